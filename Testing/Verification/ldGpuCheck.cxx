// SPDX-License-Identifier: BSD-3-Clause
// The OpenCL backend on one device against the C++ reference, then its step timings and the
// device's copy bandwidth. Linked only with the VTK-free core (LightDiffusionCore), libOpenCL
// and the C++ runtime, so that it runs on a machine where nothing is installed
// (scripts/gpu-check.sh); ctest runs it on PoCL (GpuCheck.PoCL) so that it keeps working.
//
//   ldGpuCheck [--device S] [--kernels automatic,split,points|all] [--sizes 128,256,512]
//              [--iterations N] [--budget SECONDS] [--out DIR]
//
// Accuracy: a 37 x 30 x 23 grid with anisotropic spacing, a D field with a 1000x contrast
// slab and a closed wall, three continuous sources; for D field with Ka from the albedo, D
// field with a Ka field, and constant D and Ka; vacuum and reflective walls; single and (where
// the device has it) double precision; every kernel asked for. Each runs N steps (default 300)
// and must match the reference (double, plain C++) to a relative L2 below 1e-5, and every
// kernel must give the bits of the first one of its precision. Timings: ms per step (median of
// 3 repeats) at each size for each kernel, beside the best copy bandwidth of a buffer of one
// fluence array; sizes that do not fit the device, or come after the time budget, are skipped
// and say so. Writes DIR/gpu-check.csv and DIR/gpu-check.md; exits 1 on any accuracy failure.
#include "ldBenchmarkBandwidth.h"
#include "ldBenchmarkCommon.h"
#include "ldOpenCLContext.h"
#include "ldOpenCLSolver.h"
#include "ldReferenceSolver.h"
#include "ldTestProblems.h"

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
using Clock = std::chrono::steady_clock;
using Shape = ld::OpenCLSolver::KernelShape;

struct Kernel
{
  const char* Name;
  Shape Value;
};
const Kernel AllKernels[] = { { "automatic", Shape::Automatic }, { "split", Shape::Split },
  { "points", Shape::Points }, { "vector", Shape::Vector }, { "fused", Shape::Fused },
  { "faces", Shape::FusedFaces } };

// The backend comparisons' medium (Testing/Cxx/ldTestProblems.h), continuous emission.
ld::Problem AccuracyProblem(bool dfield, ld::Absorption absorption, ld::Boundary boundary)
{
  return ldtest::BackendProblem(dfield, absorption, boundary, ld::Emission::Continuous);
}

bool Advance(ld::Solver& s, int iterations)
{
  ld::RunOptions options;
  options.Iterations = iterations;
  options.CheckInterval = iterations;
  ld::RunResult result;
  return s.Advance(options, result);
}

struct Options
{
  std::string Device, Out = ".";
  std::vector<Kernel> Kernels;
  std::vector<int> Sizes = { 128, 256, 512 };
  int Iterations = 300;
  double Budget = 300.0;
};

bool ParseKernels(const std::string& list, std::vector<Kernel>& kernels)
{
  kernels.clear();
  std::stringstream in(list == "all" ? "automatic,split,points,vector,fused,faces" : list);
  std::string item;
  while (std::getline(in, item, ','))
  {
    bool found = false;
    for (const Kernel& k : AllKernels)
    {
      if (item == k.Name)
      {
        kernels.push_back(k);
        found = true;
      }
    }
    if (!found)
    {
      return false;
    }
  }
  return !kernels.empty();
}

bool ParseArgs(int argc, char* argv[], Options& o)
{
  ParseKernels("automatic,split,points", o.Kernels);
  for (int a = 1; a < argc; ++a)
  {
    const std::string arg = argv[a];
    const std::string next = a + 1 < argc ? argv[a + 1] : "";
    bool ok = a + 1 < argc;
    if (arg == "--device")
      o.Device = next;
    else if (arg == "--out")
      o.Out = next;
    else if (arg == "--kernels")
      ok = ok && ParseKernels(next, o.Kernels);
    else if (arg == "--sizes")
      o.Sizes = ldbench::ParseIntList(next.c_str());
    else if (arg == "--iterations")
      o.Iterations = std::atoi(next.c_str());
    else if (arg == "--budget")
      o.Budget = std::atof(next.c_str());
    else
      ok = false;
    if (!ok)
    {
      std::fprintf(stderr, "bad argument %s (see the comment at the top of ldGpuCheck.cxx)\n",
        arg.c_str());
      return false;
    }
    ++a;
  }
  return o.Iterations > 0;
}

// The accuracy part: returns the number of failures; rows go to csv and md.
int CheckAccuracy(const Options& o, bool hasDouble, std::ostream& csv, std::ostream& md)
{
  struct Case
  {
    const char* Name;
    bool DField;
    ld::Absorption Kind;
  };
  const Case cases[] = { { "D field, Ka from albedo", true, ld::Absorption::FromAlbedo },
    { "D field, Ka field", true, ld::Absorption::Field },
    { "constant D and Ka", false, ld::Absorption::Constant } };
  int failures = 0;
  md << "| case | boundary | precision | kernel (ran) | relative L2 | same bits | result |\n"
        "|---|---|---|---|---|---|---|\n";
  for (const Case& c : cases)
  {
    for (ld::Boundary b : { ld::Boundary::Vacuum, ld::Boundary::Reflective })
    {
      const ld::Problem p = AccuracyProblem(c.DField, c.Kind, b);
      const double dt = 0.9 * p.StabilityLimit();
      ld::ReferenceSolver ref;
      std::vector<double> refPhi(static_cast<std::size_t>(p.NumberOfPoints()));
      if (!ref.SetProblem(p, dt) || !Advance(ref, o.Iterations) || !ref.GetFluence(refPhi.data()))
      {
        std::printf("reference failed: %s\n", ref.GetError().c_str());
        return failures + 1;
      }
      for (int prec = 0; prec < (hasDouble ? 2 : 1); ++prec)
      {
        std::vector<double> first;
        for (const Kernel& k : o.Kernels)
        {
          ld::OpenCLSolver cl;
          cl.SetKernelShape(k.Value);
          std::vector<double> phi(refPhi.size());
          const bool ran = cl.Configure(o.Device,
                             prec ? ld::OpenCLSolver::Precision::Double
                                  : ld::OpenCLSolver::Precision::Single) &&
            cl.SetProblem(p, dt) && Advance(cl, o.Iterations) && cl.GetFluence(phi.data());
          const double e = ran ? ldtest::RelativeL2(phi, refPhi) : 1.0;
          const bool same = ran && (first.empty() || phi == first);
          if (ran && first.empty())
          {
            first = phi;
          }
          const bool ok = ran && e < 1e-5 && same;
          failures += ok ? 0 : 1;
          const std::string kernel =
            std::string(k.Name) + " (" + (ran ? cl.GetStepKernelChoice() : "-") + ")";
          const char* bname = b == ld::Boundary::Vacuum ? "vacuum" : "reflective";
          const char* pname = prec ? "double" : "single";
          std::printf("%-24s %-10s %-6s %-24s rel L2 %.2e %s %s%s\n", c.Name, bname, pname,
            kernel.c_str(), e, same ? "same bits" : "DIFFERENT BITS", ok ? "ok" : "FAILED",
            ran ? "" : (": " + cl.GetError()).c_str());
          csv << "accuracy," << c.Name << "," << bname << "," << pname << "," << kernel << ","
              << e << "," << (same ? 1 : 0) << "," << (ok ? "ok" : "failed") << ",,,\n";
          md << "| " << c.Name << " | " << bname << " | " << pname << " | " << kernel << " | "
             << e << " | " << (same ? "yes" : "no") << " | " << (ok ? "ok" : "**failed**")
             << " |\n";
        }
      }
    }
  }
  return failures;
}

// The timing part (never fails the check: a size that cannot run says why).
void Time(const Options& o, const Clock::time_point start, std::ostream& csv, std::ostream& md)
{
  ldbench::DeviceBandwidth bandwidth;
  std::string error;
  const bool haveBandwidth = bandwidth.Initialize(o.Device, error);
  md << "\n| size | kernel (ran) | ms/step (median of 3) | Mvox/s | copy GB/s | step GB/s (12 B/vox) |\n"
        "|---|---|---|---|---|---|\n";
  for (int n : o.Sizes)
  {
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    if (elapsed > o.Budget)
    {
      std::printf("%d^3: skipped, past the time budget (%.0f s)\n", n, o.Budget);
      md << "| " << n << " | skipped: past the time budget | | | | |\n";
      continue;
    }
    const ld::Problem p = ldbench::MakeProblem(n, true, true);
    const double points = static_cast<double>(p.NumberOfPoints());
    double copy = 0.0;
    std::vector<ldbench::DeviceBandwidth::Method> methods;
    if (haveBandwidth &&
      bandwidth.Measure(static_cast<std::size_t>(points) * 4, 10, 3, methods, error))
    {
      copy = ldbench::BestCopyGBps(methods);
    }
    const int iterations = n <= 128 ? 30 : (n <= 256 ? 12 : 6);
    for (const Kernel& k : o.Kernels)
    {
      ld::OpenCLSolver cl;
      cl.SetKernelShape(k.Value);
      if (!cl.Configure(o.Device, ld::OpenCLSolver::Precision::Single) ||
        !cl.SetProblem(p, 0.9 * p.StabilityLimit()) || !Advance(cl, 3))
      {
        std::printf("%d^3 %s: not run: %s\n", n, k.Name, cl.GetError().c_str());
        md << "| " << n << " | " << k.Name << ": not run (" << cl.GetError() << ") | | | | |\n";
        continue;
      }
      std::vector<double> ms;
      for (int r = 0; r < 3; ++r)
      {
        const auto t0 = Clock::now();
        Advance(cl, iterations);
        ms.push_back(
          std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / iterations);
      }
      const double median = ldbench::Summarise(ms).Median;
      const std::string kernel = std::string(k.Name) + " (" + cl.GetStepKernelChoice() + ")";
      const double gbps = 12.0 * points / (median * 1e-3) / 1e9;
      std::printf("%4d^3 %-24s %9.3f ms/step %9.1f Mvox/s  copy %.1f GB/s  step %.1f GB/s\n", n,
        kernel.c_str(), median, points / (median * 1e-3) / 1e6, copy, gbps);
      csv << "timing," << n << ",,single," << kernel << ",,,," << median << "," << copy << ","
          << gbps << "\n";
      md << "| " << n << " | " << kernel << " | " << median << " | "
         << points / (median * 1e-3) / 1e6 << " | " << copy << " | " << gbps << " |\n";
    }
  }
}
}

int main(int argc, char* argv[])
{
  Options o;
  if (!ParseArgs(argc, argv, o))
  {
    return 2;
  }
  const auto start = Clock::now();
  ld::OpenCLContext context;
  std::string error;
  if (!context.Select(o.Device, error))
  {
    std::printf("no OpenCL device: %s\n", error.c_str());
    return 1;
  }
  const ld::OpenCLDeviceInfo& dev = context.GetDevice();
  std::printf("device: %s, driver %s, %u compute units, %.1f GiB, fp64 %s\n",
    dev.Describe().c_str(), dev.DriverVersion.c_str(), dev.ComputeUnits,
    static_cast<double>(dev.GlobalMemory) / (1u << 30), dev.HasDouble ? "yes" : "no");
  std::ofstream csv(o.Out + "/gpu-check.csv"), md(o.Out + "/gpu-check.md");
  csv << "part,case,boundary,precision,kernel,relative_l2,same_bits,result,ms_per_step,copy_GBps,"
         "step_GBps\n";
  md << "# ldGpuCheck on " << dev.Describe() << " (driver " << dev.DriverVersion << ")\n\n";
  const int failures = CheckAccuracy(o, dev.HasDouble, csv, md);
  Time(o, start, csv, md);
  std::printf("%d accuracy failures; wrote %s/gpu-check.csv and gpu-check.md (%.0f s)\n", failures,
    o.Out.c_str(), std::chrono::duration<double>(Clock::now() - start).count());
  return failures == 0 ? 0 : 1;
}
