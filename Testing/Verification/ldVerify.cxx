// SPDX-License-Identifier: BSD-3-Clause
// Numerical verification of the FTCS solver against references that do not come from the code
// under test: exact discrete solutions, analytic solutions, conservation laws, and invariants
// at the extremes. Every case runs on every backend and precision available (C++ reference in
// double; OpenCL in single and double precision), and the cases marked in Cases also with
// OpenCL half storage, with tolerances derived from half's unit roundoff.
//
//   ldVerify [--case NAME] [--markdown FILE]
//
// Prints one row per (case, backend): the reference, the measured error, the tolerance, and
// PASS/FAIL; exits non-zero if any row fails. States are read back in double precision, so
// the double-precision backends are held to double-precision tolerances. --markdown writes the table (Testing/VERIFICATION.md).
#include "ldOpenCLSolver.h"
#include "ldReferenceSolver.h"
#include "ldTestProblems.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace
{
const double Pi = 3.14159265358979323846;

struct Backend
{
  std::string Name;
  bool Double;
  std::function<std::unique_ptr<ld::Solver>()> Make;
  /// OpenCL half storage (fp32 arithmetic): only the cases marked for it run, with tolerances
  /// derived from half's unit roundoff u = 2^-11 = 4.9e-4 (epsilon 2^-10 = 9.8e-4).
  bool Half = false;
};

const double HalfU = 1.0 / 2048.0;

// The tolerance for the backend's precision.
double Tol(const Backend& b, double dbl, double single, double half)
{
  return b.Double ? dbl : (b.Half ? half : single);
}

struct Row
{
  std::string Case, Backend, Reference, Measured, Tolerance;
  bool Pass;
};

std::vector<Row> Rows;

std::string Fmt(double v)
{
  char b[64];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

void Add(const std::string& c, const Backend& b, const std::string& reference, double error,
  double tolerance, const std::string& extra = std::string())
{
  const bool pass = std::isfinite(error) && error <= tolerance;
  Rows.push_back({ c, b.Name, reference, Fmt(error) + extra, "≤ " + Fmt(tolerance), pass });
  std::printf("%-4s %-26s %-22s error %-10s tol %-8s %s\n", pass ? "PASS" : "FAIL", c.c_str(),
    b.Name.c_str(), (Fmt(error) + extra).c_str(), Fmt(tolerance).c_str(), reference.c_str());
  std::fflush(stdout);
}

void AddCheck(const std::string& c, const Backend& b, const std::string& reference, bool ok,
  const std::string& measured)
{
  Rows.push_back({ c, b.Name, reference, measured, "holds", ok });
  std::printf("%-4s %-26s %-22s %s: %s\n", ok ? "PASS" : "FAIL", c.c_str(), b.Name.c_str(),
    reference.c_str(), measured.c_str());
  std::fflush(stdout);
}

std::int64_t Index(const ld::Problem& p, int i, int j, int k)
{
  return i + static_cast<std::int64_t>(p.Dims[0]) * (j + static_cast<std::int64_t>(p.Dims[1]) * k);
}

// Runs `iterations` steps (in chunks that call `each` with the fluence, if given).
std::vector<double> Run(const Backend& b, const ld::Problem& p, double dt, int iterations,
  bool* ok = nullptr, std::string* error = nullptr)
{
  std::unique_ptr<ld::Solver> s = b.Make();
  std::vector<double> phi(static_cast<std::size_t>(p.NumberOfPoints()));
  ld::RunOptions o;
  o.Iterations = iterations;
  o.CheckInterval = 1000;
  ld::RunResult r;
  const bool good = s->SetProblem(p, dt) && s->Advance(o, r) && s->GetFluence(phi.data());
  if (ok)
  {
    *ok = good;
  }
  if (error)
  {
    *error = s->GetError();
  }
  if (!good)
  {
    std::printf("  run failed: %s\n", s->GetError().c_str());
    std::fill(phi.begin(), phi.end(), std::numeric_limits<float>::quiet_NaN());
  }
  return phi;
}

ld::Problem Heterogeneous(ld::Boundary boundary, bool absorbing, ld::Emission emission);

// Steady state by conjugate gradients.
std::vector<double> RunSteady(const Backend& b, const ld::Problem& p, double tolerance,
  ld::SteadyResult* out = nullptr)
{
  std::unique_ptr<ld::Solver> s = b.Make();
  std::vector<double> phi(static_cast<std::size_t>(p.NumberOfPoints()));
  ld::SteadyOptions o;
  o.Tolerance = tolerance;
  o.MaxIterations = 20000;
  ld::SteadyResult r;
  const double limit = p.StabilityLimit();
  if (!(s->SetProblem(p, std::isfinite(limit) ? 0.9 * limit : 1.0) && s->SolveSteady(o, r) &&
        s->GetFluence(phi.data())))
  {
    std::printf("  steady solve failed: %s\n", s->GetError().c_str());
    std::fill(phi.begin(), phi.end(), std::numeric_limits<double>::quiet_NaN());
  }
  if (out)
  {
    *out = r;
  }
  return phi;
}

double RelL2(const std::vector<double>& a, const std::vector<double>& ref)
{
  double d = 0, n = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    d += (a[i] - ref[i]) * (a[i] - ref[i]);
    n += ref[i] * ref[i];
  }
  return std::sqrt(d / n);
}

// ---------------------------------------------------------------------------------------------
// The product of sines sin(pi k_a (i_a + 1) / (N_a + 1)) is an exact eigenvector of the
// discrete operator with vacuum boundaries (phi = 0 one spacing outside).
ld::Problem Eigenmode(int nx, int ny, int nz, const double h[3], double d, double ka,
  const int kmode[3], double& lambda)
{
  ld::Problem p;
  p.Dims[0] = nx;
  p.Dims[1] = ny;
  p.Dims[2] = nz;
  std::copy(h, h + 3, p.Spacing);
  p.DConstant = d;
  p.KaConstant = ka;
  p.InitialFluence.resize(static_cast<std::size_t>(p.NumberOfPoints()));
  lambda = 0.0;
  for (int a = 0; a < 3; ++a)
  {
    const double s = std::sin(Pi * kmode[a] / (2.0 * (p.Dims[a] + 1)));
    lambda += 4.0 * d / (h[a] * h[a]) * s * s;
  }
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
      {
        const double v = std::sin(Pi * kmode[0] * (i + 1) / (nx + 1)) *
          std::sin(Pi * kmode[1] * (j + 1) / (ny + 1)) * std::sin(Pi * kmode[2] * (k + 1) / (nz + 1));
        p.InitialFluence[Index(p, i, j, k)] = static_cast<float>(v);
      }
  return p;
}

void CaseEigenmodeDiscrete(const Backend& b)
{
  // Positive everywhere (k = 1 per axis) would be the fundamental; (1, 2, 1) has a sign change,
  // so use |sin| only for k = 1 axes: instead use the fundamental mode, which is >= 0.
  const double h[3] = { 1.0, 0.8, 1.2 };
  const int kmode[3] = { 1, 1, 1 };
  double lambda = 0.0;
  const double d = 0.7, ka = 0.01;
  const ld::Problem p = Eigenmode(24, 20, 16, h, d, ka, kmode, lambda);
  const double dt = 0.9 * p.StabilityLimit();
  // g^1000 = 4.6e-6 lies in half's subnormal range (below 6.1e-5, spacing 6e-8), where its
  // relative precision is gone (4 % here); half storage runs 300 steps (g^300 = 0.025).
  const int n = b.Half ? 300 : 1000;
  const double g = (1.0 - dt * lambda) / (1.0 + dt * ka);
  std::vector<double> expect(p.InitialFluence.size());
  for (std::size_t i = 0; i < expect.size(); ++i)
  {
    expect[i] = std::pow(g, n) * p.InitialFluence[i];
  }
  const std::vector<double> phi = Run(b, p, dt, n);
  // The initial state is stored in float32, so double precision is held to its rounding.
  // Half: each of the n + 1 roundings (the initial state, then every step) is at most u
  // relative; as independent errors they grow like sqrt(n + 1) u.
  Add("eigenmode, exact discrete", b,
    std::string("phi0 * g^") + (b.Half ? "300" : "1000") + ", g = (1 - dt lambda_h)/(1 + dt Ka)",
    RelL2(phi, expect), Tol(b, 1e-7, 3e-5, std::sqrt(n + 1.0) * HalfU));
}

void CaseEigenmodeContinuum(const Backend& b)
{
  // Equal physical size L = (N + 1) h; the continuum decay exp(-(D |k pi / L|^2 + Ka) tau).
  const double L = 17.0, d = 1.0, ka = 0.05, tau = 20.0;
  double errors[3];
  const int ns[3] = { 16, 33, 67 };
  for (int r = 0; r < 3; ++r)
  {
    const int n = ns[r];
    const double hh = L / (n + 1);
    const double h[3] = { hh, hh, hh };
    const int kmode[3] = { 1, 1, 1 };
    double lambda = 0.0;
    const ld::Problem p = Eigenmode(n, n, n, h, d, ka, kmode, lambda);
    const int steps = static_cast<int>(std::ceil(tau / (0.9 * p.StabilityLimit())));
    const double dt = tau / steps;
    const std::vector<double> phi = Run(b, p, dt, steps);
    double num = 0, den = 0;
    for (std::size_t i = 0; i < phi.size(); ++i)
    {
      num += phi[i] * static_cast<double>(p.InitialFluence[i]);
      den += static_cast<double>(p.InitialFluence[i]) * p.InitialFluence[i];
    }
    const double amplitude = num / den;
    const double exact = std::exp(-(3.0 * d * (Pi / L) * (Pi / L) + ka) * tau);
    errors[r] = std::abs(amplitude - exact) / exact;
  }
  const double order = std::log(errors[1] / errors[2]) / std::log((L / 34.0) / (L / 68.0));
  std::ostringstream extra;
  extra << " (h, h/2, h/4: " << Fmt(errors[0]) << ", " << Fmt(errors[1]) << ", " << Fmt(errors[2])
        << "; order " << Fmt(order) << ")";
  Add("eigenmode vs continuum", b, "exp(-(D 3 (pi/L)^2 + Ka) tau), finest grid", errors[2], 1e-3,
    extra.str());
  AddCheck("eigenmode vs continuum", b, "error shrinks with resolution, order 1.8..2.2",
    errors[0] > errors[1] && errors[1] > errors[2] && order > 1.8 && order < 2.2,
    "order " + Fmt(order));
}

// Steady point source in a homogeneous medium: phi = S/(4 pi D r) exp(-r sqrt(Ka/D)).
void PointSourceStudy(const Backend& b, bool steadySolver)
{
  // Diffusion length sqrt(D/Ka) = 2 coarse voxels; the box reaches 6 lengths past the samples.
  const double half = 12.0, d = 1.0, ka = 0.25, S = 1.0;
  const double hs[3] = { 1.0, 0.5, 0.25 };
  std::vector<double> rms(3), worst(3), dts(3);
  // Half storage stops converging where an update falls below half an ulp: a relative error
  // that decays by dt Ka per step freezes at about u / (2 dt Ka), 0.1 at h/4 (more than the
  // discretisation error there), so half runs h and h/2 and is held to that floor.
  const int grids = b.Half ? 2 : 3;
  // Sample points (physical offsets from the source) common to all three grids, r in [3, 6].
  std::vector<std::array<int, 3>> samples;
  for (int x = 0; x <= 6; ++x)
    for (int y = 0; y <= x; ++y)
      for (int z = 0; z <= y; ++z)
      {
        const double r = std::sqrt(double(x * x + y * y + z * z));
        if (r >= 3.0 && r <= 6.0)
        {
          samples.push_back({ x, y, z });
        }
      }
  for (int g = 0; g < grids; ++g)
  {
    const double h = hs[g];
    const int n = static_cast<int>(std::lround(2 * half / h)) + 1;
    const int c = n / 2;
    ld::Problem p;
    p.Dims[0] = p.Dims[1] = p.Dims[2] = n;
    p.Spacing[0] = p.Spacing[1] = p.Spacing[2] = h;
    p.DConstant = d;
    p.KaConstant = ka;
    p.Sources.push_back({ Index(p, c, c, c), S / (h * h * h) });
    const double dt = 0.9 * p.StabilityLimit();
    dts[g] = dt;
    const int steps = static_cast<int>(std::ceil(16.0 / ka / dt)); // 16 relaxation times
    const std::vector<double> phi =
      steadySolver ? RunSteady(b, p, b.Double ? 1e-10 : 1e-6) : Run(b, p, dt, steps);
    double sum = 0, mx = 0;
    for (const auto& s : samples)
    {
      const double r = std::sqrt(double(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]));
      const double exact = S / (4 * Pi * d * r) * std::exp(-r * std::sqrt(ka / d));
      const int step = static_cast<int>(std::lround(1.0 / h));
      const double v = phi[Index(p, c + s[0] * step, c + s[1] * step, c + s[2] * step)];
      const double e = std::abs(v - exact) / exact;
      sum += e * e;
      mx = std::max(mx, e);
    }
    rms[g] = std::sqrt(sum / samples.size());
    worst[g] = mx;
  }
  const std::string tag = steadySolver ? " (CG)" : " (FTCS)";
  if (b.Half)
  {
    const double floor0 = HalfU / (2 * dts[0] * ka), floor1 = HalfU / (2 * dts[1] * ka);
    Add("steady point source" + tag, b,
      "as above, h = L/2; tolerance 0.05 + u/(2 dt Ka)", rms[0], 0.05 + floor0,
      " (max " + Fmt(worst[0]) + ")");
    Add("point source refinement" + tag, b,
      "h/2: second order from h, plus u/(2 dt Ka)", rms[1], rms[0] / 4 + floor1,
      " (max " + Fmt(worst[1]) + "; floor " + Fmt(floor1) + ")");
    return;
  }
  const double p12 = std::log2(rms[0] / rms[1]), p23 = std::log2(rms[1] / rms[2]);
  Add("steady point source" + tag, b,
    "S exp(-r sqrt(Ka/D))/(4 pi D r), rms over 3 <= r/h <= 6, h = L/2", rms[0], 0.05,
    " (max " + Fmt(worst[0]) + "; at h/2: rms " + Fmt(rms[1]) + ", max " + Fmt(worst[1]) + ")");
  std::ostringstream m;
  m << "rms rel. error " << Fmt(rms[0]) << ", " << Fmt(rms[1]) << ", " << Fmt(rms[2])
    << "; order " << Fmt(p12) << ", " << Fmt(p23);
  AddCheck("point source refinement" + tag, b, "h, h/2, h/4: observed order 1.8..2.2",
    p23 > 1.8 && p23 < 2.2 && p12 > 1.5, m.str());
}

void CasePointSource(const Backend& b)
{
  PointSourceStudy(b, false);
}

void CasePointSourceCG(const Backend& b)
{
  PointSourceStudy(b, true);
}

// The steady solver and FTCS run to convergence solve the same discrete equation.
void CaseSteadyAgreement(const Backend& b)
{
  const ld::Problem p = Heterogeneous(ld::Boundary::Vacuum, true, ld::Emission::Continuous);
  ld::SteadyResult r;
  const std::vector<double> cg = RunSteady(b, p, b.Double ? 1e-12 : 1e-7, &r);
  const std::vector<double> ftcs = Run(b, p, 0.9 * p.StabilityLimit(), 6000);
  Add("steady CG = converged FTCS", b, "FTCS after 6000 steps (change < 1e-9)", RelL2(cg, ftcs),
    b.Double ? 1e-8 : 2e-5, " (" + std::to_string(r.Iterations) + " CG iterations)");
}

// Impulse: (4 pi D tau)^-3/2 exp(-r^2/(4 D tau) - Ka tau), and first order in time.
ld::Problem ImpulseProblem(const int dims[3], const double h[3], double d, double ka)
{
  ld::Problem p;
  std::copy(dims, dims + 3, p.Dims);
  std::copy(h, h + 3, p.Spacing);
  p.DConstant = d;
  p.KaConstant = ka;
  p.EmissionKind = ld::Emission::Impulse;
  p.Sources.push_back({ Index(p, dims[0] / 2, dims[1] / 2, dims[2] / 2), 1.0 / (h[0] * h[1] * h[2]) });
  return p;
}

double GaussianError(const ld::Problem& p, const std::vector<double>& phi, double d, double ka,
  double tau)
{
  std::vector<double> exact(phi.size());
  const int c[3] = { p.Dims[0] / 2, p.Dims[1] / 2, p.Dims[2] / 2 };
  for (int k = 0; k < p.Dims[2]; ++k)
    for (int j = 0; j < p.Dims[1]; ++j)
      for (int i = 0; i < p.Dims[0]; ++i)
      {
        const double x = (i - c[0]) * p.Spacing[0], y = (j - c[1]) * p.Spacing[1],
                     z = (k - c[2]) * p.Spacing[2];
        exact[Index(p, i, j, k)] = std::pow(4 * Pi * d * tau, -1.5) *
          std::exp(-(x * x + y * y + z * z) / (4 * d * tau) - ka * tau);
      }
  return RelL2(phi, exact);
}

void CaseImpulse(const Backend& b)
{
  const int dims[3] = { 71, 71, 71 };
  const double h[3] = { 1, 1, 1 };
  const double d = 1.0, ka = 0.02;
  const ld::Problem p = ImpulseProblem(dims, h, d, ka);
  const double limit = p.StabilityLimit();
  for (double tau : { 10.0, 20.0, 40.0 })
  {
    const int steps = static_cast<int>(std::ceil(tau / (0.9 * limit)));
    const std::vector<double> phi = Run(b, p, tau / steps, steps);
    Add("impulse, tau = " + Fmt(tau), b, "(4 pi D tau)^-3/2 exp(-r^2/(4 D tau) - Ka tau)",
      GaussianError(p, phi, d, ka, tau), 0.02);
  }
  // First order in time: differences between dt, dt/2, dt/4 halve.
  const int small[3] = { 41, 41, 41 };
  const ld::Problem q = ImpulseProblem(small, h, d, ka);
  const double tau = 10.0;
  const int n0 = static_cast<int>(std::ceil(tau / (0.8 * q.StabilityLimit())));
  std::vector<double> runs[3];
  for (int r = 0; r < 3; ++r)
  {
    const int n = n0 << r;
    runs[r] = Run(b, q, tau / n, n);
  }
  double e01 = 0, e12 = 0;
  for (std::size_t i = 0; i < runs[0].size(); ++i)
  {
    e01 += (runs[0][i] - runs[1][i]) * double(runs[0][i] - runs[1][i]);
    e12 += (runs[1][i] - runs[2][i]) * double(runs[1][i] - runs[2][i]);
  }
  const double order = std::log2(std::sqrt(e01 / e12));
  AddCheck("impulse, time refinement", b, "dt, dt/2, dt/4: order in time 0.9..1.1",
    order > 0.9 && order < 1.1, "order " + Fmt(order));
}

// A heterogeneous medium for the conservation cases.
ld::Problem Heterogeneous(ld::Boundary boundary, bool absorbing, ld::Emission emission)
{
  ld::Problem p;
  ldtest::SetGrid(p, 30, 26, 21, 0.9, 1.1, 1.4);
  p.BoundaryKind = boundary;
  p.EmissionKind = emission;
  const std::size_t n = static_cast<std::size_t>(p.NumberOfPoints());
  p.DField.resize(n);
  if (absorbing)
  {
    p.AbsorptionKind = ld::Absorption::Field;
    p.KaField.resize(n);
  }
  for (std::size_t q = 0; q < n; ++q)
  {
    p.DField[q] = static_cast<float>(0.5 + 0.45 * std::sin(0.37 * q) * std::cos(0.011 * q));
    if (absorbing)
    {
      p.KaField[q] = static_cast<float>(0.03 * (1.0 + std::sin(0.05 * q)));
    }
  }
  p.Sources.push_back({ Index(p, 15, 13, 10), 2.0 });
  p.Sources.push_back({ Index(p, 3, 20, 5), 1.0 });
  return p;
}

// The light the sources emit per unit time.
double TotalRate(const ld::Problem& p)
{
  double q = 0.0;
  for (const auto& v : p.Sources)
  {
    q += v.Rate;
  }
  return q;
}

// Steps one iteration at a time and compares the energy change with the law at every step.
template <typename Law>
double StepwiseBalance(const Backend& b, const ld::Problem& p, double dt, int steps, Law law)
{
  std::unique_ptr<ld::Solver> s = b.Make();
  const std::size_t n = static_cast<std::size_t>(p.NumberOfPoints());
  std::vector<double> before(n, 0.0f), after(n);
  if (p.EmissionKind == ld::Emission::Impulse)
  {
    for (const ld::SourceVoxel& v : p.Sources)
    {
      before[v.Index] = v.Rate;
    }
  }
  if (!s->SetProblem(p, dt))
  {
    return std::nan("");
  }
  ld::RunOptions o;
  o.Iterations = 1;
  ld::RunResult r;
  double worst = 0.0;
  for (int k = 0; k < steps; ++k)
  {
    if (!s->Advance(o, r) || !s->GetFluence(after.data()))
    {
      return std::nan("");
    }
    worst = std::max(worst, law(before, after));
    before.swap(after);
  }
  return worst;
}

void CaseConservation(const Backend& b)
{
  const ld::Problem p = Heterogeneous(ld::Boundary::Reflective, false, ld::Emission::Continuous);
  const double dt = 0.9 * p.StabilityLimit();
  const double dv = p.VoxelVolume();
  double injectedRate = 0.0;
  for (const auto& v : p.Sources)
  {
    injectedRate += v.Rate * dv;
  }
  int step = 0;
  const double e1 = StepwiseBalance(b, p, dt, 300, [&](const std::vector<double>&, const std::vector<double>& a) {
    ++step;
    double sum = 0;
    for (double v : a)
    {
      sum += v;
    }
    return std::abs(sum * dv - injectedRate * dt * step) / (injectedRate * dt * step);
  });
  // Half: the fluxes are still exactly antisymmetric (both sides read the same stored D), so
  // only the storage rounding (<= u per voxel and step, both signs) changes the sum; as
  // independent relative errors per step they grow like sqrt(steps + 1) u.
  Add("conservation, reflective", b, "sum(phi) dV = S tau at each of 300 steps", e1,
    Tol(b, 1e-12, 1e-6, std::sqrt(301.0) * HalfU));

  const ld::Problem q = Heterogeneous(ld::Boundary::Reflective, false, ld::Emission::Impulse);
  double e0 = 0.0;
  for (const auto& v : q.Sources)
  {
    e0 += v.Rate * dv;
  }
  const double e2 = StepwiseBalance(b, q, dt, 300, [&](const std::vector<double>&, const std::vector<double>& a) {
    double sum = 0;
    for (double v : a)
    {
      sum += v;
    }
    return std::abs(sum * dv - e0) / e0;
  });
  Add("conservation, impulse", b, "sum(phi) dV = injected energy at each of 300 steps", e2,
    Tol(b, 1e-12, 1e-6, std::sqrt(301.0) * HalfU));
}

void CaseAbsorptionBalance(const Backend& b)
{
  const ld::Problem p = Heterogeneous(ld::Boundary::Reflective, true, ld::Emission::Continuous);
  const double dt = 0.9 * p.StabilityLimit();
  const double q = TotalRate(p);
  const double e = StepwiseBalance(b, p, dt, 300, [&](const std::vector<double>& before, const std::vector<double>& after) {
    double change = 0, absorbed = 0;
    for (std::size_t i = 0; i < after.size(); ++i)
    {
      change += double(after[i]) - before[i];
      absorbed += p.KaField[i] * double(after[i]);
    }
    // Implicit absorption: the balance holds with phi at the new time level.
    return std::abs(change - dt * (q - absorbed)) / (dt * q);
  });
  Add("energy balance, Ka > 0", b,
    "sum phi' - sum phi = dt (sum q - sum Ka phi'), each of 300 steps", e,
    // Half: one step's storage rounding is at most u sum(phi') <= u 300 dt q, relative to dt q.
    Tol(b, 1e-10, 1e-5, 300 * HalfU));
}

void CaseOutflow(const Backend& b)
{
  const ld::Problem p = Heterogeneous(ld::Boundary::Vacuum, false, ld::Emission::Continuous);
  const double dt = 0.9 * p.StabilityLimit();
  const double q = TotalRate(p);
  double largestOutflow = 0.0;
  const double e = StepwiseBalance(b, p, dt, 300, [&](const std::vector<double>& before, const std::vector<double>& after) {
    // Flux through the boundary faces, from the state before the step: D_i phi_i / h^2 each.
    double outflow = 0;
    for (int k = 0; k < p.Dims[2]; ++k)
      for (int j = 0; j < p.Dims[1]; ++j)
        for (int i = 0; i < p.Dims[0]; ++i)
        {
          const int idx[3] = { i, j, k };
          const std::int64_t c = Index(p, i, j, k);
          for (int a = 0; a < 3; ++a)
          {
            const int faces = (idx[a] == 0) + (idx[a] == p.Dims[a] - 1);
            outflow += faces * p.DField[c] * double(before[c]) / (p.Spacing[a] * p.Spacing[a]);
          }
        }
    double change = 0;
    for (std::size_t i = 0; i < after.size(); ++i)
    {
      change += double(after[i]) - before[i];
    }
    largestOutflow = std::max(largestOutflow, dt * outflow);
    return std::abs((dt * q - change) - dt * outflow) / (dt * q);
  });
  Add("vacuum outflow", b, "missing energy = boundary outflow, each of 300 steps", e,
    b.Double ? 1e-10 : 1e-5, " (outflow up to " + Fmt(largestOutflow / (dt * q)) + " of input)");
}

// 1-D interface between D1 and D2 at a face: the piecewise-linear analytic solution.
void CaseInterface(const Backend& b)
{
  const int n = 21, src = 5, m = 10; // interface between points m and m + 1
  const double d1 = 1.0, d2 = 0.25, S = 1.0, h = 1.0;
  ld::Problem p;
  p.Dims[0] = n;
  p.DField.resize(n);
  for (int i = 0; i < n; ++i)
  {
    p.DField[i] = static_cast<float>(i <= m ? d1 : d2);
  }
  p.Sources.push_back({ src, S / h });
  // Analytic: phi = 0 at x = -1 and x = n; linear pieces with a flux jump S at the source and
  // continuous flux D phi' at x = m + 1/2. Left of the source the flux is F_L = D1 phi'; right
  // of it F_R = F_L - S, and phi(n) = 0 fixes F_L.
  const double xs = src, xi = m + 0.5, xe = n;
  // phi(xs) = F_L/D1 (xs + 1); phi(xe) = phi(xs) + F_R/D1 (xi - xs) + F_R/D2 (xe - xi) = 0.
  const double a = (xs + 1) / d1, c = (xi - xs) / d1 + (xe - xi) / d2;
  const double fl = S * c / (a + c), fr = fl - S;
  std::vector<double> exact(n);
  for (int i = 0; i < n; ++i)
  {
    const double x = i;
    if (x <= xs)
      exact[i] = fl / d1 * (x + 1);
    else if (x <= xi)
      exact[i] = fl / d1 * (xs + 1) + fr / d1 * (x - xs);
    else
      exact[i] = fl / d1 * (xs + 1) + fr / d1 * (xi - xs) + fr / d2 * (x - xi);
  }
  const double dt = 0.9 * p.StabilityLimit();
  const std::vector<double> phi = Run(b, p, dt, 12000);
  Add("planar interface (N x 1 x 1)", b, "piecewise-linear analytic, flux continuity", RelL2(phi, exact),
    b.Double ? 1e-10 : 1e-5);
}

void CaseWall(const Backend& b)
{
  ld::Problem p;
  p.Dims[0] = p.Dims[1] = p.Dims[2] = 24;
  p.DField.assign(static_cast<std::size_t>(p.NumberOfPoints()), 1.0f);
  for (int k = 0; k < 24; ++k)
    for (int j = 0; j < 24; ++j)
      p.DField[Index(p, 10, j, k)] = 0.0f;
  p.Sources.push_back({ Index(p, 5, 12, 12), 1.0 });
  const std::vector<double> phi = Run(b, p, 0.9 * p.StabilityLimit(), 3000);
  std::int64_t lit = 0;
  double nearSide = 0;
  for (int k = 0; k < 24; ++k)
    for (int j = 0; j < 24; ++j)
      for (int i = 0; i < 24; ++i)
      {
        const double v = phi[Index(p, i, j, k)];
        if (i >= 10 && v != 0.0)
          ++lit;
        if (i == 9)
          nearSide = std::max(nearSide, double(v));
      }
  AddCheck("wall with D = 0", b, "far side exactly 0.0 after 3000 steps", lit == 0 && nearSide > 0,
    std::to_string(lit) + " lit points beyond, " + Fmt(nearSide) + " on the wall's near side");
}

void CaseAnisotropic(const Backend& b)
{
  const int dims[3] = { 161, 81, 29 };
  const double h[3] = { 0.5, 1.0, 3.0 };
  const double d = 1.0, tau = 60.0;
  const ld::Problem p = ImpulseProblem(dims, h, d, 0.0);
  const int steps = static_cast<int>(std::ceil(tau / (0.9 * p.StabilityLimit())));
  const std::vector<double> phi = Run(b, p, tau / steps, steps);
  Add("anisotropic spacing 0.5x1x3", b, "Gaussian in physical coordinates, tau = 60",
    GaussianError(p, phi, d, 0.0, tau), 0.01);
}

// --- Stability at the extremes: invariants, not reference values ------------------------------
struct Invariants
{
  bool Finite = true, NonNegative = true;
  double Max = 0.0;
};

Invariants Inspect(const std::vector<double>& phi)
{
  Invariants r;
  for (double v : phi)
  {
    r.Finite = r.Finite && std::isfinite(v);
    r.NonNegative = r.NonNegative && v >= 0.0;
    r.Max = std::max(r.Max, double(v));
  }
  return r;
}

void CaseAtLimit(const Backend& b)
{
  // Impulse (no source afterwards) at exactly the limit, 1e5 steps, heterogeneous, reflective:
  // the maximum must never grow and nothing may go negative or non-finite.
  ld::Problem p = Heterogeneous(ld::Boundary::Reflective, false, ld::Emission::Impulse);
  p.Dims[0] = 12;
  p.Dims[1] = 10;
  p.Dims[2] = 9;
  const std::size_t n = static_cast<std::size_t>(p.NumberOfPoints());
  p.DField.resize(n);
  p.Sources = { { Index(p, 6, 5, 4), 1.0 } };
  const double dt = p.StabilityLimit();
  std::unique_ptr<ld::Solver> s = b.Make();
  std::vector<double> phi(n);
  bool ok = s->SetProblem(p, dt);
  double previous = 1.0;
  bool monotone = true;
  Invariants inv;
  ld::RunOptions o;
  o.Iterations = 10000;
  o.CheckInterval = 10000;
  ld::RunResult r;
  for (int chunk = 0; ok && chunk < 10; ++chunk)
  {
    ok = s->Advance(o, r) && s->GetFluence(phi.data());
    const Invariants now = Inspect(phi);
    inv.Finite = inv.Finite && now.Finite;
    inv.NonNegative = inv.NonNegative && now.NonNegative;
    monotone = monotone && now.Max <= previous * (1 + 1e-6);
    previous = now.Max;
  }
  AddCheck("dt exactly at the limit, 1e5 steps", b, "finite, >= 0, max never grows",
    ok && inv.Finite && inv.NonNegative && monotone, "final max " + Fmt(previous));
}

void CaseExtremeMedia(const Backend& b)
{
  struct Medium
  {
    const char* Name;
    std::function<void(ld::Problem&)> Set;
  };
  const Medium media[] = {
    { "D contrast 1e8 between neighbours",
      [](ld::Problem& p) {
        for (std::size_t i = 0; i < p.DField.size(); ++i)
          p.DField[i] = (i % 2) ? 1e4f : 1e-4f;
      } },
    { "D = 0 regions",
      [](ld::Problem& p) {
        for (std::size_t i = 0; i < p.DField.size(); ++i)
          p.DField[i] = (i % 5 == 0) ? 0.0f : 1.0f;
      } },
    { "D tiny everywhere (1e-20)", [](ld::Problem& p) { std::fill(p.DField.begin(), p.DField.end(), 1e-20f); } },
    { "D huge everywhere (1e20)", [](ld::Problem& p) { std::fill(p.DField.begin(), p.DField.end(), 1e20f); } },
    { "stiff absorption, Ka dt ~ 1e6",
      [](ld::Problem& p) {
        p.AbsorptionKind = ld::Absorption::Constant;
        p.KaConstant = 1e6 / (0.9 * p.StabilityLimit());
      } },
    { "albedo exactly 0",
      [](ld::Problem& p) {
        p.AbsorptionKind = ld::Absorption::FromAlbedo;
        p.Albedo = 0.0;
      } },
    { "albedo exactly 1",
      [](ld::Problem& p) {
        p.AbsorptionKind = ld::Absorption::FromAlbedo;
        p.Albedo = 1.0;
      } },
    { "spacing 1e-6", [](ld::Problem& p) { p.Spacing[0] = p.Spacing[1] = p.Spacing[2] = 1e-6; } },
    { "spacing 1e6", [](ld::Problem& p) { p.Spacing[0] = p.Spacing[1] = p.Spacing[2] = 1e6; } },
    { "anisotropy 1:1000", [](ld::Problem& p) { p.Spacing[2] = 1000.0; } },
  };
  for (const Medium& m : media)
  {
    ld::Problem p = Heterogeneous(ld::Boundary::Vacuum, false, ld::Emission::Continuous);
    ldtest::SetGrid(p, 14, 12, 10, 1.0, 1.0, 1.0);
    p.DField.assign(static_cast<std::size_t>(p.NumberOfPoints()), 1.0f);
    p.Sources = { { Index(p, 7, 6, 5), 1.0 } };
    m.Set(p);
    const double dt = 0.9 * p.StabilityLimit();
    bool ok = false;
    std::string err;
    const std::vector<double> phi = Run(b, p, std::isfinite(dt) ? dt : 1.0, 500, &ok, &err);
    const Invariants inv = Inspect(phi);
    // Under continuous emission the fluence is bounded by what was injected.
    const double bound = 500 * (std::isfinite(dt) ? dt : 1.0) * p.Sources[0].Rate * 1.000001;
    AddCheck(m.Name, b, "finite, >= 0, bounded by the injection",
      ok && inv.Finite && inv.NonNegative && inv.Max <= bound && inv.Max > 0,
      "max " + Fmt(inv.Max) + " (bound " + Fmt(bound) + ")" + (ok ? "" : " " + err));
  }
}

void CaseShapes(const Backend& b)
{
  const int shapes[][3] = { { 1, 1, 1 }, { 1, 17, 13 }, { 40, 1, 1 }, { 30, 25, 2 }, { 1, 1, 33 } };
  for (const auto& s : shapes)
  {
    for (ld::Boundary boundary : { ld::Boundary::Vacuum, ld::Boundary::Reflective })
    {
      ld::Problem p;
      std::copy(s, s + 3, p.Dims);
      p.BoundaryKind = boundary;
      p.Sources = { { Index(p, s[0] / 2, s[1] / 2, s[2] / 2), 1.0 } };
      const double limit = p.StabilityLimit();
      const double dt = std::isfinite(limit) ? 0.9 * limit : 0.5;
      bool ok = false;
      const std::vector<double> phi = Run(b, p, dt, 400, &ok);
      const Invariants inv = Inspect(phi);
      double sum = 0;
      for (double v : phi)
        sum += v;
      // Reflective and no absorption: all injected energy stays.
      const bool conserved = boundary == ld::Boundary::Vacuum ||
        std::abs(sum - 400 * dt) <= 400 * dt * (b.Double ? 1e-12 : 1e-5);
      std::ostringstream name;
      name << "shape " << s[0] << "x" << s[1] << "x" << s[2]
           << (boundary == ld::Boundary::Vacuum ? " vacuum" : " reflective");
      AddCheck(name.str(), b, "finite, >= 0; energy kept when reflective",
        ok && inv.Finite && inv.NonNegative && inv.Max > 0 && conserved, "sum " + Fmt(sum));
    }
  }
}

void CaseStrengths(const Backend& b)
{
  // Linearity across 60 decades: phi(S)/S is the same for every S, and nothing overflows.
  std::vector<double> unit;
  double worst = 0.0;
  bool finite = true;
  for (double S : { 1.0, 1e-30, 1e-10, 1e10, 1e30 })
  {
    ld::Problem p = Heterogeneous(ld::Boundary::Vacuum, true, ld::Emission::Continuous);
    for (auto& v : p.Sources)
      v.Rate *= S;
    const std::vector<double> phi = Run(b, p, 0.9 * p.StabilityLimit(), 200);
    if (unit.empty())
    {
      unit = phi;
      continue;
    }
    double d = 0, n = 0;
    for (std::size_t i = 0; i < phi.size(); ++i)
    {
      finite = finite && std::isfinite(phi[i]);
      const double x = phi[i] / S - unit[i];
      d += x * x;
      n += double(unit[i]) * unit[i];
    }
    worst = std::max(worst, std::sqrt(d / n));
  }
  Add("source strength 1e-30..1e30", b, "phi(S)/S = phi(1) (linearity), all finite",
    finite ? worst : std::nan(""), 1e-6);
}

void CaseDeterminism(const Backend& b)
{
  const ld::Problem p = Heterogeneous(ld::Boundary::Vacuum, true, ld::Emission::Continuous);
  const double dt = 0.9 * p.StabilityLimit();
  const std::vector<double> a = Run(b, p, dt, 300), c = Run(b, p, dt, 300);
  const bool same = std::memcmp(a.data(), c.data(), a.size() * sizeof(double)) == 0;
  AddCheck("determinism", b, "two runs bit-identical", same, same ? "identical" : "differ");
}

struct Case
{
  const char* Name;
  void (*Run)(const Backend&);
  /// Also run with OpenCL half storage (its tolerances are in the case).
  bool Half = false;
};
const Case Cases[] = { { "eigenmode", CaseEigenmodeDiscrete, true },
  { "eigenmode-continuum", CaseEigenmodeContinuum }, { "point-source", CasePointSource, true },
  { "point-source-cg", CasePointSourceCG }, { "steady-agreement", CaseSteadyAgreement },
  { "impulse", CaseImpulse }, { "conservation", CaseConservation, true },
  { "absorption-balance", CaseAbsorptionBalance, true }, { "outflow", CaseOutflow },
  { "interface", CaseInterface }, { "wall", CaseWall }, { "anisotropic", CaseAnisotropic },
  { "at-limit", CaseAtLimit, true }, { "extreme-media", CaseExtremeMedia }, { "shapes", CaseShapes },
  { "strengths", CaseStrengths }, { "determinism", CaseDeterminism, true } };
}

int main(int argc, char* argv[])
{
  std::string only, markdown;
  for (int a = 1; a + 1 < argc; a += 2)
  {
    if (!std::strcmp(argv[a], "--case"))
      only = argv[a + 1];
    else if (!std::strcmp(argv[a], "--markdown"))
      markdown = argv[a + 1];
  }
  std::vector<Backend> backends;
  backends.push_back({ "C++ reference (fp64)", true,
    []() { return std::unique_ptr<ld::Solver>(new ld::ReferenceSolver); } });
  std::string device;
  for (auto precision : { ld::OpenCLSolver::Precision::Single, ld::OpenCLSolver::Precision::Double })
  {
    ld::OpenCLSolver probe;
    if (!probe.Configure("", precision))
    {
      std::printf("note: OpenCL %s unavailable: %s\n",
        precision == ld::OpenCLSolver::Precision::Single ? "fp32" : "fp64", probe.GetError().c_str());
      continue;
    }
    device = probe.GetDeviceName();
    const bool dbl = precision == ld::OpenCLSolver::Precision::Double;
    backends.push_back({ dbl ? "OpenCL fp64" : "OpenCL fp32", dbl, [precision]() {
                          auto s = new ld::OpenCLSolver;
                          s->Configure("", precision);
                          return std::unique_ptr<ld::Solver>(s);
                        } });
    if (!dbl)
    {
      backends.push_back({ "OpenCL half storage", false, []() {
                            auto s = new ld::OpenCLSolver;
                            s->Configure("", ld::OpenCLSolver::Precision::Half);
                            return std::unique_ptr<ld::Solver>(s);
                          },
        true });
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  bool found = only.empty();
  for (const Case& c : Cases)
  {
    if (!only.empty() && only != c.Name)
      continue;
    found = true;
    for (const Backend& b : backends)
      if (!b.Half || c.Half)
        c.Run(b);
  }
  if (!found)
  {
    std::printf("unknown case %s\n", only.c_str());
    return 2;
  }
  const double seconds =
    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  int failed = 0;
  for (const Row& r : Rows)
    failed += r.Pass ? 0 : 1;
  std::printf("%zu rows, %d failed, %.1f s\n", Rows.size(), failed, seconds);
  if (!markdown.empty())
  {
    std::ofstream md(markdown);
    md << "# Verification\n\nGenerated by `build/bin/ldVerify --markdown Testing/VERIFICATION.md` "
          "(the same program runs in ctest, label `verification`). Backends: C++ reference in "
          "double; OpenCL on "
       << (device.empty() ? std::string("(none)") : device)
       << " in single and double precision, and in half storage for the cases marked so in "
          "ldVerify.cxx (tolerances from half's unit roundoff u = 2^-11). Every reference is "
          "independent of the solver: "
          "exact discrete solutions, analytic solutions, conservation laws, or invariants.\n\n"
       << "| case | backend | reference | measured | tolerance | result |\n"
          "|---|---|---|---|---|---|\n";
    for (const Row& r : Rows)
    {
      md << "| " << r.Case << " | " << r.Backend << " | " << r.Reference << " | " << r.Measured
         << " | " << r.Tolerance << " | " << (r.Pass ? "pass" : "**FAIL**") << " |\n";
    }
    md << "\n" << Rows.size() << " rows, " << failed << " failed; " << Fmt(seconds)
       << " s on the machine above.\n";
  }
  return failed ? 1 : 0;
}
