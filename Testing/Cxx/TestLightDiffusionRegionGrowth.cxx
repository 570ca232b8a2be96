// SPDX-License-Identifier: BSD-3-Clause
// The local region criterion (ld::Region::Grow) against a brute-force fixed point and against
// exponential profiles whose per-voxel fall is known in closed form; the partial-volume rim
// (ld::Region::AddRim) and the absorption window (ld::AutoContrast::Window) against hand counts;
// the automatic neighbourhood of ld::AutoContrast::Choose against a brute-force count of the
// voxels within the documented radius, and against a wall it must reach across thick slices;
// Otsu's split (ld::AutoContrast::Otsu) against a brute-force minimum of the within-class sum of
// squares, and the window it guards (GuardEdge, Choose) on a structure whose texture makes
// most of the ball's steep gradients.
#include "ldAutoContrast.h"
#include "ldRegion.h"
#include "ldTestUtilities.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace
{
// Repeats "add every point that has a face neighbour in the region across which phi falls by at
// most decay h_a / hmin in ln" until nothing changes: the definition, with no queue.
std::vector<unsigned char> FixedPoint(const std::vector<float>& phi, const int dims[3],
  const double h[3], const std::vector<std::array<int, 3>>& seeds, double decay)
{
  const std::int64_t stride[3] = { 1, dims[0], static_cast<std::int64_t>(dims[0]) * dims[1] };
  std::vector<unsigned char> r(phi.size(), 0);
  for (const auto& s : seeds)
  {
    const std::int64_t p = s[0] + s[1] * stride[1] + s[2] * stride[2];
    r[p] = phi[p] > 0.0f ? 1 : 0;
  }
  const double hmin = std::min({ h[0], h[1], h[2] });
  for (bool changed = true; changed;)
  {
    changed = false;
    for (int k = 0; k < dims[2]; ++k)
      for (int j = 0; j < dims[1]; ++j)
        for (int i = 0; i < dims[0]; ++i)
        {
          const int idx[3] = { i, j, k };
          const std::int64_t q = i + j * stride[1] + k * stride[2];
          if (r[q] || !(phi[q] > 0.0f))
          {
            continue;
          }
          for (int a = 0; a < 3 && !r[q]; ++a)
          {
            for (int d = -1; d <= 1 && !r[q]; d += 2)
            {
              if (idx[a] + d < 0 || idx[a] + d >= dims[a])
              {
                continue;
              }
              const std::int64_t p = q + d * stride[a];
              if (r[p] && std::log(static_cast<double>(phi[p]) / phi[q]) <= decay * h[a] / hmin)
              {
                r[q] = 1;
                changed = true;
              }
            }
          }
        }
  }
  return r;
}

// The number of grid points within `radius` (world units) of point c (voxel indices): the ball
// the documentation describes, counted with no clipping shortcut.
std::int64_t PointsWithin(const int dims[3], const double h[3], const double c[3], double radius)
{
  std::int64_t n = 0;
  for (int k = 0; k < dims[2]; ++k)
    for (int j = 0; j < dims[1]; ++j)
      for (int i = 0; i < dims[0]; ++i)
      {
        const double dx = (i - c[0]) * h[0], dy = (j - c[1]) * h[1], dz = (k - c[2]) * h[2];
        n += dx * dx + dy * dy + dz * dz <= radius * radius ? 1 : 0;
      }
  return n;
}

// A slab s = 0 within `halfSlices` slices of slice k0 and 100 beyond, plus a deterministic
// noise of amplitude 1, so that the ball has a noise gradient everywhere and a wall gradient
// (100 / (2 h_z)) only on the slab's faces.
std::vector<double> Slab(const int dims[3], int k0, int halfSlices)
{
  std::vector<double> s(static_cast<std::size_t>(dims[0]) * dims[1] * dims[2]);
  std::uint32_t state = 2024u;
  for (std::size_t p = 0; p < s.size(); ++p)
  {
    state = state * 1664525u + 1013904223u;
    const int k = static_cast<int>(p / (static_cast<std::size_t>(dims[0]) * dims[1]));
    s[p] = (std::abs(k - k0) <= halfSlices ? 0.0 : 100.0) + (state >> 8) / 16777216.0;
  }
  return s;
}

// Choose with `radius` (0: automatic) from the centre of the slab; false if it found nothing.
bool ChooseOnSlab(const int dims[3], const double h[3], int halfSlices, double radius,
  ld::AutoContrast::Estimate& est)
{
  const std::vector<double> s = Slab(dims, dims[2] / 2, halfSlices);
  const std::vector<std::array<double, 3>> seeds = { { (dims[0] - 1) / 2.0, (dims[1] - 1) / 2.0,
    static_cast<double>(dims[2] / 2) } };
  return ld::AutoContrast::Choose(s.data(), dims, h, seeds, radius, 0.0, est);
}

// Otsu by its definition: the split of the sorted values (between two different ones) with the
// least within-class sum of squares, each class's sum computed from scratch; the midpoint.
double BruteOtsu(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  double best = std::numeric_limits<double>::infinity(), at = v.front();
  for (std::size_t k = 1; k < v.size(); ++k)
  {
    if (v[k] == v[k - 1])
    {
      continue;
    }
    double within = 0.0;
    for (int c = 0; c < 2; ++c)
    {
      const std::size_t lo = c ? k : 0, hi = c ? v.size() : k;
      double mean = 0.0;
      for (std::size_t i = lo; i < hi; ++i)
      {
        mean += v[i] / static_cast<double>(hi - lo);
      }
      for (std::size_t i = lo; i < hi; ++i)
      {
        within += (v[i] - mean) * (v[i] - mean);
      }
    }
    if (within < best)
    {
      best = within;
      at = 0.5 * (v[k - 1] + v[k]);
    }
  }
  return at;
}

// A deterministic value in [-1, 1) per point (an LCG hash), the same on every platform.
double Texture(std::uint32_t p)
{
  std::uint32_t x = p * 2654435761u + 12345u;
  x ^= x >> 13;
  x *= 1103515245u;
  x ^= x >> 16;
  return (x % 20001u) / 10000.0 - 1.0;
}

// The median of the 3x3x3 block, clamped at the faces, by a full sort.
double BlockMedian(const std::vector<double>& s, const int dims[3], int i, int j, int k)
{
  std::vector<double> b;
  for (int dk = -1; dk <= 1; ++dk)
  {
    for (int dj = -1; dj <= 1; ++dj)
    {
      for (int di = -1; di <= 1; ++di)
      {
        const int ii = std::min(dims[0] - 1, std::max(0, i + di));
        const int jj = std::min(dims[1] - 1, std::max(0, j + dj));
        const int kk = std::min(dims[2] - 1, std::max(0, k + dk));
        b.push_back(s[ii + dims[0] * (jj + dims[1] * kk)]);
      }
    }
  }
  std::sort(b.begin(), b.end());
  return b[13];
}

int SplitWindow()
{
  int failures = 0;
  {
    // Two offset modes (CT-like values, spreads of a few units) and ties.
    std::vector<double> v;
    for (std::uint32_t i = 0; i < 300; ++i)
    {
      v.push_back((i % 3 == 0 ? -1000.0 : -850.0) + 7.0 * Texture(i));
    }
    v.push_back(-850.0);
    v.push_back(-850.0);
    std::vector<double> w = v;
    const double otsu = ld::AutoContrast::Otsu(w), brute = BruteOtsu(v);
    ldtest::Check(otsu == brute && otsu > -993.0 && otsu < -857.0,
      "Otsu: the brute-force split of two modes (" + std::to_string(otsu) + " vs " +
        std::to_string(brute) + ")",
      failures);
    std::vector<double> flat(10, 5.0), two = { 3.0, 1.0 };
    ldtest::Check(ld::AutoContrast::Otsu(flat) == 5.0 && ld::AutoContrast::Otsu(two) == 2.0,
      "Otsu: equal values give that value, two values their midpoint", failures);
  }
  ldtest::Check(ld::AutoContrast::GuardEdge(0.0, 10.0, 100.0) == 100.0 &&
      ld::AutoContrast::GuardEdge(0.0, 60.0, 100.0) == 60.0 &&
      ld::AutoContrast::GuardEdge(0.0, -10.0, 100.0) == 100.0 &&
      ld::AutoContrast::GuardEdge(0.0, -60.0, 100.0) == -60.0 &&
      ld::AutoContrast::GuardEdge(0.0, 5.0, 0.0) == 5.0,
    "GuardEdge: the split replaces an edge value less than half-way to it, never a wider one",
    failures);
  // A bright textured structure (800 +- 400, x <= 20) beside a flat background (300) in a 31^3
  // grid, seed at the centre, radius 12: most of the ball's steep gradients are the texture's,
  // so the walls' median lands in the structure; its 3x3x3 medians stay near 800. The window
  // must hold the structure's medians and leave the background out.
  const int dims[3] = { 31, 31, 31 };
  const double h[3] = { 1.0, 1.0, 1.0 };
  std::vector<double> s(31 * 31 * 31);
  for (int p = 0; p < 31 * 31 * 31; ++p)
  {
    s[p] = p % 31 <= 20 ? 800.0 + 400.0 * Texture(static_cast<std::uint32_t>(p)) : 300.0;
  }
  ld::AutoContrast::Estimate est;
  const bool found =
    ld::AutoContrast::Choose(s.data(), dims, h, { { 15.0, 15.0, 15.0 } }, 12.0, 0.0, est);
  std::vector<double> ball;
  std::int64_t inside = 0, held = 0;
  for (int k = 0; k < 31; ++k)
  {
    for (int j = 0; j < 31; ++j)
    {
      for (int i = 0; i < 31; ++i)
      {
        const double r2 = (i - 15.0) * (i - 15.0) + (j - 15.0) * (j - 15.0) + (k - 15.0) * (k - 15.0);
        if (r2 > 144.0)
        {
          continue;
        }
        const double m = BlockMedian(s, dims, i, j, k);
        ball.push_back(m);
        if (i <= 19)
        {
          ++inside;
          held += std::abs(m - est.SeedValue) <= est.Window ? 1 : 0;
        }
      }
    }
  }
  ldtest::Check(found && est.SplitValue == BruteOtsu(ball) && est.EdgeFromSplit &&
      est.EdgeValue == est.SplitValue,
    "Choose: the split is Otsu's of the ball's 3x3x3 medians (" + std::to_string(est.SplitValue) +
      " vs " + std::to_string(BruteOtsu(ball)) + ") and replaces the collapsed edge value",
    failures);
  ldtest::Check(found && held >= 0.99 * inside && std::abs(300.0 - est.SeedValue) > 1.5 * est.Window,
    "Choose: the window (" + std::to_string(est.SeedValue) + " +- " + std::to_string(est.Window) +
      ") holds " + std::to_string(held) + " of the structure's " + std::to_string(inside) +
      " medians and leaves the background out",
    failures);
  return failures;
}

// The least set holding `start` and closed under "q joins from a face neighbour p in it when
// phi_q >= phi_p exp(-decay h_a / hmin) min(1, r_p / r_q)", r the distance to the nearest
// centre (a loop over all of them), at least hmin: GrowFrom's definition, by repeated sweeps.
std::vector<unsigned char> SpreadingFixedPoint(const std::vector<float>& phi, const int dims[3],
  const double h[3], const std::vector<std::int64_t>& start, double decay,
  const std::vector<std::array<double, 3>>& centres)
{
  const std::int64_t stride[3] = { 1, dims[0], static_cast<std::int64_t>(dims[0]) * dims[1] };
  const double hmin = std::min({ h[0], h[1], h[2] });
  auto r = [&](const int idx[3]) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& c : centres)
    {
      double d2 = 0.0;
      for (int a = 0; a < 3; ++a)
      {
        const double d = (static_cast<double>(idx[a]) - c[a]) * h[a];
        d2 += d * d;
      }
      best = std::min(best, d2);
    }
    return std::max(hmin, std::sqrt(best));
  };
  std::vector<unsigned char> in(phi.size(), 0);
  for (std::int64_t p : start)
  {
    in[p] = phi[p] > 0.0f ? 1 : 0;
  }
  for (bool changed = true; changed;)
  {
    changed = false;
    for (std::int64_t q = 0; q < static_cast<std::int64_t>(phi.size()); ++q)
    {
      const int idx[3] = { static_cast<int>(q % dims[0]), static_cast<int>((q / dims[0]) % dims[1]),
        static_cast<int>(q / stride[2]) };
      for (int a = 0; a < 3 && !in[q] && phi[q] > 0.0f; ++a)
      {
        for (int d = -1; d <= 1 && !in[q]; d += 2)
        {
          int from[3] = { idx[0], idx[1], idx[2] };
          from[a] += d;
          if (from[a] < 0 || from[a] >= dims[a] || !in[q + d * stride[a]])
          {
            continue;
          }
          const double spread = std::min(1.0, r(from) / r(idx));
          if (phi[q] >= phi[q + d * stride[a]] * std::exp(-decay * h[a] / hmin) * spread)
          {
            in[q] = 1;
            changed = true;
          }
        }
      }
    }
  }
  return in;
}

int SpreadingFromManyCentres()
{
  int failures = 0;
  // Random fluence (log-uniform over 4 decades) on an anisotropic grid; the allowance of 3
  // and of 150 centres (each point's distance kept once computed), some off the grid points
  // and up to half a point outside the grid.
  const int dims[3] = { 23, 19, 17 };
  const double h[3] = { 1.0, 1.5, 2.0 };
  const std::int64_t n = 23 * 19 * 17;
  std::vector<float> phi(n);
  for (std::int64_t p = 0; p < n; ++p)
  {
    phi[p] = static_cast<float>(std::pow(10.0, 2.0 * Texture(static_cast<std::uint32_t>(p + 7))));
  }
  std::vector<std::array<double, 3>> centres;
  for (std::uint32_t c = 0; c < 150; ++c)
  {
    std::array<double, 3> x;
    for (int a = 0; a < 3; ++a)
    {
      x[a] = -0.5 + (dims[a] - 1e-9) * 0.5 * (1.0 + Texture(1000u + 3u * c + a));
    }
    centres.push_back(x);
  }
  const std::vector<std::int64_t> start = { 0, 4000, 7000, n - 1, 3 + 23 * 5 + 23 * 19 * 9 };
  for (std::size_t count : { std::size_t(3), std::size_t(150) })
  {
    const std::vector<std::array<double, 3>> some(centres.begin(), centres.begin() + count);
    for (double decay : { 0.8, 2.0 })
    {
      std::vector<unsigned char> grown(n, 0);
      ld::Region::GrowFrom(phi.data(), dims, h, start, decay, grown, &some);
      const std::vector<unsigned char> reference = SpreadingFixedPoint(phi, dims, h, start, decay, some);
      std::int64_t inside = 0;
      for (unsigned char v : grown)
      {
        inside += v;
      }
      ldtest::Check(grown == reference && inside > 20,
        "GrowFrom with the spreading of " + std::to_string(count) + " centres equals its fixed point at decay " +
          std::to_string(decay) + " (" + std::to_string(inside) + " points)",
        failures);
    }
  }
  return failures;
}

int AutomaticRadius()
{
  int failures = 0;
  // 0.6 x 0.6 x 5 mm: the rule max(12 hmin, 3 hmax) gives 15 mm, 3 slices either side; a slab
  // whose faces lie 2 slices (10 mm) from the seed has its walls inside that ball. 12 hmin
  // (7.2 mm) would reach one slice and see only noise.
  const int dims[3] = { 61, 61, 11 };
  const double aniso[3] = { 0.6, 0.6, 5.0 };
  const double centre[3] = { 30.0, 30.0, 5.0 };
  const double wallGradient = 100.0 / (2.0 * aniso[2]);
  ld::AutoContrast::Estimate est;
  const bool found = ChooseOnSlab(dims, aniso, 2, 0.0, est);
  ldtest::Check(found && est.Samples == PointsWithin(dims, aniso, centre, 15.0),
    "0.6 x 0.6 x 5 mm: the automatic ball holds the points within 15 mm (" +
      std::to_string(est.Samples) + " read, " +
      std::to_string(PointsWithin(dims, aniso, centre, 15.0)) + " expected)",
    failures);
  ldtest::Check(found && std::abs(est.EdgeGradient - wallGradient) < 0.05 * wallGradient,
    "0.6 x 0.6 x 5 mm: the automatic ball reaches the walls 2 slices away (edge gradient " +
      std::to_string(est.EdgeGradient) + ", wall " + std::to_string(wallGradient) + ")",
    failures);
  ldtest::Check(ld::AutoContrast::AutomaticRadius(aniso) == 15.0,
    "AutomaticRadius(0.6, 0.6, 5) is 3 x 5 mm", failures);
  // An explicit radius is read as given: 7.2 mm stays within the slab and sees only noise.
  const bool explicitFound = ChooseOnSlab(dims, aniso, 2, 7.2, est);
  ldtest::Check(explicitFound && est.Samples == PointsWithin(dims, aniso, centre, 7.2) &&
      est.EdgeGradient < 0.5 * wallGradient,
    "an explicit radius 7.2 mm reads the points within 7.2 mm only", failures);
  // Isotropic 1 mm: 12 voxels, as before; the slab's walls 14 voxels away are out of reach.
  const int iso[3] = { 31, 31, 31 };
  const double h1[3] = { 1.0, 1.0, 1.0 };
  const double isoCentre[3] = { 15.0, 15.0, 15.0 };
  const bool isoFound = ChooseOnSlab(iso, h1, 13, 0.0, est);
  ldtest::Check(isoFound && est.Samples == PointsWithin(iso, h1, isoCentre, 12.0) &&
      est.EdgeGradient < 5.0,
    "1 mm isotropic: the automatic ball holds the points within 12 mm (" +
      std::to_string(est.Samples) + " read)",
    failures);
  // Mildly anisotropic (0.7 x 0.7 x 2.5 mm: 3 hmax = 7.5 < 12 hmin = 8.4): 12 hmin.
  const double mild[3] = { 0.7, 0.7, 2.5 };
  ldtest::Check(ld::AutoContrast::AutomaticRadius(mild) == 12.0 * 0.7,
    "AutomaticRadius(0.7, 0.7, 2.5) is 12 x 0.7 mm", failures);
  return failures;
}
}

int TestLightDiffusionRegionGrowth(int, char*[])
{
  int failures = AutomaticRadius() + SplitWindow() + SpreadingFromManyCentres();
  {
    // Random fluence (log-uniform over 6 decades, a few zeros and negatives) on an anisotropic
    // grid; Grow from two seeds must give exactly the fixed point, for several decays.
    const int dims[3] = { 9, 7, 6 };
    const double h[3] = { 1.0, 1.5, 3.0 };
    std::vector<float> phi(static_cast<std::size_t>(dims[0] * dims[1] * dims[2]));
    std::uint32_t state = 12345u;
    for (float& v : phi)
    {
      state = state * 1664525u + 1013904223u;
      const double u = (state >> 8) / 16777216.0;
      v = u < 0.05 ? (u < 0.02 ? -1.0f : 0.0f) : static_cast<float>(std::pow(10.0, -6.0 * u));
    }
    const std::vector<std::array<int, 3>> seeds = { { { 1, 1, 1 } }, { { 7, 5, 4 } } };
    phi[1 + 1 * 9 + 1 * 63] = 1.0f;
    phi[7 + 5 * 9 + 4 * 63] = 1.0f;
    const ld::SeedIndices continuous = { { { 1.2, 0.9, 1.1 } }, { { 6.6, 5.4, 4.0 } },
      { { -3.0, 0.0, 0.0 } } };
    for (double decay : { 0.3, 1.0, 2.5, 6.0 })
    {
      std::vector<unsigned char> grown;
      ld::Region::Grow(phi.data(), dims, h, continuous, decay, grown);
      const std::vector<unsigned char> reference = FixedPoint(phi, dims, h, seeds, decay);
      std::int64_t in = 0;
      for (unsigned char c : grown)
      {
        in += c;
      }
      ldtest::Check(grown == reference && in >= 2,
        "Grow equals the brute-force fixed point at decay " + std::to_string(decay) + " (" +
          std::to_string(in) + " points)",
        failures);
    }
  }
  {
    // phi = exp(-x / L) along x (h = 1) and exp(-1.25 z / L) along z (h = 4, hmin = 1): the
    // allowed fall per step is decay h_a / hmin, so a decay just above 1/L reaches the row,
    // one just below stops at the seed, and one above 1.25/L also steps along z.
    const int dims[3] = { 30, 1, 5 };
    const double h[3] = { 1.0, 1.0, 4.0 };
    const double L = 8.0;
    std::vector<float> phi(150);
    for (int k = 0; k < 5; ++k)
      for (int i = 0; i < 30; ++i)
      {
        phi[i + 30 * k] = static_cast<float>(std::exp(-(i + 1.25 * 4.0 * k) / L));
      }
    const ld::SeedIndices seed = { { { 0.0, 0.0, 0.0 } } };
    auto count = [&](double decay) {
      std::vector<unsigned char> r;
      ld::Region::Grow(phi.data(), dims, h, seed, decay, r);
      std::int64_t n = 0;
      for (unsigned char c : r)
      {
        n += c;
      }
      return n;
    };
    ldtest::Check(count(1.001 / L) == 30,
      "exp(-x/L): decay 1.001/L reaches the row (" + std::to_string(count(1.001 / L)) + ")",
      failures);
    ldtest::Check(count(0.999 / L) == 1, "exp(-x/L): decay 0.999/L stays at the seed", failures);
    ldtest::Check(count(1.251 / L) == 150, "decay 1.251/L also steps along z (h 4)", failures);
    // A wall: a fall of e^-3 between x = 9 and 10 in an otherwise flat row.
    for (int i = 0; i < 30; ++i)
    {
      phi[i] = i < 10 ? 1.0f : static_cast<float>(std::exp(-3.0));
    }
    std::vector<unsigned char> r;
    const int row[3] = { 30, 1, 1 };
    ld::Region::Grow(phi.data(), row, h, seed, 2.0, r);
    std::int64_t n = 0;
    for (unsigned char c : r)
    {
      n += c;
    }
    ldtest::Check(n == 10 && r[9] && !r[10], "a fall of e^-3 stops a decay of 2 at the wall", failures);
  }
  {
    // Rim: one point of a 5x1x1 row in the region; its neighbours join when their value lies
    // within the wall distance of the seed value, no one else does.
    const int dims[3] = { 5, 1, 1 };
    const double s[5] = { 0.0, 40.0, 0.0, 60.0, 10.0 };
    std::vector<unsigned char> region = { 0, 0, 1, 0, 0 };
    ld::Region::AddRim(s, dims, 0.0, 50.0, region);
    ldtest::Check(region == std::vector<unsigned char>({ 0, 1, 1, 0, 0 }),
      "AddRim adds the face neighbour within the wall value only", failures);
  }
  ldtest::Check(ld::AutoContrast::Window(0.0, 100.0, 1.0) == 20.0 &&
      ld::AutoContrast::Window(-10.0, 100.0, 10.0) == 110.0 &&
      ld::AutoContrast::Window(0.0, -100.0, 0.0) == 100.0,
    "Window: min(wall distance, 20 spreads), the wall distance without a spread", failures);
  {
    // SeparateClass on a 20^3 grid: an air slab (x < 6, -1000) in tissue (+40) whose face is
    // a one-voxel partial-volume layer (x = 6, -500): no class between the narrow window
    // (-1000 +- 80) and the walls (-400). Then a block at -850 (a lung) from x = 8 on: on the
    // lattice of every second point its interior (5 x 8 x 8 points) outnumbers the air's
    // 3 x 10 x 10.
    const int dims[3] = { 20, 20, 20 };
    std::vector<double> s(8000, 40.0);
    for (int p = 0; p < 8000; ++p)
    {
      const int x = p % 20;
      s[p] = x < 6 ? -1000.0 : (x == 6 ? -500.0 : 40.0);
    }
    const bool shell = ld::AutoContrast::SeparateClass(s.data(), dims, -1000.0, -400.0, 80.0);
    for (int p = 0; p < 8000; ++p)
    {
      s[p] = p % 20 >= 8 ? -850.0 : s[p];
    }
    const bool lung = ld::AutoContrast::SeparateClass(s.data(), dims, -1000.0, -400.0, 80.0);
    ldtest::Check(!shell && lung,
      "SeparateClass: a partial-volume layer is no class of its own, a homogeneous -850 block is",
      failures);
  }
  return failures == 0 ? 0 : 1;
}
