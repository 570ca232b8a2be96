// SPDX-License-Identifier: BSD-3-Clause
// Times the FTCS step of the OpenCL backend (and, for small sizes, the C++ reference) on a
// heterogeneous medium with a D field, a constant Ka and a source in the centre, so that the
// whole grid is active from the first timed iteration (the warm-up covers the growth).
//
//   ldBenchmark [--sizes 64,128,256] [--iterations N] [--repeats R] [--csv FILE] [--device S]
//               [--constant-d] [--precision single,double,half|both|all] [--bandwidth-csv FILE]
//               [--initial-fluence zero|uniform]
//               [--kernels fused,faces,vector,split,points|all] [--fused-tile ROWS,PLANES[,STEPS]]
//               [--no-reference] [--cpu-time]
//               [--dump-fluence FILE [--dump-iterations K]]
//   ldBenchmark --autotune [--sizes ...] [--repeats R] [--precision P] [--constant-d] [--csv FILE]
//
// --kernels also takes "automatic": the kernel chosen by measurement (ldStepTuning.h), labelled
// with its choice. --autotune compares that choice with every candidate it measured, each
// timed on the whole grid in the same process (ldBenchmarkAutotune.h).
//
// The state starts at 0 (the default: the lit region grows from the source, and the warm-up of
// n/2 + 2 iterations makes the whole grid active) or at 1 everywhere (uniform: the whole grid
// is active from the first step, so the warm-up is 3 iterations, and a peer that has no active
// box, such as peers.py's numpy FTCS, can be timed on the same state without that warm-up).
//
// Prints, per size: ms per iteration (median of the repeats, and min..max), voxel updates per
// second, the device memory the solver holds per voxel (GetStateBytes), the bandwidth achieved
// for the bytes one step must move (read phi, read D when it varies, write phi': 12 bytes per
// voxel in single precision with a D field, 8 with a constant D; half storage moves half of
// that, 6 and 4 bytes: "half" is the solver's half-storage mode, arithmetic in single
// precision), and that bandwidth as a
// fraction of the copy bandwidth measured on the same OpenCL device for a buffer of the size
// of one fluence array (the better of clEnqueueCopyBuffer and a copy kernel, counted as read +
// write). A 2-read-1-write kernel (c = (a + b)/2, the traffic pattern of the D-field step) is
// measured as well and printed in the bandwidth table.
//
// --dump-fluence writes the single-precision fluence of the first size after K iterations
// from tau = 0 (raw float32, x fastest), so that peers.py --check-fluence can compare its numpy
// FTCS of the same discretisation with it.
#include "ldBenchmarkAutotune.h"
#include "ldBenchmarkBandwidth.h"
#include "ldBenchmarkCommon.h"
#include "ldOpenCLContext.h"
#include "ldOpenCLSolver.h"
#include "ldReferenceSolver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

using ldbench::DeviceBandwidth;
using ldbench::Stats;
using ldbench::Summarise;

namespace
{

// --cpu-time: time as the CPU time of the whole process (all PoCL threads) instead of the wall
// clock. On a machine shared with other jobs, a thread that waits for a core then costs
// nothing, so A/B comparisons of kernels (with POCL_MAX_PTHREAD_COUNT=1) stay meaningful;
// it is not the time a user waits.
bool UseCpuTime = false;

double ProcessCpuMs()
{
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

double TimeIterations(ld::Solver& solver, int iterations)
{
  ld::RunOptions options;
  options.Iterations = iterations;
  options.CheckInterval = iterations; // one synchronisation at the end
  ld::RunResult result;
  const double c0 = ProcessCpuMs();
  const auto t0 = std::chrono::steady_clock::now();
  solver.Advance(options, result);
  const auto t1 = std::chrono::steady_clock::now();
  const double c1 = ProcessCpuMs();
  return (UseCpuTime ? c1 - c0 : std::chrono::duration<double, std::milli>(t1 - t0).count()) /
    iterations;
}

std::string CsvQuote(const std::string& s)
{
  std::string q = "\"";
  for (char c : s)
  {
    q += c == '"' ? std::string("\"\"") : std::string(1, c);
  }
  return q + "\"";
}
}

int main(int argc, char* argv[])
{
  std::vector<int> sizes = { 64, 128, 256 };
  int iterations = 50, repeats = 7, dumpIterations = 100;
  std::string csv, bandwidthCsv, device, dump;
  bool field = true, uniformStart = false, reference = true, autotune = false;
  int fusedRows = 0, fusedPlanes = 0, fusedSteps = 0;
  std::vector<ld::OpenCLSolver::Precision> precisions = { ld::OpenCLSolver::Precision::Single };
  std::vector<ld::OpenCLSolver::KernelShape> shapes = { ld::OpenCLSolver::KernelShape::Fused,
    ld::OpenCLSolver::KernelShape::Vector, ld::OpenCLSolver::KernelShape::Split,
    ld::OpenCLSolver::KernelShape::Points };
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
    else if (arg == "--bandwidth-csv")
    {
      bandwidthCsv = next;
      ++a;
    }
    else if (arg == "--autotune")
    {
      autotune = true;
    }
    else if (arg == "--no-reference")
    {
      reference = false;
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
    else if (arg == "--precision")
    {
      // A comma-separated list of single, double, half; both = single,double; all = all three.
      std::string p = next;
      if (p == "both")
      {
        p = "single,double";
      }
      else if (p == "all")
      {
        p = "single,double,half";
      }
      precisions.clear();
      std::stringstream list(p);
      std::string item;
      while (std::getline(list, item, ','))
      {
        if (item == "single")
          precisions.push_back(ld::OpenCLSolver::Precision::Single);
        else if (item == "double")
          precisions.push_back(ld::OpenCLSolver::Precision::Double);
        else if (item == "half")
          precisions.push_back(ld::OpenCLSolver::Precision::Half);
        else
        {
          precisions.clear();
          break;
        }
      }
      if (precisions.empty())
      {
        std::fprintf(stderr, "--precision takes single, double, half, both (single and double) or all\n");
        return 2;
      }
      ++a;
    }
    else if (arg == "--initial-fluence")
    {
      const std::string v = next;
      if (v != "zero" && v != "uniform")
      {
        std::fprintf(stderr, "--initial-fluence takes zero or uniform\n");
        return 2;
      }
      uniformStart = v == "uniform";
      ++a;
    }
    else if (arg == "--cpu-time")
    {
      UseCpuTime = true;
    }
    else if (arg == "--fused-tile")
    {
      // rows,planes[,steps] of the fused kernel's tile (0: the solver's choice).
      if (std::sscanf(next, "%d,%d,%d", &fusedRows, &fusedPlanes, &fusedSteps) < 2)
      {
        std::fprintf(stderr, "--fused-tile takes rows,planes[,steps]\n");
        return 2;
      }
      ++a;
    }
    else if (arg == "--kernels")
    {
      // A comma-separated list of fused, faces, vector, split, points; all = all five.
      std::string k = next;
      if (k == "all")
      {
        k = "fused,faces,vector,split,points";
      }
      shapes.clear();
      std::stringstream list(k);
      std::string item;
      while (std::getline(list, item, ','))
      {
        if (item == "automatic")
          shapes.push_back(ld::OpenCLSolver::KernelShape::Automatic);
        else if (item == "points")
          shapes.push_back(ld::OpenCLSolver::KernelShape::Points);
        else if (item == "split")
          shapes.push_back(ld::OpenCLSolver::KernelShape::Split);
        else if (item == "vector")
          shapes.push_back(ld::OpenCLSolver::KernelShape::Vector);
        else if (item == "fused")
          shapes.push_back(ld::OpenCLSolver::KernelShape::Fused);
        else if (item == "faces")
          shapes.push_back(ld::OpenCLSolver::KernelShape::FusedFaces);
        else
          shapes.clear();
        if (shapes.empty())
          break;
      }
      if (shapes.empty())
      {
        std::fprintf(
          stderr, "--kernels takes a list of automatic, fused, faces, vector, split, points, or all\n");
        return 2;
      }
      ++a;
    }
    else if (arg == "--dump-fluence")
    {
      dump = next;
      ++a;
    }
    else if (arg == "--dump-iterations")
    {
      dumpIterations = std::atoi(next);
      ++a;
    }
    else
    {
      std::fprintf(stderr, "unknown argument %s\n", arg.c_str());
      return 2;
    }
  }
  if (!dump.empty() && uniformStart)
  {
    std::fprintf(stderr, "--dump-fluence starts from zero; drop --initial-fluence uniform\n");
    return 2;
  }
  if (sizes.empty() || iterations < 1 || repeats < 1 ||
    std::any_of(sizes.begin(), sizes.end(), [](int n) { return n < 2; }))
  {
    std::fprintf(stderr, "need sizes >= 2, --iterations >= 1 and --repeats >= 1\n");
    return 2;
  }

  if (autotune)
  {
    return ldbench::RunAutotune(sizes, device, precisions.front(), field, repeats, csv);
  }

  DeviceBandwidth bandwidth;
  std::string bandwidthError;
  const bool haveBandwidth = bandwidth.Initialize(device, bandwidthError);
  if (haveBandwidth)
  {
    std::printf("device: %s\n", bandwidth.GetDeviceName().c_str());
  }
  else
  {
    std::printf("copy bandwidth unavailable: %s\n", bandwidthError.c_str());
  }
  std::printf("medium: %s D, constant Ka, one continuous source in the centre, initial fluence "
              "%s; %d iterations per repeat, %d repeats (median, min..max)\n",
    field ? "varying (field)" : "constant", uniformStart ? "1 everywhere" : "0", iterations,
    repeats);

  std::ofstream out, bwOut;
  if (!csv.empty())
  {
    out.open(csv);
    out << "size,precision,backend,kernel,device,d_field,iterations,repeats,"
           "ms_per_iteration_median,ms_min,ms_max,voxel_updates_per_s,state_bytes_per_voxel,"
           "moved_bytes_per_voxel,achieved_GBps,achieved_GBps_min,achieved_GBps_max,copy_GBps,"
           "fraction_of_copy\n";
  }
  if (!bandwidthCsv.empty())
  {
    bwOut.open(bandwidthCsv);
    bwOut << "size,buffer_bytes,method,device,ms_median,ms_min,ms_max,bytes_moved,GBps_median,"
             "GBps_min,GBps_max\n";
  }

  // Copy bandwidth per fluence-array size, measured before the solvers of that size.
  std::map<std::size_t, double> copyGBps;
  auto measureBandwidth = [&](int n, std::size_t realSize) -> double {
    if (!haveBandwidth)
    {
      return 0.0;
    }
    const std::size_t bytes = static_cast<std::size_t>(n) * n * n * realSize;
    auto found = copyGBps.find(bytes);
    if (found != copyGBps.end())
    {
      return found->second;
    }
    std::vector<DeviceBandwidth::Method> methods;
    std::string error;
    if (!bandwidth.Measure(bytes, iterations, repeats, methods, error))
    {
      std::printf("bandwidth measurement failed at %d: %s\n", n, error.c_str());
      return copyGBps[bytes] = 0.0;
    }
    double best = 0.0;
    std::printf("  bandwidth, %d^3 x %zu B = %.1f MiB per buffer:", n, realSize,
      static_cast<double>(bytes) / (1 << 20));
    for (const auto& m : methods)
    {
      std::printf("  %s %.2f GB/s (%.2f..%.2f)", m.Name.c_str(), m.GBps(m.Ms.Median),
        m.GBps(m.Ms.Max), m.GBps(m.Ms.Min));
      if (m.Name.compare(0, 4, "copy") == 0)
      {
        best = std::max(best, m.GBps(m.Ms.Median));
      }
      if (bwOut)
      {
        bwOut << n << "," << bytes << "," << m.Name << "," << CsvQuote(bandwidth.GetDeviceName())
              << "," << m.Ms.Median << "," << m.Ms.Min << "," << m.Ms.Max << "," << m.BytesMoved
              << "," << m.GBps(m.Ms.Median) << "," << m.GBps(m.Ms.Max) << ","
              << m.GBps(m.Ms.Min) << "\n";
      }
    }
    std::printf("\n  -> copy bandwidth (best copy, read+write counted) %.2f GB/s\n", best);
    return copyGBps[bytes] = best;
  };

  const char* header = "%6s  %-6s %-16s %9s %19s %10s %7s %6s %7s %6s\n";
  std::printf(header, "size", "prec", "backend", "ms/iter", "(min..max)", "Mvox/s", "B/vox",
    "moved", "GB/s", "%copy");
  for (int n : sizes)
  {
    const ld::Problem problem = ldbench::MakeProblem(n, field, uniformStart);
    const double dt = 0.9 * problem.StabilityLimit();
    const double points = static_cast<double>(problem.NumberOfPoints());
    auto report = [&](ld::Solver& solver, const char* precision, const char* label,
                    const char* kernel, double movedPerVoxel, double copy) {
      if (!solver.SetProblem(problem, dt))
      {
        std::printf("%6d  %-6s %-16s failed: %s\n", n, precision, label, solver.GetError().c_str());
        return;
      }
      // Warm-up: compilation, first touch, and (from zero) the active box growing to the
      // whole grid; a uniform start makes the whole grid active from the first step.
      TimeIterations(solver, uniformStart ? 3 : n / 2 + 2);
      std::vector<double> ms;
      for (int r = 0; r < repeats; ++r)
      {
        ms.push_back(TimeIterations(solver, iterations));
      }
      const Stats s = Summarise(ms);
      const double bytes = static_cast<double>(solver.GetStateBytes()) / points;
      auto gbps = [&](double t) { return movedPerVoxel * points / (t * 1e-3) / 1e9; };
      const double fraction = copy > 0.0 && movedPerVoxel > 0.0 ? gbps(s.Median) / copy : 0.0;
      char gb[32] = "-", frac[32] = "-";
      if (movedPerVoxel > 0.0)
      {
        std::snprintf(gb, sizeof(gb), "%.2f", gbps(s.Median));
      }
      if (fraction > 0.0)
      {
        std::snprintf(frac, sizeof(frac), "%.0f%%", 100.0 * fraction);
      }
      char range[64];
      std::snprintf(range, sizeof(range), "(%.3f..%.3f)", s.Min, s.Max);
      std::printf("%6d  %-6s %-16s %9.3f %19s %10.1f %7.2f %6.0f %7s %6s\n", n, precision, label,
        s.Median, range, points / (s.Median * 1e-3) / 1e6, bytes, movedPerVoxel, gb, frac);
      std::fflush(stdout);
      if (out)
      {
        out << n << "," << precision << "," << solver.GetBackendName() << "," << kernel << ","
            << CsvQuote(solver.GetDeviceName()) << "," << (field ? 1 : 0) << "," << iterations
            << "," << repeats << "," << s.Median << "," << s.Min << "," << s.Max << ","
            << points / (s.Median * 1e-3) << "," << bytes << ",";
        if (movedPerVoxel > 0.0)
        {
          out << movedPerVoxel << "," << gbps(s.Median) << "," << gbps(s.Max) << ","
              << gbps(s.Min);
        }
        else
        {
          out << ",,,";
        }
        out << ",";
        if (copy > 0.0)
        {
          out << copy;
        }
        out << ",";
        if (fraction > 0.0)
        {
          out << fraction;
        }
        out << "\n";
      }
    };
    for (auto precision : precisions)
    {
      const bool isDouble = precision == ld::OpenCLSolver::Precision::Double;
      const bool isHalf = precision == ld::OpenCLSolver::Precision::Half;
      // Bytes of one stored value: the copy reference uses buffers of one fluence array.
      const std::size_t realSize = isDouble ? 8 : (isHalf ? 2 : 4);
      const char* precisionName = isDouble ? "double" : (isHalf ? "half" : "single");
      const double copy = measureBandwidth(n, realSize);
      // Read phi (and D where it varies), write phi'. Ka is a constant, the source is 1 voxel.
      const double moved = static_cast<double>(realSize) * (field ? 3 : 2);
      for (auto kernel : shapes)
      {
        if (isHalf && kernel == ld::OpenCLSolver::KernelShape::Split)
        {
          // Half storage runs points for split (GetStepKernelName).
          continue;
        }
        ld::OpenCLSolver cl;
        cl.SetKernelShape(kernel);
        cl.SetFusedTile(fusedRows, fusedPlanes, fusedSteps);
        if (!cl.Configure(device, precision))
        {
          std::printf("OpenCL (%s) unavailable: %s\n", precisionName, cl.GetError().c_str());
          break;
        }
        const char* kname = kernel == ld::OpenCLSolver::KernelShape::Automatic ? "automatic"
          : kernel == ld::OpenCLSolver::KernelShape::Split                  ? "split"
          : kernel == ld::OpenCLSolver::KernelShape::Vector                 ? "vector"
          : kernel == ld::OpenCLSolver::KernelShape::Fused                  ? "fused"
          : kernel == ld::OpenCLSolver::KernelShape::FusedFaces             ? "faces"
                                                                            : "points";
        const std::string label = std::string("OpenCL ") + kname;
        report(cl, precisionName, label.c_str(), kname, moved, copy);
      }
    }
    if (reference && n <= 64)
    {
      ld::ReferenceSolver ref;
      report(ref, "double", "C++ reference", "", 0.0, 0.0);
    }
  }

  if (!dump.empty())
  {
    const int n = sizes.front();
    const ld::Problem problem = ldbench::MakeProblem(n, field, false);
    ld::OpenCLSolver cl;
    cl.SetKernelShape(ld::OpenCLSolver::KernelShape::Points);
    std::vector<float> phi(static_cast<std::size_t>(problem.NumberOfPoints()));
    ld::RunOptions options;
    options.Iterations = dumpIterations;
    options.CheckInterval = dumpIterations;
    ld::RunResult result;
    if (!cl.Configure(device, ld::OpenCLSolver::Precision::Single) ||
      !cl.SetProblem(problem, 0.9 * problem.StabilityLimit()) || !cl.Advance(options, result) ||
      !cl.GetFluence(phi.data()))
    {
      std::printf("dump failed: %s\n", cl.GetError().c_str());
      return 1;
    }
    std::ofstream f(dump, std::ios::binary);
    f.write(reinterpret_cast<const char*>(phi.data()),
      static_cast<std::streamsize>(phi.size() * sizeof(float)));
    double sum = 0.0;
    for (float v : phi)
    {
      sum += v;
    }
    std::printf("dumped the single-precision fluence of %d^3 after %d iterations (dt = 0.9 x "
                "limit = %.9g, sum %.9g) to %s\n",
      n, dumpIterations, 0.9 * problem.StabilityLimit(), sum, dump.c_str());
  }
  return 0;
}
