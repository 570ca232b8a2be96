// SPDX-License-Identifier: BSD-3-Clause
#include "ldLabels.h"

#include "ldRegion.h"
#include "ldSettings.h"

#include <climits>
#include <sstream>

namespace ld
{

std::string Labels::Group(const std::vector<long long>& labels, Groups& groups)
{
  groups.clear();
  for (std::size_t s = 0; s < labels.size(); ++s)
  {
    const long long label = labels[s];
    if (label < 1 || label > INT_MAX)
    {
      std::ostringstream os;
      os << "Seed " << s << " has label " << label
         << "; seed labels must be integers >= 1 (0 means no seed in DominantSeed).";
      return os.str();
    }
    groups[label].push_back(static_cast<std::int64_t>(s));
  }
  return groups.empty() ? "No seed points: the seed label array is empty." : std::string();
}

Labels::Labels(std::int64_t points, bool irradiance, const Settings& s)
  : Points(points)
  , Linear(s.RegionScale == 0)
  , Decades(s.RegionDecades)
  , Threshold(static_cast<float>(s.RegionThreshold))
  , Sum(static_cast<std::size_t>(points), 0.0)
  , Best(static_cast<std::size_t>(points), 0.0f)
  , Dominant(static_cast<std::size_t>(points), 0)
{
  if (irradiance)
  {
    this->IrradianceSum.assign(static_cast<std::size_t>(3 * points), 0.0);
  }
}

void Labels::Add(
  long long label, const float* phi, const float* irradiance, const unsigned char* region)
{
  const std::int64_t n = this->Points;
  for (std::int64_t i = 0; i < n; ++i)
  {
    this->Sum[i] += phi[i];
  }
  for (std::size_t i = 0; irradiance && i < this->IrradianceSum.size(); ++i)
  {
    this->IrradianceSum[i] += irradiance[i];
  }
  // With a local region, phi / max(phi) orders the labels: the same order as the logarithmic
  // scale, without its clamp at RegionDecades, which the region may reach beyond.
  std::vector<float> normalized;
  Region::Normalize(phi, n,
    this->Linear || region ? Region::Scale::Linear : Region::Scale::Logarithmic, this->Decades,
    normalized);
  for (std::int64_t i = 0; i < n; ++i)
  {
    const float v = normalized[i];
    const bool candidate = region ? region[i] != 0 : v >= this->Threshold;
    if (v > 0.0f && candidate && v > this->Best[i])
    {
      this->Best[i] = v;
      this->Dominant[i] = static_cast<int>(label);
    }
  }
}

void Labels::GetFluence(float* out) const
{
  for (std::size_t i = 0; i < this->Sum.size(); ++i)
  {
    out[i] = static_cast<float>(this->Sum[i]);
  }
}

void Labels::GetIrradiance(float* out) const
{
  for (std::size_t i = 0; i < this->IrradianceSum.size(); ++i)
  {
    out[i] = static_cast<float>(this->IrradianceSum[i]);
  }
}

std::int64_t Labels::GetRegion(unsigned char* out) const
{
  std::int64_t inside = 0;
  for (std::size_t i = 0; i < this->Dominant.size(); ++i)
  {
    out[i] = this->Dominant[i] > 0 ? 1 : 0;
    inside += out[i];
  }
  return inside;
}

} // namespace ld
