// SPDX-License-Identifier: BSD-3-Clause
#include "ldSolver.h"

#include "ldConjugateGradient.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>
#include <vector>

namespace ld
{

Distribution::~Distribution() = default;

bool ReportProgress(const std::function<bool(int)>& progress, int done, Distribution* dist)
{
  double abort = progress && progress(done) ? 1.0 : 0.0;
  if (dist)
  {
    dist->SumAll(&abort, 1);
  }
  return abort > 0.0;
}

Solver::~Solver() = default;

void Solver::SetDistribution(Distribution* distribution, const Box& sources, double globalMaximum)
{
  this->Dist = distribution;
  this->GlobalSources = sources;
  this->GlobalMaximum = globalMaximum;
}

bool Solver::ExchangeGhosts(bool all, bool everywhere)
{
  if (!this->Dist)
  {
    return true;
  }
  int lo[3] = { 0, 0, 0 }, hi[3] = { this->Scaled.Dims[0], this->Scaled.Dims[1], this->Scaled.Dims[2] };
  if (!everywhere)
  {
    this->ActiveBox(std::max(1, this->IterationsDone), lo, hi);
  }
  const Box& local = this->Dist->GetPartition().GetLocal(this->Dist->GetPartition().GetRank());
  Box active;
  for (int a = 0; a < 3; ++a)
  {
    active.Lo[a] = lo[a] + local.Lo[a];
    active.Hi[a] = hi[a] + local.Lo[a];
  }
  if (!this->Dist->Exchange(*this, active, all))
  {
    if (this->Error.empty())
    {
      this->Error = "the exchange of ghost points between ranks failed";
    }
    return false;
  }
  return true;
}

bool Solver::SetProblem(Problem problem, double timeStep)
{
  this->Error.clear();
  this->IterationsDone = 0;
  this->Lit = false;
  this->Scaled = std::move(problem);
  this->TimeStep = timeStep;
  // Backends may rely on the sources being in index order (the fused OpenCL kernel finds each
  // plane's sources by it). Problem::Validate requires that order; a problem given directly
  // (Testing/Verification) may not be validated, so it is established here once for all.
  std::stable_sort(this->Scaled.Sources.begin(), this->Scaled.Sources.end(),
    [](const SourceVoxel& a, const SourceVoxel& b) { return a.Index < b.Index; });

  double maxValue = 0.0;
  for (const SourceVoxel& s : this->Scaled.Sources)
  {
    maxValue = std::max(maxValue, s.Rate);
  }
  for (float v : this->Scaled.InitialFluence)
  {
    maxValue = std::max(maxValue, static_cast<double>(v));
  }
  if (this->Dist)
  {
    maxValue = this->GlobalMaximum;
  }
  this->Scale = maxValue > 0.0 ? maxValue : 1.0;
  // Continuous sources add dt q per step: the state is held in units of (about) dt q_max, so
  // that a step's increments are O(1) whatever dt, D and h are (dt D / h^2 is O(1) by the
  // stability limit). The fluence in units of q_max alone is of order dt x steps, which
  // flushes to zero or overflows in float at extreme scales (D0 = 1e39, h = 1e-20). A power of
  // two: exact, so ordinary results keep their bits. The rule depends on dt and the global
  // maximum only, so all ranks of a distributed run agree. With an initial fluence, which is
  // at most the maximum, the state keeps the unit maximum.
  this->TimeUnit = Problem::PowerOfTwo(timeStep);
  if (this->Scaled.EmissionKind == Emission::Continuous && this->Scaled.InitialFluence.empty())
  {
    this->Scale *= this->TimeUnit;
    // A stiff absorber at the sources (dt Ka >> 1) keeps a step's increment at about
    // dt q / (dt Ka): the unit follows the largest increment, or float would flush the whole
    // state to zero at Ka dt ~ 1e45 while the answer fits. A power of two, 1 where dt Ka < 0.4
    // at the brightest source; serial only (all ranks must share the unit, and Ka is local).
    double increment = 0.0;
    for (const SourceVoxel& s : this->Scaled.Sources)
    {
      const double ka = this->Scaled.Ka(s.Index);
      increment = std::isinf(ka) ? increment
                                 : std::max(increment, s.Rate / maxValue / (1.0 + timeStep * ka));
    }
    if (!this->Dist && increment > 0.0)
    {
      this->Scale *= Problem::PowerOfTwo(increment);
    }
  }
  for (SourceVoxel& s : this->Scaled.Sources)
  {
    s.Rate /= this->Scale;
  }
  for (float& v : this->Scaled.InitialFluence)
  {
    v = static_cast<float>(static_cast<double>(v) / this->Scale);
  }

  const int* n = this->Scaled.Dims;
  const std::int64_t sy = n[0], sz = static_cast<std::int64_t>(n[0]) * n[1];
  this->SourceBox[0] = n[0];
  this->SourceBox[2] = n[1];
  this->SourceBox[4] = n[2];
  this->SourceBox[1] = this->SourceBox[3] = this->SourceBox[5] = -1;
  auto include = [&](std::int64_t index) {
    const int idx[3] = { static_cast<int>(index % sy), static_cast<int>((index / sy) % n[1]),
      static_cast<int>(index / sz) };
    for (int a = 0; a < 3; ++a)
    {
      this->SourceBox[2 * a] = std::min(this->SourceBox[2 * a], idx[a]);
      this->SourceBox[2 * a + 1] = std::max(this->SourceBox[2 * a + 1], idx[a]);
    }
  };
  this->SourceIncrements.clear();
  for (const SourceVoxel& s : this->Scaled.Sources)
  {
    include(s.Index);
    const double ka = this->Scaled.Ka(s.Index);
    this->SourceIncrements.push_back(
      std::isinf(ka) ? 0.0 : timeStep * s.Rate / (1.0 + timeStep * ka));
  }
  const std::int64_t count = static_cast<std::int64_t>(this->Scaled.InitialFluence.size());
  bool initial = false;
  for (std::int64_t i = 0; i < count; ++i)
  {
    if (this->Scaled.InitialFluence[i] != 0.0f)
    {
      include(i);
      initial = true;
    }
  }
  this->HasSources = this->SourceBox[1] >= 0;
  this->CanLight = initial ||
    std::any_of(this->SourceIncrements.begin(), this->SourceIncrements.end(),
      [](double v) { return v > 0.0; });
  // An impulse or an initial fluence is light from tau = 0 on; continuous sources after a step.
  this->Lit = this->CanLight &&
    (initial || this->Scaled.EmissionKind == Emission::Impulse);
  if (this->Dist)
  {
    // Light from another rank's sources arrives here too: the active box is global, in this
    // rank's coordinates (it may start outside the local box).
    const Box& local = this->Dist->GetPartition().GetLocal(this->Dist->GetPartition().GetRank());
    this->HasSources = !this->GlobalSources.IsEmpty();
    for (int a = 0; a < 3; ++a)
    {
      this->SourceBox[2 * a] = this->GlobalSources.Lo[a] - local.Lo[a];
      this->SourceBox[2 * a + 1] = this->GlobalSources.Hi[a] - 1 - local.Lo[a];
    }
  }
  return this->Initialize();
}

void Solver::ActiveBox(int step, int lo[3], int hi[3]) const
{
  const int* n = this->Scaled.Dims;
  for (int a = 0; a < 3; ++a)
  {
    if (!this->HasSources)
    {
      lo[a] = hi[a] = 0;
      continue;
    }
    // 64-bit: step can be large, and the box saturates at the grid.
    const std::int64_t l = static_cast<std::int64_t>(this->SourceBox[2 * a]) - step;
    const std::int64_t h = static_cast<std::int64_t>(this->SourceBox[2 * a + 1]) + step + 1;
    lo[a] = static_cast<int>(std::min<std::int64_t>(n[a], std::max<std::int64_t>(0, l)));
    hi[a] = static_cast<int>(std::max<std::int64_t>(lo[a], std::min<std::int64_t>(n[a], h)));
  }
}

void Solver::OwnedBox(int lo[3], int hi[3]) const
{
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = 0;
    hi[a] = this->Scaled.Dims[a];
  }
  if (this->Dist)
  {
    const Partition& part = this->Dist->GetPartition();
    const Box& local = part.GetLocal(part.GetRank());
    const Box& owned = part.GetOwned(part.GetRank());
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = std::max(0, owned.Lo[a] - local.Lo[a]);
      hi[a] = std::max(lo[a], std::min(hi[a], owned.Hi[a] - local.Lo[a]));
    }
  }
}

void Solver::MeasuredBox(int step, int lo[3], int hi[3]) const
{
  this->ActiveBox(step, lo, hi);
  if (!this->Dist)
  {
    return;
  }
  const Partition& part = this->Dist->GetPartition();
  const Box& local = part.GetLocal(part.GetRank());
  const Box& owned = part.GetOwned(part.GetRank());
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = std::max(lo[a], owned.Lo[a] - local.Lo[a]);
    hi[a] = std::max(lo[a], std::min(hi[a], owned.Hi[a] - local.Lo[a]));
  }
}

std::int64_t Solver::ActiveBoxSize(int step) const
{
  int lo[3], hi[3];
  this->ActiveBox(step, lo, hi);
  return static_cast<std::int64_t>(hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
}

bool Solver::Advance(const RunOptions& options, RunResult& result)
{
  result = RunResult();
  this->Error.clear();
  const int total = std::max(0, options.Iterations);
  const int interval = std::max(1, options.CheckInterval);
  const bool measure = options.Tolerance > 0.0 || static_cast<bool>(options.Record);
  int done = 0;
  while (done < total)
  {
    const int chunk = std::min(interval, total - done);
    for (int s = 1; s <= chunk; ++s)
    {
      result.PointUpdates += this->ActiveBoxSize(this->IterationsDone + s);
    }
    // Distributed, the owned points stay exact for GhostLayers steps between exchanges.
    const int width = this->Dist ? this->Dist->GetPartition().GetGhostLayers() : chunk;
    for (int s = 0; s < chunk;)
    {
      const int n = std::min(width, chunk - s);
      this->PreviousStateNeeded = measure && s + n == chunk;
      if (!this->Iterate(n))
      {
        return false;
      }
      this->IterationsDone += n;
      s += n;
      if (!this->ExchangeGhosts(false))
      {
        return false;
      }
    }
    done += chunk;
    result.Iterations = done;
    this->Lit = this->CanLight;
    if (measure)
    {
      double sums[2] = { 0.0, 0.0 };
      if (!this->MeasureLastStep(sums[0], sums[1]))
      {
        return false;
      }
      if (this->Dist)
      {
        this->Dist->SumAll(sums, 2);
      }
      const double change2 = sums[0], norm2 = sums[1];
      result.RelativeChange = norm2 > 0.0 ? std::sqrt(change2 / norm2) : 0.0;
      if (options.Record)
      {
        options.Record(this->IterationsDone, result.RelativeChange, chunk);
      }
      // With nothing lit yet (a source behind a wall, say) there is nothing to converge.
      if (norm2 > 0.0 && result.RelativeChange < options.Tolerance)
      {
        result.Converged = true;
        break;
      }
    }
    if (ReportProgress(options.Progress, done, this->Dist))
    {
      result.Aborted = true;
      break;
    }
  }
  // Every ghost point, for the output and for a later continuation.
  return done == 0 || this->ExchangeGhosts(true);
}

bool Solver::SolveSteady(const SteadyOptions& options, SteadyResult& result)
{
  result = SteadyResult();
  this->Error.clear();
  const Problem& p = this->Scaled;
  if (p.EmissionKind != Emission::Continuous)
  {
    this->Error = "an impulse has no steady state; use continuous emission or time stepping";
    return false;
  }
  if (p.BoundaryKind == Boundary::Reflective && !p.HasAbsorption())
  {
    this->Error = "with reflective boundaries and no absorption the light never leaves, so "
                  "there is no steady state; add absorption, use vacuum boundaries, or step in time";
    return false;
  }
  if (!p.InitialFluence.empty())
  {
    this->Error = "the steady state does not depend on an initial fluence; switch it off";
    return false;
  }
  double trapped = 0.0;
  for (const SourceVoxel& s : p.Sources)
  {
    // A source where light can neither spread nor be absorbed would grow without bound.
    const std::int64_t i = s.Index;
    trapped += s.Rate > 0.0 && p.D(i) == 0.0 && p.Ka(i) == 0.0 ? 1.0 : 0.0;
  }
  if (this->Dist)
  {
    this->Dist->SumAll(&trapped, 1); // all ranks give up together
  }
  if (trapped > 0.0)
  {
    this->Error = "a source lies where D = 0 and Ka = 0: its light can go nowhere, so there "
                  "is no steady state";
    return false;
  }
  if (this->Dist && options.Preconditioning == Preconditioner::Multigrid)
  {
    // Every rank decides alike (the options are the same on all), so none waits for another.
    this->Error = "the multigrid preconditioner runs on one process only; use the Jacobi "
                  "preconditioner for a distributed steady state";
    return false;
  }
  ConjugateGradientBackend* backend = this->GetSteadyBackend();
  // Distributed: the direction's ghost points are refreshed before each product (the other
  // vectors' ghost values are never read).
  auto refresh = [this, backend]() {
    backend->AddressDirection(true);
    const bool ok = this->ExchangeGhosts(false, true);
    backend->AddressDirection(false);
    return ok;
  };
  // ... and the solution's before the true residual b - A x is formed.
  auto refreshSolution = [this]() { return this->ExchangeGhosts(false, true); };
  if (!backend || !backend->SetPreconditioner(options.Preconditioning) ||
    !ConjugateGradient(*backend, this->Dist, refresh, refreshSolution).Run(options, result))
  {
    return false;
  }
  // Distributed, the backends leave the ghost points of the solution stale.
  if (!this->ExchangeGhosts(true, true))
  {
    return false;
  }
  this->IterationsDone = 0;
  this->Lit = this->CanLight;
  return true;
}

bool Solver::GetEnergy(EnergySums& sums)
{
  if (!this->MeasureEnergy(sums))
  {
    return false;
  }
  if (this->Dist)
  {
    double v[3] = { sums.Total, sums.AbsorptionRate, sums.OutflowRate };
    this->Dist->SumAll(v, 3);
    sums.Total = v[0];
    sums.AbsorptionRate = v[1];
    sums.OutflowRate = v[2];
  }
  sums.Total *= this->Scale;
  sums.AbsorptionRate *= this->Scale;
  sums.OutflowRate *= this->Scale;
  return true;
}

namespace
{
// Why a float field of n values (3 per point for the irradiance) cannot be returned, or empty.
std::string FloatRange(const float* v, std::int64_t n, const char* what)
{
  std::int64_t bad = 0;
  float largest = 0.0f;
  for (std::int64_t i = 0; i < n; ++i)
  {
    bad += std::isfinite(v[i]) ? 0 : 1;
    largest = std::max(largest, std::fabs(v[i]));
  }
  std::ostringstream os;
  if (bad > 0)
  {
    os << bad << " " << what << " values would exceed float's range ("
       << std::numeric_limits<float>::max()
       << "); lower SourceStrength (the result is linear in it)";
  }
  else if (largest > 0.0f && largest < std::numeric_limits<float>::min())
  {
    os << "the " << what << " would lie below float's smallest normal ("
       << std::numeric_limits<float>::min() << "; largest value " << largest
       << "); raise SourceStrength (the result is linear in it)";
  }
  return os.str();
}
}

bool Solver::GetFluence(float* out)
{
  if (!this->ReadFluence(out, this->Scale))
  {
    return false;
  }
  const std::int64_t n = this->Scaled.NumberOfPoints();
  this->Error = FloatRange(out, n, "fluence");
  if (this->Error.empty() && n > 0 && *std::max_element(out, out + n) == 0.0f)
  {
    // All zero in float: lit points whose fluence is below float's smallest subnormal?
    std::vector<double> exact(static_cast<std::size_t>(n));
    if (!this->ReadFluence(exact.data(), this->Scale))
    {
      return false;
    }
    const double largest = *std::max_element(exact.begin(), exact.end());
    std::ostringstream os;
    if (largest > 0.0)
    {
      os << "the fluence would lie below float's smallest normal ("
         << std::numeric_limits<float>::min() << "; largest value " << largest
         << "); raise SourceStrength (the result is linear in it)";
    }
    else if (this->Lit && !this->Dist && this->FlushesSmallValues())
    {
      os << "the whole fluence lies below half storage's resolution (values under 6e-8 of the "
            "brightest source flush to 0), so the result would be all zeros; use Precision = "
            "Single";
    }
    else if (this->Lit && !this->Dist)
    {
      // Light was injected where it can stay (a source with finite Ka, an impulse, an initial
      // fluence), so the exact field is positive somewhere: all of it underflowed the state's
      // precision. Distributed, a rank the light has not reached is rightly all zero.
      os << "the fluence would lie below float's smallest normal ("
         << std::numeric_limits<float>::min()
         << ") everywhere: it underflowed the backend's precision; raise SourceStrength (the "
            "result is linear in it)";
    }
    this->Error = os.str();
  }
  return this->Error.empty();
}

bool Solver::GetFluence(double* out)
{
  return this->ReadFluence(out, this->Scale);
}

bool Solver::GetIrradiance(float* out)
{
  if (!this->ReadIrradiance(out, this->Scale))
  {
    return false;
  }
  this->Error = FloatRange(out, 3 * this->Scaled.NumberOfPoints(), "irradiance");
  // A field below float's normals but not zero is still the right answer there (the
  // fluence's check refuses a problem whose whole answer is that small).
  if (!this->Error.empty() && this->Error.find("below") != std::string::npos)
  {
    this->Error.clear();
  }
  return this->Error.empty();
}

} // namespace ld
