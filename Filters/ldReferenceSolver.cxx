// SPDX-License-Identifier: BSD-3-Clause
#include "ldReferenceSolver.h"

#include "ldConjugateGradient.h"
#include "ldMultigrid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ld
{

template <typename F>
void ReferenceSolver::ForEachPoint(const int lo[3], const int hi[3], F f) const
{
  const int* n = this->GetProblem().Dims;
  for (int k = lo[2]; k < hi[2]; ++k)
  {
    for (int j = lo[1]; j < hi[1]; ++j)
    {
      for (int i = lo[0]; i < hi[0]; ++i)
      {
        f(i, j, k, i + static_cast<std::int64_t>(n[0]) * (j + static_cast<std::int64_t>(n[1]) * k));
      }
    }
  }
}

template <typename F>
void ReferenceSolver::ForEachMeasured(F f) const
{
  // The whole grid is updated here (no active box): only ownership restricts.
  int lo[3], hi[3];
  this->OwnedBox(lo, hi);
  this->ForEachPoint(lo, hi, f);
}

std::int64_t ReferenceSolver::GetStateBytes() const
{
  return static_cast<std::int64_t>((this->Phi.size() + this->Next.size()) * sizeof(double));
}

bool ReferenceSolver::ReadStateBox(const int lo[3], const int hi[3], double* out)
{
  const int* n = this->GetProblem().Dims;
  for (int k = lo[2]; k < hi[2]; ++k)
  {
    for (int j = lo[1]; j < hi[1]; ++j)
    {
      const std::int64_t row = (static_cast<std::int64_t>(k) * n[1] + j) * n[0];
      const std::vector<double>& v = this->BoxTarget ? *this->BoxTarget : this->Phi;
      out = std::copy(v.begin() + row + lo[0], v.begin() + row + hi[0], out);
    }
  }
  return true;
}

bool ReferenceSolver::WriteStateBox(const int lo[3], const int hi[3], const double* in)
{
  const int* n = this->GetProblem().Dims;
  const std::int64_t width = hi[0] - lo[0];
  for (int k = lo[2]; k < hi[2]; ++k)
  {
    for (int j = lo[1]; j < hi[1]; ++j)
    {
      const std::int64_t row = (static_cast<std::int64_t>(k) * n[1] + j) * n[0];
      std::vector<double>& v = this->BoxTarget ? *this->BoxTarget : this->Phi;
      std::copy(in, in + width, v.begin() + row + lo[0]);
      in += width;
    }
  }
  return true;
}

bool ReferenceSolver::Initialize()
{
  const Problem& p = this->GetProblem();
  const std::size_t n = static_cast<std::size_t>(p.NumberOfPoints());
  this->Phi.assign(n, 0.0);
  this->Next.assign(n, 0.0);
  if (!p.InitialFluence.empty())
  {
    std::copy(p.InitialFluence.begin(), p.InitialFluence.end(), this->Phi.begin());
  }
  if (p.EmissionKind == Emission::Impulse)
  {
    for (const SourceVoxel& s : p.Sources)
    {
      this->Phi[s.Index] += s.Rate;
    }
  }
  return true;
}

void ReferenceSolver::Step()
{
  const Problem& p = this->GetProblem();
  const double dt = this->GetTimeStep();
  const int n[3] = { p.Dims[0], p.Dims[1], p.Dims[2] };
  const std::int64_t stride[3] = { 1, n[0], static_cast<std::int64_t>(n[0]) * n[1] };
  const double c[3] = { dt * p.InverseSpacingSquared(0), dt * p.InverseSpacingSquared(1),
    dt * p.InverseSpacingSquared(2) };
  const bool vacuum = p.BoundaryKind == Boundary::Vacuum;
  const bool absorbs = p.HasAbsorption();

  const int all[3] = { 0, 0, 0 };
  this->ForEachPoint(all, n, [&](int i, int j, int k, std::int64_t q) {
    const int idx[3] = { i, j, k };
    const double pc = this->Phi[q];
    const double dc = p.D(q);
    double acc = 0.0;
    for (int a = 0; a < 3; ++a)
    {
      if (n[a] < 2)
      {
        continue;
      }
      if (idx[a] > 0)
      {
        const std::int64_t m = q - stride[a];
        acc += c[a] * Problem::FaceD(dc, p.D(m)) * (this->Phi[m] - pc);
      }
      else if (vacuum)
      {
        acc -= c[a] * dc * pc;
      }
      if (idx[a] < n[a] - 1)
      {
        const std::int64_t m = q + stride[a];
        acc += c[a] * Problem::FaceD(dc, p.D(m)) * (this->Phi[m] - pc);
      }
      else if (vacuum)
      {
        acc -= c[a] * dc * pc;
      }
    }
    double v = pc + acc;
    if (absorbs)
    {
      const double ka = p.Ka(q);
      v = std::isinf(ka) ? 0.0 : v / (1.0 + dt * ka);
    }
    this->Next[q] = std::max(v, 0.0);
  });
  const std::vector<double>& inc = this->GetSourceIncrements();
  if (p.EmissionKind == Emission::Continuous)
  {
    for (std::size_t s = 0; s < p.Sources.size(); ++s)
    {
      this->Next[p.Sources[s].Index] += inc[s];
    }
  }
  this->Phi.swap(this->Next);
}

bool ReferenceSolver::Iterate(int n)
{
  for (int s = 0; s < n; ++s)
  {
    this->Step();
  }
  return true;
}

void ReferenceSolver::Apply(
  const std::vector<double>& x, std::vector<double>& y, std::vector<double>* diag) const
{
  const Problem& p = this->GetProblem();
  const int n[3] = { p.Dims[0], p.Dims[1], p.Dims[2] };
  const std::int64_t stride[3] = { 1, n[0], static_cast<std::int64_t>(n[0]) * n[1] };
  const double c[3] = { p.InverseSpacingSquared(0), p.InverseSpacingSquared(1),
    p.InverseSpacingSquared(2) };
  const bool vacuum = p.BoundaryKind == Boundary::Vacuum;
  const int all[3] = { 0, 0, 0 };
  this->ForEachPoint(all, n, [&](int i, int j, int k, std::int64_t q) {
    const int idx[3] = { i, j, k };
    const double dc = p.D(q);
    double d = 0.0, off = 0.0;
    for (int a = 0; a < 3; ++a)
    {
      if (n[a] < 2)
      {
        continue;
      }
      for (int side = -1; side <= 1; side += 2)
      {
        const bool inside = side < 0 ? idx[a] > 0 : idx[a] < n[a] - 1;
        if (inside)
        {
          const std::int64_t m = q + side * stride[a];
          const double f = c[a] * Problem::FaceD(dc, p.D(m));
          d += f;
          off += f * x[m];
        }
        else if (vacuum)
        {
          d += c[a] * dc;
        }
      }
    }
    const double ka = p.Ka(q);
    // Rows nothing can reach (no coupling, no or infinite absorption) are held at 0.
    const bool decoupled = std::isinf(ka) || d + ka == 0.0;
    d += decoupled ? 0.0 : ka;
    y[q] = decoupled ? 0.0 : d * x[q] - off;
    if (diag)
    {
      (*diag)[q] = decoupled ? 0.0 : d;
    }
  });
}

/**
 * The reference's conjugate-gradient primitives: its arithmetic is the textbook one in double
 * precision, z = r / diag(A) (Jacobi) or z = one cycle of ld::Multigrid stored and r.z summed
 * as r z, point by point in index order; the slots are host doubles, so the residual is read
 * every iteration for nothing. The multigrid hierarchy outlives a solve: a re-solve with the
 * same operator (only the seeds moved) keeps it.
 */
class ReferenceSolver::Steady : public ConjugateGradientBackend
{
public:
  explicit Steady(ReferenceSolver& solver)
    : S(solver)
  {
  }
  ResidualReads GetResidualReads() const override { return ResidualReads::EveryIteration; }
  bool SetPreconditioner(Preconditioner kind) override
  {
    this->Kind = kind;
    return true;
  }
  bool Prepare() override;
  bool Precondition() override
  {
    if (this->Kind == Preconditioner::Multigrid)
    {
      this->MG.Precondition(this->R.data(), this->Z.data());
    }
    return true;
  }
  bool Apply() override
  {
    this->S.Apply(this->P, this->Q, nullptr);
    return true;
  }
  bool DotOwned(Product what, double sums[2]) override;
  bool UpdateSolution(int rz) override;
  bool UpdateDirection(int rzOld, int rzNew, bool first) override;
  bool ReadSlot(int slot, double& value) override
  {
    value = this->Slots[slot];
    return true;
  }
  bool WriteSlot(int slot, double value) override
  {
    this->Slots[slot] = value;
    return true;
  }
  void AddressDirection(bool on) override { this->S.BoxTarget = on ? &this->P : nullptr; }
  bool ClampSolution() override
  {
    for (double& v : this->S.Phi)
    {
      v = std::max(v, 0.0);
    }
    return true;
  }
  bool Residual() override;
  bool Finish() override;

private:
  ReferenceSolver& S;
  Preconditioner Kind = Preconditioner::Jacobi;
  Multigrid MG;
  std::vector<double> Diag, R, Z, P, Q;
  /// 1 at the points this rank owns (every point when serial): what the sums add.
  std::vector<char> Mine;
  double Slots[RR + 1] = {};
};

bool ReferenceSolver::Steady::Prepare()
{
  const Problem& p = this->S.GetProblem();
  const std::size_t n = this->S.Phi.size();
  this->R.assign(n, 0.0);
  for (const SourceVoxel& s : p.Sources)
  {
    this->R[s.Index] += s.Rate;
  }
  this->Diag.assign(n, 0.0);
  this->Z.assign(n, 0.0);
  this->P.assign(n, 0.0);
  this->Q.assign(n, 0.0);
  std::fill(this->S.Phi.begin(), this->S.Phi.end(), 0.0);
  this->S.Apply(this->S.Phi, this->Q, &this->Diag);
  if (this->Kind == Preconditioner::Multigrid)
  {
    this->MG.Prepare(p);
  }
  const bool distributed = this->S.GetDistribution() != nullptr;
  this->Mine.assign(n, distributed ? 0 : 1);
  if (distributed)
  {
    int lo[3], hi[3];
    this->S.OwnedBox(lo, hi);
    const int* nd = p.Dims;
    for (int k = lo[2]; k < hi[2]; ++k)
    {
      for (int j = lo[1]; j < hi[1]; ++j)
      {
        const std::size_t row = (static_cast<std::size_t>(k) * nd[1] + j) * nd[0];
        std::fill(this->Mine.begin() + row + lo[0], this->Mine.begin() + row + hi[0], 1);
      }
    }
  }
  std::fill(this->Slots, this->Slots + RR + 1, 0.0);
  return true;
}

bool ReferenceSolver::Steady::DotOwned(Product what, double sums[2])
{
  const std::size_t n = this->R.size();
  const std::vector<char>& mine = this->Mine;
  double s0 = 0.0, s1 = 0.0;
  if (what == Product::PQ)
  {
    for (std::size_t i = 0; i < n; ++i)
    {
      s0 += mine[i] ? this->P[i] * this->Q[i] : 0.0;
    }
  }
  else
  {
    const bool jacobi = this->Kind == Preconditioner::Jacobi;
    for (std::size_t i = 0; i < n; ++i)
    {
      const double r = this->R[i];
      if (jacobi)
      {
        this->Z[i] = this->Diag[i] > 0.0 ? r / this->Diag[i] : 0.0;
      }
      s1 += mine[i] ? r * r : 0.0;
      s0 += mine[i] ? r * this->Z[i] : 0.0;
    }
  }
  sums[0] = s0;
  sums[1] = s1;
  return true;
}

bool ReferenceSolver::Steady::UpdateSolution(int rz)
{
  const double pq = this->Slots[PQ];
  const double alpha = pq > 0.0 ? this->Slots[rz] / pq : 0.0;
  std::vector<double>& x = this->S.Phi;
  for (std::size_t i = 0; i < x.size(); ++i)
  {
    x[i] += alpha * this->P[i];
    this->R[i] -= alpha * this->Q[i];
  }
  return true;
}

bool ReferenceSolver::Steady::UpdateDirection(int rzOld, int rzNew, bool first)
{
  if (first)
  {
    this->P = this->Z;
    return true;
  }
  const double old = this->Slots[rzOld];
  const double beta = old > 0.0 ? this->Slots[rzNew] / old : 0.0;
  for (std::size_t i = 0; i < this->P.size(); ++i)
  {
    this->P[i] = this->Z[i] + beta * this->P[i];
  }
  return true;
}

bool ReferenceSolver::Steady::Residual()
{
  // r = b - A x, with b the source rates as Prepare forms them.
  std::fill(this->R.begin(), this->R.end(), 0.0);
  for (const SourceVoxel& s : this->S.GetProblem().Sources)
  {
    this->R[s.Index] += s.Rate;
  }
  this->S.Apply(this->S.Phi, this->Q, nullptr);
  for (std::size_t i = 0; i < this->R.size(); ++i)
  {
    this->R[i] -= this->Q[i];
  }
  return true;
}

bool ReferenceSolver::Steady::Finish()
{
  for (double& v : this->S.Phi)
  {
    v = std::max(v, 0.0);
  }
  // No step precedes the solution: the state "before the last step" is zero.
  std::fill(this->S.Next.begin(), this->S.Next.end(), 0.0);
  for (std::vector<double>* v : { &this->Diag, &this->R, &this->Z, &this->P, &this->Q })
  {
    std::vector<double>().swap(*v);
  }
  std::vector<char>().swap(this->Mine);
  return true;
}

ReferenceSolver::ReferenceSolver() = default;

ReferenceSolver::~ReferenceSolver() = default;

ConjugateGradientBackend* ReferenceSolver::GetSteadyBackend()
{
  if (!this->SteadyPrimitives)
  {
    this->SteadyPrimitives.reset(new Steady(*this));
  }
  return this->SteadyPrimitives.get();
}

bool ReferenceSolver::MeasureEnergy(EnergySums& sums)
{
  const Problem& p = this->GetProblem();
  const int n[3] = { p.Dims[0], p.Dims[1], p.Dims[2] };
  const double c[3] = { p.InverseSpacingSquared(0), p.InverseSpacingSquared(1),
    p.InverseSpacingSquared(2) };
  const bool vacuum = p.BoundaryKind == Boundary::Vacuum;
  sums = EnergySums();
  this->ForEachMeasured([&](int i, int j, int k, std::int64_t q) {
    const double now = this->Phi[q];
    sums.Total += now;
    if (now > 0.0)
    {
      sums.AbsorptionRate += p.Ka(q) * now;
    }
    if (vacuum)
    {
      const int idx[3] = { i, j, k };
      double w = 0.0;
      for (int a = 0; a < 3; ++a)
      {
        w += n[a] > 1 ? c[a] * ((idx[a] == 0) + (idx[a] == n[a] - 1)) : 0.0;
      }
      // Next holds the state before the last step.
      sums.OutflowRate += w * p.D(q) * this->Next[q];
    }
  });
  return true;
}

bool ReferenceSolver::MeasureLastStep(double& change2, double& norm2)
{
  change2 = norm2 = 0.0;
  this->ForEachMeasured([&](int, int, int, std::int64_t q) {
    const double d = this->Phi[q] - this->Next[q];
    change2 += d * d;
    norm2 += this->Phi[q] * this->Phi[q];
  });
  return true;
}

template <typename T>
void ReferenceSolver::CopyFluence(T* out, double scale) const
{
  for (std::size_t q = 0; q < this->Phi.size(); ++q)
  {
    out[q] = static_cast<T>(scale * this->Phi[q]);
  }
}

bool ReferenceSolver::ReadFluence(float* out, double scale)
{
  this->CopyFluence(out, scale);
  return true;
}

bool ReferenceSolver::ReadFluence(double* out, double scale)
{
  this->CopyFluence(out, scale);
  return true;
}

bool ReferenceSolver::ReadIrradiance(float* out, double scale)
{
  const Problem& p = this->GetProblem();
  const int n[3] = { p.Dims[0], p.Dims[1], p.Dims[2] };
  const std::int64_t stride[3] = { 1, n[0], static_cast<std::int64_t>(n[0]) * n[1] };
  const bool vacuum = p.BoundaryKind == Boundary::Vacuum;
  const int all[3] = { 0, 0, 0 };
  this->ForEachPoint(all, n, [&](int i, int j, int k, std::int64_t q) {
    const int idx[3] = { i, j, k };
    const double pc = this->Phi[q];
    const double dc = p.D(q);
    for (int a = 0; a < 3; ++a)
    {
      double e = 0.0;
      if (n[a] > 1)
      {
        // Face fluxes -D_f (phi_+ - phi_-)/h on both sides, averaged onto the point.
        const double ih = 1.0 / p.Spacing[a];
        double lower = 0.0, upper = 0.0;
        if (idx[a] > 0)
        {
          const std::int64_t m = q - stride[a];
          lower = -Problem::FaceD(dc, p.D(m)) * (pc - this->Phi[m]) * ih;
        }
        else if (vacuum)
        {
          lower = -dc * pc * ih;
        }
        if (idx[a] < n[a] - 1)
        {
          const std::int64_t m = q + stride[a];
          upper = -Problem::FaceD(dc, p.D(m)) * (this->Phi[m] - pc) * ih;
        }
        else if (vacuum)
        {
          upper = dc * pc * ih;
        }
        e = 0.5 * (lower + upper);
      }
      out[3 * q + a] = static_cast<float>(scale * e);
    }
  });
  return true;
}

} // namespace ld
