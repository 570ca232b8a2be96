// SPDX-License-Identifier: BSD-3-Clause
// ldBenchmark --autotune: whether the step kernel chosen by measurement (ldStepTuning.h) is
// within 10 % of the best candidate, each timed here on the whole grid in the same process.
//
// Per size: a solver with the automatic choice measures its candidates (the cache is off, so
// every size measures afresh); then each candidate it timed runs `iterations` whole-grid
// iterations `repeats` times, alternating with the chosen solver. The table gives the choice,
// the candidate with the largest ratio (choice's median / candidate's median, both from that
// pair's alternating repeats), both times, that ratio (at most 1 when the choice is the best),
// and the measurement's cost.
#ifndef ldBenchmarkAutotune_h
#define ldBenchmarkAutotune_h

#include "ldBenchmarkBandwidth.h"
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

inline double MsPerIteration(ld::Solver& solver, int iterations)
{
  ld::RunOptions options;
  options.Iterations = iterations;
  options.CheckInterval = iterations;
  ld::RunResult result;
  const auto t0 = std::chrono::steady_clock::now();
  solver.Advance(options, result);
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() /
    iterations;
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
    MsPerIteration(chosen, 3); // warm-up
    // Each candidate is timed in turn with the choice, repeat by repeat (the pair shares
    // whatever else the machine does meanwhile); the ratio is of the two medians.
    std::string best = choice, list;
    double bestMs = 0.0, choiceMs = 0.0, ratio = 0.0;
    for (const auto& m : chosen.GetStepKernelMeasurements())
    {
      ld::OpenCLSolver cl;
      if (!SetCandidate(cl, m.first) || !cl.Configure(device, precision) ||
        !cl.SetProblem(problem, dt))
      {
        std::printf("%6d  %s failed: %s\n", n, m.first.c_str(), cl.GetError().c_str());
        return 1;
      }
      MsPerIteration(cl, 3);
      std::vector<double> mine, theirs;
      for (int r = 0; r < repeats; ++r)
      {
        theirs.push_back(MsPerIteration(cl, iterations));
        mine.push_back(MsPerIteration(chosen, iterations));
      }
      const double ms = Median(theirs), own = Median(mine);
      char item[96];
      // A negative measurement: dropped after the warm-up's few planes, its time there.
      std::snprintf(item, sizeof(item), "%s%s=%.3f (%s %.3f)", list.empty() ? "" : "; ",
        cl.GetStepKernelChoice().c_str(), ms, m.second < 0.0 ? "8 planes" : "slab",
        m.second < 0.0 ? -m.second : m.second);
      list += item;
      if (own / ms > ratio)
      {
        ratio = own / ms;
        bestMs = ms;
        choiceMs = own;
        best = cl.GetStepKernelChoice();
      }
    }
    worse += ratio > 1.10 ? 1 : 0;
    const unsigned int units = chosen.GetContext().GetDevice().ComputeUnits;
    std::printf("%6d %7u  %-14s %9.3f  %-14s %9.3f %6.3f %9.1f\n", n, units, choice.c_str(),
      choiceMs, best.c_str(), bestMs, ratio, chosen.GetStepKernelMeasurementMs());
    std::printf("        candidates (whole grid, and what the choice measured, ms/step): %s\n",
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
