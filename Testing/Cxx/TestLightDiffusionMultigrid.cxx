// SPDX-License-Identifier: BSD-3-Clause
// The multigrid preconditioner of the steady state (ld::Multigrid) against independent
// references, on hard media: a direct dense solve of the same operator written out here (small
// grids), Jacobi-preconditioned CG in double to 1e-12 (larger ones), exact zeros where a D = 0
// wall shuts light out, symmetry and positivity of the V- and W-cycles (CG needs both), the hierarchy
// kept when only a seed moves, fewer iterations than Jacobi, and the OpenCL backend's fp32
// multigrid solve against the reference's.
#include "ldMultigrid.h"
#include "ldOpenCLMultigrid.h"
#include "ldOpenCLSolver.h"
#include "ldReferenceSolver.h"
#include "ldTestUtilities.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>
#include <sstream>

namespace
{
struct Medium
{
  const char* Name;
  int N[3];
  double H[3];
  ld::Boundary Boundary;
  double Contrast; // D of the slab relative to the rest
  double Ka;       // constant absorption (0: none)
  bool Wall;       // a D = 0 shell enclosing a box that no light reaches
  bool Stiff;      // a region of very strong absorption
};

std::int64_t At(const int n[3], int i, int j, int k)
{
  return i + static_cast<std::int64_t>(n[0]) * (j + static_cast<std::int64_t>(n[1]) * k);
}

// Whether (i, j, k) is inside the walled box (the wall itself excluded) of a medium with a wall.
bool Enclosed(const int n[3], int i, int j, int k)
{
  return i > n[0] / 2 + 1 && i < n[0] - 2 && j > 1 && j < n[1] / 2 && k > 1 && k < n[2] - 2;
}

bool WallAt(const int n[3], int i, int j, int k)
{
  const bool shell = i >= n[0] / 2 + 1 && i <= n[0] - 2 && j >= 1 && j <= n[1] / 2 && k >= 1 &&
    k <= n[2] - 2;
  return shell && !Enclosed(n, i, j, k);
}

ld::Problem MakeProblem(const Medium& m, int seedShift = 0)
{
  ld::Problem p;
  std::copy(m.N, m.N + 3, p.Dims);
  std::copy(m.H, m.H + 3, p.Spacing);
  p.BoundaryKind = m.Boundary;
  const int* n = p.Dims;
  p.DField.resize(static_cast<std::size_t>(p.NumberOfPoints()));
  p.AbsorptionKind = ld::Absorption::Field;
  p.KaField.assign(p.DField.size(), static_cast<float>(m.Ka));
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i)
      {
        const std::int64_t q = At(n, i, j, k);
        double d = 1.0 + 0.5 * std::sin(0.7 * i + 0.3 * j) * std::cos(0.4 * k);
        d *= (i >= n[0] / 4 && i < n[0] / 4 + 3) ? m.Contrast : 1.0; // the slab across x
        d = m.Wall && WallAt(n, i, j, k) ? 0.0 : d;
        p.DField[q] = static_cast<float>(d);
        if (m.Stiff && j >= n[1] - 3)
        {
          p.KaField[q] = 1e6f;
        }
      }
  p.Sources.push_back({ At(n, n[0] / 5 + seedShift, n[1] / 2, n[2] / 2), 1.0 });
  p.Sources.push_back({ At(n, n[0] - 3, n[1] - 5, n[2] / 3), 0.5 });
  return p;
}

// The steady operator of p written out densely (harmonic face D, D/h^2 per vacuum face, rows
// nothing reaches held at 0 via Ka = inf or no coupling), solved by Gaussian elimination with
// partial pivoting: the independent reference on small grids. Rows with a zero diagonal are
// the identity (their solution is 0).
std::vector<double> DirectSolve(const ld::Problem& p)
{
  const int* n = p.Dims;
  const std::int64_t m = p.NumberOfPoints();
  const std::int64_t stride[3] = { 1, n[0], static_cast<std::int64_t>(n[0]) * n[1] };
  std::vector<double> A(static_cast<std::size_t>(m * m), 0.0), b(static_cast<std::size_t>(m), 0.0);
  for (const ld::SourceVoxel& s : p.Sources)
    b[s.Index] += s.Rate;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i)
      {
        const int idx[3] = { i, j, k };
        const std::int64_t q = At(n, i, j, k);
        double d = p.Ka(q);
        for (int a = 0; a < 3; ++a)
        {
          const double c = 1.0 / (p.Spacing[a] * p.Spacing[a]);
          for (int side = -1; side <= 1; side += 2)
          {
            const int to = idx[a] + side;
            if (to < 0 || to >= n[a])
            {
              d += p.BoundaryKind == ld::Boundary::Vacuum ? c * p.D(q) : 0.0;
              continue;
            }
            const double da = p.D(q), db = p.D(q + side * stride[a]);
            const double f = da + db > 0.0 ? c * 2.0 * da * db / (da + db) : 0.0;
            d += f;
            A[q * m + q + side * stride[a]] = -f;
          }
        }
        A[q * m + q] = d;
      }
  std::vector<double> x(b);
  for (std::int64_t c = 0; c < m; ++c)
  {
    std::int64_t pivot = c;
    for (std::int64_t r = c + 1; r < m; ++r)
      pivot = std::fabs(A[r * m + c]) > std::fabs(A[pivot * m + c]) ? r : pivot;
    if (A[pivot * m + c] == 0.0)
    {
      A[c * m + c] = 1.0; // a point that nothing couples to: x = b = 0 there
      continue;
    }
    for (std::int64_t k = 0; k < m; ++k)
      std::swap(A[c * m + k], A[pivot * m + k]);
    std::swap(x[c], x[pivot]);
    for (std::int64_t r = c + 1; r < m; ++r)
    {
      const double f = A[r * m + c] / A[c * m + c];
      if (f == 0.0)
        continue;
      for (std::int64_t k = c; k < m; ++k)
        A[r * m + k] -= f * A[c * m + k];
      x[r] -= f * x[c];
    }
  }
  for (std::int64_t r = m - 1; r >= 0; --r)
  {
    double s = x[r];
    for (std::int64_t k = r + 1; k < m; ++k)
      s -= A[r * m + k] * x[k];
    x[r] = s / A[r * m + r];
  }
  return x;
}

bool Solve(ld::Solver& s, const ld::Problem& p, ld::Preconditioner kind, double tolerance,
  std::vector<double>& phi, ld::SteadyResult& r, int maxIterations = 5000)
{
  ld::SteadyOptions o;
  o.Preconditioning = kind;
  o.Tolerance = tolerance;
  o.MaxIterations = maxIterations;
  phi.assign(static_cast<std::size_t>(p.NumberOfPoints()), 0.0);
  return s.SetProblem(p, 0.9 * p.StabilityLimit()) && s.SolveSteady(o, r) &&
    s.GetFluence(phi.data());
}

std::size_t NonZeroEnclosed(const Medium& m, const std::vector<double>& phi)
{
  std::size_t count = 0;
  if (!m.Wall)
    return 0;
  for (int k = 0; k < m.N[2]; ++k)
    for (int j = 0; j < m.N[1]; ++j)
      for (int i = 0; i < m.N[0]; ++i)
        count += Enclosed(m.N, i, j, k) && phi[At(m.N, i, j, k)] != 0.0 ? 1 : 0;
  return count;
}

// The error a residual of 1e-12 allows grows with the conditioning, which the contrast sets.
double ErrorBound(const Medium& m)
{
  return m.Contrast > 1e6 || m.Contrast < 1e-6 ? 1e-5 : 1e-9;
}

// Converged, or (contrast 1e8) stopped at double's rounding floor of the residual, ~1e-7 there.
bool Settled(const Medium& m, const ld::SteadyResult& r)
{
  return r.Converged || (ErrorBound(m) > 1e-9 && !r.Warning.empty() && r.RelativeResidual < 1e-6);
}

const Medium Media[] = {
  { "slab 1e3 + D = 0 wall, vacuum", { 40, 36, 32 }, { 1, 1, 1 }, ld::Boundary::Vacuum, 1e3, 0.0,
    true, false },
  { "slab 1e-8, reflective, absorbing", { 36, 32, 30 }, { 1, 1, 1 }, ld::Boundary::Reflective,
    1e-8, 1e-3, false, false },
  { "CT voxels 0.63 x 0.63 x 5, wall, stiff absorber", { 48, 44, 12 }, { 0.63, 0.63, 5.0 },
    ld::Boundary::Vacuum, 1e3, 1e-4, true, true },
  { "slab 1e8, reflective, wall", { 33, 31, 29 }, { 1.0, 1.3, 0.8 }, ld::Boundary::Reflective,
    1e8, 1e-2, true, false },
};

void CheckAgainstDirect(int& failures)
{
  // Small grids (two levels and more: CoarsestPoints is 64) against the dense solve.
  for (const Medium& big : Media)
  {
    Medium m = big;
    m.N[0] = 14;
    m.N[1] = 12;
    m.N[2] = std::min(big.N[2], 10);
    const ld::Problem p = MakeProblem(m);
    const std::vector<double> direct = DirectSolve(p);
    ld::ReferenceSolver s;
    std::vector<double> phi;
    ld::SteadyResult r;
    const bool ran = Solve(s, p, ld::Preconditioner::Multigrid, 1e-12, phi, r);
    const double error = ldtest::RelativeL2(phi, direct);
    std::ostringstream msg;
    msg << m.Name << ", 14 x 12 x " << m.N[2] << ": multigrid-CG vs direct solve, error " << error
        << " after " << r.Iterations << " iterations (residual " << r.RelativeResidual << ")";
    ldtest::Check(ran && Settled(m, r) && error < ErrorBound(m), msg.str(), failures);
    ldtest::Check(NonZeroEnclosed(m, phi) == 0, std::string(m.Name) + ": walled-off box exactly 0",
      failures);
  }
}

void CheckAgainstJacobi(int& failures)
{
  for (const Medium& m : Media)
  {
    const ld::Problem p = MakeProblem(m);
    ld::ReferenceSolver s;
    std::vector<double> jacobi, mg;
    ld::SteadyResult rj, rm;
    const bool ran = Solve(s, p, ld::Preconditioner::Jacobi, 1e-12, jacobi, rj) &&
      Solve(s, p, ld::Preconditioner::Multigrid, 1e-12, mg, rm);
    const double error = ldtest::RelativeL2(mg, jacobi);
    std::ostringstream msg;
    msg << m.Name << ": multigrid " << rm.Iterations << " vs Jacobi " << rj.Iterations
        << " iterations to 1e-12, difference " << error << " (residuals " << rm.RelativeResidual
        << ", " << rj.RelativeResidual << ")";
    std::printf("%s\n", msg.str().c_str());
    ldtest::Check(
      ran && Settled(m, rm) && Settled(m, rj) && error < ErrorBound(m), msg.str(), failures);
    ldtest::Check(rm.Iterations * 3 < rj.Iterations, msg.str() + ": multigrid needs 3x fewer",
      failures);
    ldtest::Check(NonZeroEnclosed(m, mg) == 0, std::string(m.Name) + ": walled-off box exactly 0",
      failures);
  }
}

// The V-cycle and the W-cycle (the default): each must be a symmetric positive definite
// preconditioner that gives the direct solve's answer.
struct Variant
{
  int Cycle;
  std::int64_t TwicePoints;
  const char* Name;
};
// The hybrid visits the test media's two largest coarse levels twice and the rest once.
const Variant Variants[] = { { 1, 0, "V-cycle" }, { 2, 0, "W-cycle" },
  { 2, 500, "W-cycle above 500 points, V below" } };

// CG on the finest level's operator of mg, preconditioned by mg's cycle, from x = 0 to
// ||b - A x|| <= tolerance ||b||: the same CG for both cycles.
int HostCG(ld::Multigrid& mg, const std::vector<double>& b, double tolerance,
  std::vector<double>& x)
{
  const ld::MultigridLevel& L = mg.GetLevel(0);
  using Vector = std::vector<double>;
  return ldtest::PreconditionedCG(
    [&L](const Vector& p, Vector& q) { L.Apply(p.data(), q.data()); },
    [&mg](const Vector& r, Vector& z) { mg.Precondition(r.data(), z.data()); }, b, tolerance,
    500, x);
}

std::vector<double> Rates(const ld::Problem& p)
{
  std::vector<double> b(static_cast<std::size_t>(p.NumberOfPoints()), 0.0);
  for (const ld::SourceVoxel& s : p.Sources)
    b[s.Index] += s.Rate;
  return b;
}

void CheckVariants(int& failures)
{
  for (const Medium& big : Media)
    for (const Variant& v : Variants)
    {
      Medium m = big;
      m.N[0] = 14;
      m.N[1] = 12;
      m.N[2] = std::min(big.N[2], 10);
      const ld::Problem small = MakeProblem(m);
      const std::vector<double> direct = DirectSolve(small);
      ld::Multigrid mg;
      mg.SetCycleIndex(v.Cycle);
      mg.SetTwicePoints(v.TwicePoints);
      mg.Prepare(small);
      std::vector<double> phi;
      const int iterations = HostCG(mg, Rates(small), 1e-12, phi);
      const double error = ldtest::RelativeL2(phi, direct);
      // The full-size medium: iterations to 1e-6, against the default cycle's.
      const ld::Problem p = MakeProblem(big);
      ld::Multigrid full, plain;
      full.SetCycleIndex(v.Cycle);
      full.SetTwicePoints(v.TwicePoints);
      plain.SetCycleIndex(1);
      full.Prepare(p);
      plain.Prepare(p);
      std::vector<double> x, y;
      const int its = HostCG(full, Rates(p), 1e-6, x), base = HostCG(plain, Rates(p), 1e-6, y);
      std::ostringstream msg;
      msg << m.Name << ", " << v.Name << ": vs direct solve " << error << " after " << iterations
          << " iterations; full size " << its << " iterations to 1e-6 (V-cycle: " << base
          << "), difference " << ldtest::RelativeL2(x, y);
      std::printf("%s\n", msg.str().c_str());
      // Contrast 1e8 stops at double's rounding floor: its residual cannot reach 1e-12.
      const bool floor = ErrorBound(m) > 1e-9;
      // Visiting coarse levels twice solves them better: never more iterations than the V-cycle.
      ldtest::Check((iterations > 0 || floor) && error < ErrorBound(m) && its > 0 &&
          its <= base && ldtest::RelativeL2(x, y) < 1e-4,
        msg.str(), failures);
      ldtest::Check(NonZeroEnclosed(m, phi) == 0 && NonZeroEnclosed(big, x) == 0,
        msg.str() + ": walled-off box exactly 0", failures);
    }
}

void CheckSymmetry(int& failures)
{
  // <u, M v> = <v, M u> and <u, M u> > 0 for random u, v: CG's requirements of M (an odd and
  // an even number of smoothing steps take different paths through the work vectors).
  for (const Medium& m : Media)
    for (int sweeps : { 1, 2, 3 })
      for (const Variant& variant : Variants)
  {
    ld::Multigrid mg;
    mg.SetSweeps(sweeps);
    mg.SetCycleIndex(variant.Cycle);
    mg.SetTwicePoints(variant.TwicePoints);
    mg.Prepare(ld::Multigrid::FineLevel(MakeProblem(m)));
    const std::size_t n = static_cast<std::size_t>(m.N[0]) * m.N[1] * m.N[2];
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u01(-1.0, 1.0);
    std::vector<double> u(n), v(n), mu(n), mv(n);
    const ld::MultigridLevel& fine = mg.GetLevel(0);
    for (std::size_t i = 0; i < n; ++i)
    {
      // Only the points multigrid solves for: the rest are held at 0 (M is 0 there).
      u[i] = fine.Diag[i] > 0.0 ? u01(rng) : 0.0;
      v[i] = fine.Diag[i] > 0.0 ? u01(rng) : 0.0;
    }
    mg.Precondition(u.data(), mu.data());
    mg.Precondition(v.data(), mv.data());
    double umv = 0.0, vmu = 0.0, umu = 0.0, scale = 0.0;
    for (std::size_t i = 0; i < n; ++i)
    {
      umv += u[i] * mv[i];
      vmu += v[i] * mu[i];
      umu += u[i] * mu[i];
      scale += std::fabs(u[i] * mv[i]);
    }
    std::ostringstream msg;
    msg << m.Name << ", " << variant.Name << ", " << sweeps << " smoothing steps: " << mg.GetNumberOfLevels() << " levels, <u,Mv> = " << umv
        << ", <v,Mu> = " << vmu << ", <u,Mu> = " << umu << ", asymmetry " << std::fabs(umv - vmu) / scale;
    ldtest::Check(mg.GetNumberOfLevels() >= 3, msg.str() + " (at least 3 levels)", failures);
    // A second visit's residual b - A x cancels on the coarse levels, its rounding growing
    // with the contrast (1e-11 of the scale at 1e8; the V-cycle stays at 1e-16).
    const double contrast = std::max(m.Contrast, 1.0 / m.Contrast);
    ldtest::Check(std::fabs(umv - vmu) <= (1e-11 + 1e-18 * contrast) * scale && umu > 0.0,
      msg.str(), failures);
  }
}

// Whether mg's finest level is the one built from scratch for p (W and diag, bit for bit).
bool FinestIs(const ld::Multigrid& mg, const ld::Problem& p)
{
  const ld::MultigridLevel fresh = ld::Multigrid::FineLevel(p);
  const ld::MultigridLevel& kept = mg.GetLevel(0);
  return kept.Diag == fresh.Diag && kept.W[0] == fresh.W[0] && kept.W[1] == fresh.W[1] &&
    kept.W[2] == fresh.W[2];
}

void CheckReuse(int& failures)
{
  const Medium& m = Media[0];
  ld::Multigrid mg;
  const bool built = mg.Prepare(ld::Multigrid::FineLevel(MakeProblem(m)));
  const bool movedSeed = mg.Prepare(ld::Multigrid::FineLevel(MakeProblem(m, 3)));
  ld::Problem changed = MakeProblem(m, 3);
  changed.DField[At(m.N, 2, 2, 2)] *= 2.0f;
  const bool changedMedium = mg.Prepare(ld::Multigrid::FineLevel(changed));
  ldtest::Check(built && !movedSeed && changedMedium,
    "hierarchy built once, kept when a seed moves, rebuilt when D changes", failures);

  // From the problem: the finest level is not even built while the medium and the regions the
  // sources light stay; what it keeps must be what a fresh build gives.
  ld::Multigrid cached;
  const ld::Problem first = MakeProblem(m), moved = MakeProblem(m, 3);
  ld::Problem inside = moved, absorbing = moved;
  // A third source inside the walled box lights a region that was held at 0.
  inside.Sources.push_back({ At(m.N, m.N[0] - 5, m.N[1] / 2 - 2, m.N[2] / 2), 1.0 });
  std::sort(inside.Sources.begin(), inside.Sources.end(),
    [](const ld::SourceVoxel& a, const ld::SourceVoxel& b) { return a.Index < b.Index; });
  absorbing.KaField[At(m.N, 5, 5, 5)] += 1.0f;
  const bool b0 = cached.Prepare(first);
  const bool b1 = cached.Prepare(moved);
  const bool keptOk = FinestIs(cached, moved);
  const bool b2 = cached.Prepare(inside);
  const bool insideOk = FinestIs(cached, inside);
  const bool b3 = cached.Prepare(moved);
  const bool b4 = cached.Prepare(absorbing);
  const bool absorbingOk = FinestIs(cached, absorbing);
  std::ostringstream msg;
  msg << "Prepare(problem): built " << b0 << ", seed moved " << b1 << " (finest as fresh "
      << keptOk << "), source in the walled box " << b2 << " (" << insideOk << "), back " << b3
      << ", Ka changed " << b4 << " (" << absorbingOk << ")";
  ldtest::Check(b0 && !b1 && keptOk && b2 && insideOk && b3 && b4 && absorbingOk, msg.str(),
    failures);
}

// The smoother's steps, alone: from x = 0, Sweeps steps of x += omega_k diag^-1 (b - A x) are
// p(diag^-1 A) diag^-1 b for the Chebyshev polynomial; on an eigenvector-free check, its error
// on A x = b must shrink for every Sweeps (a smoother that diverges would not).
void CheckSmoother(int& failures)
{
  const ld::Problem p = MakeProblem(Media[2]);
  for (int sweeps : { 1, 2, 3, 4 })
  {
    ld::Multigrid mg;
    mg.SetSweeps(sweeps);
    mg.Prepare(p);
    const ld::MultigridLevel& L = mg.GetLevel(0);
    const std::size_t n = static_cast<std::size_t>(L.Size());
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u01(-1.0, 1.0);
    // error e: rough, on the points solved for; A-norm before and after the steps.
    std::vector<double> e(n), ae(n), next(n), an(n);
    for (std::size_t i = 0; i < n; ++i)
      e[i] = L.Diag[i] > 0.0 ? u01(rng) : 0.0;
    double before = 0.0, after = 0.0;
    L.Apply(e.data(), ae.data());
    for (std::size_t i = 0; i < n; ++i)
      before += e[i] * ae[i];
    // The error propagates as x does for b = 0.
    const std::vector<double> zero(n, 0.0);
    for (double omega : mg.GetWeights())
    {
      L.Smooth(zero.data(), e.data(), next.data(), omega);
      e.swap(next);
    }
    L.Apply(e.data(), an.data());
    for (std::size_t i = 0; i < n; ++i)
      after += e[i] * an[i];
    std::ostringstream msg;
    msg << "Chebyshev smoother, " << sweeps << " steps: rough error's A-norm^2 " << before
        << " -> " << after;
    std::printf("%s\n", msg.str().c_str());
    ldtest::Check(mg.GetWeights().size() == static_cast<std::size_t>(sweeps) && after < 0.5 * before,
      msg.str(), failures);
  }
}

// hostPoints: LD_MULTIGRID_HOST_POINTS for the device cycle (empty: the device's default).
void CheckOpenCL(bool fp64, const std::string& hostPoints, int& failures)
{
  if (hostPoints.empty())
  {
    unsetenv(ld::OpenCLMultigrid::HostPointsVariable);
  }
  else
  {
    setenv(ld::OpenCLMultigrid::HostPointsVariable, hostPoints.c_str(), 1);
  }
  const std::string split = hostPoints.empty() ? "default" : hostPoints;
  ld::OpenCLSolver cl;
  if (!cl.Configure("", fp64 ? ld::OpenCLSolver::Precision::Double : ld::OpenCLSolver::Precision::Single))
  {
    std::printf("No OpenCL device (%s): OpenCL multigrid not checked\n", cl.GetError().c_str());
    return;
  }
  std::vector<Medium> media(std::begin(Media), std::end(Media));
  if (fp64)
  {
    // A deeper hierarchy (six levels): where a cycle that is not positive definite (a W-cycle
    // only on the 34560-point level, SetTwicePoints(16384)) stalls CG for hundreds of
    // iterations, the W-cycle takes a dozen.
    Medium big = Media[0];
    big.Name = "slab 1e3 + D = 0 wall, vacuum, 72 x 64 x 60";
    big.N[0] = 72;
    big.N[1] = 64;
    big.N[2] = 60;
    media.push_back(big);
  }
  for (const Medium& m : media)
  {
    // fp32's rounding floor of the residual is above 1e-5 past a contrast of ~1e5, whatever the
    // preconditioner (Jacobi's too): those media are checked in fp64.
    if (!fp64 && (m.Contrast > 1e5 || m.Contrast < 1e-5))
    {
      continue;
    }
    const ld::Problem p = MakeProblem(m);
    ld::ReferenceSolver ref;
    std::vector<double> expected, phi;
    ld::SteadyResult rr, rc;
    const bool ran = Solve(ref, p, ld::Preconditioner::Multigrid, 1e-12, expected, rr) &&
      Solve(cl, p, ld::Preconditioner::Multigrid, fp64 ? 1e-10 : 1e-5, phi, rc);
    const double error = ldtest::RelativeL2(phi, expected);
    std::ostringstream msg;
    msg << m.Name << ": OpenCL " << (fp64 ? "fp64" : "fp32") << " multigrid (host levels <= "
        << split << " points), " << rc.Iterations << " iterations, residual "
        << rc.RelativeResidual << ", error " << error << " (" << cl.GetError() << ")";
    std::printf("%s\n", msg.str().c_str());
    // fp32's rounding floor on these contrasts is near 1e-5: a 1e-4 error bound.
    const double bound = fp64 ? 1e2 * ErrorBound(m) : 1e-4;
    ldtest::Check(ran && (rc.Converged || !rc.Warning.empty()) && error < bound, msg.str(),
      failures);
    ldtest::Check(NonZeroEnclosed(m, phi) == 0, msg.str() + ": walled-off box exactly 0", failures);
    if (fp64)
    {
      // The device's cycle (its fused passes, q = A p from the finest stencil) is the
      // reference's preconditioner: in fp64 CG takes the same iterations to the same tolerance
      // (one more or less where the last residual lands at the tolerance).
      std::vector<double> same;
      ld::SteadyResult rs;
      const bool again = Solve(ref, p, ld::Preconditioner::Multigrid, 1e-10, same, rs);
      std::ostringstream it;
      it << m.Name << ": OpenCL fp64 (host levels <= " << split << ") " << rc.Iterations
         << " iterations, reference " << rs.Iterations;
      ldtest::Check(again && std::abs(rc.Iterations - rs.Iterations) <= 1, it.str(), failures);
      // Closer: the iterate after two iterations, far from converged (where a different
      // preconditioner, e.g. a coarse level visited once instead of twice, lands elsewhere),
      // is the reference's to rounding (which grows with the contrast: 1e-7 at 1e8).
      std::vector<double> early, earlyRef;
      ld::SteadyResult re, rf;
      const bool two = Solve(cl, p, ld::Preconditioner::Multigrid, 1e-30, early, re, 2) &&
        Solve(ref, p, ld::Preconditioner::Multigrid, 1e-30, earlyRef, rf, 2);
      const double gap = ldtest::RelativeL2(early, earlyRef);
      std::ostringstream e;
      e << m.Name << ": OpenCL fp64 (host levels <= " << split
        << ") iterate after 2 iterations vs the reference's: " << gap << " (residual "
        << re.RelativeResidual << ")";
      ldtest::Check(two && gap < 1e-10 + 1e-14 * std::max(m.Contrast, 1.0), e.str(), failures);
      // The deep hierarchy's W-cycle: a dozen iterations; a cycle that is not positive
      // definite takes hundreds.
      if (&m == &media.back())
      {
        ldtest::Check(rc.Iterations <= 50, it.str() + " (at most 50)", failures);
      }
    }
  }
}
}

int TestLightDiffusionMultigrid(int, char*[])
{
  int failures = 0;
  CheckAgainstDirect(failures);
  CheckAgainstJacobi(failures);
  CheckSymmetry(failures);
  CheckVariants(failures);
  CheckReuse(failures);
  CheckSmoother(failures);
  // The device cycle with every level on the device, with its default split, with the levels of
  // at most 2500 points on the host (ld::Multigrid::Visit) and with every coarse level there:
  // the same preconditioner each time.
  for (const char* hostPoints : { "0", "", "2500", "100000000" })
  {
    CheckOpenCL(false, hostPoints, failures);
    CheckOpenCL(true, hostPoints, failures);
  }
  unsetenv(ld::OpenCLMultigrid::HostPointsVariable);
  return failures ? 1 : 0;
}
