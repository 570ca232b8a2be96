// SPDX-License-Identifier: BSD-3-Clause
#include "ldRegion.h"

#include "ldAutoContrast.h"
#include "ldMedium.h"
#include "ldSettings.h"

#include <algorithm>
#include <cmath>

namespace ld
{

void Region::Normalize(
  const float* phi, std::int64_t n, Scale scale, double decades, std::vector<float>& out)
{
  out.assign(static_cast<std::size_t>(n), 0.0f);
  double peak = 0.0;
  for (std::int64_t i = 0; i < n; ++i)
  {
    peak = std::max(peak, static_cast<double>(phi[i]));
  }
  if (!(peak > 0.0))
  {
    return;
  }
  for (std::int64_t i = 0; i < n; ++i)
  {
    const double r = phi[i] / peak;
    if (!(r > 0.0))
    {
      continue;
    }
    const double v = scale == Scale::Linear ? r : 1.0 + std::log10(r) / decades;
    out[i] = static_cast<float>(std::min(1.0, std::max(0.0, v)));
  }
}

void Region::Threshold(
  const std::vector<float>& normalized, double threshold, std::vector<unsigned char>& region)
{
  region.resize(normalized.size());
  const float t = static_cast<float>(threshold);
  for (std::size_t i = 0; i < normalized.size(); ++i)
  {
    region[i] = normalized[i] > 0.0f && normalized[i] >= t ? 1 : 0;
  }
}

void Region::Grow(const float* phi, const int dims[3], const double spacing[3],
  const SeedIndices& seeds, double decay, std::vector<unsigned char>& region)
{
  const std::int64_t stride[3] = { 1, dims[0], static_cast<std::int64_t>(dims[0]) * dims[1] };
  region.assign(static_cast<std::size_t>(stride[2] * dims[2]), 0);
  const double hmin = std::min({ spacing[0], spacing[1], spacing[2] });
  // phi_q >= phi_p * exp(-decay h_a / hmin): a ratio per axis, no logarithm per face.
  double floor[3];
  for (int a = 0; a < 3; ++a)
  {
    floor[a] = std::exp(-decay * spacing[a] / hmin);
  }
  std::vector<std::int64_t> queue;
  for (const auto& c : seeds)
  {
    std::int64_t p = 0;
    bool inside = true;
    for (int a = 0; a < 3; ++a)
    {
      const long long i = std::llround(c[a]);
      inside = inside && i >= 0 && i < dims[a];
      p += inside ? i * stride[a] : 0;
    }
    if (inside && phi[p] > 0.0f && !region[p])
    {
      region[p] = 1;
      queue.push_back(p);
    }
  }
  for (std::size_t next = 0; next < queue.size(); ++next)
  {
    const std::int64_t p = queue[next];
    const std::int64_t idx[3] = { p % stride[1], (p / stride[1]) % dims[1], p / stride[2] };
    for (int a = 0; a < 3; ++a)
    {
      for (int step = -1; step <= 1; step += 2)
      {
        const std::int64_t j = idx[a] + step;
        if (j < 0 || j >= dims[a])
        {
          continue;
        }
        const std::int64_t q = p + step * stride[a];
        if (!region[q] && phi[q] > 0.0f && phi[q] >= phi[p] * floor[a])
        {
          region[q] = 1;
          queue.push_back(q);
        }
      }
    }
  }
}

Region::Overlap Region::Compare(const unsigned char* p, const unsigned char* t, std::int64_t n)
{
  Overlap o;
  for (std::int64_t i = 0; i < n; ++i)
  {
    const bool a = p[i] != 0, b = t[i] != 0;
    o.Predicted += a;
    o.Truth += b;
    o.Common += a && b;
  }
  o.Dice =
    o.Predicted + o.Truth > 0 ? 2.0 * o.Common / static_cast<double>(o.Predicted + o.Truth) : 1.0;
  o.Leak = o.Predicted > 0 ? static_cast<double>(o.Predicted - o.Common) / o.Predicted : 0.0;
  return o;
}

Region::Diagnostics Region::Diagnose(const float* phi, const std::vector<float>& d, double d0,
  const std::vector<unsigned char>& edgePoints, const std::vector<unsigned char>& like,
  const int dims[3], const double spacing[3], const std::vector<unsigned char>& region)
{
  Diagnostics out;
  const std::int64_t stride[3] = { 1, dims[0], static_cast<std::int64_t>(dims[0]) * dims[1] };
  const double edgeD = 0.5 * d0;
  double flowAll = 0.0, flowEdge = 0.0;
  std::int64_t boundary = 0, boundaryOpen = 0;
  const bool withRegion = !region.empty();
  for (int k = 0; k < dims[2]; ++k)
  {
    for (int j = 0; j < dims[1]; ++j)
    {
      for (int i = 0; i < dims[0]; ++i)
      {
        const int idx[3] = { i, j, k };
        const std::int64_t p = i + j * stride[1] + k * stride[2];
        for (int a = 0; a < 3; ++a)
        {
          if (idx[a] + 1 >= dims[a])
          {
            continue;
          }
          const std::int64_t q = p + stride[a];
          double df = d0;
          if (!d.empty())
          {
            const double dp = d[p], dq = d[q];
            df = dp + dq > 0.0 ? 2.0 * dp * dq / (dp + dq) : 0.0;
          }
          const bool edge =
            !edgePoints.empty() ? (edgePoints[p] || edgePoints[q]) : (!d.empty() && df <= edgeD);
          // Flow through the face per unit area: D_f |phi_q - phi_p| / h (the area factor is
          // common to the faces of one axis; weight by it so anisotropic grids add up).
          const double area = spacing[0] * spacing[1] * spacing[2] / spacing[a];
          const double flow =
            df * std::abs(static_cast<double>(phi[q]) - phi[p]) / spacing[a] * area;
          flowAll += flow;
          flowEdge += edge ? flow : 0.0;
          if (withRegion && region[p] != region[q])
          {
            ++boundary;
            const std::int64_t outside = region[p] ? q : p;
            const bool edgeOutside = !edgePoints.empty() ? edgePoints[outside] != 0 : edge;
            const bool likeOutside = like.empty() || like[outside] != 0;
            boundaryOpen += !edgeOutside && likeOutside ? 1 : 0;
          }
        }
      }
    }
  }
  out.EdgeFlowFraction = flowAll > 0.0 ? flowEdge / flowAll : 0.0;
  out.BoundaryFaces = boundary;
  out.OpenBoundaryFraction = boundary > 0 ? static_cast<double>(boundaryOpen) / boundary : 0.0;
  if (d.empty() && edgePoints.empty())
  {
    out.Advice = "no edges (constant D): the contrast does not apply";
  }
  else if (out.EdgeFlowFraction > 0.5)
  {
    out.Advice = "overflow: over half of the light flow crosses edges; lower GradientContrast "
                 "(or raise the absorption outside the structure)";
  }
  else if (withRegion && out.OpenBoundaryFraction > 0.04)
  {
    out.Advice = "stops short: the region ends inside the structure; raise GradientContrast, "
                 "lower the absorption inside it or the RegionThreshold";
  }
  else
  {
    out.Advice = "ok: the light stays inside edges and fills the structure";
  }
  return out;
}

void Region::AddRim(const double* scalars, const int dims[3], double seedValue, double wall,
  std::vector<unsigned char>& region)
{
  const std::int64_t stride[3] = { 1, dims[0], static_cast<std::int64_t>(dims[0]) * dims[1] };
  std::vector<std::int64_t> rim;
  for (std::int64_t p = 0; p < static_cast<std::int64_t>(region.size()); ++p)
  {
    if (region[p] || !(std::abs(scalars[p] - seedValue) <= wall))
    {
      continue;
    }
    const std::int64_t idx[3] = { p % stride[1], (p / stride[1]) % dims[1], p / stride[2] };
    bool touches = false;
    for (int a = 0; a < 3 && !touches; ++a)
    {
      touches = (idx[a] > 0 && region[p - stride[a]]) || (idx[a] + 1 < dims[a] && region[p + stride[a]]);
    }
    if (touches)
    {
      rim.push_back(p);
    }
  }
  for (std::int64_t p : rim)
  {
    region[p] = 1;
  }
}

Region::Analysis Region::Analyze(const float* phi, const int dims[3], const double spacing[3],
  const double* scalars, const SeedIndices& seeds, const Settings& s, double kappa)
{
  Analysis out;
  const std::int64_t n = static_cast<std::int64_t>(dims[0]) * dims[1] * dims[2];
  AutoContrast::Estimate est;
  const bool estimated = scalars &&
    AutoContrast::Choose(scalars, dims, spacing, seeds, s.AutomaticRadius, s.SourceRadius, est);
  if (s.RegionScale == static_cast<int>(Scale::Local))
  {
    Grow(phi, dims, spacing, seeds, s.RegionDecay, out.Mask);
    if (estimated)
    {
      AddRim(scalars, dims, est.SeedValue, std::abs(est.EdgeValue - est.SeedValue), out.Mask);
    }
  }
  else
  {
    std::vector<float> normalized;
    Normalize(phi, n, s.RegionScale == 0 ? Scale::Linear : Scale::Logarithmic, s.RegionDecades,
      normalized);
    Threshold(normalized, s.RegionThreshold, out.Mask);
  }
  for (unsigned char m : out.Mask)
  {
    out.Inside += m;
  }
  const bool gradient = s.DiffusionMode == Settings::DiffusionGradient;
  if (!gradient && s.DiffusionMode != Settings::DiffusionConstant)
  {
    return out;
  }
  std::vector<float> d;
  std::vector<unsigned char> edges, like;
  if (scalars && gradient)
  {
    Medium::EdgeStopping(scalars, dims, spacing, s.DiffusionCoefficient, kappa, d);
  }
  if (estimated)
  {
    // D = 1/(1 + (g/wall)^2) <= 1/2 exactly where g >= wall.
    std::vector<float> unit;
    Medium::EdgeStopping(scalars, dims, spacing, 1.0, est.WallGradient, unit);
    edges.resize(unit.size());
    for (std::size_t i = 0; i < unit.size(); ++i)
    {
      edges[i] = unit[i] <= 0.5f ? 1 : 0;
    }
    out.HasWallGradient = true;
    out.WallGradient = est.WallGradient;
    // Like the structure: within the inner window of the automatic absorption.
    like.resize(static_cast<std::size_t>(n));
    for (std::int64_t i = 0; i < n; ++i)
    {
      like[i] = std::abs(scalars[i] - est.SeedValue) <= est.Window ? 1 : 0;
    }
  }
  out.HasDiagnostics = true;
  out.Diagnosis = Diagnose(phi, d, s.DiffusionCoefficient, edges, like, dims, spacing, out.Mask);
  return out;
}

} // namespace ld
