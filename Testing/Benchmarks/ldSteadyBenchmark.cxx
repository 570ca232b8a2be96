// SPDX-License-Identifier: BSD-3-Clause
// Steady state fast, two studies.
//
// Default: on a heterogeneous N^3 medium with a diffusion length of L voxels, the wall time for
// plain FTCS (at 0.9 of the stability limit) and for the steady-state solver (its default
// preconditioner) to come within 1 % (relative L2) of the converged solution, on the same
// OpenCL device. The converged reference is CG in double precision to a residual of 1e-10.
//
//   ldSteadyBenchmark [--size 128] [--length 24] [--target 0.01] [--csv FILE]
//
// --preconditioners: Jacobi against multigrid on the same matrices, per grid size, on a medium
// with a slab 1e3 times less diffusive and a D = 0 wall with a window (diffusion length N/6, so
// that every size is the same continuum problem). For each: the first solve (multigrid's
// setup included), a re-solve with the seed moved (the hierarchy kept), their iterations, and
// all times also in multiples of one FTCS step of the same grid and backend measured in the
// same process.
//
//   ldSteadyBenchmark --preconditioners [--sizes 32,64,128] [--backend opencl|reference]
//                     [--tolerance 1e-4] [--csv FILE]
//
// --ct FILE: the same comparison through the filter on a CT with the main job's recipe
// (Examples/main_job.py: gradient D with kappa = 25, the absorption transfer function, a 3 mm
// source ball at the top of the trachea, steady state to 1e-4), at the CT's resolution and
// resampled by each of --scales (0.5,1,2: half and double resolution per axis). Times are the
// filter's own (LightDiffusionWallTime: medium, solve, output); an FTCS step is the filter's
// time-stepping cost per step on the same grid ((t(2n) - t(n)) / n); "filter s" is the filter's
// time around any solve (a one-step run less the step), the part of a time no solver changes;
// "cpu first" and "cpu moved" are the same two runs in the process's CPU time, in FTCS steps
// of CPU time (steadier than the wall time where other work shares the machine).
//
//   ldSteadyBenchmark --ct Data/lung-airway.vti [--scales 0.5,1,2] [--backend opencl|reference]
//                     [--only jacobi|multigrid] [--host-points 0,20000]
//
// --host-points: after the multigrid row, the re-solve with the device cycle's levels of at most
// N points on the host (ld::OpenCLMultigrid::SetHostPoints through LD_MULTIGRID_HOST_POINTS; 0:
// every level on the device) for each N, the values interleaved and each the median of five
// re-solves (the hierarchy kept), so that the values compare within one run.
#include "ldOpenCLMultigrid.h"
#include "ldOpenCLSolver.h"
#include "ldReferenceSolver.h"
#include "ldSteadyCases.h"
#include "LightDiffusionCTRecipe.h"
#include "vtkLightDiffusion.h"

#include "vtkImageData.h"
#include "vtkImageResize.h"
#include "vtkNew.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkXMLImageDataReader.h"

#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <algorithm>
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

int Preconditioners(int argc, char* argv[]);
int CT(int argc, char* argv[]);

int main(int argc, char* argv[])
{
  for (int a = 1; a < argc; ++a)
  {
    if (!std::strcmp(argv[a], "--preconditioners"))
    {
      return Preconditioners(argc, argv);
    }
    if (!std::strcmp(argv[a], "--ct"))
    {
      return CT(argc, argv);
    }
  }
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

namespace
{
struct Timed
{
  double Seconds = 0.0;
  int Iterations = 0;
  double Residual = 0.0;
};

Timed SolveTimed(ld::Solver& s, const ld::Problem& p, ld::Preconditioner kind, double tolerance)
{
  ld::SteadyOptions o;
  o.Preconditioning = kind;
  o.Tolerance = tolerance;
  o.MaxIterations = 100000;
  ld::SteadyResult r;
  const auto t0 = std::chrono::steady_clock::now();
  if (!s.SetProblem(p, 0.9 * p.StabilityLimit()) || !s.SolveSteady(o, r))
  {
    std::printf("solve failed: %s\n", s.GetError().c_str());
    std::exit(1);
  }
  Timed t;
  t.Seconds = Seconds(t0);
  t.Iterations = r.Iterations;
  t.Residual = r.RelativeResidual;
  return t;
}

// Seconds per FTCS step of p on s: the median of 5 runs of `steps` steps.
double StepSeconds(ld::Solver& s, const ld::Problem& p, int steps)
{
  std::vector<double> runs;
  for (int rep = 0; rep < 5; ++rep)
  {
    ld::RunOptions o;
    o.Iterations = steps;
    o.CheckInterval = steps;
    ld::RunResult r;
    s.SetProblem(p, 0.9 * p.StabilityLimit());
    // The active box must span the grid, as in the steady state's: the light is everywhere
    // after `size` steps, so those are run first and not timed.
    ld::RunOptions warm = o;
    warm.Iterations = p.Dims[0];
    s.Advance(warm, r);
    const auto t0 = std::chrono::steady_clock::now();
    s.Advance(o, r);
    runs.push_back(Seconds(t0) / steps);
  }
  std::sort(runs.begin(), runs.end());
  return runs[runs.size() / 2];
}

std::unique_ptr<ld::Solver> MakeSolver(const std::string& backend)
{
  if (backend == "reference")
  {
    return std::unique_ptr<ld::Solver>(new ld::ReferenceSolver);
  }
  auto* cl = new ld::OpenCLSolver;
  std::unique_ptr<ld::Solver> owned(cl);
  if (!cl->Configure("", ld::OpenCLSolver::Precision::Single))
  {
    std::printf("OpenCL unavailable: %s\n", cl->GetError().c_str());
    std::exit(1);
  }
  return owned;
}
}

int Preconditioners(int argc, char* argv[])
{
  std::vector<int> sizes = { 32, 64, 128 };
  std::string backend = "opencl", csv;
  double tolerance = 1e-4;
  for (int a = 1; a + 1 < argc; ++a)
  {
    if (!std::strcmp(argv[a], "--sizes"))
    {
      sizes.clear();
      for (const char* c = argv[a + 1]; *c; c += *c == ',' ? 1 : 0)
        sizes.push_back(static_cast<int>(std::strtol(c, const_cast<char**>(&c), 10)));
    }
    else if (!std::strcmp(argv[a], "--backend"))
      backend = argv[a + 1];
    else if (!std::strcmp(argv[a], "--tolerance"))
      tolerance = std::atof(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--csv"))
      csv = argv[a + 1];
  }
  std::unique_ptr<ld::Solver> solver = MakeSolver(backend);
  std::printf("backend %s, %s, tolerance %g; times in s and in FTCS steps of the same grid\n",
    solver->GetBackendName(), solver->GetDeviceName().c_str(), tolerance);
  std::printf("%6s %-10s %5s %9s %8s %5s %9s %8s %9s\n", "size", "precond", "iters", "first s",
    "steps", "iters", "resolve s", "steps", "step ms");
  std::ofstream out;
  if (!csv.empty())
  {
    out.open(csv);
    out << "backend,size,preconditioner,iterations,first_seconds,first_steps,resolve_iterations,"
           "resolve_seconds,resolve_steps,step_seconds\n";
  }
  for (int size : sizes)
  {
    ld::Problem p = ldbench::HardMedium(size);
    ldbench::Seed(p, size, 0.2);
    const double step = StepSeconds(*solver, p, std::max(10, 2000000 / (size * size * size) * 10));
    SolveTimed(*solver, p, ld::Preconditioner::Jacobi, 1e-2); // warm-up: kernels compiled
    for (ld::Preconditioner kind : { ld::Preconditioner::Jacobi, ld::Preconditioner::Multigrid })
    {
      const char* name = kind == ld::Preconditioner::Jacobi ? "Jacobi" : "multigrid";
      ldbench::Seed(p, size, 0.2);
      // A medium seen for the first time: multigrid builds its hierarchy.
      ld::Problem other = p;
      other.KaConstant *= 1.0000001;
      SolveTimed(*solver, other, kind, 1e-1);
      const Timed first = SolveTimed(*solver, p, kind, tolerance);
      ldbench::Seed(p, size, 0.6);
      const Timed again = SolveTimed(*solver, p, kind, tolerance);
      std::printf("%6d %-10s %5d %9.3f %8.0f %5d %9.3f %8.0f %9.3f\n", size, name,
        first.Iterations, first.Seconds, first.Seconds / step, again.Iterations, again.Seconds,
        again.Seconds / step, 1e3 * step);
      std::fflush(stdout);
      if (out)
      {
        out << backend << "," << size << "," << name << "," << first.Iterations << ","
            << first.Seconds << "," << first.Seconds / step << "," << again.Iterations << ","
            << again.Seconds << "," << again.Seconds / step << "," << step << "\n";
      }
    }
  }
  return 0;
}

namespace
{
std::vector<double> ParseList(const char* text)
{
  std::vector<double> out;
  for (const char* c = text; *c; c += *c == ',' ? 1 : 0)
  {
    char* end = nullptr;
    out.push_back(std::strtod(c, &end));
    c = end;
  }
  return out;
}

// The main job's recipe (Examples/main_job.py) on `light`.
void Recipe(vtkLightDiffusion* light, bool opencl)
{
  light->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "CT");
  light->SetBackend(opencl ? vtkLightDiffusion::BACKEND_OPENCL : vtkLightDiffusion::BACKEND_REFERENCE);
  light->SetDiffusionMode(vtkLightDiffusion::DIFFUSION_GRADIENT);
  ldexample::ApplyCTRecipe(light);
  light->SetComputeIrradiance(false);
}

// The process's CPU time (all threads, the device's included on a CPU device) of the last Run:
// on a machine shared with other work it varies less than the wall time.
double LastCpu = 0.0;

// Wall time of the filter's run (its own measure).
double Run(vtkLightDiffusion* light)
{
  const std::clock_t c0 = std::clock();
  light->Modified();
  light->Update();
  LastCpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  return light->GetLastWallTime();
}
}

// The re-solves of `light` (a multigrid steady solve whose hierarchy is built) for each value of
// LD_MULTIGRID_HOST_POINTS, interleaved, the seed moving between seeds[0] and seeds[1].
void HostPointsRows(vtkLightDiffusion* light, vtkPoints* points, const double seeds[2][3],
  const std::vector<double>& values, double step, double cpuStep, const char* grid)
{
  const std::size_t nv = values.size();
  std::vector<std::vector<double>> wall(nv), cpu(nv);
  std::vector<int> iterations(nv, 0);
  int at = 1;
  for (int rep = 0; rep < 5; ++rep)
  {
    for (std::size_t v = 0; v < nv; ++v)
    {
      const std::string text = std::to_string(static_cast<long long>(values[v]));
      setenv(ld::OpenCLMultigrid::HostPointsVariable, text.c_str(), 1);
      // The first solve after a change uploads the device's levels again: not timed.
      for (int run = 0; run < 2; ++run)
      {
        at = 1 - at;
        points->SetPoint(0, seeds[at]);
        points->Modified();
        const double t = Run(light);
        if (run == 1)
        {
          wall[v].push_back(t);
          cpu[v].push_back(LastCpu);
          iterations[v] = light->GetLastIterations();
        }
      }
    }
  }
  unsetenv(ld::OpenCLMultigrid::HostPointsVariable);
  for (std::size_t v = 0; v < nv; ++v)
  {
    std::sort(wall[v].begin(), wall[v].end());
    std::sort(cpu[v].begin(), cpu[v].end());
    std::printf("%-16s host<=%-9.0f %5d %9.3f %8.0f %9.0f   (re-solve, median of 5)\n", grid,
      values[v], iterations[v], wall[v][2], wall[v][2] / step, cpu[v][2] / cpuStep);
  }
  std::fflush(stdout);
}

int CT(int argc, char* argv[])
{
  std::string file, backend = "opencl", only;
  std::vector<double> scales = { 0.5, 1.0, 2.0 }, hostPoints;
  for (int a = 1; a + 1 < argc; ++a)
  {
    if (!std::strcmp(argv[a], "--host-points"))
      hostPoints = ParseList(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--ct"))
      file = argv[a + 1];
    else if (!std::strcmp(argv[a], "--scales"))
      scales = ParseList(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--backend"))
      backend = argv[a + 1];
    else if (!std::strcmp(argv[a], "--only"))
      only = argv[a + 1];
  }
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(file.c_str());
  reader->Update();
  // The top of the trachea (main_job.py's seed), and a second seed 10 mm lower in it.
  const double seeds[2][3] = { { -9.9, -174.9, -65.0 }, { -9.9, -174.9, -75.0 } };
  std::printf("CT %s, main job's recipe, steady state to 1e-4, backend %s; times in s and in "
              "FTCS steps of the same grid\n",
    file.c_str(), backend.c_str());
  std::printf("%-16s %-10s %5s %9s %8s %5s %9s %8s %9s %9s %9s %9s\n", "grid", "precond", "iters",
    "first s", "steps", "iters", "moved s", "steps", "step ms", "filter s", "cpu first", "cpu moved");
  for (double scale : scales)
  {
    vtkNew<vtkImageResize> resize;
    resize->SetInputConnection(reader->GetOutputPort());
    resize->SetResizeMethodToMagnificationFactors();
    resize->SetMagnificationFactors(scale, scale, scale);
    resize->Update();
    vtkImageData* image = resize->GetOutput();
    int dims[3];
    image->GetDimensions(dims);
    vtkNew<vtkPolyData> seed;
    vtkNew<vtkPoints> points;
    points->InsertNextPoint(seeds[0]);
    seed->SetPoints(points);
    vtkNew<vtkLightDiffusion> light;
    light->SetInputData(0, image);
    light->SetInputData(1, seed);
    Recipe(light, backend == "opencl");
    // One FTCS step: the difference of two runs, so that the medium and output cancel.
    light->SetSolver(vtkLightDiffusion::SOLVER_TIME_STEPPING);
    light->SetConvergenceTolerance(0.0);
    light->SetNumberOfIterations(200);
    Run(light); // warm-up: kernels compiled
    std::vector<double> steps, cpuSteps;
    for (int rep = 0; rep < 3; ++rep)
    {
      light->SetNumberOfIterations(200);
      const double t1 = Run(light);
      const double c1 = LastCpu;
      light->SetNumberOfIterations(600);
      steps.push_back((Run(light) - t1) / 400.0);
      cpuSteps.push_back((LastCpu - c1) / 400.0);
    }
    std::sort(steps.begin(), steps.end());
    std::sort(cpuSteps.begin(), cpuSteps.end());
    const double step = steps[1], cpuStep = cpuSteps[1];
    // The filter's own cost around any solve (the medium from the CT, the outputs): one step's
    // run less the step, so that the solver's share of a solve shows.
    std::vector<double> fixed;
    for (int rep = 0; rep < 3; ++rep)
    {
      light->SetNumberOfIterations(1);
      fixed.push_back(Run(light) - step);
    }
    std::sort(fixed.begin(), fixed.end());
    light->SetSolver(vtkLightDiffusion::SOLVER_STEADY_STATE);
    light->SetNumberOfIterations(0);
    light->SetConvergenceTolerance(1e-4);
    char grid[32];
    std::snprintf(grid, sizeof grid, "%dx%dx%d", dims[0], dims[1], dims[2]);
    for (int kind : { vtkLightDiffusion::PRECONDITIONER_JACOBI, vtkLightDiffusion::PRECONDITIONER_MULTIGRID })
    {
      const bool jacobi = kind == vtkLightDiffusion::PRECONDITIONER_JACOBI;
      if (!only.empty() && only != (jacobi ? "jacobi" : "multigrid"))
      {
        continue;
      }
      light->SetPreconditioner(kind);
      points->SetPoint(0, seeds[0]);
      points->Modified();
      // A fresh hierarchy: the filter's solver is new for each grid, and the first solve of a
      // medium builds it.
      const double first = Run(light);
      const double firstCpu = LastCpu;
      const int firstIterations = light->GetLastIterations();
      points->SetPoint(0, seeds[1]);
      points->Modified();
      const double moved = Run(light);
      std::printf("%-16s %-10s %5d %9.3f %8.0f %5d %9.3f %8.0f %9.3f %9.3f %9.0f %9.0f\n", grid,
        kind == vtkLightDiffusion::PRECONDITIONER_JACOBI ? "Jacobi" : "multigrid", firstIterations,
        first, first / step, light->GetLastIterations(), moved, moved / step, 1e3 * step,
        fixed[1], firstCpu / cpuStep, LastCpu / cpuStep);
      std::fflush(stdout);
      if (!jacobi && !hostPoints.empty())
      {
        std::printf("%-16s %-15s %5s %9s %8s %9s\n", "grid", "device cycle", "iters", "moved s",
          "steps", "cpu moved");
        HostPointsRows(light, points, seeds, hostPoints, step, cpuStep, grid);
      }
    }
  }
  return 0;
}
