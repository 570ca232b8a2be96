// SPDX-License-Identifier: BSD-3-Clause
// The relays of a local region (ld::Region::Relay) on a 1D absorbing rod, against the local
// criterion applied to the rod's exact steady fluence (a long-double tridiagonal solve, not the
// solver under test): the first fluence, cut where single precision and the solve's tolerance
// lose it (below 1e-7 of the peak), stops the region short; relays must carry it to the end of
// the rod, stop at an absorbing plug exactly where the exact criterion stops, keep to their
// bound, and be undone where what they add is background. The spreading allowance of
// ld::Region::Grow against a point source's closed-form fluence exp(-r/L)/r and a brute-force
// fixed point of its definition. Relays end with the first past the end of the way on.
#include "ldOpenCLSolver.h"
#include "ldProblem.h"
#include "ldReferenceSolver.h"
#include "ldRegion.h"
#include "ldTestUtilities.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <string>
#include <vector>

namespace
{
constexpr int N = 400;

// The rod: D = 1, h = 1, reflective ends, Ka per point; a unit source at point 0.
ld::Problem Rod(const std::vector<float>& ka)
{
  ld::Problem p;
  p.Dims[0] = N;
  p.BoundaryKind = ld::Boundary::Reflective;
  p.AbsorptionKind = ld::Absorption::Field;
  p.KaField = ka;
  p.Sources.push_back({ 0, 1.0 });
  return p;
}

// The exact discrete steady state of Rod(ka) in long double: (2 phi_i - phi_i-1 - phi_i+1)
// + Ka_i phi_i = q_i with no flux through the ends (Thomas algorithm).
std::vector<long double> Exact(const std::vector<float>& ka)
{
  std::vector<long double> c(N), d(N), x(N);
  for (int i = 0; i < N; ++i)
  {
    const long double lower = i > 0 ? -1.0L : 0.0L, upper = i + 1 < N ? -1.0L : 0.0L;
    const long double diag = -lower - upper + ka[i];
    const long double q = i == 0 ? 1.0L : 0.0L;
    const long double m = diag - (i > 0 ? lower * c[i - 1] : 0.0L);
    c[i] = upper / m;
    d[i] = (q - (i > 0 ? lower * d[i - 1] : 0.0L)) / m;
  }
  for (int i = N - 1; i >= 0; --i)
  {
    x[i] = d[i] - (i + 1 < N ? c[i] * x[i + 1] : 0.0L);
  }
  return x;
}

// The criterion on the exact fluence: the run from 0 while ln phi falls by at most decay.
int ExactEnd(const std::vector<long double>& phi, double decay)
{
  int i = 1;
  while (i < N && std::log(phi[i - 1] / phi[i]) <= decay)
  {
    ++i;
  }
  return i; // points [0, i) are in
}

int Count(const std::vector<unsigned char>& r)
{
  int n = 0;
  for (unsigned char v : r)
  {
    n += v;
  }
  return n;
}

// True when the region is exactly the points [0, end).
bool IsPrefix(const std::vector<unsigned char>& r, int end)
{
  for (int i = 0; i < N; ++i)
  {
    if ((r[i] != 0) != (i < end))
    {
      return false;
    }
  }
  return true;
}


// A 21^3 grid (h = 1) with phi = exp(-r/L) / max(r, 1) around the centre.
std::vector<float> PointSource(double L)
{
  std::vector<float> phi(21 * 21 * 21);
  for (int k = 0; k < 21; ++k)
    for (int j = 0; j < 21; ++j)
      for (int i = 0; i < 21; ++i)
      {
        const double r = std::sqrt((i - 10.0) * (i - 10.0) + (j - 10.0) * (j - 10.0) + (k - 10.0) * (k - 10.0));
        phi[i + 21 * (j + 21 * k)] = static_cast<float>(std::exp(-r / L) / std::max(r, 1.0));
      }
  return phi;
}

// The definition with no queue: add q when a face neighbour p in the region has
// ln(phi_p / phi_q) <= decay + max(0, ln(r_q / r_p)), r = max(1, distance to (cx, cy, cz)).
std::vector<unsigned char> SpreadFixedPoint(
  const std::vector<float>& phi, int n, const std::array<int, 3>& c, double decay)
{
  auto radius = [&](int i, int j, int k) {
    return std::max(1.0, std::sqrt(double((i - c[0]) * (i - c[0]) + (j - c[1]) * (j - c[1]) + (k - c[2]) * (k - c[2]))));
  };
  std::vector<unsigned char> r(phi.size(), 0);
  r[c[0] + n * (c[1] + n * c[2])] = 1;
  for (bool changed = true; changed;)
  {
    changed = false;
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
        {
          const int q = i + n * (j + n * k);
          const int idx[3] = { i, j, k };
          for (int a = 0; a < 3 && !r[q] && phi[q] > 0.0f; ++a)
            for (int d = -1; d <= 1 && !r[q]; d += 2)
            {
              int o[3] = { i, j, k };
              o[a] += d;
              if (idx[a] + d < 0 || idx[a] + d >= n)
              {
                continue;
              }
              const int p = o[0] + n * (o[1] + n * o[2]);
              const double allowed = decay +
                std::max(0.0, std::log(radius(i, j, k) / radius(o[0], o[1], o[2])));
              if (r[p] && std::log(static_cast<double>(phi[p]) / phi[q]) <= allowed + 1e-9)
              {
                r[q] = 1;
                changed = true;
              }
            }
        }
  }
  return r;
}

int Spreading()
{
  int failures = 0;
  const int dims[3] = { 21, 21, 21 };
  const double h[3] = { 1.0, 1.0, 1.0 };
  const ld::SeedIndices centre = { { { 10.0, 10.0, 10.0 } } };
  std::vector<unsigned char> plain, spread;
  // 1/L = 0.3: the fall beyond the 1/r spreading is 0.3 per voxel at most, within 0.5.
  const std::vector<float> slow = PointSource(1.0 / 0.3);
  ld::Region::Grow(slow.data(), dims, h, centre, 0.5, plain, false);
  ld::Region::Grow(slow.data(), dims, h, centre, 0.5, spread, true);
  ldtest::Check(Count(plain) < 100 && Count(spread) == 21 * 21 * 21,
    "a point source: without the allowance the region stops by the seed (" +
      std::to_string(Count(plain)) + "), with it it covers the grid (" +
      std::to_string(Count(spread)) + ")",
    failures);
  // 1/L = 0.6 > 0.5: the allowance must not let it past the seed's first neighbours.
  const std::vector<float> fast = PointSource(1.0 / 0.6);
  ld::Region::Grow(fast.data(), dims, h, centre, 0.5, spread, true);
  ldtest::Check(spread == SpreadFixedPoint(fast, 21, { { 10, 10, 10 } }, 0.5) && Count(spread) < 100,
    "a point source falling faster than the decay: the fixed point (" +
      std::to_string(Count(spread)) + ")",
    failures);
  // Random fluence: the queue gives the definition's fixed point.
  std::vector<float> noisy(slow.size());
  std::uint32_t state = 777u;
  for (std::size_t i = 0; i < noisy.size(); ++i)
  {
    state = state * 1664525u + 1013904223u;
    noisy[i] = static_cast<float>(slow[i] * std::exp(1.5 * ((state >> 8) / 16777216.0)));
  }
  ld::Region::Grow(noisy.data(), dims, h, centre, 0.5, spread, true);
  ldtest::Check(spread == SpreadFixedPoint(noisy, 21, { { 10, 10, 10 } }, 0.5),
    "a noisy point source: the fixed point (" + std::to_string(Count(spread)) + ")", failures);
  return failures;
}

struct Run
{
  std::vector<unsigned char> Region;
  ld::Region::RelayReport Report;
  int FirstEnd = 0;
};

// Grows from the exact fluence cut below 1e-7 of its peak, then relays with `solver` (null:
// the C++ reference, the test oracle's backend, in double).
Run Relayed(const std::vector<float>& ka, int relays, const std::vector<unsigned char>& background,
  ld::Solver* solver = nullptr, const std::vector<unsigned char>& onward = {})
{
  const std::vector<long double> exact = Exact(ka);
  std::vector<float> phi(N);
  for (int i = 0; i < N; ++i)
  {
    const long double v = exact[i] / exact[0];
    phi[i] = v >= 1e-7L ? static_cast<float>(v) : 0.0f;
  }
  const int dims[3] = { N, 1, 1 };
  const double h[3] = { 1.0, 1.0, 1.0 };
  Run run;
  ld::Region::Grow(phi.data(), dims, h, { { { 0.0, 0.0, 0.0 } } }, 0.5, run.Region);
  run.FirstEnd = Count(run.Region);
  ld::ReferenceSolver reference;
  run.Report = ld::Region::Relay(Rod(ka), solver ? *solver : reference, 1e-6, phi.data(), relays,
    0.5, background, run.Region, onward);
  return run;
}
} // namespace

int TestLightDiffusionRegionRelay(int, char*[])
{
  int failures = Spreading();
  // Ka = r + 1/r - 2 with r = exp(-0.45): the exact fluence falls by 0.45 per voxel (180 nats
  // along the rod), within RegionDecay 0.5 everywhere; a relay's float fluence spans at most
  // 104 nats (to the smallest denormal), so it takes two relays at least.
  const float k = static_cast<float>(std::exp(-0.45) + std::exp(0.45) - 2.0);
  std::vector<float> ka(N, k);
  const int end = ExactEnd(Exact(ka), 0.5);
  ldtest::Check(end == N, "the exact criterion covers the rod: " + std::to_string(end), failures);
  {
    const Run run = Relayed(ka, 16, {});
    ldtest::Check(run.FirstEnd < N / 2,
      "without relays the region stops short: " + std::to_string(run.FirstEnd), failures);
    ldtest::Check(IsPrefix(run.Region, end) && run.Report.Error.empty(),
      "relays carry it to the exact end " + std::to_string(end) + ": " +
        std::to_string(Count(run.Region)) + " " + run.Report.Error,
      failures);
    ldtest::Check(run.Report.Relays >= 2 && run.Report.Added == end - run.FirstEnd,
      "relays counted: " + std::to_string(run.Report.Relays), failures);
    const Run one = Relayed(ka, 1, {});
    ldtest::Check(one.Report.Relays == 1 && Count(one.Region) > one.FirstEnd &&
        Count(one.Region) < end && IsPrefix(one.Region, Count(one.Region)),
      "one relay goes part of the way: " + std::to_string(Count(one.Region)), failures);
    const Run none = Relayed(ka, 0, {});
    ldtest::Check(none.Report.Relays == 0 && Count(none.Region) == none.FirstEnd,
      "RegionRelays 0 leaves the region", failures);
    // The filter relays on the run's backend: OpenCL in single precision, where installed, must
    // carry the region as far (the float fluence's last voxels may differ).
    ld::OpenCLSolver cl;
    if (cl.Configure("", ld::OpenCLSolver::Precision::Single))
    {
      const Run onCL = Relayed(ka, 16, {}, &cl);
      const int reached = Count(onCL.Region);
      ldtest::Check(onCL.Report.Error.empty() && IsPrefix(onCL.Region, reached) &&
          std::abs(reached - end) <= 2,
        "OpenCL single relays reach the exact end " + std::to_string(end) + ": " +
          std::to_string(reached) + " " + onCL.Report.Error,
        failures);
    }
    else
    {
      std::cout << "no OpenCL device: the OpenCL relay check is skipped\n";
    }
  }
  {
    // An absorbing plug at 150-152 (Ka 50: about 4 nats per voxel): the relays must stop
    // where the exact criterion stops, before it.
    std::vector<float> plugged = ka;
    for (int i = 150; i < 153; ++i)
    {
      plugged[i] = 50.0f;
    }
    const int plugEnd = ExactEnd(Exact(plugged), 0.5);
    const Run run = Relayed(plugged, 16, {});
    ldtest::Check(plugEnd > 100 && plugEnd <= 151 && IsPrefix(run.Region, plugEnd),
      "relays stop at the plug like the exact criterion (" + std::to_string(plugEnd) +
        "): " + std::to_string(Count(run.Region)),
      failures);
  }
  {
    // Beyond point 100 everything is background: a relay adding mostly background is undone.
    std::vector<unsigned char> background(N, 0);
    for (int i = 100; i < N; ++i)
    {
      background[i] = 1;
    }
    const Run run = Relayed(ka, 16, background);
    const int in = Count(run.Region);
    ldtest::Check(run.Report.Leaked && in <= 100 + (in - run.FirstEnd) / 10 + 1 &&
        IsPrefix(run.Region, in),
      "the leak guard undoes a relay into background: " + std::to_string(in), failures);
  }
  {
    // Beyond point 100 the rod is not a way on (a wall or values unlike the structure's): a
    // relay re-injects light only where the dark point beyond the region's end is one, so the
    // relays end with the first whose region passes 100, which is the region of that many
    // relays without the rule.
    std::vector<unsigned char> onward(N, 1);
    std::fill(onward.begin() + 100, onward.end(), 0);
    const Run run = Relayed(ka, 16, {}, nullptr, onward);
    int m = 0;
    Run free;
    do
    {
      free = Relayed(ka, ++m, {});
    } while (Count(free.Region) <= 100 && m < 16);
    ldtest::Check(Count(run.Region) > 100 && run.Region == free.Region &&
        run.Report.Relays == m && Count(run.Region) < N,
      "relays stop where the dark point beyond is no way on: " +
        std::to_string(Count(run.Region)) + " after " + std::to_string(run.Report.Relays) +
        " relays, without the rule " + std::to_string(Count(free.Region)) + " after " +
        std::to_string(m),
      failures);
  }
  return failures == 0 ? 0 : 1;
}
