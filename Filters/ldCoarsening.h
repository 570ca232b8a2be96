// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::Coarsening
 * @brief   Solve on a coarser grid, then interpolate back: speed and memory for accuracy.
 *
 * Coarse point c stands at fine point c*f along each axis with more than one point. Its D is the
 * harmonic mean of the fine D over the block of fine points nearest to it (so a wall, D = 0,
 * stays closed: it becomes thicker, never open), its Ka and initial fluence the arithmetic
 * means; each source voxel moves to the nearest coarse point with its power kept. Fields come
 * back by trilinear interpolation.
 */
#ifndef ldCoarsening_h
#define ldCoarsening_h

#include "LightDiffusionFiltersModule.h"
#include "ldProblem.h"

namespace ld
{

class LIGHTDIFFUSIONFILTERS_EXPORT Coarsening
{
public:
  /// The coarse problem (factor >= 1; 1 returns a copy).
  static Problem Coarsen(const Problem& fine, int factor);
  /// Coarse dimensions for fine dimensions and a factor.
  static void CoarseDims(const int fine[3], int factor, int coarse[3]);
  /// Trilinear interpolation of a coarse field with `components` values per point.
  static void Interpolate(const float* coarse, const int coarseDims[3], int factor, int components,
    const int fineDims[3], float* fine);

private:
  /// D (harmonic), Ka and initial fluence (arithmetic) means over each coarse point's block.
  static void CoarsenFields(const Problem& fine, int factor, Problem& coarse);
  static void CoarsenSources(const Problem& fine, int factor, Problem& coarse);
};

} // namespace ld

#endif
