// SPDX-License-Identifier: BSD-3-Clause
#include "ldConjugateGradient.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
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

ConjugateGradient::ConjugateGradient(ConjugateGradientBackend& backend, Distribution* dist,
  std::function<bool()> refreshDirection, std::function<bool()> refreshSolution)
  : B(backend)
  , Dist(dist)
  , RefreshDirection(std::move(refreshDirection))
  , RefreshSolution(std::move(refreshSolution))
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
    this->B.Precondition() && this->Dot(Backend::Product::Residual, rzNew, Backend::RR) &&
    this->B.UpdateDirection(rzOld, rzNew, false);
}

bool ConjugateGradient::TrueResidual(int k, double bnorm, double& relative)
{
  const int rz = k % 2 ? Backend::RZOdd : Backend::RZEven;
  double rr = 0.0;
  if (!this->B.ClampSolution() || (this->Dist && !this->RefreshSolution()) ||
    !this->B.Residual() || !this->B.Precondition() || !this->Dot(Backend::Product::Residual, rz, Backend::RR) ||
    !this->B.ReadSlot(Backend::RR, rr))
  {
    return false;
  }
  relative = std::sqrt(std::max(rr, 0.0)) / bnorm;
  return true;
}

bool ConjugateGradient::Run(const SteadyOptions& options, SteadyResult& result)
{
  // The first direction p = z = M^-1 b; r.r is then b.b, the scale of the residual.
  double bb = 0.0;
  if (!this->B.Prepare() || !this->B.Precondition() || !this->Dot(Backend::Product::Residual, Backend::RZEven, Backend::RR) ||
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
  int k = 0;
  int restarts = 0;
  double previous = std::numeric_limits<double>::infinity();
  while (true)
  {
    // CG until the recurrence's residual is below the tolerance, the iterations run out or the
    // caller aborts.
    bool recurrence = false;
    while (k < options.MaxIterations && !recurrence && !result.Aborted)
    {
      if (!this->Iterate(++k))
      {
        return false;
      }
      result.Iterations = k;
      // Checks: every CheckInterval iterations, and the last where the residual is read only
      // at checks.
      const bool check = k % interval == 0 || (!everyIteration && k == options.MaxIterations);
      if (everyIteration || check)
      {
        double rr = 0.0;
        if (!this->B.ReadSlot(Backend::RR, rr))
        {
          return false;
        }
        recurrence = std::sqrt(std::max(rr, 0.0)) / bnorm < options.Tolerance;
      }
      if (!recurrence && check && ReportProgress(options.Progress, k, this->Dist))
      {
        result.Aborted = true;
      }
    }
    // What is reported and decides: the true residual of the solution.
    double relative = 0.0;
    if (!this->TrueResidual(k, bnorm, relative))
    {
      return false;
    }
    result.RelativeResidual = relative;
    if (relative < options.Tolerance)
    {
      result.Converged = true;
      break;
    }
    if (!recurrence || result.Aborted)
    {
      break; // out of iterations (or aborted) before the tolerance
    }
    // The recurrence says converged, the solution is not: rounding has separated them.
    if (restarts == MaxRestarts || !(relative < 0.5 * previous))
    {
      std::ostringstream warning;
      warning << "the true relative residual ||q - A phi||/||q|| stays at " << relative
              << " after " << restarts << (restarts == 1 ? " restart" : " restarts")
              << " of conjugate gradients, above the tolerance " << options.Tolerance
              << ": this is the rounding floor of the arithmetic; use double precision or a "
                 "tolerance above "
              << relative;
      result.Warning = warning.str();
      break;
    }
    // Restart from x: r = b - A x (its r.z is in the slot of k's parity), p = z.
    previous = relative;
    ++restarts;
    const int rz = k % 2 ? Backend::RZOdd : Backend::RZEven;
    if (!this->B.UpdateDirection(rz, rz, true))
    {
      return false;
    }
  }
  return this->B.Finish();
}

} // namespace ld
