// SPDX-License-Identifier: BSD-3-Clause
#include "ldConjugateGradient.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace ld
{

ConjugateGradientBackend::~ConjugateGradientBackend() = default;

bool ConjugateGradientBackend::Dot(Product what, int slot0, int slot1)
{
  double sums[2] = { 0.0, 0.0 };
  return this->DotOwned(what, sums) && this->WriteSlot(slot0, sums[0]) &&
    (what == Product::PQ || this->WriteSlot(slot1, sums[1]));
}

ConjugateGradient::ConjugateGradient(
  ConjugateGradientBackend& backend, Distribution* dist, std::function<bool()> refreshDirection)
  : B(backend)
  , Dist(dist)
  , RefreshDirection(std::move(refreshDirection))
{
}

bool ConjugateGradient::Dot(Backend::Product what, int slot0, int slot1)
{
  if (!this->Dist)
  {
    return this->B.Dot(what, slot0, slot1);
  }
  double sums[2] = { 0.0, 0.0 };
  const int count = what == Backend::Product::PQ ? 1 : 2;
  if (!this->B.DotOwned(what, sums))
  {
    return false;
  }
  this->Dist->SumAll(sums, count);
  return this->B.WriteSlot(slot0, sums[0]) && (count < 2 || this->B.WriteSlot(slot1, sums[1]));
}

bool ConjugateGradient::Iterate(int k)
{
  // r.z after iteration j is in the slot of j's parity: k reads k - 1's and writes its own.
  const int rzOld = k % 2 ? Backend::RZEven : Backend::RZOdd;
  const int rzNew = k % 2 ? Backend::RZOdd : Backend::RZEven;
  return (!this->Dist || this->RefreshDirection()) && this->B.Apply() &&
    this->Dot(Backend::Product::PQ, Backend::PQ, -1) && this->B.UpdateSolution(rzOld) &&
    this->Dot(Backend::Product::Residual, rzNew, Backend::RR) &&
    this->B.UpdateDirection(rzOld, rzNew, false);
}

bool ConjugateGradient::Run(const SteadyOptions& options, SteadyResult& result)
{
  // The first direction p = z = M^-1 b; r.r is then b.b, the scale of the residual.
  double bb = 0.0;
  if (!this->B.Prepare() || !this->Dot(Backend::Product::Residual, Backend::RZEven, Backend::RR) ||
    !this->B.UpdateDirection(Backend::RZEven, Backend::RZEven, true) ||
    !this->B.ReadSlot(Backend::RR, bb))
  {
    return false;
  }
  const double bnorm = std::sqrt(bb);
  if (bnorm == 0.0)
  {
    result.Converged = true;
    result.RelativeResidual = 0.0;
    return this->B.Finish();
  }
  const int interval = std::max(1, options.CheckInterval);
  const bool everyIteration =
    this->B.GetResidualReads() == Backend::ResidualReads::EveryIteration;
  for (int k = 1; k <= options.MaxIterations; ++k)
  {
    if (!this->Iterate(k))
    {
      return false;
    }
    result.Iterations = k;
    // Checks: every CheckInterval iterations, and the last where the residual is read only at
    // checks, so that the result reports the final one.
    const bool check = k % interval == 0 || (!everyIteration && k == options.MaxIterations);
    if (everyIteration || check)
    {
      double rr = 0.0;
      if (!this->B.ReadSlot(Backend::RR, rr))
      {
        return false;
      }
      result.RelativeResidual = std::sqrt(std::max(rr, 0.0)) / bnorm;
      if (result.RelativeResidual < options.Tolerance)
      {
        result.Converged = true;
        break;
      }
    }
    if (check && ReportProgress(options.Progress, k, this->Dist))
    {
      result.Aborted = true;
      break;
    }
  }
  return this->B.Finish();
}

} // namespace ld
