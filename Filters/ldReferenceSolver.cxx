// SPDX-License-Identifier: BSD-3-Clause
#include "ldReferenceSolver.h"

#include <algorithm>
#include <cmath>

namespace ld
{

std::int64_t ReferenceSolver::GetStateBytes() const
{
  return static_cast<std::int64_t>((this->Phi.size() + this->Next.size()) * sizeof(double));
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

  for (int k = 0; k < n[2]; ++k)
  {
    for (int j = 0; j < n[1]; ++j)
    {
      for (int i = 0; i < n[0]; ++i)
      {
        const int idx[3] = { i, j, k };
        const std::int64_t q = i + j * stride[1] + k * stride[2];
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
      }
    }
  }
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

bool ReferenceSolver::MeasureLastStep(double& change2, double& norm2)
{
  change2 = norm2 = 0.0;
  for (std::size_t q = 0; q < this->Phi.size(); ++q)
  {
    const double d = this->Phi[q] - this->Next[q];
    change2 += d * d;
    norm2 += this->Phi[q] * this->Phi[q];
  }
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
  for (int k = 0; k < n[2]; ++k)
  {
    for (int j = 0; j < n[1]; ++j)
    {
      for (int i = 0; i < n[0]; ++i)
      {
        const int idx[3] = { i, j, k };
        const std::int64_t q = i + j * stride[1] + k * stride[2];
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
      }
    }
  }
  return true;
}

} // namespace ld
