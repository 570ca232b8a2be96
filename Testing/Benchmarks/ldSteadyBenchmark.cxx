// SPDX-License-Identifier: BSD-3-Clause
// Steady state fast: on a heterogeneous N^3 medium with a diffusion length of L voxels, the
// wall time for plain FTCS (at 0.9 of the stability limit) and for the conjugate-gradient
// steady-state solver to come within 1 % (relative L2) of the converged solution, on the same
// OpenCL device. The converged reference is CG in double precision to a residual of 1e-10.
//
//   ldSteadyBenchmark [--size 128] [--length 24] [--target 0.01] [--csv FILE]
#include "ldOpenCLSolver.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace
{
double Seconds(std::chrono::steady_clock::time_point t0)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double RelL2(const std::vector<double>& a, const std::vector<double>& b)
{
  double d = 0, n = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    d += (a[i] - b[i]) * (a[i] - b[i]);
    n += b[i] * b[i];
  }
  return std::sqrt(d / n);
}
}

int main(int argc, char* argv[])
{
  int size = 128;
  double length = 24.0, target = 0.01;
  std::string csv;
  for (int a = 1; a + 1 < argc; a += 2)
  {
    if (!std::strcmp(argv[a], "--size"))
      size = std::atoi(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--length"))
      length = std::atof(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--target"))
      target = std::atof(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--csv"))
      csv = argv[a + 1];
  }
  // A heterogeneous medium: D varies smoothly by a factor of ~10, with slabs 100x less
  // diffusive; Ka constant, chosen so that sqrt(mean D / Ka) = length voxels.
  ld::Problem p;
  p.Dims[0] = p.Dims[1] = p.Dims[2] = size;
  const std::size_t n = static_cast<std::size_t>(p.NumberOfPoints());
  p.DField.resize(n);
  double mean = 0.0;
  for (int k = 0; k < size; ++k)
    for (int j = 0; j < size; ++j)
      for (int i = 0; i < size; ++i)
      {
        double d = 0.55 + 0.45 * std::sin(0.11 * i) * std::cos(0.07 * j + 0.05 * k);
        if ((i / 16) % 3 == 2 && (j + k) % 7 != 0)
          d *= 0.01;
        p.DField[i + size * (j + static_cast<std::size_t>(size) * k)] = static_cast<float>(d);
        mean += d;
      }
  mean /= n;
  p.AbsorptionKind = ld::Absorption::Constant;
  p.KaConstant = mean / (length * length);
  const std::int64_t c = size / 2;
  p.Sources.push_back({ c + size * (c + static_cast<std::int64_t>(size) * c), 1.0 });
  const double dt = 0.9 * p.StabilityLimit();

  std::vector<double> reference(n), phi(n);
  {
    ld::OpenCLSolver cg;
    if (!cg.Configure("", ld::OpenCLSolver::Precision::Double))
    {
      std::printf("OpenCL fp64 unavailable: %s\n", cg.GetError().c_str());
      return 1;
    }
    ld::SteadyOptions o;
    o.Tolerance = 1e-10;
    o.MaxIterations = 100000;
    ld::SteadyResult r;
    cg.SetProblem(p, dt);
    cg.SolveSteady(o, r);
    cg.GetFluence(reference.data());
    std::printf("reference: CG fp64, %d iterations, residual %.2g\n", r.Iterations, r.RelativeResidual);
  }

  ld::OpenCLSolver cl;
  if (!cl.Configure("", ld::OpenCLSolver::Precision::Single))
  {
    std::printf("OpenCL unavailable: %s\n", cl.GetError().c_str());
    return 1;
  }
  // Warm-up (kernel compilation) outside the timings.
  {
    ld::RunOptions o;
    o.Iterations = 2;
    ld::RunResult r;
    cl.SetProblem(p, dt);
    cl.Advance(o, r);
    ld::SteadyOptions so;
    so.MaxIterations = 2;
    ld::SteadyResult sr;
    cl.SetProblem(p, dt);
    cl.SolveSteady(so, sr);
  }

  // CG: tighten the residual until the error is under the target.
  double cgTime = 0.0, cgError = 1.0;
  int cgIterations = 0;
  double cgTolerance = 1e-2;
  for (; cgTolerance > 1e-8; cgTolerance /= 3.0)
  {
    ld::SteadyOptions o;
    o.Tolerance = cgTolerance;
    o.MaxIterations = 100000;
    ld::SteadyResult r;
    const auto t0 = std::chrono::steady_clock::now();
    cl.SetProblem(p, dt);
    cl.SolveSteady(o, r);
    cl.GetFluence(phi.data());
    cgTime = Seconds(t0);
    cgError = RelL2(phi, reference);
    cgIterations = r.Iterations;
    if (cgError < target)
      break;
  }
  std::printf("CG fp32: residual tolerance %.2g, %d iterations, %.2f s, error %.3g\n", cgTolerance,
    cgIterations, cgTime, cgError);

  // FTCS: step in chunks until within the target (the checks are not counted in the time).
  double ftcsTime = 0.0, ftcsError = 1.0;
  int steps = 0;
  cl.SetProblem(p, dt);
  const int chunk = 250;
  while (ftcsError >= target && steps < 400000)
  {
    ld::RunOptions o;
    o.Iterations = chunk;
    o.CheckInterval = chunk;
    ld::RunResult r;
    const auto t0 = std::chrono::steady_clock::now();
    cl.Advance(o, r);
    ftcsTime += Seconds(t0);
    steps += chunk;
    cl.GetFluence(phi.data());
    ftcsError = RelL2(phi, reference);
  }
  std::printf("FTCS fp32 at 0.9 of the limit: %d iterations, %.2f s, error %.3g\n", steps, ftcsTime,
    ftcsError);
  std::printf("speed-up of the steady-state solver: %.1fx (target >= 10x), %d^3, L = %.0f voxels, %s\n",
    ftcsTime / cgTime, size, length, cl.GetDeviceName().c_str());
  if (!csv.empty())
  {
    std::ofstream out(csv);
    out << "size,length,target,cg_iterations,cg_seconds,cg_error,ftcs_iterations,ftcs_seconds,"
           "ftcs_error,speedup\n"
        << size << "," << length << "," << target << "," << cgIterations << "," << cgTime << ","
        << cgError << "," << steps << "," << ftcsTime << "," << ftcsError << ","
        << ftcsTime / cgTime << "\n";
  }
  return 0;
}
