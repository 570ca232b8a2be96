// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::Labels
 * @brief   The per-label runs of a seed label array, assembled: the summed fluence and the
 *          label that dominates each point.
 *
 * With a seed label array, one diffusion runs per distinct label and the output holds each
 * label's fluence, their sum (the equation is linear in the sources, so the sum is the run of
 * all seeds together), and at each point the label whose normalised fluence is the highest
 * (0 where none reaches the region threshold, or where no light arrives). Normalising each
 * label's fluence by its own maximum lets a weak seed own the structure it lights even next to
 * a strong one. Labels must be >= 1: 0 means "no label" in the output. VTK-free.
 */
#ifndef ldLabels_h
#define ldLabels_h

#include "LightDiffusionFiltersModule.h"

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace ld
{

class Settings;

class LIGHTDIFFUSIONFILTERS_EXPORT Labels
{
public:
  /// Seed indices by label: labels in increasing order, the seeds of each in their order.
  using Groups = std::map<long long, std::vector<std::int64_t>>;

  /**
   * Groups seeds by their `labels` (one per seed). Returns an empty string, or the message
   * naming the first seed whose label is not an integer in [1, INT_MAX], or saying that there
   * are no seeds.
   */
  static std::string Group(const std::vector<long long>& labels, Groups& groups);

  /// An assembly over `points` points, with the irradiance summed too when `irradiance`; the
  /// region threshold, scale and decades come from `settings`.
  Labels(std::int64_t points, bool irradiance, const Settings& settings);

  /// Adds the run of `label`: its fluence and (null when not computed) irradiance. region: the
  /// label's own local region (RegionScale Local), or null; where given, a label may own a point
  /// only inside it, in place of the threshold.
  void Add(long long label, const float* phi, const float* irradiance,
    const unsigned char* region = nullptr);

  /// The summed fluence and irradiance (3 components), rounded to float once at the end.
  void GetFluence(float* out) const;
  void GetIrradiance(float* out) const;
  /// The dominant label at each point (0: none).
  const std::vector<int>& GetDominant() const { return this->Dominant; }
  /// The region of all the labels: 1 where some label dominates. Returns its point count.
  std::int64_t GetRegion(unsigned char* out) const;

private:
  std::int64_t Points;
  bool Linear;
  double Decades;
  float Threshold;
  std::vector<double> Sum, IrradianceSum;
  std::vector<float> Best;
  std::vector<int> Dominant;
};

} // namespace ld

#endif
