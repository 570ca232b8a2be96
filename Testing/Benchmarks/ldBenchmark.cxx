// SPDX-License-Identifier: BSD-3-Clause
// Times the FTCS step of the OpenCL backend (and, for small sizes, the C++ reference) on a
// heterogeneous medium with a D field, a constant Ka and a source in the centre, so that the
// whole grid is active from the first timed iteration (the warm-up covers the growth).
//
//   ldBenchmark [--sizes 64,128,256] [--iterations N] [--repeats R] [--csv FILE] [--device S]
//
// Prints, per size: ms per iteration (median of the repeats, and min..max), point updates per
// second, and the device memory the solver holds per point.
#include "ldOpenCLSolver.h"
#include "ldReferenceSolver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace
{
ld::Problem MakeProblem(int n, bool field)
{
  ld::Problem p;
  p.Dims[0] = p.Dims[1] = p.Dims[2] = n;
  p.Spacing[0] = p.Spacing[1] = p.Spacing[2] = 1.0;
  p.DConstant = 0.6;
  if (field)
  {
    p.DField.resize(static_cast<std::size_t>(p.NumberOfPoints()));
  }
  for (std::size_t i = 0; i < p.DField.size(); ++i)
  {
    p.DField[i] = static_cast<float>(0.6 + 0.3 * std::sin(0.01 * static_cast<double>(i)));
  }
  p.AbsorptionKind = ld::Absorption::Constant;
  p.KaConstant = 1e-3;
  const std::int64_t c = n / 2;
  p.Sources.push_back({ c + n * (c + static_cast<std::int64_t>(n) * c), 1.0 });
  return p;
}

double Median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

double TimeIterations(ld::Solver& solver, int iterations)
{
  ld::RunOptions options;
  options.Iterations = iterations;
  options.CheckInterval = iterations; // one synchronisation at the end
  ld::RunResult result;
  const auto t0 = std::chrono::steady_clock::now();
  solver.Advance(options, result);
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::milli>(t1 - t0).count() / iterations;
}
}

int main(int argc, char* argv[])
{
  std::vector<int> sizes = { 64, 128, 256 };
  int iterations = 50, repeats = 7;
  std::string csv, device;
  bool field = true;
  for (int a = 1; a < argc; ++a)
  {
    const std::string arg = argv[a];
    const char* next = a + 1 < argc ? argv[a + 1] : "";
    if (arg == "--sizes")
    {
      sizes.clear();
      std::stringstream ss(next);
      std::string item;
      while (std::getline(ss, item, ','))
      {
        sizes.push_back(std::atoi(item.c_str()));
      }
      ++a;
    }
    else if (arg == "--iterations")
    {
      iterations = std::atoi(next);
      ++a;
    }
    else if (arg == "--repeats")
    {
      repeats = std::atoi(next);
      ++a;
    }
    else if (arg == "--csv")
    {
      csv = next;
      ++a;
    }
    else if (arg == "--constant-d")
    {
      field = false;
    }
    else if (arg == "--device")
    {
      device = next;
      ++a;
    }
    else
    {
      std::fprintf(stderr, "unknown argument %s\n", arg.c_str());
      return 2;
    }
  }
  std::ofstream out;
  if (!csv.empty())
  {
    out.open(csv);
    out << "size,backend,device,ms_per_iteration_median,ms_min,ms_max,point_updates_per_s,"
           "device_bytes_per_point\n";
  }
  std::printf("%6s  %-14s %10s %18s %14s %10s\n", "size", "backend", "ms/iter", "(min..max)",
    "updates/s", "B/point");
  for (int n : sizes)
  {
    const ld::Problem problem = MakeProblem(n, field);
    const double dt = 0.9 * problem.StabilityLimit();
    const double points = static_cast<double>(problem.NumberOfPoints());
    auto report = [&](ld::Solver& solver) {
      if (!solver.SetProblem(problem, dt))
      {
        std::printf("%6d  %-14s failed: %s\n", n, solver.GetBackendName(), solver.GetError().c_str());
        return;
      }
      // Warm-up: compilation, first touch, and the active box growing to the whole grid.
      TimeIterations(solver, n / 2 + 2);
      std::vector<double> ms;
      for (int r = 0; r < repeats; ++r)
      {
        ms.push_back(TimeIterations(solver, iterations));
      }
      const double med = Median(ms);
      const double lo = *std::min_element(ms.begin(), ms.end());
      const double hi = *std::max_element(ms.begin(), ms.end());
      const double bytes = static_cast<double>(solver.GetStateBytes()) / points;
      std::printf("%6d  %-14s %10.3f %8.3f..%-8.3f %14.3g %10.2f\n", n, solver.GetBackendName(),
        med, lo, hi, points / (med * 1e-3), bytes);
      if (out)
      {
        out << n << "," << solver.GetBackendName() << ",\"" << solver.GetDeviceName() << "\","
            << med << "," << lo << "," << hi << "," << points / (med * 1e-3) << "," << bytes
            << "\n";
      }
    };
    for (auto kernel : { ld::OpenCLSolver::KernelShape::Points, ld::OpenCLSolver::KernelShape::Rows })
    {
      ld::OpenCLSolver cl;
      cl.SetKernelShape(kernel);
      if (!cl.Configure(device, ld::OpenCLSolver::Precision::Single))
      {
        std::printf("OpenCL unavailable: %s\n", cl.GetError().c_str());
        break;
      }
      std::printf("[%s kernel] ", kernel == ld::OpenCLSolver::KernelShape::Rows ? "rows" : "points");
      report(cl);
    }
    if (n <= 64)
    {
      ld::ReferenceSolver ref;
      report(ref);
    }
  }
  return 0;
}
