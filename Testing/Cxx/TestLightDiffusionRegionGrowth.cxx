// SPDX-License-Identifier: BSD-3-Clause
// The local region criterion (ld::Region::Grow) against a brute-force fixed point and against
// exponential profiles whose per-voxel fall is known in closed form; the partial-volume rim
// (ld::Region::AddRim) and the absorption window (ld::AutoContrast::Window) against hand counts;
// the automatic neighbourhood of ld::AutoContrast::Choose against a brute-force count of the
// voxels within the documented radius, and against a wall it must reach across thick slices.
#include "ldAutoContrast.h"
#include "ldRegion.h"
#include "ldTestUtilities.h"

#include <array>
#include <cmath>
#include <cstdint>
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
  int failures = AutomaticRadius();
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
