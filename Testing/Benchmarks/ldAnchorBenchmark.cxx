// SPDX-License-Identifier: BSD-3-Clause
// The steady state's solvers beside two anchors on the same matrices: the project's
// multigrid-preconditioned CG (OpenCL fp32, the filter's default, and the C++ reference in
// double) and hypre's PFMG-preconditioned PCG (Debian's libhypre, one MPI rank, in this
// process). PyAMG's smoothed aggregation runs on the exported matrices in
// Testing/Benchmarks/anchors.py, which runs this program and merges the tables.
//
//   ldAnchorBenchmark [--cases hard:64,hard:128,ct:1] [--ct Data/lung-airway.vti]
//                     [--tolerance 1e-4] [--repeats 3] [--reference-repeats 1]
//                     [--pfmg RAP,RELAX,PRE,POST,SKIP] [--export DIR] [--check] [--pfmg-sweep]
//                     [--host-cycles] [--twice-points N,N...]
//
// Cases: hard:N, the medium of ldSteadyBenchmark --preconditioners on N^3 (a slab 1e3 times
// less diffusive, a D = 0 wall with a window, diffusion length N/6, vacuum faces, the seed at
// x = 0.2 N); ct:S, the CT with the main job's recipe (ldSteadyBenchmark --ct) resampled by S
// per axis, built by the core (ld::MediumBuilder, ld::Sources) as the filter builds it.
//
// Every solver solves A x = b (ldAnchorSystem.h) from x = 0 until its own ||r||_2 / ||b||_2 is
// below the tolerance (ours: the true residual; hypre: the two-norm criterion of its PCG);
// each answer is then judged by its true relative residual in double (one function) and by
// its error against hypre run to 1e-12. Setup: ours, SetProblem plus the first solve of a new
// medium less a re-solve with the hierarchy kept; hypre, the grid, matrix and vectors
// assembled plus HYPRE_StructPCGSetup (PFMG's hierarchy). Solve: ours, the re-solve; hypre,
// HYPRE_StructPCGSolve. Medians over the repeats.
//
// PFMG's settings (--pfmg, default 0,2,1,1,1): Galerkin coarse grids (RAP type 0),
// symmetric red/black Gauss-Seidel, one sweep before and after, relaxation skipped where
// PFMG's rule allows: the fastest solve of --pfmg-sweep's 16 combinations (RAP type, weighted
// Jacobi or Gauss-Seidel, 1 or 2 sweeps, skip or not) on hard:128 and ct:1. hypre and this program's host code run on one core; the OpenCL device (PoCL) uses
// them all.
//
// --host-cycles: also ld::Multigrid's V-cycle and W-cycle on the host, each preconditioning a
// plain CG on the assembled system, one core, double, --reference-repeats times: setup =
// Prepare, solve = the CG. --twice-points adds, for each N, the W-cycle that visits a coarse
// level twice only while it has more than N points (ld::Multigrid::SetTwicePoints).
//
// --check: the assertions of ctest Benchmarks.AnchorAgreement (exit 1 when one fails): the
// exported matrix is the operator the solvers use (its residual equals one FTCS step's of the
// C++ reference backend, for the answers and for an arbitrary vector), it gives our solvers'
// reported residuals for their answers, hypre's answer meets the tolerance in our operator,
// the answers agree within ||r|| / lambda_min (Gershgorin bound), and (ct cases) the filter's
// own Fluence equals the solution of the system built here.
#include "ldAnchorHypre.h"
#include "ldAnchorSystem.h"

#include "ldMediumBuilder.h"
#include "ldOpenCLSolver.h"
#include "ldMultigrid.h"
#include "ldReferenceSolver.h"
#include "ldSettings.h"
#include "ldSources.h"
#include "ldSteadyCases.h"
#include "ldTestProblems.h"
#include "LightDiffusionCTRecipe.h"
#include "vtkLightDiffusion.h"

#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkImageResize.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkXMLImageDataReader.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <sys/stat.h>
#include <vector>

namespace
{
double Since(std::chrono::steady_clock::time_point t0)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double Median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

struct Options
{
  std::vector<std::string> Cases = { "hard:64", "hard:128", "ct:1" };
  std::string CT = "Data/lung-airway.vti";
  double Tolerance = 1e-4;
  int Repeats = 3;
  int ReferenceRepeats = 1;
  anchor::PfmgSettings Pfmg;
  std::string Export;
  bool Check = false;
  bool Sweep = false;
  bool HostCycles = false;
  std::vector<std::string> TwicePoints;
};

std::vector<std::string> Split(const char* text)
{
  std::vector<std::string> out;
  std::string item;
  for (const char* c = text;; ++c)
  {
    if (*c == ',' || *c == '\0')
    {
      out.push_back(item);
      item.clear();
      if (!*c)
        break;
    }
    else
      item += *c;
  }
  return out;
}

Options Parse(int argc, char* argv[])
{
  Options o;
  for (int a = 1; a < argc; ++a)
  {
    const std::string key = argv[a];
    const char* value = a + 1 < argc ? argv[a + 1] : "";
    if (key == "--check" || key == "--pfmg-sweep" || key == "--host-cycles")
    {
      (key == "--check" ? o.Check : key == "--host-cycles" ? o.HostCycles : o.Sweep) = true;
      continue;
    }
    ++a;
    if (key == "--cases")
      o.Cases = Split(value);
    else if (key == "--ct")
      o.CT = value;
    else if (key == "--tolerance")
      o.Tolerance = std::atof(value);
    else if (key == "--repeats")
      o.Repeats = std::max(1, std::atoi(value));
    else if (key == "--reference-repeats")
      o.ReferenceRepeats = std::max(1, std::atoi(value));
    else if (key == "--export")
      o.Export = value;
    else if (key == "--twice-points")
      o.TwicePoints = Split(value);
    else if (key == "--pfmg")
    {
      const std::vector<std::string> v = Split(value);
      int* fields[5] = { &o.Pfmg.RapType, &o.Pfmg.RelaxType, &o.Pfmg.PreRelax, &o.Pfmg.PostRelax,
        &o.Pfmg.SkipRelax };
      for (std::size_t i = 0; i < v.size() && i < 5; ++i)
        *fields[i] = std::atoi(v[i].c_str());
    }
    else
    {
      std::fprintf(stderr, "unknown option %s\n", key.c_str());
      std::exit(2);
    }
  }
  return o;
}

// ldSteadyBenchmark --preconditioners' medium, seeded at x = 0.2 N.
ld::Problem HardMedium(int size)
{
  ld::Problem p = ldbench::HardMedium(size);
  ldbench::Seed(p, size, 0.2);
  return p;
}

const double TracheaTop[3] = { -9.9, -174.9, -65.0 };

// The main job's recipe (Examples/main_job.py, ldSteadyBenchmark's Recipe) on the filter.
void Recipe(vtkLightDiffusion* light)
{
  light->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "CT");
  light->SetDiffusionMode(vtkLightDiffusion::DIFFUSION_GRADIENT);
  ldexample::ApplyCTRecipe(light);
  light->SetComputeIrradiance(false);
}

// The same recipe in the core's settings.
ld::Settings RecipeSettings()
{
  ld::Settings s;
  s.DiffusionMode = ld::Settings::DiffusionGradient;
  s.GradientContrast = 25.0;
  s.AbsorptionMode = ld::Settings::AbsorptionTransferFunction;
  const double tf[8] = { -1100, 1e-4, -600, 1e-4, -300, 0.3, 3000, 0.3 };
  for (int i = 0; i < 8; i += 2)
    s.AbsorptionTF.AddPoint(tf[i], tf[i + 1]);
  s.SourceRadius = 3.0;
  return s;
}

vtkSmartPointer<vtkImageData> ReadCT(const std::string& file, double scale)
{
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(file.c_str());
  vtkNew<vtkImageResize> resize;
  resize->SetInputConnection(reader->GetOutputPort());
  resize->SetResizeMethodToMagnificationFactors();
  resize->SetMagnificationFactors(scale, scale, scale);
  resize->Update();
  vtkSmartPointer<vtkImageData> image = resize->GetOutput();
  return image->GetNumberOfPoints() > 0 ? image : nullptr;
}

bool CTProblem(vtkImageData* image, ld::Problem& p, std::string& error)
{
  image->GetDimensions(p.Dims);
  image->GetSpacing(p.Spacing);
  // vtkImageResize names its output ImageScalars; the filter falls back to them as here.
  vtkDataArray* ct = image->GetPointData()->GetScalars();
  if (!ct)
  {
    error = "the image has no point scalars";
    return false;
  }
  std::vector<double> scalars(static_cast<std::size_t>(ct->GetNumberOfTuples()));
  for (vtkIdType i = 0; i < ct->GetNumberOfTuples(); ++i)
    scalars[i] = ct->GetComponent(i, 0);
  double ijk[3];
  image->TransformPhysicalPointToContinuousIndex(TracheaTop, ijk);
  const int* extent = image->GetExtent();
  const ld::SeedIndices seeds = { { ijk[0] - extent[0], ijk[1] - extent[2], ijk[2] - extent[4] } };
  const ld::Settings s = RecipeSettings();
  ld::PointField d, ka;
  ld::MediumBuilder::Choice choice;
  error = ld::MediumBuilder::Build(s, scalars.data(), seeds, d, ka, p, choice);
  ld::Box keep;
  std::copy(p.Dims, p.Dims + 3, keep.Hi);
  p.Sources = ld::Sources::Place(seeds, p.Dims, p.Spacing, s.SourceRadius, s.SourceStrength,
    p.VoxelVolume(), keep)
                .Voxels;
  error = error.empty() ? p.Validate() : error;
  return error.empty();
}

// The filter's Fluence for the CT (reference backend, steady state to `tolerance`).
bool FilterFluence(vtkImageData* image, double tolerance, std::vector<double>& out)
{
  vtkNew<vtkPolyData> seed;
  vtkNew<vtkPoints> points;
  points->InsertNextPoint(TracheaTop);
  seed->SetPoints(points);
  vtkNew<vtkLightDiffusion> light;
  light->SetInputData(0, image);
  light->SetInputData(1, seed);
  Recipe(light);
  light->SetBackend(vtkLightDiffusion::BACKEND_REFERENCE);
  light->SetSolver(vtkLightDiffusion::SOLVER_STEADY_STATE);
  light->SetConvergenceTolerance(tolerance);
  light->Update();
  vtkDataArray* f = light->GetOutput()->GetPointData()->GetArray("Fluence");
  if (!f)
    return false;
  out.resize(static_cast<std::size_t>(f->GetNumberOfTuples()));
  for (vtkIdType i = 0; i < f->GetNumberOfTuples(); ++i)
    out[i] = f->GetComponent(i, 0);
  return true;
}

struct Answer
{
  std::string Name;
  double Setup = 0.0, Solve = 0.0;
  int Iterations = 0;
  /// What the solver itself reports (ours: the true residual in its arithmetic).
  double Reported = 0.0;
  std::vector<double> X;
};

// A medium the hierarchy has not seen: the next solve of the real one builds it anew.
ld::Problem Perturbed(const ld::Problem& p)
{
  ld::Problem other = p;
  const double f = 1.0 + std::ldexp(1.0, -20);
  if (!other.KaField.empty())
    other.KaFieldScale *= f;
  else
    other.KaConstant = other.KaConstant > 0.0 ? other.KaConstant * f : 1e-6;
  return other;
}

bool Solve(ld::Solver& s, double tolerance, int maxIterations, ld::SteadyResult& r)
{
  ld::SteadyOptions o;
  o.Preconditioning = ld::Preconditioner::Multigrid;
  o.Tolerance = tolerance;
  o.MaxIterations = maxIterations;
  if (!s.SolveSteady(o, r))
  {
    std::fprintf(stderr, "%s: %s\n", s.GetBackendName(), s.GetError().c_str());
    return false;
  }
  return true;
}

bool TimeOurs(ld::Solver& s, const ld::Problem& p, double tolerance, int repeats, Answer& a)
{
  const ld::Problem other = Perturbed(p);
  const double dt = p.StabilityLimit();
  std::vector<double> setups, solves;
  ld::SteadyResult r;
  for (int rep = 0; rep < repeats; ++rep)
  {
    // The other medium, one iteration: kernels compiled, and a hierarchy the next one replaces.
    if (!s.SetProblem(other, dt) || !Solve(s, 0.5, 1, r))
      return false;
    auto t0 = std::chrono::steady_clock::now();
    if (!s.SetProblem(p, dt))
      return false;
    const double set = Since(t0);
    t0 = std::chrono::steady_clock::now();
    if (!Solve(s, tolerance, 1000, r))
      return false;
    const double first = Since(t0);
    t0 = std::chrono::steady_clock::now();
    if (!Solve(s, tolerance, 1000, r))
      return false;
    const double again = Since(t0);
    // Below the timer's noise (the C++ reference's hierarchy on a small grid) it reads 0.
    setups.push_back(std::max(0.0, set + first - again));
    solves.push_back(again);
  }
  a.Setup = Median(setups);
  a.Solve = Median(solves);
  a.Iterations = r.Iterations;
  a.Reported = r.RelativeResidual;
  a.X.resize(static_cast<std::size_t>(p.NumberOfPoints()));
  return s.GetFluence(a.X.data());
}

bool TimeHypre(const anchor::System& sys, double tolerance, const anchor::PfmgSettings& settings,
  int repeats, Answer& a)
{
  std::vector<double> setups, solves;
  for (int rep = 0; rep < repeats; ++rep)
  {
    anchor::HypreRun run = anchor::SolveWithHypre(sys, tolerance, settings);
    if (!run.Error.empty())
    {
      std::fprintf(stderr, "hypre: %s\n", run.Error.c_str());
      return false;
    }
    setups.push_back(run.SetupSeconds);
    solves.push_back(run.SolveSeconds);
    a.Iterations = run.Iterations;
    a.Reported = run.ReportedResidual;
    a.X = std::move(run.X);
  }
  a.Setup = Median(setups);
  a.Solve = Median(solves);
  return true;
}

struct Case
{
  std::string Name, Grid;
  ld::Problem Problem;
  vtkSmartPointer<vtkImageData> Image; // ct cases
};

bool MakeCase(const std::string& spec, const Options& o, Case& c)
{
  const std::size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const double value = colon == std::string::npos ? 0.0 : std::atof(spec.c_str() + colon + 1);
  c.Name = spec;
  std::string error;
  if (kind == "hard" && value >= 8)
    c.Problem = HardMedium(static_cast<int>(value));
  else if (kind == "ct" && value > 0.0)
  {
    c.Image = ReadCT(o.CT, value);
    if (!c.Image || !CTProblem(c.Image, c.Problem, error))
    {
      std::fprintf(stderr, "%s: cannot build the CT problem from %s: %s\n", spec.c_str(),
        o.CT.c_str(), error.c_str());
      return false;
    }
  }
  else
  {
    std::fprintf(stderr, "unknown case %s (hard:N or ct:SCALE)\n", spec.c_str());
    return false;
  }
  const int* d = c.Problem.Dims;
  char grid[64];
  std::snprintf(grid, sizeof grid, "%dx%dx%d", d[0], d[1], d[2]);
  c.Grid = grid;
  return true;
}

void Report(const Case& c, const anchor::System& sys, const Answer& a, const Answer& tight)
{
  std::printf("%-9s %-14s %-16s %8.3f %8.3f %5d %10.3g %10.3g %10.3g\n", c.Name.c_str(),
    c.Grid.c_str(), a.Name.c_str(), a.Setup, a.Solve, a.Iterations, a.Reported,
    anchor::RelativeResidual(sys, a.X), ldtest::RelativeL2(a.X, tight.X));
  std::fflush(stdout);
}

bool WriteJson(const std::string& dir, const Case& c, const Options& o,
  const std::vector<Answer>& answers)
{
  std::ofstream j(dir + "/system.json");
  j.precision(17);
  j << "{\n  \"case\": \"" << c.Name << "\",\n  \"grid\": \"" << c.Grid << "\",\n  \"dims\": ["
    << c.Problem.Dims[0] << ", " << c.Problem.Dims[1] << ", " << c.Problem.Dims[2]
    << "],\n  \"format\": \"float64 little endian, x fastest; A = diag + couplings to +x "
       "(xp), +y (yp), +z (zp) and their transposes\",\n  \"tolerance\": "
    << o.Tolerance << ",\n  \"pfmg\": \"" << o.Pfmg.Describe() << "\",\n  \"solvers\": [\n";
  for (std::size_t i = 0; i < answers.size(); ++i)
  {
    const Answer& a = answers[i];
    j << "    {\"name\": \"" << a.Name << "\", \"setup_s\": " << a.Setup << ", \"solve_s\": "
      << a.Solve << ", \"iterations\": " << a.Iterations << ", \"reported_residual\": "
      << a.Reported << ", \"x\": \"x" << i << ".f64\"}" << (i + 1 < answers.size() ? "," : "")
      << "\n";
    if (!anchor::WriteVector(a.X, dir + "/x" + std::to_string(i) + ".f64"))
      return false;
  }
  j << "  ]\n}\n";
  return static_cast<bool>(j);
}

// --check's assertions (see the file's comment); prints each, returns whether all held.
class Checks
{
public:
  bool Ok = true;
  void Expect(bool ok, const std::string& what, double value, double bound)
  {
    std::printf("  %s %-62s %10.3g <= %10.3g\n", ok ? "ok  " : "FAIL", what.c_str(), value, bound);
    this->Ok = this->Ok && ok;
  }
};

// ||r_ours - r_system|| / (||b|| + ||A x||): the two residuals of max(x, 0) agree (our step
// clamps at 0, as our solvers clamp their answers; hypre's may hold rounding noise below 0).
double OperatorMismatch(const ld::Problem& p, const anchor::System& sys,
  const std::vector<double>& answer, double& relative)
{
  std::vector<double> x(answer.size()), ours, ax;
  std::transform(answer.begin(), answer.end(), x.begin(), [](double v) { return std::max(v, 0.0); });
  std::string error;
  if (!anchor::OperatorResidual(p, x, ours, error))
  {
    std::fprintf(stderr, "operator residual: %s\n", error.c_str());
    relative = HUGE_VAL;
    return HUGE_VAL;
  }
  anchor::Multiply(sys, x, ax);
  double d = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i)
  {
    const double r = sys.Held[i] ? -x[i] : sys.B[i] - ax[i];
    ours[i] = sys.Held[i] ? -x[i] : ours[i];
    d += (ours[i] - r) * (ours[i] - r);
  }
  relative = anchor::Norm(ours) / anchor::Norm(sys.B);
  return std::sqrt(d) / (anchor::Norm(sys.B) + anchor::Norm(ax));
}

bool Check(const Case& c, const anchor::System& sys, const std::vector<Answer>& answers,
  const Answer& tight, double tolerance)
{
  Checks k;
  std::printf("checks, %s (%s):\n", c.Name.c_str(), c.Grid.c_str());
  std::vector<double> arbitrary(sys.Size());
  for (std::size_t i = 0; i < arbitrary.size(); ++i)
    arbitrary[i] = sys.Held[i] ? 0.0 : 0.5 + 0.5 * std::sin(0.37 * static_cast<double>(i));
  double rel = 0.0;
  const double any = OperatorMismatch(c.Problem, sys, arbitrary, rel);
  k.Expect(any <= 1e-12, "exported A = our operator (arbitrary x)", any, 1e-12);
  const double lambda = anchor::SmallestEigenvalueBound(sys);
  const double bnorm = anchor::Norm(sys.B);
  const double tightResidual = anchor::RelativeResidual(sys, tight.X);
  for (const Answer& a : answers)
  {
    const double mismatch = OperatorMismatch(c.Problem, sys, a.X, rel);
    k.Expect(mismatch <= 1e-12, "exported A = our operator (" + a.Name + "'s x)", mismatch, 1e-12);
    const bool hypre = a.Name.compare(0, 5, "hypre") == 0;
    const bool fp32 = a.Name.find("fp32") != std::string::npos;
    // Ours report the true residual in their own arithmetic: double agrees to rounding, fp32
    // to its rounding of A x (about 1e-7 of ||A x||, which is ||b|| here).
    const double slack = fp32 ? 0.1 * tolerance : 1e-3 * tolerance;
    if (!hypre)
      k.Expect(std::abs(rel - a.Reported) <= slack, "exported A gives " + a.Name + "'s residual",
        std::abs(rel - a.Reported), slack);
    k.Expect(rel <= tolerance * (fp32 ? 1.1 : 1.001),
      a.Name + "'s answer: our operator's residual", rel, tolerance * (fp32 ? 1.1 : 1.001));
    // ||x - x_tight|| <= (||r(x)|| + ||r(x_tight)||) / lambda_min, for x as it is.
    const double own = anchor::RelativeResidual(sys, a.X);
    const double bound = lambda > 0.0
      ? (own + tightResidual) * bnorm / lambda / anchor::Norm(tight.X) : HUGE_VAL;
    k.Expect(ldtest::RelativeL2(a.X, tight.X) <= bound,
      a.Name + " vs hypre 1e-12: within ||r|| / lambda_min",
      ldtest::RelativeL2(a.X, tight.X), bound);
  }
  // hypre's answer and ours, directly: within (||r_hypre|| + ||r_ours||) / lambda_min.
  const Answer& hypre = answers.back();
  for (std::size_t i = 0; i + 1 < answers.size() && lambda > 0.0; ++i)
  {
    std::vector<double> d(sys.Size());
    for (std::size_t j = 0; j < d.size(); ++j)
      d[j] = hypre.X[j] - answers[i].X[j];
    const double bound = (anchor::RelativeResidual(sys, hypre.X) +
                           anchor::RelativeResidual(sys, answers[i].X)) *
      bnorm / lambda;
    k.Expect(anchor::Norm(d) <= bound, "||x_hypre - x_" + answers[i].Name + "|| / bound",
      anchor::Norm(d) / bound, 1.0);
  }
  if (c.Image)
  {
    std::vector<double> filter;
    const bool ran = FilterFluence(c.Image, 1e-9, filter);
    // The Fluence array is float: rounding 6e-8 per value.
    const double d = ran ? ldtest::RelativeL2(filter, tight.X) : HUGE_VAL;
    k.Expect(d <= 1e-6, "the filter's Fluence = this system's solution", d, 1e-6);
  }
  return k.Ok;
}

void Sweep(const anchor::System& sys, const Case& c, double tolerance)
{
  for (int rap : { 0, 1 })
    for (int relax : { 1, 2 })
      for (int skip : { 0, 1 })
        for (int sweeps : { 1, 2 })
        {
          anchor::PfmgSettings s;
          s.RapType = rap;
          s.RelaxType = relax;
          s.SkipRelax = skip;
          s.PreRelax = s.PostRelax = sweeps;
          Answer a;
          a.Name = "pfmg";
          if (TimeHypre(sys, tolerance, s, 1, a))
            std::printf("%-9s %-52s setup %7.3f solve %7.3f iterations %4d residual %.3g\n",
              c.Name.c_str(), s.Describe().c_str(), a.Setup, a.Solve, a.Iterations,
              anchor::RelativeResidual(sys, a.X));
          std::fflush(stdout);
        }
}

// --host-cycles: ld::Multigrid's V-cycle (the backends' cycle, the baseline) and W-cycle as
// preconditioners of the same plain CG on the assembled system, on one core in double.
int HostCG(const anchor::System& sys, ld::Multigrid& mg, double tolerance, std::vector<double>& x)
{
  using Vector = std::vector<double>;
  return ldtest::PreconditionedCG(
    [&sys](const Vector& p, Vector& q) { anchor::Multiply(sys, p, q); },
    [&mg](const Vector& r, Vector& z) { mg.Precondition(r.data(), z.data()); }, sys.B,
    tolerance, 1000, x);
}

void HostCycles(const Case& c, const anchor::System& sys, const Answer& tight, const Options& o)
{
  struct Variant
  {
    int Cycle;
    std::int64_t TwicePoints;
    std::string Name;
  };
  std::vector<Variant> variants = { { 1, 0, "host CG V-cycle" }, { 2, 0, "host CG W-cycle" } };
  for (const std::string& n : o.TwicePoints)
    variants.push_back({ 2, std::atoll(n.c_str()), "host CG W>" + n });
  for (const Variant& v : variants)
  {
    Answer a;
    a.Name = v.Name;
    std::vector<double> setups, solves;
    for (int rep = 0; rep < o.ReferenceRepeats; ++rep)
    {
      ld::Multigrid mg;
      mg.SetCycleIndex(v.Cycle);
      mg.SetTwicePoints(v.TwicePoints);
      auto t0 = std::chrono::steady_clock::now();
      mg.Prepare(c.Problem);
      setups.push_back(Since(t0));
      t0 = std::chrono::steady_clock::now();
      a.Iterations = HostCG(sys, mg, o.Tolerance, a.X);
      solves.push_back(Since(t0));
      if (&v == &variants[0] && rep == 0)
      {
        // The level sizes, to read --twice-points against.
        std::printf("%-9s levels' points:", c.Name.c_str());
        for (int l = 0; l < mg.GetNumberOfLevels(); ++l)
          std::printf(" %lld", static_cast<long long>(mg.GetLevel(l).Size()));
        std::printf("\n");
      }
    }
    a.Setup = Median(setups);
    a.Solve = Median(solves);
    a.Reported = anchor::RelativeResidual(sys, a.X);
    Report(c, sys, a, tight);
  }
}

bool RunCase(const std::string& spec, const Options& o, ld::OpenCLSolver& cl)
{
  Case c;
  if (!MakeCase(spec, o, c))
    return false;
  const anchor::System sys = anchor::Assemble(c.Problem);
  if (o.Sweep)
  {
    Sweep(sys, c, o.Tolerance);
    return true;
  }
  Answer tight;
  tight.Name = "hypre 1e-12";
  std::vector<Answer> answers(3);
  answers[0].Name = "ours OpenCL fp32";
  answers[1].Name = "ours C++ double";
  answers[2].Name = "hypre PFMG-PCG";
  ld::ReferenceSolver reference;
  if (!TimeHypre(sys, 1e-12, o.Pfmg, 1, tight) ||
    !TimeOurs(cl, c.Problem, o.Tolerance, o.Repeats, answers[0]) ||
    !TimeOurs(reference, c.Problem, o.Tolerance, o.ReferenceRepeats, answers[1]) ||
    !TimeHypre(sys, o.Tolerance, o.Pfmg, o.Repeats, answers[2]))
    return false;
  for (const Answer& a : answers)
    Report(c, sys, a, tight);
  if (o.HostCycles)
    HostCycles(c, sys, tight, o);
  if (!o.Export.empty())
  {
    const std::string dir = o.Export + "/" + c.Name.substr(0, c.Name.find(':')) + "-" +
      c.Name.substr(c.Name.find(':') + 1);
    mkdir(o.Export.c_str(), 0755);
    mkdir(dir.c_str(), 0755);
    answers.push_back(tight);
    if (!anchor::WriteSystem(sys, dir) || !WriteJson(dir, c, o, answers))
    {
      std::fprintf(stderr, "cannot write %s\n", dir.c_str());
      return false;
    }
    answers.pop_back();
  }
  return !o.Check || Check(c, sys, answers, tight, o.Tolerance);
}
}

int main(int argc, char* argv[])
{
  anchor::Initialize(&argc, &argv);
  const Options o = Parse(argc, argv);
  ld::OpenCLSolver cl;
  if (!o.Sweep && !cl.Configure("", ld::OpenCLSolver::Precision::Single))
  {
    // ctest's SKIP_RETURN_CODE: no device is not a disagreement.
    std::printf("OpenCL unavailable: %s\n", cl.GetError().c_str());
    anchor::Finalize();
    return 125;
  }
  std::printf("tolerance %g on ||b - A x||_2 / ||b||_2; PFMG: %s; OpenCL device: %s; medians "
              "of %d repeats (C++ reference: %d)\n",
    o.Tolerance, o.Pfmg.Describe().c_str(), o.Sweep ? "-" : cl.GetDeviceName().c_str(),
    o.Repeats, o.ReferenceRepeats);
  std::printf("%-9s %-14s %-16s %8s %8s %5s %10s %10s %10s\n", "case", "grid", "solver",
    "setup s", "solve s", "iters", "reported", "true res", "error");
  bool ok = true;
  for (const std::string& spec : o.Cases)
    ok = RunCase(spec, o, cl) && ok;
  anchor::Finalize();
  std::printf("%s\n", ok ? "all done" : "FAILED");
  return ok ? 0 : 1;
}
