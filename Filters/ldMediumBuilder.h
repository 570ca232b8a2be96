// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::MediumBuilder
 * @brief   The medium of a problem (D and Ka) from the settings, the scalars and the seeds.
 *
 * The diffusion modes: a constant D0; edge stopping, D = D0 / (1 + (|grad s| / kappa)^2)
 * (ld::Medium::EdgeStopping), with kappa either GradientContrast or chosen from the data around
 * the seeds (ld::AutoContrast); a transfer function of the scalar; a point array. The
 * absorption modes: from the albedo, Ka = (1 - albedo) / (3 D); a constant; a transfer
 * function; a point array; or, with AutomaticAbsorption, a field that is AbsorptionCoefficient
 * for values like the seeded structure and 10 D0 / h^2 past its walls (light that leaks through
 * a wall is then absorbed within a fraction of a voxel).
 *
 * Every refused value gives the message the user sees, and the values are checked in one fixed
 * order, so that with several mistakes the first one named is always the same. The caller reads
 * the point arrays into PointFields (it knows the array types); this class only judges them.
 * VTK-free.
 */
#ifndef ldMediumBuilder_h
#define ldMediumBuilder_h

#include "LightDiffusionFiltersModule.h"
#include "ldAutoContrast.h"
#include "ldSources.h"

#include <cstdint>
#include <string>
#include <vector>

namespace ld
{

class Problem;
class Settings;

/// A point array given for D, Ka or the initial fluence, as the caller read it.
struct PointField
{
  /// An array was found for the input index.
  bool Selected = false;
  /// It has one component and one value per point.
  bool Usable = false;
  /// Its name ("(unnamed)" when it has none), for messages.
  std::string Name;
  /// The values, when usable, as float values times Scale (a power of two near the largest,
  /// chosen in double, so that double arrays beyond float's range keep their values; 1 when
  /// the largest lies well inside float's range, so that ordinary values keep their bits).
  std::vector<float> Values;
  double Scale = 1.0;
  /// The largest finite value (for messages).
  double Largest = 0.0;
  /// Values that float holds as normal numbers on their own but not divided by Scale (the
  /// field spans more than float's range), and the smallest of them.
  std::int64_t Lost = 0;
  double Smallest = 0.0;
  /// Negative or non-finite values among them.
  std::int64_t Invalid = 0;
};

class LIGHTDIFFUSIONFILTERS_EXPORT MediumBuilder
{
public:
  /// What the medium was built with. The caller initialises it with its previous values: the
  /// members are updated only as far as the build got (as the filter's Last* values).
  struct Choice
  {
    /// The kappa of the edge-stopping D (GradientContrast, or the chosen one).
    double GradientContrast = 0.0;
    /// The automatic choice's estimate, when one was made (see ld::AutoContrast).
    AutoContrast::Estimate Estimate;
  };

  /**
   * Fills the D and Ka of `problem`, whose Dims and Spacing are set. scalars: one value per
   * point (null when the settings read none, see Settings::UsesInputArray); seeds: continuous
   * indices on the same grid, invalid ones included (only the automatic choices read them);
   * d, ka: the arrays of the array modes (their values
   * are moved into the problem). Returns an empty string, or the message for the user.
   */
  static std::string Build(const Settings& settings, const double* scalars,
    const SeedIndices& seeds, PointField& d, PointField& ka, Problem& problem, Choice& choice);

  /**
   * Moves a usable field into `out` and its scale into `scale`; otherwise returns the message
   * naming input array `index` and `what` it is for ("initial fluence", ...). Without `scale`
   * (a field held as float values alone) values beyond float's range are refused.
   */
  static std::string TakeField(PointField& field, int index, const char* what,
    std::vector<float>& out, double* scale = nullptr);

private:
  static std::string ChooseAutomatically(const Settings& settings, const double* scalars,
    const SeedIndices& seeds, const Problem& problem, Choice& choice);
  static std::string BuildDiffusion(const Settings& settings, const double* scalars, PointField& d,
    Problem& problem, const Choice& choice);
  static std::string BuildAbsorption(const Settings& settings, const double* scalars,
    PointField& ka, Problem& problem, const Choice& choice);
};

} // namespace ld

#endif
