// SPDX-License-Identifier: BSD-3-Clause
// ldBenchmark --autotune: whether the step kernel chosen by measurement (ldStepTuning.h) is
// within 10 % of the best candidate, each timed here on the whole grid in the same process.
//
// Per size: a solver with the automatic choice measures its candidates (the cache is off, so
// every size measures afresh), then every candidate it timed, and the chosen solver itself,
// run `iterations` whole-grid iterations `repeats` times (median). The table gives the
// choice, its time, the best candidate and its time, their ratio and the measurement's cost.
#ifndef ldBenchmarkAutotune_h
#define ldBenchmarkAutotune_h

#include "ldBenchmarkCommon.h"
#include "ldOpenCLSolver.h"
#include "ldStepTuning.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

namespace ldbench
{

inline double MedianMsPerIteration(ld::Solver& solver, int iterations, int repeats)
{
  ld::RunOptions options;
  options.Iterations = iterations;
  options.CheckInterval = iterations;
  ld::RunResult result;
  solver.Advance(options, result); // warm-up
  std::vector<double> ms;
  for (int r = 0; r < repeats; ++r)
  {
    const auto t0 = std::chrono::steady_clock::now();
    solver.Advance(options, result);
    ms.push_back(
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() /
      iterations);
  }
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

/// Configures cl for the candidate in StepChoice's text form.
inline bool SetCandidate(ld::OpenCLSolver& cl, const std::string& name)
{
  ld::StepChoice c;
  if (!ld::StepChoice::Parse(name, c))
  {
    return false;
  }
  cl.SetKernelShape(static_cast<ld::OpenCLSolver::KernelShape>(c.Shape));
  cl.SetFusedTile(c.Rows, 0, c.Steps);
  return true;
}

inline int RunAutotune(const std::vector<int>& sizes, const std::string& device,
  ld::OpenCLSolver::Precision precision, bool field, int repeats, const std::string& csv)
{
  setenv(ld::StepTuning::CacheVariable, "off", 1);
  unsetenv(ld::StepTuning::OverrideVariable);
  std::ofstream out;
  if (!csv.empty())
  {
    out.open(csv);
    out << "size,device,threads,choice,choice_ms,best,best_ms,ratio,measurement_ms,candidates\n";
  }
  std::printf("%6s %7s  %-14s %9s  %-14s %9s %6s %9s\n", "size", "units", "choice", "ms/iter",
    "best", "ms/iter", "ratio", "tune ms");
  int worse = 0;
  for (int n : sizes)
  {
    const ld::Problem problem = MakeProblem(n, field, true);
    const double dt = 0.9 * problem.StabilityLimit();
    const int iterations = n <= 64 ? 120 : (n <= 128 ? 24 : (n <= 256 ? 12 : 6));
    ld::StepTuning::ClearMemory();
    ld::OpenCLSolver chosen;
    if (!chosen.Configure(device, precision) || !chosen.SetProblem(problem, dt))
    {
      std::printf("%6d  failed: %s\n", n, chosen.GetError().c_str());
      return 1;
    }
    const std::string choice = chosen.GetStepKernelChoice();
    const double choiceMs = MedianMsPerIteration(chosen, iterations, repeats);
    std::string best = choice, list;
    double bestMs = choiceMs;
    for (const auto& m : chosen.GetStepKernelMeasurements())
    {
      ld::OpenCLSolver cl;
      if (!SetCandidate(cl, m.first) || !cl.Configure(device, precision) ||
        !cl.SetProblem(problem, dt))
      {
        std::printf("%6d  %s failed: %s\n", n, m.first.c_str(), cl.GetError().c_str());
        return 1;
      }
      const double ms = MedianMsPerIteration(cl, iterations, repeats);
      char item[96];
      std::snprintf(item, sizeof(item), "%s%s=%.3f (slab %.3f)", list.empty() ? "" : "; ",
        cl.GetStepKernelChoice().c_str(), ms, m.second);
      list += item;
      if (ms < bestMs)
      {
        bestMs = ms;
        best = cl.GetStepKernelChoice();
      }
    }
    const double ratio = choiceMs / bestMs;
    worse += ratio > 1.10 ? 1 : 0;
    const unsigned int units = chosen.GetContext().GetDevice().ComputeUnits;
    std::printf("%6d %7u  %-14s %9.3f  %-14s %9.3f %6.3f %9.1f\n", n, units, choice.c_str(),
      choiceMs, best.c_str(), bestMs, ratio, chosen.GetStepKernelMeasurementMs());
    std::printf("        candidates (whole grid, and the slab the choice measured, ms/step): %s\n",
      list.c_str());
    std::fflush(stdout);
    if (out)
    {
      out << n << ",\"" << chosen.GetDeviceName() << "\"," << units << "," << choice << ","
          << choiceMs << "," << best << "," << bestMs << "," << ratio << ","
          << chosen.GetStepKernelMeasurementMs() << ",\"" << list << "\"\n";
    }
  }
  std::printf("%d of %zu sizes with the choice more than 10 %% slower than the best candidate\n",
    worse, sizes.size());
  return 0;
}

} // namespace ldbench

#endif
