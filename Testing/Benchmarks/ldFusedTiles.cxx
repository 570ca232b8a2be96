// SPDX-License-Identifier: BSD-3-Clause
// A/B timing of the fused kernel's tile shapes (rows x planes x steps per pass), and of its cost
// per voxel across grid sizes, in one process: one solver per size and shape on ldBenchmark's
// problem (a D field, constant Ka, a source in the centre, the whole grid active after the
// warm-up), timed in alternation, round after round, so that the VM's drifting CPU speed and
// the other jobs on it bias no entry. Prints each entry's median and minimum ms per iteration,
// its voxel updates per second, and the median over the rounds of its time per voxel relative
// to the first entry's in the same round; then checks that the shapes of one size left the
// same fluence bits (they ran the same iterations: the tiling changes where points are
// computed, not how).
//
//   ldFusedTiles [--sizes 64,128] [--iterations N] [--rounds R] [--device S] [--copy] [--cpu-time]
//                ROWS,PLANES,STEPS|auto[:noprefetch][:w8|:w16][:faces] [...]
//
// 0 for rows, planes or steps: the solver's own choice (ChooseFusedTile); "auto" is 0,0,0;
// ":noprefetch" turns the first step's software prefetch off (SetCPUPrefetch); ":w8" and
// ":w16" set the points per vector (SetVectorWidth; else the solver's rule); ":faces" runs the
// fused kernel with the faces stored once (KernelShape::FusedFaces) instead of dividing.
// --copy adds, per size, the copy bandwidth of the same device for a buffer of one fluence array
// (ldBenchmark's reference, ldBenchmarkBandwidth.h) to the rotation, so that every round
// measures it next to the step; each entry's "% of copy" is then the median over the rounds of
// its bandwidth for the 12 bytes per voxel a step must move (read phi and D, write phi') over
// the copy's of the same round. At 256^3 the copy runs partly from the host's L3, whose share
// varies with the other tenants (15-40 GB/s in one day), so a copy measured minutes apart
// from the step says little.
// --iterations is for the smallest size; larger sizes run fewer, for about the same time (at
// least 12).
#include "ldBenchmarkCommon.h"
#include "ldBenchmarkBandwidth.h"
#include "ldOpenCLSolver.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace
{

using ldbench::Median;

// --cpu-time: the process's CPU time (all PoCL threads) instead of the wall clock, as
// ldBenchmark --cpu-time: on a machine shared with other jobs, time spent waiting for a core
// then counts for nothing.
bool UseCpuTime = false;

double ProcessCpuMs()
{
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

double Run(ld::Solver& solver, int iterations)
{
  ld::RunOptions options;
  options.Iterations = iterations;
  options.CheckInterval = iterations;
  ld::RunResult result;
  const double c0 = ProcessCpuMs();
  const auto t0 = std::chrono::steady_clock::now();
  if (!solver.Advance(options, result))
  {
    std::fprintf(stderr, "Advance failed: %s\n", solver.GetError().c_str());
    std::exit(1);
  }
  const auto t1 = std::chrono::steady_clock::now();
  const double c1 = ProcessCpuMs();
  return (UseCpuTime ? c1 - c0 : std::chrono::duration<double, std::milli>(t1 - t0).count()) /
    iterations;
}

struct Entry
{
  int Size = 0, Rows = 0, Planes = 0, Steps = 0, Iterations = 0, Width = 0;
  bool Prefetch = true, Faces = false;
  std::unique_ptr<ld::OpenCLSolver> Solver;
  std::vector<double> Ms, Ratio, OfCopy;
};
}

int main(int argc, char* argv[])
{
  std::vector<int> sizes = { 128 };
  int iterations = 30, rounds = 7;
  std::string device;
  bool copy = false;
  std::vector<std::array<int, 6>> shapes;
  for (int a = 1; a < argc; ++a)
  {
    const std::string arg = argv[a];
    const char* next = a + 1 < argc ? argv[a + 1] : "";
    if (arg == "--sizes")
    {
      sizes = ldbench::ParseIntList(next);
      ++a;
    }
    else if (arg == "--iterations")
    {
      iterations = std::atoi(next);
      ++a;
    }
    else if (arg == "--rounds")
    {
      rounds = std::atoi(next);
      ++a;
    }
    else if (arg == "--cpu-time")
    {
      UseCpuTime = true;
    }
    else if (arg == "--copy")
    {
      copy = true;
    }
    else if (arg == "--device")
    {
      device = next;
      ++a;
    }
    else
    {
      std::array<int, 6> t = { 0, 0, 0, 1, 0, 0 };
      std::string shape = arg;
      auto strip = [&shape](const std::string& tail) {
        const bool has = shape.size() > tail.size() &&
          shape.compare(shape.size() - tail.size(), tail.size(), tail) == 0;
        if (has)
        {
          shape.erase(shape.size() - tail.size());
        }
        return has;
      };
      t[5] = strip(":faces") ? 1 : 0;
      t[4] = strip(":w8") ? 8 : (strip(":w16") ? 16 : 0);
      if (strip(":noprefetch"))
      {
        t[3] = 0;
      }
      if (shape != "auto" && std::sscanf(shape.c_str(), "%d,%d,%d", &t[0], &t[1], &t[2]) != 3)
      {
        std::fprintf(stderr,
          "unknown argument %s (a shape is ROWS,PLANES,STEPS or auto, then :noprefetch, "
          ":w8 or :w16, then :faces)\n",
          arg.c_str());
        return 2;
      }
      shapes.push_back(t);
    }
  }
  if (shapes.empty())
  {
    shapes.push_back({ 0, 0, 0, 1, 0, 0 });
  }
  if (sizes.empty() || *std::min_element(sizes.begin(), sizes.end()) < 16 || iterations < 1 ||
    rounds < 1)
  {
    std::fprintf(stderr, "usage: ldFusedTiles [--sizes N,N,... (>= 16)] [--iterations N] "
                         "[--rounds R] [--device S] [--copy] ROWS,PLANES,STEPS|auto ...\n");
    return 2;
  }
  const int smallest = *std::min_element(sizes.begin(), sizes.end());
  std::vector<Entry> entries;
  std::vector<ld::Problem> problems;
  for (int n : sizes)
  {
    problems.push_back(ldbench::MakeProblem(n, true, false));
    const ld::Problem& problem = problems.back();
    const double dt = 0.9 * problem.StabilityLimit();
    for (const auto& t : shapes)
    {
      Entry e;
      e.Size = n;
      e.Rows = t[0];
      e.Planes = t[1];
      e.Steps = t[2];
      e.Prefetch = t[3] != 0;
      e.Width = t[4];
      e.Faces = t[5] != 0;
      const double scale = std::pow(static_cast<double>(smallest) / n, 3);
      e.Iterations = std::max(12, static_cast<int>(std::lround(iterations * scale)));
      e.Solver.reset(new ld::OpenCLSolver);
      e.Solver->SetKernelShape(e.Faces ? ld::OpenCLSolver::KernelShape::FusedFaces
                                       : ld::OpenCLSolver::KernelShape::Fused);
      e.Solver->SetFusedTile(e.Rows, e.Planes, e.Steps);
      e.Solver->SetCPUPrefetch(e.Prefetch);
      e.Solver->SetVectorWidth(e.Width);
      if (!e.Solver->Configure(device, ld::OpenCLSolver::Precision::Single) ||
        !e.Solver->SetProblem(problem, dt))
      {
        std::fprintf(stderr, "solver: %s\n", e.Solver->GetError().c_str());
        return 1;
      }
      Run(*e.Solver, n / 2 + 2); // compilation, first touch, the active box growing
      entries.push_back(std::move(e));
    }
  }
  // Copy bandwidth entries (--copy): one per size, in the rotation after the solvers.
  struct CopyEntry
  {
    int Size = 0, Count = 0;
    std::vector<double> Copy, Add;
  };
  std::vector<CopyEntry> copies;
  ldbench::DeviceBandwidth bandwidth;
  if (copy)
  {
    std::string error;
    if (!bandwidth.Initialize(device, error))
    {
      std::fprintf(stderr, "copy bandwidth: %s\n", error.c_str());
      return 1;
    }
    for (int n : sizes)
    {
      CopyEntry c;
      c.Size = n;
      const double scale = std::pow(static_cast<double>(smallest) / n, 3);
      c.Count = std::max(12, static_cast<int>(std::lround(iterations * scale)));
      copies.push_back(c);
    }
  }
  auto measureCopy = [&](CopyEntry& c) {
    std::vector<ldbench::DeviceBandwidth::Method> methods;
    std::string error;
    const std::size_t bytes = static_cast<std::size_t>(c.Size) * c.Size * c.Size * sizeof(float);
    if (!bandwidth.Measure(bytes, c.Count, 1, methods, error))
    {
      std::fprintf(stderr, "copy bandwidth: %s\n", error.c_str());
      std::exit(1);
    }
    c.Copy.push_back(ldbench::BestCopyGBps(methods));
    for (const auto& m : methods)
    {
      if (m.Name == "add-kernel")
      {
        c.Add.push_back(m.GBps(m.Ms.Median));
      }
    }
  };
  std::printf("device: %s\nfp32, D field; %d rounds, every entry once per round in rotating "
              "order (%d iterations at %d^3, fewer above)\n",
    entries[0].Solver->GetDeviceName().c_str(), rounds, iterations, smallest);
  auto perVoxel = [](const Entry& e) { return e.Ms.back() / std::pow(e.Size, 3); };
  for (int r = 0; r < rounds; ++r)
  {
    // Rotate the order so that no entry always runs after the same one.
    const std::size_t all = entries.size() + copies.size();
    for (std::size_t i = 0; i < all; ++i)
    {
      const std::size_t k = (i + static_cast<std::size_t>(r)) % all;
      if (k < entries.size())
      {
        Entry& e = entries[k];
        e.Ms.push_back(Run(*e.Solver, e.Iterations));
      }
      else
      {
        measureCopy(copies[k - entries.size()]);
      }
    }
    for (Entry& e : entries)
    {
      e.Ratio.push_back(perVoxel(e) / perVoxel(entries[0]));
      for (const CopyEntry& c : copies)
      {
        if (c.Size == e.Size && c.Copy.back() > 0.0)
        {
          e.OfCopy.push_back(12.0 * std::pow(e.Size, 3) / (e.Ms.back() * 1e-3) / 1e9 / c.Copy.back());
        }
      }
    }
  }
  for (const CopyEntry& c : copies)
  {
    std::printf("%6d copy bandwidth (best copy, read + write counted) %.2f GB/s median "
                "(%.2f..%.2f), 2-read-1-write kernel %.2f GB/s\n",
      c.Size, Median(c.Copy), *std::min_element(c.Copy.begin(), c.Copy.end()),
      *std::max_element(c.Copy.begin(), c.Copy.end()), Median(c.Add));
  }
  std::printf("%6s %-15s %-12s %10s %10s %10s %14s %8s %8s\n", "size", "requested", "used",
    "ms median", "ms min", "Mvox/s", "ns/vox vs 1st", "GB/s", "%copy");
  bool same = true;
  std::vector<float> first, other;
  for (std::size_t i = 0; i < entries.size(); ++i)
  {
    Entry& e = entries[i];
    char req[48], used[32];
    std::snprintf(req, sizeof(req), "%d,%d,%d%s%s%s", e.Rows, e.Planes, e.Steps,
      e.Prefetch ? "" : ":nopf", e.Width == 8 ? ":w8" : (e.Width == 16 ? ":w16" : ""),
      e.Faces ? ":faces" : "");
    std::snprintf(used, sizeof(used), "%d,%d,%d:w%d%s", e.Solver->GetFusedRows(),
      e.Solver->GetFusedPlanes(), e.Solver->GetFusedSteps(), e.Solver->GetVectorWidth(),
      std::string(e.Solver->GetStepKernelName()) == "faces" ? ":faces" : "");
    const double med = Median(e.Ms);
    char frac[16] = "-";
    if (!e.OfCopy.empty())
    {
      std::snprintf(frac, sizeof(frac), "%.0f%%", 100.0 * Median(e.OfCopy));
    }
    std::printf("%6d %-15s %-12s %10.3f %10.3f %10.1f %14.3f %8.2f %8s\n", e.Size, req, used,
      med, *std::min_element(e.Ms.begin(), e.Ms.end()), std::pow(e.Size, 3) / (med * 1e-3) / 1e6,
      Median(e.Ratio), 12.0 * std::pow(e.Size, 3) / (med * 1e-3) / 1e9, frac);
    // Every shape of a size ran the same iterations from the same state.
    const bool firstOfSize = i == 0 || entries[i - 1].Size != e.Size;
    std::vector<float>& f = firstOfSize ? first : other;
    f.resize(static_cast<std::size_t>(e.Size) * e.Size * e.Size);
    if (!e.Solver->GetFluence(f.data()))
    {
      std::fprintf(stderr, "GetFluence: %s\n", e.Solver->GetError().c_str());
      return 1;
    }
    if (!firstOfSize && std::memcmp(first.data(), other.data(), f.size() * sizeof(float)) != 0)
    {
      std::printf("  %d^3, shape %s: fluence differs from the size's first shape\n", e.Size, req);
      same = false;
    }
  }
  std::printf(same ? "fluence: bit-identical across the shapes of each size\n"
                   : "fluence: DIFFERS between shapes\n");
  return same ? 0 : 1;
}
