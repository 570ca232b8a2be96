// SPDX-License-Identifier: BSD-3-Clause
#include "ldAutoContrast.h"
#include "ldMedium.h"
#include "ldSources.h"

#include <algorithm>
#include <cmath>

namespace ld
{

namespace
{
double Median(std::vector<double>& v)
{
  if (v.empty())
  {
    return 0.0;
  }
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// |grad s| at point (i, j, k), as ld::Medium computes it for the edge-stopping D.
double GradientMagnitude(
  const double* s, const int dims[3], const double spacing[3], int i, int j, int k)
{
  return std::sqrt(Medium::GradientSquared(s, dims, spacing, i, j, k));
}

// The median of the 3x3x3 block around (i, j, k), clamped at the faces: the value the
// absorption reads, so that noise does not punch absorbing holes into a structure.
double Median27(const double* s, const int dims[3], int i, int j, int k)
{
  double window[27];
  int m = 0;
  for (int dk = -1; dk <= 1; ++dk)
  {
    const int kk = std::min(dims[2] - 1, std::max(0, k + dk));
    for (int dj = -1; dj <= 1; ++dj)
    {
      const int jj = std::min(dims[1] - 1, std::max(0, j + dj));
      for (int di = -1; di <= 1; ++di)
      {
        const int ii = std::min(dims[0] - 1, std::max(0, i + di));
        window[m++] = s[ii + jj * static_cast<std::int64_t>(dims[0]) +
          kk * static_cast<std::int64_t>(dims[0]) * dims[1]];
      }
    }
  }
  std::nth_element(window, window + 13, window + 27);
  return window[13];
}

// The 3x3x3 medians at the flat indices `points`.
std::vector<double> Medians27(const double* s, const int dims[3], const std::vector<std::int64_t>& points)
{
  const std::int64_t sy = dims[0], sz = static_cast<std::int64_t>(dims[0]) * dims[1];
  std::vector<double> out;
  out.reserve(points.size());
  for (std::int64_t p : points)
  {
    out.push_back(Median27(s, dims, static_cast<int>(p % sy),
      static_cast<int>((p / sy) % dims[1]), static_cast<int>(p / sz)));
  }
  return out;
}

// Every voxel within `radius` of any seed inside the grid (ball), and within `seedRadius`
// (core), each once and in index order.
void Neighbourhood(const int dims[3], const double spacing[3],
  const std::vector<std::array<double, 3>>& seeds, double radius, double seedRadius,
  std::vector<std::int64_t>& ball, std::vector<std::int64_t>& core)
{
  const std::int64_t sy = dims[0], sz = static_cast<std::int64_t>(dims[0]) * dims[1];
  for (const auto& c : seeds)
  {
    bool inside = true;
    for (int a = 0; a < 3; ++a)
    {
      inside = inside && c[a] >= -0.5 && c[a] <= dims[a] - 0.5;
    }
    if (!inside)
    {
      continue;
    }
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a)
    {
      Sources::Reach(c[a], radius / spacing[a], dims[a], lo[a], hi[a]);
    }
    for (int k = lo[2]; k <= hi[2]; ++k)
    {
      for (int j = lo[1]; j <= hi[1]; ++j)
      {
        for (int i = lo[0]; i <= hi[0]; ++i)
        {
          const double dx = (i - c[0]) * spacing[0], dy = (j - c[1]) * spacing[1],
                       dz = (k - c[2]) * spacing[2];
          const double r2 = dx * dx + dy * dy + dz * dz;
          if (r2 <= radius * radius)
          {
            ball.push_back(i + j * sy + k * sz);
          }
          if (r2 <= seedRadius * seedRadius)
          {
            core.push_back(i + j * sy + k * sz);
          }
        }
      }
    }
  }
  std::sort(ball.begin(), ball.end());
  ball.erase(std::unique(ball.begin(), ball.end()), ball.end());
  std::sort(core.begin(), core.end());
  core.erase(std::unique(core.begin(), core.end()), core.end());
}
}

bool AutoContrast::Choose(const double* s, const int dims[3], const double spacing[3],
  const std::vector<std::array<double, 3>>& seeds, double radius, double seedRadius, Estimate& est)
{
  const double hmin = std::min({ spacing[0], spacing[1], spacing[2] });
  if (!(radius > 0.0))
  {
    radius = AutomaticRadius(spacing);
  }
  seedRadius = std::max(seedRadius, 1.01 * hmin);
  const std::int64_t sy = dims[0], sz = static_cast<std::int64_t>(dims[0]) * dims[1];
  std::vector<std::int64_t> ball, core;
  Neighbourhood(dims, spacing, seeds, radius, seedRadius, ball, core);
  if (ball.empty() || core.empty())
  {
    return false;
  }
  std::vector<double> g(ball.size());
  for (std::size_t n = 0; n < ball.size(); ++n)
  {
    const std::int64_t p = ball[n];
    const int i = static_cast<int>(p % sy), j = static_cast<int>((p / sy) % dims[1]),
              k = static_cast<int>(p / sz);
    g[n] = GradientMagnitude(s, dims, spacing, i, j, k);
  }
  std::vector<double> sorted = g;
  std::sort(sorted.begin(), sorted.end());
  const double gNoise = sorted[sorted.size() / 2];
  const std::size_t top =
    std::min(sorted.size() - 1, static_cast<std::size_t>(0.9 * sorted.size()));
  std::vector<double> upper(sorted.begin() + static_cast<std::ptrdiff_t>(top), sorted.end());
  const double gEdge = Median(upper);
  if (!(gEdge > 0.0))
  {
    return false;
  }
  // kappa = gNoise / 3: inside the structure D ~ 0.1 D0 (noise gradients), at walls
  // D ~ (3 gNoise / gEdge)^2 D0 / 9... the ratio of the two is about (gNoise / gEdge)^2 for any
  // kappa well below gNoise, so a smaller kappa only shortens the diffusion length inside.
  const double kappa = (gNoise > 0.0 ? gNoise : 0.01 * gEdge) / 3.0;

  std::vector<double> values;
  values.reserve(core.size());
  for (std::int64_t p : core)
  {
    values.push_back(s[p]);
  }
  const double seedValue = Median(values);
  // The walls: the voxels of the ball whose gradient is at least the geometric mean of the
  // noise and wall gradients. Every wall voxel lies between the structure and what surrounds
  // it, so the median of their values is the partial-volume value of the nearest walls.
  const double wall = std::sqrt(std::max(gNoise, 1e-12 * gEdge) * gEdge);
  // Where the gradients are all equal (a uniform ramp), the mean equals them and rounding
  // alone would decide, differently at another scale of the same problem: gradients within
  // 1e-9 of the mean (far above rounding, far below any real contrast) count as walls.
  const double atLeast = wall * (1.0 - 1e-9);
  values.clear();
  for (std::size_t n = 0; n < ball.size(); ++n)
  {
    if (g[n] >= atLeast)
    {
      values.push_back(s[ball[n]]);
    }
  }
  const double wallMedian = values.empty() ? seedValue : Median(values);
  // The two classes of the ball as the absorption reads it (3x3x3 medians): the split guards
  // the walls' median where that lands in the seed's own class.
  std::vector<double> smoothed = Medians27(s, dims, ball);
  const double split = Otsu(smoothed);
  const double edgeValue = GuardEdge(seedValue, wallMedian, split);
  // The structure's own spread: the robust deviation (1.4826 MAD) of the values the absorption
  // reads (3x3x3 medians) over the seed's core.
  values = Medians27(s, dims, core);
  const double centre = Median(values);
  for (double& v : values)
  {
    v = std::abs(v - centre);
  }
  const double spread = 1.4826 * Median(values);

  est.Kappa = kappa;
  est.NoiseGradient = gNoise;
  est.EdgeGradient = gEdge;
  est.WallGradient = wall;
  est.SeedValue = seedValue;
  est.EdgeValue = edgeValue;
  est.SplitValue = split;
  est.EdgeFromSplit = edgeValue != wallMedian;
  est.SeedSpread = spread;
  const double narrow = Window(seedValue, edgeValue, spread);
  const double walls = std::abs(edgeValue - seedValue);
  est.Window = narrow < walls && !SeparateClass(s, dims, seedValue, edgeValue, narrow) ? walls : narrow;
  est.Samples = static_cast<std::int64_t>(ball.size());
  return true;
}

double AutoContrast::Otsu(std::vector<double>& v)
{
  if (v.size() < 2)
  {
    return v.empty() ? 0.0 : v[0];
  }
  std::sort(v.begin(), v.end());
  // Values relative to the lowest: the prefix sums keep their precision on offset data (CT's
  // -1000 HU beside spreads of a few HU).
  const double base = v.front();
  double total = 0.0;
  for (double x : v)
  {
    total += x - base;
  }
  const double n = static_cast<double>(v.size());
  double below = 0.0, best = -1.0;
  std::size_t at = 0;
  for (std::size_t k = 1; k < v.size(); ++k)
  {
    below += v[k - 1] - base;
    if (v[k] == v[k - 1])
    {
      continue; // not a split: equal values stay in one class
    }
    const double n0 = static_cast<double>(k), n1 = n - n0;
    const double m0 = below / n0, m1 = (total - below) / n1;
    const double between = n0 * n1 * (m1 - m0) * (m1 - m0);
    if (between > best)
    {
      best = between;
      at = k;
    }
  }
  return at == 0 ? v.front() : 0.5 * (v[at - 1] + v[at]);
}

double AutoContrast::GuardEdge(double seedValue, double edge, double split)
{
  // Only ever wider: a ball all inside one material splits its noise, whose threshold lies
  // nearer the seed's value than any wall, and keeps the walls' median.
  return std::abs(edge - seedValue) < 0.5 * std::abs(split - seedValue) ? split : edge;
}

double AutoContrast::AutomaticRadius(const double spacing[3])
{
  // A ball in world units: the statistics read the same physical neighbourhood along every
  // axis. 12 voxels of the finest spacing alone reach about one 5 mm slice either side of the
  // seed, so a structure a few slices thick never shows its walls across the slices.
  const double hmin = std::min({ spacing[0], spacing[1], spacing[2] });
  const double hmax = std::max({ spacing[0], spacing[1], spacing[2] });
  return std::max(12.0 * hmin, 3.0 * hmax);
}

double AutoContrast::Window(double seedValue, double edgeValue, double spread)
{
  // At most 20 spreads of the structure's own values: wide enough for the partial-volume
  // values of its walls on the phantoms of Testing/Regions, narrow enough that a third class of
  // values near the structure's (the lungs at -850 HU beside airways at -1000) absorbs, which
  // the walls' midpoint alone cannot see when no wall lies between them (chosen on the tuning
  // set of Testing/Regions among 5, 10, 20, 30 and 40 spreads). With no spread (a constant
  // core), the walls' value alone.
  const double wall = std::abs(edgeValue - seedValue);
  return spread > 0.0 ? std::min(wall, 20.0 * spread) : wall;
}

bool AutoContrast::SeparateClass(
  const double* s, const int dims[3], double seedValue, double edgeValue, double narrow)
{
  const double walls = std::abs(edgeValue - seedValue);
  const double side = edgeValue >= seedValue ? 1.0 : -1.0;
  int lattice[3];
  for (int a = 0; a < 3; ++a)
  {
    lattice[a] = (dims[a] + 1) / 2;
  }
  const std::int64_t ly = lattice[0], lz = static_cast<std::int64_t>(lattice[0]) * lattice[1];
  // 0: elsewhere, 1: the structure's own class (within the narrow window), 2: the band.
  std::vector<unsigned char> kind(static_cast<std::size_t>(lz * lattice[2]));
  std::int64_t own = 0;
  for (int k = 0; k < lattice[2]; ++k)
  {
    for (int j = 0; j < lattice[1]; ++j)
    {
      for (int i = 0; i < lattice[0]; ++i)
      {
        const double d = (Median27(s, dims, 2 * i, 2 * j, 2 * k) - seedValue) * side;
        unsigned char& c = kind[i + j * ly + k * lz];
        c = std::abs(d) <= narrow ? 1 : (d > narrow && d <= walls ? 2 : 0);
        own += c == 1 ? 1 : 0;
      }
    }
  }
  std::int64_t interior = 0;
  for (int k = 1; k + 1 < lattice[2]; ++k)
  {
    for (int j = 1; j + 1 < lattice[1]; ++j)
    {
      for (int i = 1; i + 1 < lattice[0]; ++i)
      {
        const std::int64_t p = i + j * ly + k * lz;
        interior += kind[p] == 2 && kind[p - 1] == 2 && kind[p + 1] == 2 && kind[p - ly] == 2 &&
            kind[p + ly] == 2 && kind[p - lz] == 2 && kind[p + lz] == 2
          ? 1
          : 0;
      }
    }
  }
  return interior > own;
}

void AutoContrast::Absorption(const double* s, const int dims[3], const Estimate& est,
  double kaInside, double kaOutside, std::vector<float>& ka)
{
  const std::int64_t n = static_cast<std::int64_t>(dims[0]) * dims[1] * dims[2];
  std::vector<double> a(static_cast<std::size_t>(n));
  for (int k = 0; k < dims[2]; ++k)
  {
    for (int j = 0; j < dims[1]; ++j)
    {
      for (int i = 0; i < dims[0]; ++i)
      {
        a[i + j * static_cast<std::int64_t>(dims[0]) +
          k * static_cast<std::int64_t>(dims[0]) * dims[1]] = Median27(s, dims, i, j, k);
      }
    }
  }
  ka.resize(static_cast<std::size_t>(n));
  const double w = est.Window;
  for (std::int64_t i = 0; i < n; ++i)
  {
    const double d = std::abs(a[i] - est.SeedValue);
    double t;
    if (!(w > 0.0))
    {
      t = d > 0.0 ? 1.0 : 0.0;
    }
    else
    {
      t = std::min(1.0, std::max(0.0, (d - w) / (0.5 * w)));
    }
    ka[i] = static_cast<float>(kaInside + t * (kaOutside - kaInside));
  }
}

} // namespace ld
