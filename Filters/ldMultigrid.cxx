// SPDX-License-Identifier: BSD-3-Clause
#include "ldMultigrid.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

namespace ld
{

namespace
{
std::int64_t Index(const int n[3], int i, int j, int k)
{
  return i + static_cast<std::int64_t>(n[0]) * (j + static_cast<std::int64_t>(n[1]) * k);
}

/// The sum over the neighbours of W_f x_nb at point q = (i, j, k).
double Neighbours(const MultigridLevel& L, const double* x, int i, int j, int k, std::int64_t q)
{
  const int* n = L.Dims;
  const std::int64_t sy = n[0], sz = static_cast<std::int64_t>(n[0]) * n[1];
  double s = 0.0;
  if (i > 0)
    s += L.W[0][q - 1] * x[q - 1];
  if (i < n[0] - 1)
    s += L.W[0][q] * x[q + 1];
  if (j > 0)
    s += L.W[1][q - sy] * x[q - sy];
  if (j < n[1] - 1)
    s += L.W[1][q] * x[q + sy];
  if (k > 0)
    s += L.W[2][q - sz] * x[q - sz];
  if (k < n[2] - 1)
    s += L.W[2][q] * x[q + sz];
  return s;
}

/// Calls f(i, j, k, q) for every point of an n grid, x fastest.
template <typename F>
void ForEach(const int n[3], F f)
{
  std::int64_t q = 0;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i, ++q)
        f(i, j, k, q);
}
}

void MultigridLevel::FormDiagonal()
{
  const int* n = this->Dims;
  const std::int64_t stride[3] = { 1, n[0], static_cast<std::int64_t>(n[0]) * n[1] };
  this->Diag.assign(static_cast<std::size_t>(this->Size()), 0.0);
  ForEach(n, [&](int i, int j, int k, std::int64_t q) {
    const int idx[3] = { i, j, k };
    double d = this->Ka[q];
    for (int a = 0; a < 3; ++a)
    {
      d += this->W[a][q] + this->Open[a][q] + (idx[a] > 0 ? this->W[a][q - stride[a]] : 0.0);
    }
    this->Diag[q] = d;
  });
}

void MultigridLevel::Apply(const double* x, double* y) const
{
  ForEach(this->Dims, [&](int i, int j, int k, std::int64_t q) {
    y[q] = this->Diag[q] > 0.0 ? this->Diag[q] * x[q] - Neighbours(*this, x, i, j, k, q) : 0.0;
  });
}

void MultigridLevel::Residual(const double* b, const double* x, double* r) const
{
  ForEach(this->Dims, [&](int i, int j, int k, std::int64_t q) {
    r[q] =
      this->Diag[q] > 0.0 ? b[q] - this->Diag[q] * x[q] + Neighbours(*this, x, i, j, k, q) : 0.0;
  });
}

void MultigridLevel::Smooth(const double* b, const double* x, double* y, double omega) const
{
  ForEach(this->Dims, [&](int i, int j, int k, std::int64_t q) {
    const double d = this->Diag[q];
    const double r = x ? b[q] - d * x[q] + Neighbours(*this, x, i, j, k, q) : b[q];
    y[q] = d > 0.0 ? (x ? x[q] : 0.0) + omega * r / d : 0.0;
  });
}

namespace
{
/// Marks the points that light from the sources can reach over faces with W > 0.
std::vector<char> Reached(const MultigridLevel& L, const Problem& p)
{
  const int* n = L.Dims;
  const std::int64_t stride[3] = { 1, n[0], static_cast<std::int64_t>(n[0]) * n[1] };
  std::vector<char> seen(static_cast<std::size_t>(L.Size()), 0);
  std::vector<std::int64_t> stack;
  for (const SourceVoxel& s : p.Sources)
  {
    if (s.Rate > 0.0 && L.Diag[s.Index] > 0.0 && !seen[s.Index])
    {
      seen[s.Index] = 1;
      stack.push_back(s.Index);
    }
  }
  while (!stack.empty())
  {
    const std::int64_t q = stack.back();
    stack.pop_back();
    std::int64_t rest = q;
    for (int a = 0; a < 3; ++a)
    {
      const int idx = static_cast<int>(rest % n[a]);
      rest /= n[a];
      const std::int64_t lower = q - stride[a], upper = q + stride[a];
      if (idx > 0 && L.W[a][lower] > 0.0 && !seen[lower])
      {
        seen[lower] = 1;
        stack.push_back(lower);
      }
      if (idx < n[a] - 1 && L.W[a][q] > 0.0 && !seen[upper])
      {
        seen[upper] = 1;
        stack.push_back(upper);
      }
    }
  }
  return seen;
}

/// The raw 7-point operator of p: face coefficients, vacuum terms, absorption, and the rows
/// that are decoupled (no coupling and no absorption, or infinite Ka).
void RawOperator(const Problem& p, MultigridLevel& L, std::vector<char>& decoupled)
{
  const int* n = L.Dims;
  const std::int64_t stride[3] = { 1, n[0], static_cast<std::int64_t>(n[0]) * n[1] };
  const bool vacuum = p.BoundaryKind == Boundary::Vacuum;
  const std::size_t size = static_cast<std::size_t>(L.Size());
  for (int a = 0; a < 3; ++a)
  {
    L.W[a].assign(size, 0.0);
    L.Open[a].assign(size, 0.0);
  }
  L.Ka.assign(size, 0.0);
  decoupled.assign(size, 0);
  ForEach(n, [&](int i, int j, int k, std::int64_t q) {
    const int idx[3] = { i, j, k };
    const double dc = p.D(q);
    for (int a = 0; a < 3; ++a)
    {
      const double c = p.InverseSpacingSquared(a);
      if (n[a] < 2)
        continue;
      if (idx[a] < n[a] - 1)
        L.W[a][q] = c * Problem::FaceD(dc, p.D(q + stride[a]));
      if (vacuum)
        L.Open[a][q] = c * dc * ((idx[a] == 0) + (idx[a] == n[a] - 1));
    }
    const double ka = p.Ka(q);
    decoupled[q] = std::isinf(ka) ? 1 : 0;
    L.Ka[q] = std::isinf(ka) ? 0.0 : ka;
  });
  L.FormDiagonal();
  for (std::size_t q = 0; q < size; ++q)
  {
    decoupled[q] = decoupled[q] || L.Diag[q] == 0.0;
  }
}

/// A face to a point held at 0 couples nothing: for the other end it is a term of its diagonal,
/// as a vacuum face is (x = 0 beyond it), which is how the coarse grids must see it.
void DetachHeld(MultigridLevel& L, const std::vector<char>& held)
{
  const int* n = L.Dims;
  const std::int64_t stride[3] = { 1, n[0], static_cast<std::int64_t>(n[0]) * n[1] };
  ForEach(n, [&](int i, int j, int k, std::int64_t q) {
    const int idx[3] = { i, j, k };
    for (int a = 0; a < 3; ++a)
    {
      const std::int64_t m = q + stride[a];
      if (idx[a] < n[a] - 1 && L.W[a][q] != 0.0 && (held[q] || held[m]))
      {
        L.Open[a][held[q] ? m : q] += L.W[a][q];
        L.W[a][q] = 0.0;
      }
    }
    if (held[q])
    {
      L.Ka[q] = 0.0;
      for (int a = 0; a < 3; ++a)
      {
        L.Open[a][q] = 0.0;
      }
    }
  });
}
}

MultigridLevel Multigrid::FineLevel(const Problem& p)
{
  MultigridLevel L;
  std::copy(p.Dims, p.Dims + 3, L.Dims);
  std::copy(p.Spacing, p.Spacing + 3, L.Spacing);
  std::vector<char> held;
  RawOperator(p, L, held);
  DetachHeld(L, held);
  L.FormDiagonal();
  // What no source reaches is held at 0 too: its faces to the rest are all 0 already.
  std::vector<char> reached = Reached(L, p);
  for (std::size_t q = 0; q < reached.size(); ++q)
  {
    held[q] = !reached[q];
  }
  DetachHeld(L, held);
  L.FormDiagonal();
  return L;
}

void Multigrid::Coarsen(MultigridLevel& fine, MultigridLevel& coarse)
{
  // Coarsen the axes whose coupling 1/h^2 is within a factor of 2 of the strongest one's.
  double h2min = 0.0;
  for (int a = 0; a < 3; ++a)
  {
    const double h2 = fine.Spacing[a] * fine.Spacing[a];
    h2min = fine.Dims[a] > 1 && (h2min == 0.0 || h2 < h2min) ? h2 : h2min;
  }
  for (int a = 0; a < 3; ++a)
  {
    const double h2 = fine.Spacing[a] * fine.Spacing[a];
    fine.Ratio[a] = fine.Dims[a] > 1 && h2 <= 2.0 * h2min ? 2 : 1;
    coarse.Dims[a] = (fine.Dims[a] + fine.Ratio[a] - 1) / fine.Ratio[a];
    coarse.Spacing[a] = fine.Spacing[a] * fine.Ratio[a];
  }
  const std::size_t size = static_cast<std::size_t>(coarse.Size());
  for (int a = 0; a < 3; ++a)
  {
    coarse.W[a].assign(size, 0.0);
    coarse.Open[a].assign(size, 0.0);
  }
  coarse.Ka.assign(size, 0.0);
  const int* r = fine.Ratio;
  ForEach(fine.Dims, [&](int i, int j, int k, std::int64_t q) {
    const int idx[3] = { i, j, k };
    const std::int64_t c = Index(coarse.Dims, i / r[0], j / r[1], k / r[2]);
    coarse.Ka[c] += fine.Ka[q];
    for (int a = 0; a < 3; ++a)
    {
      const double half = r[a] == 2 ? 0.5 : 1.0;
      coarse.Open[a][c] += half * fine.Open[a][q];
      // A face inside a block couples nothing on the coarse grid (its ends move together).
      const bool inside = r[a] == 2 && idx[a] % 2 == 0;
      coarse.W[a][c] += inside ? 0.0 : half * fine.W[a][q];
    }
  });
  coarse.FormDiagonal();
}

std::uint64_t Multigrid::Digest(const MultigridLevel& fine)
{
  // FNV-1a over the 64-bit words of the terms.
  std::uint64_t h = 1469598103934665603ull;
  auto add = [&h](const std::vector<double>& v) {
    for (double x : v)
    {
      std::uint64_t w;
      std::memcpy(&w, &x, sizeof w);
      h = (h ^ w) * 1099511628211ull;
    }
  };
  add(fine.Ka);
  for (int a = 0; a < 3; ++a)
  {
    add(fine.Open[a]);
  }
  return h;
}

namespace
{
bool SameMedium(const Problem& a, const Problem& b)
{
  return std::equal(a.Dims, a.Dims + 3, b.Dims) && std::equal(a.Spacing, a.Spacing + 3, b.Spacing) &&
    a.BoundaryKind == b.BoundaryKind && a.DConstant == b.DConstant && a.DField == b.DField &&
    a.DFieldScale == b.DFieldScale && a.AbsorptionKind == b.AbsorptionKind &&
    a.KaConstant == b.KaConstant && a.Albedo == b.Albedo && a.KaField == b.KaField &&
    a.KaFieldScale == b.KaFieldScale;
}
}

bool Multigrid::SameOperator(const Problem& p) const
{
  if (!this->HasMedium || this->Levels.empty() || !SameMedium(p, this->Medium))
  {
    return false;
  }
  // The regions p's sources light must be exactly the regions lit before.
  std::vector<char> hit(static_cast<std::size_t>(this->Regions), 0);
  int count = 0;
  for (const SourceVoxel& s : p.Sources)
  {
    if (s.Rate <= 0.0)
    {
      continue;
    }
    const int r = this->Region[static_cast<std::size_t>(s.Index)];
    if (r < 0)
    {
      return false;
    }
    count += hit[static_cast<std::size_t>(r)] ? 0 : 1;
    hit[static_cast<std::size_t>(r)] = 1;
  }
  return count == this->Regions;
}

void Multigrid::RememberMedium(const Problem& p)
{
  this->Medium = p;
  this->Medium.Sources.clear();
  this->Medium.InitialFluence.clear();
  this->HasMedium = true;
  // Each source's region by a flood fill over the faces that couple (W > 0) of the finest level.
  const MultigridLevel& L = this->Levels[0];
  const int* n = L.Dims;
  const std::int64_t stride[3] = { 1, n[0], static_cast<std::int64_t>(n[0]) * n[1] };
  this->Region.assign(static_cast<std::size_t>(L.Size()), -1);
  this->Regions = 0;
  std::vector<std::int64_t> stack;
  for (const SourceVoxel& s : p.Sources)
  {
    if (s.Rate <= 0.0 || L.Diag[s.Index] <= 0.0 || this->Region[s.Index] >= 0)
    {
      continue;
    }
    const int label = this->Regions++;
    this->Region[s.Index] = label;
    stack.push_back(s.Index);
    while (!stack.empty())
    {
      const std::int64_t q = stack.back();
      stack.pop_back();
      std::int64_t rest = q;
      for (int a = 0; a < 3; ++a)
      {
        const int idx = static_cast<int>(rest % n[a]);
        rest /= n[a];
        const std::int64_t nb[2] = { q - stride[a], q + stride[a] };
        const bool open[2] = { idx > 0 && L.W[a][q - stride[a]] > 0.0,
          idx < n[a] - 1 && L.W[a][q] > 0.0 };
        for (int e = 0; e < 2; ++e)
        {
          if (open[e] && this->Region[nb[e]] < 0)
          {
            this->Region[nb[e]] = label;
            stack.push_back(nb[e]);
          }
        }
      }
    }
  }
}

bool Multigrid::Prepare(const Problem& p)
{
  if (this->SameOperator(p))
  {
    return false;
  }
  const bool rebuilt = this->Prepare(FineLevel(p));
  this->RememberMedium(p);
  return rebuilt;
}

void Multigrid::SetSweeps(int s)
{
  this->Sweeps = s < 1 ? 1 : s;
  // The roots of the Chebyshev polynomial of degree s on [Top / Range, Top]: the product of
  // (1 - omega_k lambda) is smallest there among polynomials with p(0) = 1.
  this->Weights.resize(static_cast<std::size_t>(this->Sweeps));
  const double pi = std::acos(-1.0), lo = SpectrumTop / SpectrumRange, hi = SpectrumTop;
  for (int k = 0; k < this->Sweeps; ++k)
  {
    const double root =
      0.5 * (hi + lo) + 0.5 * (hi - lo) * std::cos(pi * (2 * k + 1) / (2.0 * this->Sweeps));
    this->Weights[static_cast<std::size_t>(k)] = 1.0 / root;
  }
}

bool Multigrid::Prepare(MultigridLevel fine)
{
  // Prepare(Problem) says again which medium this is.
  this->HasMedium = false;
  const std::uint64_t digest = Digest(fine);
  if (!this->Levels.empty())
  {
    const MultigridLevel& old = this->Levels[0];
    bool same = digest == this->FineDigest && old.Diag == fine.Diag &&
      std::equal(old.Dims, old.Dims + 3, fine.Dims);
    for (int a = 0; a < 3 && same; ++a)
    {
      same = old.W[a] == fine.W[a];
    }
    if (same)
    {
      return false;
    }
  }
  this->FineDigest = digest;
  this->Levels.clear();
  this->Levels.push_back(std::move(fine));
  while (this->Levels.back().Size() > CoarsestPoints)
  {
    MultigridLevel coarse;
    Coarsen(this->Levels.back(), coarse);
    MultigridLevel& parent = this->Levels.back();
    parent.R.assign(static_cast<std::size_t>(parent.Size()), 0.0);
    parent.T.assign(static_cast<std::size_t>(parent.Size()), 0.0);
    // Only the coarsening needed the terms; the operator is W and diag.
    for (int a = 0; a < 3; ++a)
    {
      std::vector<double>().swap(parent.Open[a]);
    }
    std::vector<double>().swap(parent.Ka);
    coarse.B.assign(static_cast<std::size_t>(coarse.Size()), 0.0);
    coarse.X.assign(static_cast<std::size_t>(coarse.Size()), 0.0);
    this->Levels.push_back(std::move(coarse));
  }
  this->FactorCoarsest();
  return true;
}

void Multigrid::FactorCoarsest()
{
  const MultigridLevel& L = this->Levels.back();
  const std::int64_t m = L.Size();
  const int* n = L.Dims;
  const std::int64_t stride[3] = { 1, n[0], static_cast<std::int64_t>(n[0]) * n[1] };
  std::vector<double>& A = this->Factor;
  A.assign(static_cast<std::size_t>(m * m), 0.0);
  ForEach(n, [&](int i, int j, int k, std::int64_t q) {
    const int idx[3] = { i, j, k };
    // Rows held at 0: the identity (their right-hand side is 0).
    A[q * m + q] = L.Diag[q] > 0.0 ? L.Diag[q] : 1.0;
    for (int a = 0; a < 3; ++a)
    {
      if (idx[a] < n[a] - 1 && L.Diag[q] > 0.0 && L.Diag[q + stride[a]] > 0.0)
      {
        A[(q + stride[a]) * m + q] = -L.W[a][q];
      }
    }
  });
  // In place, the lower triangle: A = L L^T.
  for (std::int64_t j = 0; j < m; ++j)
  {
    double d = A[j * m + j];
    for (std::int64_t c = 0; c < j; ++c)
      d -= A[j * m + c] * A[j * m + c];
    // A is positive definite; a pivot lost to rounding is replaced by its row's diagonal.
    d = d > 0.0 ? std::sqrt(d) : std::sqrt(std::max(A[j * m + j], 1e-300));
    A[j * m + j] = d;
    for (std::int64_t i = j + 1; i < m; ++i)
    {
      double s = A[i * m + j];
      for (std::int64_t c = 0; c < j; ++c)
        s -= A[i * m + c] * A[j * m + c];
      A[i * m + j] = s / d;
    }
  }
}

void Multigrid::SolveCoarsest(const double* b, double* x) const
{
  const std::int64_t m = this->Levels.back().Size();
  const std::vector<double>& A = this->Factor;
  for (std::int64_t i = 0; i < m; ++i)
  {
    double s = b[i];
    for (std::int64_t c = 0; c < i; ++c)
      s -= A[i * m + c] * x[c];
    x[i] = s / A[i * m + i];
  }
  for (std::int64_t i = m - 1; i >= 0; --i)
  {
    double s = x[i];
    for (std::int64_t c = i + 1; c < m; ++c)
      s -= A[c * m + i] * x[c];
    x[i] = s / A[i * m + i];
  }
  const std::vector<double>& diag = this->Levels.back().Diag;
  for (std::int64_t i = 0; i < m; ++i)
  {
    x[i] = diag[i] > 0.0 ? x[i] : 0.0;
  }
}

void Multigrid::Smooth(MultigridLevel& L, const double* b, double* x, bool fromZero) const
{
  // x and T in turn, so that the last step writes x: the first reads T when the count is odd
  // (after the correction, Cycle puts its start there).
  const int steps = this->Sweeps;
  for (int s = 0; s < steps; ++s)
  {
    double* out = (steps - 1 - s) % 2 == 0 ? x : L.T.data();
    const double* in = s == 0 && fromZero ? nullptr : (out == x ? L.T.data() : x);
    L.Smooth(b, in, out, this->Weights[static_cast<std::size_t>(s)]);
  }
}

void Multigrid::Cycle(int l, const double* b, double* x, bool fromZero)
{
  MultigridLevel& L = this->Levels[l];
  if (l + 1 == static_cast<int>(this->Levels.size()))
  {
    this->SolveCoarsest(b, x);
    return;
  }
  if (!fromZero && this->Sweeps % 2)
  {
    // An odd count's first step reads T (see Smooth).
    std::copy(x, x + L.Size(), L.T.begin());
  }
  this->Smooth(L, b, x, fromZero);
  L.Residual(b, x, L.R.data());
  MultigridLevel& C = this->Levels[l + 1];
  const int* r = L.Ratio;
  std::fill(C.B.begin(), C.B.end(), 0.0);
  ForEach(L.Dims, [&](int i, int j, int k, std::int64_t q) {
    C.B[Index(C.Dims, i / r[0], j / r[1], k / r[2])] += L.R[q];
  });
  this->Visit(l + 1, C.B.data(), C.X.data());
  double* start = this->Sweeps % 2 ? L.T.data() : x;
  ForEach(L.Dims, [&](int i, int j, int k, std::int64_t q) {
    start[q] = x[q] + (L.Diag[q] > 0.0 ? C.X[Index(C.Dims, i / r[0], j / r[1], k / r[2])] : 0.0);
  });
  // The same polynomial after the correction: its factors commute, so the cycle is symmetric.
  this->Smooth(L, b, x, false);
}

void Multigrid::Visit(int l, const double* b, double* x)
{
  // A W-cycle visits a coarse level that is not the coarsest twice: the second visit continues
  // from the first's correction (one more stationary step, x + B (b - A x) with the same
  // symmetric B), so the correction stays a symmetric positive definite operator.
  this->Cycle(l, b, x, true);
  if (this->VisitsTwice(l - 1))
  {
    this->Cycle(l, b, x, false);
  }
}

void Multigrid::Precondition(const double* r, double* z)
{
  this->Cycle(0, r, z, true);
}

} // namespace ld
