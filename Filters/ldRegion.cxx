// SPDX-License-Identifier: BSD-3-Clause
#include "ldRegion.h"

#include "ldAutoContrast.h"
#include "ldMedium.h"
#include "ldProblem.h"
#include "ldSolver.h"
#include "ldSettings.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <utility>

namespace ld
{

void Region::Normalize(
  const float* phi, std::int64_t n, Scale scale, double decades, std::vector<float>& out)
{
  out.assign(static_cast<std::size_t>(n), 0.0f);
  double peak = 0.0;
  for (std::int64_t i = 0; i < n; ++i)
  {
    peak = std::max(peak, static_cast<double>(phi[i]));
  }
  if (!(peak > 0.0))
  {
    return;
  }
  for (std::int64_t i = 0; i < n; ++i)
  {
    const double r = phi[i] / peak;
    if (!(r > 0.0))
    {
      continue;
    }
    const double v = scale == Scale::Linear ? r : 1.0 + std::log10(r) / decades;
    out[i] = static_cast<float>(std::min(1.0, std::max(0.0, v)));
  }
}

void Region::Threshold(
  const std::vector<float>& normalized, double threshold, std::vector<unsigned char>& region)
{
  region.resize(normalized.size());
  const float t = static_cast<float>(threshold);
  for (std::size_t i = 0; i < normalized.size(); ++i)
  {
    region[i] = normalized[i] > 0.0f && normalized[i] >= t ? 1 : 0;
  }
}

void Region::Grow(const float* phi, const int dims[3], const double spacing[3],
  const SeedIndices& seeds, double decay, std::vector<unsigned char>& region, bool spreading)
{
  const std::int64_t stride[3] = { 1, dims[0], static_cast<std::int64_t>(dims[0]) * dims[1] };
  region.assign(static_cast<std::size_t>(stride[2] * dims[2]), 0);
  std::vector<std::int64_t> start;
  for (const auto& c : seeds)
  {
    std::int64_t p = 0;
    bool inside = true;
    for (int a = 0; a < 3; ++a)
    {
      const long long i = std::llround(c[a]);
      inside = inside && i >= 0 && i < dims[a];
      p += inside ? i * stride[a] : 0;
    }
    if (inside)
    {
      start.push_back(p);
    }
  }
  GrowFrom(phi, dims, spacing, start, decay, region, spreading ? &seeds : nullptr);
}

namespace
{
// The distance from a grid point to the nearest of `centres` (continuous indices), at least
// hmin: the centres bucketed in cubes of Cell points, searched ring by ring outward from the
// point's cube until no farther ring can hold a nearer centre. The squared distance to each
// centre is the same expression as a loop over all centres, so the minimum is the same
// number; the cost is that of the centres nearby, not all of them (a relay's frontier has
// thousands).
class NearestCentre
{
public:
  NearestCentre(const int dims[3], const double spacing[3], double hmin, const SeedIndices& centres)
    : Spacing(spacing), Hmin(hmin), Centres(centres)
  {
    for (int a = 0; a < 3; ++a)
    {
      this->Cells[a] = (dims[a] + Cell - 1) / Cell;
    }
    this->Buckets.resize(static_cast<std::size_t>(this->Cells[0]) * this->Cells[1] * this->Cells[2]);
    for (std::size_t n = 0; n < centres.size(); ++n)
    {
      int c[3];
      for (int a = 0; a < 3; ++a)
      {
        c[a] = this->CellOf(centres[n][a], a);
      }
      this->Buckets[this->Flat(c)].push_back(n);
    }
  }

  double operator()(const std::int64_t idx[3]) const
  {
    if (this->Centres.size() <= Few)
    {
      double best = std::numeric_limits<double>::infinity();
      for (const auto& c : this->Centres)
      {
        best = std::min(best, this->Squared(idx, c));
      }
      return std::max(this->Hmin, std::sqrt(best));
    }
    int home[3];
    for (int a = 0; a < 3; ++a)
    {
      home[a] = this->CellOf(static_cast<double>(idx[a]), a);
    }
    const int rings = std::max({ this->Cells[0], this->Cells[1], this->Cells[2] });
    double best = std::numeric_limits<double>::infinity();
    for (int k = 0; k <= rings; ++k)
    {
      this->Ring(idx, home, k, best);
      // A centre in ring k + 1 or beyond lies more than k Cell - 1 points away along some
      // axis (the -1: centres up to half a point outside the grid share the border cubes).
      const double reach = std::max(0.0, (k * Cell - 1.0) * this->Hmin);
      if (best <= reach * reach)
      {
        break;
      }
    }
    return std::max(this->Hmin, std::sqrt(best));
  }

private:
  static constexpr int Cell = 4;
  // Up to this many centres (the seeds, as a rule) a loop over all is cheaper than the rings.
  static constexpr std::size_t Few = 64;

  int CellOf(double x, int a) const
  {
    const int c = static_cast<int>(std::floor(x / Cell));
    return std::min(this->Cells[a] - 1, std::max(0, c));
  }
  std::size_t Flat(const int c[3]) const
  {
    return static_cast<std::size_t>(c[0]) +
      static_cast<std::size_t>(this->Cells[0]) * (c[1] + static_cast<std::size_t>(this->Cells[1]) * c[2]);
  }
  // The centres in the cubes whose Chebyshev distance from `home` is exactly k.
  void Ring(const std::int64_t idx[3], const int home[3], int k, double& best) const
  {
    int c[3];
    for (c[2] = home[2] - k; c[2] <= home[2] + k; ++c[2])
    {
      for (c[1] = home[1] - k; c[1] <= home[1] + k; ++c[1])
      {
        // Off the ring's faces along the other two axes, only its two ends along this one.
        const bool face = std::abs(c[1] - home[1]) == k || std::abs(c[2] - home[2]) == k;
        const int step = face || k == 0 ? 1 : 2 * k;
        for (c[0] = home[0] - k; c[0] <= home[0] + k; c[0] += step)
        {
          bool inside = true;
          for (int a = 0; a < 3; ++a)
          {
            inside = inside && c[a] >= 0 && c[a] < this->Cells[a];
          }
          if (inside)
          {
            for (std::size_t n : this->Buckets[this->Flat(c)])
            {
              best = std::min(best, this->Squared(idx, this->Centres[n]));
            }
          }
        }
      }
    }
  }
  double Squared(const std::int64_t idx[3], const std::array<double, 3>& c) const
  {
    double d2 = 0.0;
    for (int a = 0; a < 3; ++a)
    {
      const double d = (static_cast<double>(idx[a]) - c[a]) * this->Spacing[a];
      d2 += d * d;
    }
    return d2;
  }

  const double* Spacing;
  double Hmin;
  const SeedIndices& Centres;
  int Cells[3];
  std::vector<std::vector<std::size_t>> Buckets;
};
} // namespace

void Region::GrowFrom(const float* phi, const int dims[3], const double spacing[3],
  const std::vector<std::int64_t>& start, double decay, std::vector<unsigned char>& region,
  const SeedIndices* centres)
{
  const std::int64_t stride[3] = { 1, dims[0], static_cast<std::int64_t>(dims[0]) * dims[1] };
  const double hmin = std::min({ spacing[0], spacing[1], spacing[2] });
  // phi_q >= phi_p * exp(-decay h_a / hmin): a ratio per axis, no logarithm per face.
  double floor[3];
  for (int a = 0; a < 3; ++a)
  {
    floor[a] = std::exp(-decay * spacing[a] / hmin);
  }
  // Each point's distance to the nearest seed, computed once when first needed: a point is
  // read as p once and as q by up to six neighbours, each a nearest-centre search.
  std::vector<double> distance(centres ? region.size() : 0, -1.0);
  const SeedIndices none;
  const NearestCentre nearestCentre(dims, spacing, hmin, centres ? *centres : none);
  auto seedDistance = [&](std::int64_t p) {
    double& d = distance[static_cast<std::size_t>(p)];
    if (d < 0.0)
    {
      const std::int64_t idx[3] = { p % stride[1], (p / stride[1]) % dims[1], p / stride[2] };
      d = nearestCentre(idx);
    }
    return d;
  };
  std::vector<std::int64_t> queue;
  std::vector<unsigned char> queued(region.size(), 0);
  for (std::int64_t p : start)
  {
    if (phi[p] > 0.0f && !queued[p])
    {
      region[p] = 1;
      queued[p] = 1;
      queue.push_back(p);
    }
  }
  for (std::size_t next = 0; next < queue.size(); ++next)
  {
    const std::int64_t p = queue[next];
    const std::int64_t idx[3] = { p % stride[1], (p / stride[1]) % dims[1], p / stride[2] };
    const double rp = centres ? seedDistance(p) : 0.0;
    for (int a = 0; a < 3; ++a)
    {
      for (int step = -1; step <= 1; step += 2)
      {
        const std::int64_t j = idx[a] + step;
        const std::int64_t q = p + step * stride[a];
        if (j < 0 || j >= dims[a] || queued[q] || !(phi[q] > 0.0f))
        {
          continue;
        }
        // The spreading allowance: phi_q may be lower by r_p / r_q where q lies further out.
        const double spread =
          centres ? std::min(1.0, rp / seedDistance(q)) : 1.0;
        if (phi[q] >= phi[p] * floor[a] * spread)
        {
          region[q] = 1;
          queued[q] = 1;
          queue.push_back(q);
        }
      }
    }
  }
}

namespace
{
// The points of `last` (in the region) with a face neighbour outside the region that is dark
// in the solve `phi` that lit them: where a relay re-injects the light.
std::vector<std::int64_t> DarkFrontier(const float* phi, const int dims[3],
  const std::vector<unsigned char>& region, const std::vector<unsigned char>& last,
  const std::vector<unsigned char>& onward)
{
  const std::int64_t stride[3] = { 1, dims[0], static_cast<std::int64_t>(dims[0]) * dims[1] };
  const std::int64_t n = stride[2] * dims[2];
  float peak = 0.0f;
  for (std::int64_t i = 0; i < n; ++i)
  {
    peak = std::max(peak, phi[i]);
  }
  const double dark = Region::RelayLevel * peak;
  std::vector<std::int64_t> frontier;
  for (std::int64_t p = 0; p < n; ++p)
  {
    if (!last[p])
    {
      continue;
    }
    const std::int64_t idx[3] = { p % stride[1], (p / stride[1]) % dims[1], p / stride[2] };
    bool found = false;
    for (int a = 0; a < 3 && !found; ++a)
    {
      for (int step = -1; step <= 1 && !found; step += 2)
      {
        const std::int64_t j = idx[a] + step, q = p + step * stride[a];
        found = j >= 0 && j < dims[a] && !region[q] && phi[q] < dark &&
          (onward.empty() || onward[q]);
      }
    }
    if (found)
    {
      frontier.push_back(p);
    }
  }
  return frontier;
}

// The grid points `points` as continuous indices.
SeedIndices Centres(const std::vector<std::int64_t>& points, const int dims[3])
{
  const std::int64_t sy = dims[0], sz = static_cast<std::int64_t>(dims[0]) * dims[1];
  SeedIndices out;
  out.reserve(points.size());
  for (std::int64_t p : points)
  {
    out.push_back({ static_cast<double>(p % sy), static_cast<double>((p / sy) % dims[1]),
      static_cast<double>(p / sz) });
  }
  return out;
}

// The steady fluence of `medium` lit by a unit source at each point of `frontier`.
bool SolveRelay(Solver& solver, const Problem& medium, double tolerance,
  const std::vector<std::int64_t>& frontier, std::vector<float>& phi, std::string& error)
{
  Problem p = medium;
  p.EmissionKind = Emission::Continuous;
  p.InitialFluence.clear();
  p.Sources.clear();
  for (std::int64_t i : frontier)
  {
    p.Sources.push_back({ i, 1.0 });
  }
  const double dt = p.StabilityLimit();
  SteadyOptions options;
  options.Tolerance = tolerance;
  SteadyResult result;
  phi.assign(static_cast<std::size_t>(p.NumberOfPoints()), 0.0f);
  if (!solver.SetProblem(std::move(p), dt) || !solver.SolveSteady(options, result) ||
    !solver.GetFluence(phi.data()))
  {
    error = solver.GetError();
    return false;
  }
  return true;
}
} // namespace

Region::RelayReport Region::Relay(const Problem& medium, Solver& solver, double tolerance,
  const float* phi0, int maxRelays, double decay, const std::vector<unsigned char>& background,
  std::vector<unsigned char>& region, const std::vector<unsigned char>& onward)
{
  RelayReport report;
  std::vector<unsigned char> last = region;
  std::vector<float> lit(phi0, phi0 + medium.NumberOfPoints()), phi;
  for (int k = 0; k < maxRelays; ++k)
  {
    const std::vector<std::int64_t> frontier = DarkFrontier(lit.data(), medium.Dims, region, last, onward);
    if (frontier.empty() || !SolveRelay(solver, medium, tolerance, frontier, phi, report.Error))
    {
      break;
    }
    std::vector<unsigned char> grown(region.size(), 0);
    // Each relay point is a source like a seed: near it the light's spreading falls faster
    // than any decay (ln 2 from one voxel to two).
    const SeedIndices centres = Centres(frontier, medium.Dims);
    GrowFrom(phi.data(), medium.Dims, medium.Spacing, frontier, decay, grown, &centres);
    std::int64_t added = 0, leaked = 0;
    for (std::size_t i = 0; i < grown.size(); ++i)
    {
      grown[i] = grown[i] && !region[i];
      added += grown[i];
      leaked += grown[i] && !background.empty() && background[i] ? 1 : 0;
    }
    if (added == 0)
    {
      break;
    }
    if (leaked > RelayLeakLimit * added)
    {
      report.Leaked = true;
      break;
    }
    for (std::size_t i = 0; i < grown.size(); ++i)
    {
      region[i] = region[i] || grown[i];
    }
    report.Added += added;
    ++report.Relays;
    last.swap(grown);
    lit.swap(phi);
  }
  return report;
}

Region::Overlap Region::Compare(const unsigned char* p, const unsigned char* t, std::int64_t n)
{
  Overlap o;
  for (std::int64_t i = 0; i < n; ++i)
  {
    const bool a = p[i] != 0, b = t[i] != 0;
    o.Predicted += a;
    o.Truth += b;
    o.Common += a && b;
  }
  o.Dice =
    o.Predicted + o.Truth > 0 ? 2.0 * o.Common / static_cast<double>(o.Predicted + o.Truth) : 1.0;
  o.Leak = o.Predicted > 0 ? static_cast<double>(o.Predicted - o.Common) / o.Predicted : 0.0;
  return o;
}

namespace
{
// The census of one face p|q along axis a (q = p + stride[a]).
struct Census
{
  double FlowAll = 0.0, FlowEdge = 0.0;
  std::int64_t Boundary = 0, Open = 0, Dark = 0, AgainstUnlike = 0;
};

void CountFace(const float* phi, const Region::Evidence& e, const std::vector<unsigned char>& region,
  double area, double h, double dark, std::int64_t p, std::int64_t q, Census& c)
{
  double df = e.D0;
  if (!e.D.empty())
  {
    const double dp = e.D[p], dq = e.D[q];
    df = dp + dq > 0.0 ? 2.0 * dp * dq / (dp + dq) : 0.0;
  }
  const bool edge =
    !e.Edge.empty() ? (e.Edge[p] || e.Edge[q]) : (!e.D.empty() && df <= 0.5 * e.D0);
  // Flow through the face: D_f |phi_q - phi_p| / h times its area (anisotropic grids add up).
  const double flow = df * std::abs(static_cast<double>(phi[q]) - phi[p]) / h * area;
  c.FlowAll += flow;
  c.FlowEdge += edge ? flow : 0.0;
  if (region.empty() || region[p] == region[q])
  {
    return;
  }
  ++c.Boundary;
  const std::int64_t outside = region[p] ? q : p;
  c.AgainstUnlike += !e.Like.empty() && !e.Like[outside] ? 1 : 0;
  const bool edgeOutside = !e.Edge.empty() ? e.Edge[outside] != 0 : edge;
  if (edgeOutside || !(e.Like.empty() || e.Like[outside] != 0))
  {
    return;
  }
  ++c.Open;
  c.Dark += phi[outside] < dark ? 1 : 0;
}

void AddAction(Region::Diagnostics& d, const std::string& action)
{
  if (std::find(d.Actions.begin(), d.Actions.end(), action) == d.Actions.end())
  {
    d.Actions.push_back(action);
  }
}

// The causes the diagnostics point at; each names one change.
struct Causes
{
  bool Short = false;     // over 4 % of the region's boundary opens onto the structure
  bool Dark = false;      // ... where the fluence is at single precision's resolution
  bool Medium = false;    // the medium's own decay takes most of the allowed fall
  bool LowKappa = false;  // D inside is below 3 % of D0
  bool OpenWalls = false; // light crosses the walls
  bool Spread = false;    // the region covers background or most of the volume
  bool Strict = false;    // none of these: the criterion is stricter than the light's fall
};

Causes Find(const Region::Evidence& e, bool withRegion, const Region::Diagnostics& d)
{
  Causes c;
  const bool local = e.RegionScale == Region::Scale::Local;
  c.Short = withRegion && d.OpenBoundaryFraction > 0.04;
  c.Dark = c.Short && d.DarkFraction > 0.5;
  // D this low all through the region: the contrast takes the structure's noise for walls.
  c.LowKappa = withRegion && !e.D.empty() && d.RegionDiffusion < 0.03;
  c.Medium = withRegion && local && !c.Dark && d.MediumFall >= 0.7 * e.Decay;
  // A region with no open boundary face and no background point, which ends where the values
  // stop being like the structure's, did not follow the light across the walls.
  const bool sealed = withRegion && d.OpenBoundaryFraction < 0.005 &&
    d.BackgroundFraction < 0.001 && d.UnlikeBoundaryFraction > 0.5;
  // D near D0 all through a region that stops short: the contrast sees no noise, so it sees
  // the walls little more; the light leaves through them.
  c.OpenWalls = (d.EdgeFlowFraction > 0.5 && !sealed) ||
    (c.Short && !c.Dark && !c.Medium && !e.D.empty() && d.RegionDiffusion > 0.8);
  c.Spread = withRegion && (d.BackgroundFraction > 0.1 || d.VolumeFraction > 0.5);
  // A criterion under 5 times the medium's own fall leaves too little for the spreading near
  // the source and at bends, even where no boundary is open yet.
  const bool tight = local && e.Decay < 5.0 * d.MediumFall;
  c.Strict = (c.Short || tight) && !c.Dark && !c.Medium && !c.LowKappa && !c.OpenWalls;
  // A region ending where the structure's values end on over 95 % of its boundary does not end
  // inside the structure: a low D or a steep medium fall there did no harm.
  const bool intact = withRegion && d.UnlikeBoundaryFraction > 0.95;
  c.LowKappa = c.LowKappa && !intact;
  c.Medium = c.Medium && !intact;
  return c;
}

void Advise(const Region::Evidence& e, bool withRegion, Region::Diagnostics& d)
{
  const Causes c = Find(e, withRegion, d);
  const bool local = e.RegionScale == Region::Scale::Local;
  std::vector<std::string> reasons;
  auto say = [&](bool when, const char* reason, std::initializer_list<const char*> actions) {
    if (when)
    {
      reasons.emplace_back(reason);
      for (const char* a : actions)
      {
        AddAction(d, a);
      }
    }
  };
  say(c.OpenWalls, "the light crosses the walls", { "lower GradientContrast" });
  say(c.Spread, "the region covers background or most of the volume",
    { local ? "lower RegionDecay" : "raise RegionThreshold" });
  say(c.Dark && e.DoublePrecision, "the light does not reach further (fluence below 1e-7 of its peak)",
    { "lower AbsorptionCoefficient" });
  say(c.Dark && !e.DoublePrecision,
    "the light does not reach further (fluence at single precision's resolution)",
    { "lower AbsorptionCoefficient", "use Precision Double" });
  say(c.LowKappa, "D inside the structure is below 3 % of D0 (the contrast takes its noise for walls)",
    { "raise GradientContrast" });
  say(c.Medium && !c.LowKappa, "the absorption inside makes the light fall faster than RegionDecay allows",
    { "lower AbsorptionCoefficient" });
  say(c.Strict, local ? "the light goes on, falling faster than RegionDecay allows"
                      : "the fluence falls below RegionThreshold inside the structure",
    { local ? "raise RegionDecay" : "lower RegionThreshold" });
  const bool over = c.OpenWalls || c.Spread;
  const bool shortRegion = c.Short || c.Medium || c.LowKappa || c.Strict;
  if (!over && !shortRegion)
  {
    d.Advice = "ok: the region ends at walls and the light stays inside them";
    return;
  }
  std::string text = over && shortRegion ? "overflow and stops short: "
                                         : (over ? "overflow: " : "stops short: ");
  for (std::size_t i = 0; i < reasons.size(); ++i)
  {
    text += (i ? "; " : "") + reasons[i];
  }
  text += " - ";
  for (std::size_t i = 0; i < d.Actions.size(); ++i)
  {
    text += (i ? ", " : "") + d.Actions[i];
  }
  d.Advice = text;
}
} // namespace

Region::Diagnostics Region::Diagnose(const float* phi, const int dims[3], const double spacing[3],
  const std::vector<unsigned char>& region, const Evidence& e)
{
  Diagnostics out;
  const std::int64_t stride[3] = { 1, dims[0], static_cast<std::int64_t>(dims[0]) * dims[1] };
  const std::int64_t n = stride[2] * dims[2];
  double peak = 0.0;
  for (std::int64_t i = 0; i < n; ++i)
  {
    peak = std::max(peak, static_cast<double>(phi[i]));
  }
  Census c;
  for (std::int64_t p = 0; p < n; ++p)
  {
    const std::int64_t idx[3] = { p % stride[1], (p / stride[1]) % dims[1], p / stride[2] };
    for (int a = 0; a < 3; ++a)
    {
      if (idx[a] + 1 < dims[a])
      {
        const double area = spacing[0] * spacing[1] * spacing[2] / spacing[a];
        CountFace(phi, e, region, area, spacing[a], DarkLevel * peak, p, p + stride[a], c);
      }
    }
  }
  std::int64_t inside = 0, background = 0, interior = 0;
  double logD = 0.0;
  for (std::size_t i = 0; i < region.size(); ++i)
  {
    inside += region[i] ? 1 : 0;
    background += region[i] && !e.Background.empty() && e.Background[i] ? 1 : 0;
    if (region[i] && !e.D.empty() && (e.Edge.empty() || !e.Edge[i]))
    {
      logD += std::log(std::max(e.D[i] / e.D0, 1e-12));
      ++interior;
    }
  }
  out.EdgeFlowFraction = c.FlowAll > 0.0 ? c.FlowEdge / c.FlowAll : 0.0;
  out.BoundaryFaces = c.Boundary;
  out.OpenBoundaryFraction = c.Boundary > 0 ? static_cast<double>(c.Open) / c.Boundary : 0.0;
  out.DarkFraction = c.Open > 0 ? static_cast<double>(c.Dark) / c.Open : 0.0;
  out.UnlikeBoundaryFraction =
    c.Boundary > 0 ? static_cast<double>(c.AgainstUnlike) / c.Boundary : 0.0;
  out.RegionDiffusion = interior > 0 ? std::exp(logD / interior) : 1.0;
  const double hmin = std::min({ spacing[0], spacing[1], spacing[2] });
  out.MediumFall = hmin * std::sqrt(std::max(0.0, e.Absorption) / (out.RegionDiffusion * e.D0));
  out.BackgroundFraction = inside > 0 ? static_cast<double>(background) / inside : 0.0;
  out.VolumeFraction = n > 0 ? static_cast<double>(inside) / n : 0.0;
  if (e.D.empty() && e.Edge.empty())
  {
    out.Advice = "no edges (constant D): the contrast does not apply";
    return out;
  }
  Advise(e, !region.empty(), out);
  return out;
}

void Region::AddRim(const double* scalars, const int dims[3], double seedValue, double wall,
  std::vector<unsigned char>& region)
{
  const std::int64_t stride[3] = { 1, dims[0], static_cast<std::int64_t>(dims[0]) * dims[1] };
  std::vector<std::int64_t> rim;
  for (std::int64_t p = 0; p < static_cast<std::int64_t>(region.size()); ++p)
  {
    if (region[p] || !(std::abs(scalars[p] - seedValue) <= wall))
    {
      continue;
    }
    const std::int64_t idx[3] = { p % stride[1], (p / stride[1]) % dims[1], p / stride[2] };
    bool touches = false;
    for (int a = 0; a < 3 && !touches; ++a)
    {
      touches = (idx[a] > 0 && region[p - stride[a]]) || (idx[a] + 1 < dims[a] && region[p + stride[a]]);
    }
    if (touches)
    {
      rim.push_back(p);
    }
  }
  for (std::int64_t p : rim)
  {
    region[p] = 1;
  }
}

namespace
{
// Where the walls are (the edge-stopping D = 1/(1 + (g/wall)^2) at most 1/2, i.e. g >= wall)
// and which points are like the structure (within the absorption's inner window): the relays'
// way on and the diagnostics' evidence, computed once for both.
void WallsAndLike(const double* scalars, const int dims[3], const double spacing[3],
  const AutoContrast::Estimate& est, std::vector<unsigned char>& edge,
  std::vector<unsigned char>& like)
{
  std::vector<float> unit;
  Medium::EdgeStopping(scalars, dims, spacing, 1.0, est.WallGradient, unit);
  edge.resize(unit.size());
  like.resize(unit.size());
  for (std::size_t i = 0; i < unit.size(); ++i)
  {
    edge[i] = unit[i] <= 0.5f ? 1 : 0;
    like[i] = std::abs(scalars[i] - est.SeedValue) <= est.Window ? 1 : 0;
  }
}

// Where a relay may go on: like the structure and no wall (empty where neither is known).
std::vector<unsigned char> Onward(
  const std::vector<unsigned char>& edge, const std::vector<unsigned char>& like)
{
  std::vector<unsigned char> out(edge.size());
  for (std::size_t i = 0; i < edge.size(); ++i)
  {
    out[i] = !edge[i] && like[i] ? 1 : 0;
  }
  return out;
}

// Points whose value is background: where the automatic absorption is full (beyond 1.5 w)
// and beyond the walls' partial-volume value.
std::vector<unsigned char> BackgroundOf(
  const double* scalars, std::int64_t n, const AutoContrast::Estimate& est)
{
  const double background = std::max(1.5 * est.Window, std::abs(est.EdgeValue - est.SeedValue));
  std::vector<unsigned char> out(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i)
  {
    out[i] = std::abs(scalars[i] - est.SeedValue) > background ? 1 : 0;
  }
  return out;
}
} // namespace

Region::Analysis Region::Analyze(const float* phi, const int dims[3], const double spacing[3],
  const double* scalars, const SeedIndices& seeds, const Settings& s, double kappa)
{
  return Analyze(phi, dims, spacing, scalars, seeds, s, kappa, RelayMedium());
}

Region::Analysis Region::Analyze(const float* phi, const int dims[3], const double spacing[3],
  const double* scalars, const SeedIndices& seeds, const Settings& s, double kappa,
  const RelayMedium& relay)
{
  Analysis out;
  const std::int64_t n = static_cast<std::int64_t>(dims[0]) * dims[1] * dims[2];
  AutoContrast::Estimate est;
  const bool estimated = scalars &&
    AutoContrast::Choose(scalars, dims, spacing, seeds, s.AutomaticRadius, s.SourceRadius, est);
  const std::vector<unsigned char> background =
    estimated ? BackgroundOf(scalars, n, est) : std::vector<unsigned char>();
  const bool local = s.RegionScale == static_cast<int>(Scale::Local);
  const Problem* medium = relay.Medium;
  const bool relays = local && s.RegionRelays > 0 && medium && relay.Backend &&
    medium->Dims[0] == dims[0] && medium->Dims[1] == dims[1] && medium->Dims[2] == dims[2];
  const bool gradient = s.DiffusionMode == Settings::DiffusionGradient;
  const bool diagnose = gradient || s.DiffusionMode == Settings::DiffusionConstant;
  std::vector<unsigned char> edge, like;
  if (estimated && (relays || diagnose))
  {
    WallsAndLike(scalars, dims, spacing, est, edge, like);
  }
  if (local)
  {
    Grow(phi, dims, spacing, seeds, s.RegionDecay, out.Mask, true);
    if (relays)
    {
      out.Relays = Relay(*medium, *relay.Backend, relay.Tolerance, phi, s.RegionRelays,
        s.RegionDecay, background, out.Mask, Onward(edge, like));
    }
    if (estimated)
    {
      AddRim(scalars, dims, est.SeedValue, std::abs(est.EdgeValue - est.SeedValue), out.Mask);
    }
  }
  else
  {
    std::vector<float> normalized;
    Normalize(phi, n, s.RegionScale == 0 ? Scale::Linear : Scale::Logarithmic, s.RegionDecades,
      normalized);
    Threshold(normalized, s.RegionThreshold, out.Mask);
  }
  for (unsigned char m : out.Mask)
  {
    out.Inside += m;
  }
  if (!diagnose)
  {
    return out;
  }
  Evidence e;
  e.D0 = s.DiffusionCoefficient;
  e.RegionScale = static_cast<Scale>(s.RegionScale);
  e.Decay = s.RegionDecay;
  e.Absorption = s.AbsorptionCoefficient;
  e.DoublePrecision = s.Precision == Settings::PrecisionDouble;
  if (scalars && gradient)
  {
    Medium::EdgeStopping(scalars, dims, spacing, s.DiffusionCoefficient, kappa, e.D);
  }
  if (estimated)
  {
    e.Edge = std::move(edge);
    e.Like = std::move(like);
    out.HasWallGradient = true;
    out.WallGradient = est.WallGradient;
    e.Background = background;
  }
  out.HasDiagnostics = true;
  out.Diagnosis = Diagnose(phi, dims, spacing, out.Mask, e);
  return out;
}

} // namespace ld
