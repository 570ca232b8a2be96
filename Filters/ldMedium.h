// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::Medium
 * @brief   Maps a scalar field to optical coefficients (the paper's section 4.2).
 */
#ifndef ldMedium_h
#define ldMedium_h

#include "LightDiffusionFiltersModule.h"

#include <cstdint>
#include <vector>

namespace ld
{

class TransferFunction;

class LIGHTDIFFUSIONFILTERS_EXPORT Medium
{
public:
  /**
   * Edge-stopping diffusion: D = D0 / (1 + (|grad s| / kappa)^2), with |grad s| from central
   * differences in physical units (one-sided on the grid's faces; axes with one point skipped).
   * Light then spreads freely through homogeneous structures and is held back at their edges.
   */
  static void EdgeStopping(const double* scalars, const int dims[3], const double spacing[3],
    double d0, double kappa, std::vector<float>& d);

  /// |grad s|^2 at point (i, j, k): central differences, one-sided on the faces, and no term
  /// for an axis with a single point.
  static double GradientSquared(
    const double* s, const int dims[3], const double spacing[3], int i, int j, int k);

  /**
   * The image's typical gradient: the median of |grad s| over the points where it is not 0
   * (0 when there are none, a constant image). GradientContrast = 0 takes it as kappa, so that
   * D halves at the median gradient and the image's stronger edges hold the light back. It is
   * in the scalars' units per length: scaling the scalars by c scales it by c and leaves D, and
   * so the fluence, as it was. Zero gradients are left out, so a constant background (the air
   * around a head) does not make it 0.
   */
  static double TypicalGradient(const double* scalars, const int dims[3], const double spacing[3]);

  /// out[i] = tf(scalars[i]).
  static void Map(
    const double* scalars, std::int64_t n, const TransferFunction& tf, std::vector<float>& out);
};

} // namespace ld

#endif
