// SPDX-License-Identifier: BSD-3-Clause
// The VTK-free core behind the filter, without a pipeline: source placement (ld::Sources), the
// summaries of what the sources inject (ld::SourceSummary), the medium from the settings
// (ld::MediumBuilder), what the settings mean (ld::Settings), the region output (ld::Region)
// and the assembly of per-label runs (ld::Labels). Each check compares with an
// independent reference: a brute-force count over the whole grid, a hand computation on a tiny
// grid, the rule the documentation states.
#include "ldLabels.h"
#include "ldMediumBuilder.h"
#include "ldProblem.h"
#include "ldRegion.h"
#include "ldSettings.h"
#include "ldSolution.h"
#include "ldSources.h"
#include "ldTestProblems.h"
#include "ldTestUtilities.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace
{
using ldtest::Check;

bool Near(double a, double b, double tolerance)
{
  return std::abs(a - b) <= tolerance * std::max(std::abs(a), std::abs(b));
}

// Voxels of the grid within `radius` of c: every voxel of the grid, one by one.
std::map<std::int64_t, int> BruteForceBall(
  const double c[3], const int grid[3], const double spacing[3], double radius)
{
  std::map<std::int64_t, int> voxels;
  for (int k = 0; k < grid[2]; ++k)
  {
    for (int j = 0; j < grid[1]; ++j)
    {
      for (int i = 0; i < grid[0]; ++i)
      {
        const double d[3] = { (i - c[0]) * spacing[0], (j - c[1]) * spacing[1],
          (k - c[2]) * spacing[2] };
        if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= radius * radius)
        {
          voxels[i + grid[0] * (j + static_cast<std::int64_t>(grid[1]) * k)] = 1;
        }
      }
    }
  }
  return voxels;
}

ld::Box WholeBox(const int grid[3])
{
  ld::Box b;
  std::copy(grid, grid + 3, b.Hi);
  return b;
}

void TestBalls(int& failures)
{
  const int grid[3] = { 23, 19, 11 };
  const double spacings[][3] = { { 1.0, 1.0, 1.0 }, { 0.7, 0.7, 1.9 }, { 2.0, 0.5, 1.0 } };
  const double centres[][3] = { { 11.0, 9.0, 5.0 }, { 0.2, 17.6, 3.4 }, { -0.4, -0.3, 10.4 },
    { 6.5, 6.5, 6.5 } };
  for (const auto& h : spacings)
  {
    for (const auto& c : centres)
    {
      for (double r : { 0.9, 2.5, 4.0, 7.3 })
      {
        const ld::SeedIndices seeds = { { c[0], c[1], c[2] } };
        const double dv = h[0] * h[1] * h[2];
        const ld::Sources::Placement p =
          ld::Sources::Place(seeds, grid, h, r, 3.0, dv, WholeBox(grid));
        const std::map<std::int64_t, int> truth = BruteForceBall(c, grid, h, r);
        std::ostringstream what;
        what << "ball r=" << r << " at (" << c[0] << ", " << c[1] << ", " << c[2] << "), spacing "
             << h[0] << "x" << h[1] << "x" << h[2] << ": ";
        bool same = p.Voxels.size() == (truth.empty() ? 1 : truth.size());
        for (const ld::SourceVoxel& v : p.Voxels)
        {
          same = same && (truth.empty() || truth.count(v.Index) == 1);
        }
        Check(same,
          what.str() + "the voxels of a brute-force count (" + std::to_string(truth.size()) + ")",
          failures);
        double total = 0.0;
        for (const ld::SourceVoxel& v : p.Voxels)
        {
          total += v.Rate * dv;
        }
        Check(Near(total, 3.0, 1e-12), what.str() + "rates x voxel volume sum to the strength",
          failures);
      }
    }
  }
}

void TestSeedCounts(int& failures)
{
  const int grid[3] = { 10, 8, 1 };
  const double h[3] = { 1.0, 1.0, 1.0 };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  // Within half a voxel of the grid belongs to it; NaN and infinite coordinates are invalid.
  const ld::SeedIndices seeds = { { -0.5, 0.0, 0.0 }, { -0.51, 3.0, 0.0 }, { 9.5, 7.5, 0.4 },
    { 9.6, 1.0, 0.0 }, { nan, 1.0, 0.0 }, { 2.0, inf, 0.0 }, { 4.4, 2.6, 0.0 },
    { 2.0, 2.0, -0.7 } };
  const ld::Sources::Placement p =
    ld::Sources::Place(seeds, grid, h, 0.0, 1.0, 1.0, WholeBox(grid));
  Check(p.Used == 3 && p.Outside == 3 && p.Invalid == 2,
    "seeds: 3 used, 3 outside (beyond half a voxel), 2 invalid (NaN, inf): got " +
      std::to_string(p.Used) + ", " + std::to_string(p.Outside) + ", " + std::to_string(p.Invalid),
    failures);
  // Radius 0: the nearest voxel, (0, 0), (9, 7) and (4, 3).
  const std::vector<std::int64_t> nearest = { 0, 4 + 10 * 3, 9 + 10 * 7 };
  bool ok = p.Voxels.size() == nearest.size();
  for (std::size_t i = 0; ok && i < nearest.size(); ++i)
  {
    ok = p.Voxels[i].Index == nearest[i] && p.Voxels[i].Rate == 1.0;
  }
  Check(ok, "radius 0: each seed into its nearest voxel, sorted by index", failures);
}

void TestOverlaps(int& failures)
{
  const int grid[3] = { 16, 14, 9 };
  const double h[3] = { 0.8, 0.8, 1.5 };
  const double dv = h[0] * h[1] * h[2];
  const double r = 2.6, strength = 1.7;
  const ld::SeedIndices seeds = { { 7.2, 6.1, 4.0 }, { 8.0, 6.6, 4.4 }, { 7.2, 6.1, 4.0 },
    { 2.0, 3.0, 1.0 } };
  const ld::Sources::Placement p =
    ld::Sources::Place(seeds, grid, h, r, strength, dv, WholeBox(grid));
  // The reference: each seed's ball by brute force, its rates added in seed order.
  std::map<std::int64_t, double> expected;
  for (const auto& c : seeds)
  {
    const std::map<std::int64_t, int> ball = BruteForceBall(c.data(), grid, h, r);
    const double rate = strength / (static_cast<double>(ball.size()) * dv);
    for (const auto& v : ball)
    {
      expected[v.first] += rate;
    }
  }
  bool ok = p.Voxels.size() == expected.size() && p.Used == 4;
  std::size_t i = 0;
  for (const auto& e : expected)
  {
    ok = ok && p.Voxels[i].Index == e.first && p.Voxels[i].Rate == e.second;
    ++i;
  }
  Check(ok, "overlapping balls: one entry per voxel, the rates of all seeds added in seed order",
    failures);

  // Split along y in two boxes: together they hold the same voxels and the same bits.
  ld::Box lower = WholeBox(grid), upper = WholeBox(grid);
  lower.Hi[1] = 6;
  upper.Lo[1] = 6;
  std::map<std::int64_t, double> pieces;
  for (const ld::Box& b : { lower, upper })
  {
    const int nx = b.Hi[0] - b.Lo[0], ny = b.Hi[1] - b.Lo[1];
    for (const ld::SourceVoxel& v : ld::Sources::Place(seeds, grid, h, r, strength, dv, b).Voxels)
    {
      const int li = static_cast<int>(v.Index % nx), lj = static_cast<int>((v.Index / nx) % ny),
                lk = static_cast<int>(v.Index / (static_cast<std::int64_t>(nx) * ny));
      pieces[(li + b.Lo[0]) + grid[0] * ((lj + b.Lo[1]) + grid[1] * (lk + b.Lo[2]))] = v.Rate;
    }
  }
  Check(pieces == expected, "two boxes of a split keep between them every voxel, bit for bit",
    failures);
  const ld::Sources::Placement none =
    ld::Sources::Place(seeds, grid, h, r, strength, dv, ld::Box());
  Check(none.Voxels.empty() && none.Used == 4, "an empty box keeps no voxel but counts the seeds",
    failures);
}

void TestSummary(int& failures)
{
  ld::Problem problem;
  ldtest::SetGrid(problem, 6, 5, 4, 0.5, 2.0, 1.0); // voxel volume 1
  problem.Sources = { { 1 + 6 * (2 + 5 * 1), 3.0 }, { 4 + 6 * (3 + 5 * 2), 5.0 } };
  problem.InitialFluence.assign(6 * 5 * 4, 0.0f);
  problem.InitialFluence[0 + 6 * (4 + 5 * 3)] = 7.0f;
  // The problem covers the box from (10, 20, 30) of a larger grid; this rank owns x < 12.
  ld::Box local, owned;
  const int lo[3] = { 10, 20, 30 };
  for (int a = 0; a < 3; ++a)
  {
    local.Lo[a] = owned.Lo[a] = lo[a];
    local.Hi[a] = owned.Hi[a] = lo[a] + problem.Dims[a];
  }
  owned.Hi[0] = 12;
  const ld::SourceSummary s = ld::SourceSummary::Measure(problem, local, owned);
  const ld::Box b = s.Bounds();
  Check(b.Lo[0] == 10 && b.Hi[0] == 15 && b.Lo[1] == 22 && b.Hi[1] == 25 && b.Lo[2] == 31 &&
      b.Hi[2] == 34,
    "summary: the bounds of sources and initial fluence, in whole-grid indices", failures);
  Check(s.Maximum == 7.0, "summary: the largest rate or initial fluence", failures);
  // Owned: the source at x = 11 and the initial fluence at x = 10; not the source at x = 14.
  Check(
    s.Sums[0] == 3.0 && s.Sums[1] == 7.0, "summary: energies of the owned points only", failures);
  Check(s.InjectedRate(ld::Emission::Continuous) == 3.0 &&
      s.InjectedAtStart(ld::Emission::Continuous) == 7.0 &&
      s.InjectedRate(ld::Emission::Impulse) == 0.0 &&
      s.InjectedAtStart(ld::Emission::Impulse) == 10.0,
    "summary: an impulse injects its sources at tau = 0, continuous emission per unit tau",
    failures);
  const ld::SourceSummary empty = ld::SourceSummary::Measure(ld::Problem(), ld::Box(), ld::Box());
  Check(empty.Bounds().IsEmpty() && empty.Maximum == 0.0, "summary: nothing gives an empty box",
    failures);
}

ld::Problem Grid(int nx, int ny, int nz, double h)
{
  ld::Problem p;
  ldtest::SetGrid(p, nx, ny, nz, h, h, h);
  return p;
}

// Edge-stopping D from the image gradient, D0 = 2, with contrast kappa (0: from the image), on
// the 3 x 2 grid of spacing 2 of TestEdgeStopping.
ld::Settings GradientSettings(double kappa)
{
  ld::Settings s;
  s.DiffusionMode = ld::Settings::DiffusionGradient;
  s.DiffusionCoefficient = 2.0;
  s.GradientContrast = kappa;
  return s;
}

std::string Build(const ld::Settings& s, const std::vector<double>& scalars, ld::Problem& p,
  ld::MediumBuilder::Choice& choice, const ld::SeedIndices& seeds = ld::SeedIndices())
{
  ld::PointField d, ka;
  return ld::MediumBuilder::Build(s, scalars.data(), seeds, d, ka, p, choice);
}

void TestEdgeStopping(int& failures)
{
  // 3 x 2 x 1 points, spacing 2; D0 = 2, kappa = 5. Central differences inside, one-sided on
  // the faces, the z axis (one point) skipped:
  //   s = 0 10 30      gx = 5 7.5 10       gy = 20 20 20
  //       40 50 70          5 7.5 10
  // D = D0 / (1 + (gx^2 + gy^2) / kappa^2).
  ld::Settings s = GradientSettings(5.0);
  const std::vector<double> scalars = { 0, 10, 30, 40, 50, 70 };
  ld::Problem p = Grid(3, 2, 1, 2.0);
  ld::MediumBuilder::Choice choice;
  const std::string error = Build(s, scalars, p, choice);
  const double gx[3] = { 5.0, 7.5, 10.0 };
  bool ok = error.empty() && p.DField.size() == 6;
  for (int i = 0; ok && i < 6; ++i)
  {
    const double g2 = gx[i % 3] * gx[i % 3] + 20.0 * 20.0;
    ok = Near(p.D(i), 2.0 / (1.0 + g2 / 25.0), 1e-6);
  }
  Check(ok, "edge stopping: D from the hand-computed gradients of a 3 x 2 grid", failures);
  Check(
    choice.GradientContrast == 5.0, "edge stopping: the kappa used is GradientContrast", failures);

  s.DiffusionMode = ld::Settings::DiffusionConstant;
  ld::Problem c = Grid(3, 2, 1, 2.0);
  Check(Build(s, scalars, c, choice).empty() && c.DField.empty() && c.DConstant == 2.0 &&
      c.AbsorptionKind == ld::Absorption::Constant && c.KaConstant == 3e-4,
    "constant D and the default constant Ka, without fields", failures);

  s.DiffusionMode = ld::Settings::DiffusionTransferFunction;
  s.DiffusionTF.AddPoint(60.0, 0.5);
  s.DiffusionTF.AddPoint(20.0, 1.5); // out of order: sorted by the build
  ld::Problem t = Grid(3, 2, 1, 2.0);
  const float expectedTF[6] = { 1.5f, 1.5f, 1.25f, 1.0f, 0.75f, 0.5f };
  Check(Build(s, scalars, t, choice).empty() &&
      std::equal(t.DField.begin(), t.DField.end(), expectedTF),
    "transfer function: piecewise linear, clamped outside its points", failures);
  Check(s.DiffusionTF.GetPoints().front().first == 60.0,
    "transfer function: the settings' own points are left as given", failures);
}

void TestMessages(int& failures)
{
  const std::vector<double> scalars(8, 1.0);
  ld::MediumBuilder::Choice choice;
  ld::Settings s;
  s.DiffusionMode = ld::Settings::DiffusionConstant;
  s.DiffusionCoefficient = -1.0;
  s.AbsorptionMode = ld::Settings::AbsorptionAlbedo;
  s.Albedo = 1.5;
  ld::Problem p = Grid(2, 2, 2, 1.0);
  const std::string first = Build(s, scalars, p, choice);
  Check(first == "DiffusionCoefficient is -1; it must be finite and >= 0.",
    "two mistakes: D0 is named first (got \"" + first + "\")", failures);
  s.DiffusionCoefficient = 1.0;
  const std::string second = Build(s, scalars, p, choice);
  Check(second == "Albedo is 1.5; it must lie in [0, 1].",
    "then the albedo (got \"" + second + "\")", failures);

  s = ld::Settings();
  s.DiffusionMode = ld::Settings::DiffusionArray;
  ld::PointField d, ka;
  const std::string missing = ld::MediumBuilder::Build(s, nullptr, {}, d, ka, p, choice);
  Check(missing == "No point array selected for diffusion coefficient (input array 1).",
    "array mode without an array (got \"" + missing + "\")", failures);
  d.Selected = d.Usable = true;
  d.Name = "D";
  d.Values.assign(8, 1.0f);
  d.Invalid = 2;
  const std::string bad = ld::MediumBuilder::Build(s, nullptr, {}, d, ka, p, choice);
  Check(bad == "The diffusion coefficient array \"D\" has 2 negative or non-finite values.",
    "array mode with bad values (got \"" + bad + "\")", failures);
  d.Invalid = 0;
  Check(ld::MediumBuilder::Build(s, nullptr, {}, d, ka, p, choice).empty() && p.DField.size() == 8,
    "array mode: the values move into the problem", failures);

  s = ld::Settings();
  s.DiffusionMode = 7;
  const std::string unknown = Build(s, scalars, p, choice);
  Check(unknown == "Unknown DiffusionMode 7.", "unknown mode (got \"" + unknown + "\")", failures);
}

void TestAutomaticMedium(int& failures)
{
  // Along x: the seeded structure (0) up to i = 19, a wall (100) to i = 24, then 300. The
  // automatic absorption keeps AbsorptionCoefficient inside and puts 10 D0 / h^2 well past the
  // wall's value; kappa becomes a third of a hundredth of the wall gradient (no noise at all).
  const int n = 40;
  const double h = 0.5;
  std::vector<double> scalars(n);
  for (int i = 0; i < n; ++i)
  {
    scalars[i] = i < 20 ? 0.0 : (i < 25 ? 100.0 : 300.0);
  }
  ld::Settings s;
  s.AutomaticContrast = true;
  s.AutomaticAbsorption = true;
  ld::Problem p = Grid(n, 1, 1, h);
  ld::MediumBuilder::Choice choice;
  const std::string none = Build(s, scalars, p, choice);
  Check(none.find("connect seed points") != std::string::npos,
    "automatic medium without seeds is refused", failures);
  const std::string error = Build(s, scalars, p, choice, { { 10.0, 0.0, 0.0 } });
  const double wallGradient = 100.0 / (2.0 * h);
  Check(error.empty() && Near(choice.GradientContrast, 0.01 * wallGradient / 3.0, 1e-12) &&
      choice.Estimate.SeedValue == 0.0 && choice.Estimate.EdgeValue == 100.0,
    "automatic contrast: kappa, the structure's and the wall's values", failures);
  Check(p.AbsorptionKind == ld::Absorption::Field && p.KaField.size() == n &&
      static_cast<float>(p.Ka(5)) == static_cast<float>(3e-4) &&
      static_cast<float>(p.Ka(35)) == static_cast<float>(10.0 * 1.0 / (h * h)),
    "automatic absorption: AbsorptionCoefficient inside, 10 D0 / h^2 outside", failures);
}

void TestSettings(int& failures)
{
  ld::Settings s;
  const int dims[3] = { 41, 37, 25 };
  Check(s.Iterations(dims) == 421, "automatic iterations: (41 / 2)^2 rounded up", failures);
  const int small[3] = { 5, 5, 5 };
  Check(s.Iterations(small) == 100 && s.SteadyIterations(small) == 200 &&
      s.SteadyIterations(dims) == 820,
    "automatic iterations: at least 100 steps, 200 or 20 x the largest dimension for CG", failures);
  s.NumberOfIterations = 100;
  s.IterationsPerTimeStep = 30;
  const std::vector<double> steps = s.TimeSteps(dims);
  Check(steps == std::vector<double>({ 0, 30, 60, 90, 100 }), "time steps up to the last iteration",
    failures);
  s.Solver = ld::Settings::SolverSteadyState;
  Check(s.TimeSteps(dims).empty(), "no time steps for a steady state", failures);

  double dt = -1.0;
  Check(s.ChooseTimeStep(0.25, dt).empty() && dt == 0.9 * 0.25, "time step: 0.9 of the limit",
    failures);
  s.TimeStepMode = ld::Settings::TimeStepModeExplicit;
  s.TimeStep = 0.3;
  dt = -1.0;
  const std::string over = s.ChooseTimeStep(0.25, dt);
  Check(over.find("exceeds the stability limit 0.25") != std::string::npos && dt == -1.0,
    "time step: an explicit step over the limit is refused", failures);
  s.TimeStepMode = ld::Settings::TimeStepModeFraction;
  Check(s.ChooseTimeStep(std::numeric_limits<double>::infinity(), dt).find("D is zero") == 0,
    "time step: no fraction of an infinite limit", failures);
  s.RegionThreshold = 1.5;
  Check(!s.CheckRegion().empty() && s.CheckIterations().empty(), "region threshold over 1 refused",
    failures);
  s.RegionThreshold = 0.5;
  s.NumberOfIterations = -2;
  Check(s.CheckRegion().empty() && s.CheckIterations().find("NumberOfIterations is -2") == 0,
    "negative iterations refused", failures);
}
}

void TestLabels(int& failures)
{
  ld::Labels::Groups groups;
  Check(ld::Labels::Group({ 2, 1, 2, 3 }, groups).empty() && groups.size() == 3 &&
      groups[1] == std::vector<std::int64_t>({ 1 }) &&
      groups[2] == std::vector<std::int64_t>({ 0, 2 }) &&
      groups[3] == std::vector<std::int64_t>({ 3 }),
    "labels: seeds grouped by label, in seed order", failures);
  const std::string zero = ld::Labels::Group({ 4, 0 }, groups);
  Check(
    zero.find("Seed 1 has label 0;") == 0, "labels: 0 is refused (got \"" + zero + "\")", failures);
  Check(!ld::Labels::Group({ 1LL << 40 }, groups).empty(), "labels: beyond an int is refused",
    failures);
  Check(ld::Labels::Group({}, groups) == "No seed points: the seed label array is empty.",
    "labels: none", failures);

  // Two labels on four points, linear scale: each fluence normalised by its own maximum.
  //   label 1: 4 2 0 1   -> 1    0.5 0 0.25
  //   label 7: 1 3 0 0   -> 1/3  1   0 0
  ld::Settings s;
  s.RegionScale = 0;
  s.RegionThreshold = 0.3;
  ld::Labels labels(4, true, s);
  const float phi1[4] = { 4, 2, 0, 1 }, phi7[4] = { 1, 3, 0, 0 };
  const float e1[12] = { 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1 };
  labels.Add(1, phi1, e1);
  labels.Add(7, phi7, nullptr);
  float sum[4], e[12];
  labels.GetFluence(sum);
  labels.GetIrradiance(e);
  Check(sum[0] == 5 && sum[1] == 5 && sum[2] == 0 && sum[3] == 1 && std::equal(e, e + 12, e1),
    "labels: fluences and irradiances summed", failures);
  Check(labels.GetDominant() == std::vector<int>({ 1, 7, 0, 0 }),
    "labels: the dominant label reaches the threshold (0.25 at the last point does not)", failures);
  unsigned char region[4];
  Check(labels.GetRegion(region) == 2 && region[0] == 1 && region[1] == 1 && region[2] == 0 &&
      region[3] == 0,
    "labels: the region is where a label dominates", failures);
}

void TestRegion(int& failures)
{
  // Linear scale, threshold 0.5: the points with at least half the peak.
  const int dims[3] = { 5, 1, 1 };
  const double h[3] = { 1.0, 1.0, 1.0 };
  const float phi[5] = { 1, 4, 8, 4, 1 };
  ld::Settings s;
  s.RegionScale = 0;
  s.RegionThreshold = 0.5;
  s.DiffusionMode = ld::Settings::DiffusionConstant;
  const ld::Region::Analysis a = ld::Region::Analyze(phi, dims, h, nullptr, {}, s, 1.0);
  Check(a.Mask == std::vector<unsigned char>({ 0, 1, 1, 1, 0 }) && a.Inside == 3,
    "region: the points at or over half the peak", failures);
  Check(
    a.HasDiagnostics && !a.HasWallGradient && a.Diagnosis.Advice.find("no edges (constant D)") == 0,
    "region: a constant D without scalars has no edges to diagnose", failures);
  // Logarithmic, 4 decades, threshold 0.75: within one decade of the peak.
  s.RegionScale = 1;
  s.RegionThreshold = 0.75;
  s.DiffusionMode = ld::Settings::DiffusionTransferFunction;
  const float decades[5] = { 1e-3f, 0.05f, 1.0f, 0.2f, 0.09f };
  const ld::Region::Analysis b = ld::Region::Analyze(decades, dims, h, nullptr, {}, s, 1.0);
  Check(b.Mask == std::vector<unsigned char>({ 0, 0, 1, 1, 0 }) && !b.HasDiagnostics,
    "region: logarithmic scale; no diagnostics for a transfer-function D", failures);
}

void TestImageContrast(int& failures)
{
  // GradientContrast = 0: kappa is the median |grad s| over the points where it is not 0. On
  // the 3 x 2 grid of TestEdgeStopping |grad s|^2 = gx^2 + 20^2 with gx = 5, 7.5, 10 in each
  // row: six values, whose upper median is sqrt(7.5^2 + 20^2).
  ld::Settings s = GradientSettings(0.0);
  const std::vector<double> scalars = { 0, 10, 30, 40, 50, 70 };
  const double k2 = 7.5 * 7.5 + 20.0 * 20.0;
  ld::Problem p = Grid(3, 2, 1, 2.0);
  ld::MediumBuilder::Choice choice;
  const std::string error = Build(s, scalars, p, choice);
  Check(error.empty() && Near(choice.GradientContrast, std::sqrt(k2), 1e-15),
    "GradientContrast 0: kappa is the median gradient magnitude", failures);
  const double gx[3] = { 5.0, 7.5, 10.0 };
  bool ok = error.empty() && p.DField.size() == 6;
  for (int i = 0; ok && i < 6; ++i)
  {
    ok = Near(p.D(i), 2.0 / (1.0 + (gx[i % 3] * gx[i % 3] + 400.0) / k2), 1e-6);
  }
  Check(ok, "GradientContrast 0: D from the hand-computed gradients and that kappa", failures);

  // Other units, the same medium: s x 1000 and s / 255 give the same D (to float rounding).
  for (double factor : { 1000.0, 1.0 / 255.0 })
  {
    std::vector<double> scaled(scalars);
    for (double& v : scaled)
    {
      v *= factor;
    }
    ld::Problem q = Grid(3, 2, 1, 2.0);
    ld::MediumBuilder::Choice c;
    bool same = Build(s, scaled, q, c).empty() && q.DField.size() == 6 &&
      Near(c.GradientContrast, factor * std::sqrt(k2), 1e-14);
    for (int i = 0; same && i < 6; ++i)
    {
      same = Near(q.D(i), p.D(i), 1e-7);
    }
    Check(same, "GradientContrast 0: the scalars times " + std::to_string(factor) +
        " give the same D, and kappa times that factor", failures);
  }

  // A constant image has no gradient: D = D0 everywhere, with a kappa that is still valid.
  ld::Problem flat = Grid(3, 2, 1, 2.0);
  ld::MediumBuilder::Choice c;
  const std::vector<double> constant(6, 7.0);
  ok = Build(s, constant, flat, c).empty() && c.GradientContrast > 0.0;
  for (int i = 0; ok && i < 6; ++i)
  {
    ok = flat.D(i) == 2.0;
  }
  Check(ok, "GradientContrast 0 on a constant image: D = D0", failures);

  // Still refused: negative and non-finite; and on several ranks (one process's median).
  s.GradientContrast = -1.0;
  ld::Problem bad = Grid(3, 2, 1, 2.0);
  Check(Build(s, scalars, bad, c).find("GradientContrast is -1") != std::string::npos,
    "a negative GradientContrast is refused", failures);
  s.GradientContrast = 0.0;
  Check(s.CheckDistributed().find("GradientContrast") != std::string::npos,
    "GradientContrast 0 is refused on several ranks", failures);
  s.GradientContrast = 25.0;
  Check(s.CheckDistributed().empty(), "an explicit GradientContrast runs on several ranks", failures);
}

void TestBrightness(int& failures)
{
  // 1 + log10(phi / peak) / 4, clamped to [0, 1]: 1e-5 is 5 decades down (0), 1e-2 is 2 (0.5).
  const float phi[5] = { 0.0f, 1e-5f, 1e-2f, 1.0f, 2.0f };
  float out[5];
  ld::Solution::LogNormalise(phi, 5, 2.0, 4.0, out);
  const double expected[5] = { 0.0, 0.0, 1.0 + std::log10(0.005) / 4.0, 1.0 + std::log10(0.5) / 4.0,
    1.0 };
  bool ok = true;
  for (int i = 0; i < 5; ++i)
  {
    ok = ok && std::abs(out[i] - expected[i]) <= 1e-7;
  }
  Check(ok, "Brightness: 1 + log10(phi / peak) / decades, clamped to [0, 1]", failures);
  ld::Solution::LogNormalise(phi, 5, 0.0, 4.0, out);
  Check(out[3] == 0.0f && out[4] == 0.0f, "Brightness with no light: 0 everywhere", failures);
  ld::Settings s;
  s.ComputeBrightness = true;
  s.BrightnessDecades = 0.0;
  Check(s.CheckChoices().find("BrightnessDecades") != std::string::npos,
    "BrightnessDecades 0 is refused", failures);
}

int TestLightDiffusionCore(int, char*[])
{
  int failures = 0;
  TestBalls(failures);
  TestSeedCounts(failures);
  TestOverlaps(failures);
  TestSummary(failures);
  TestEdgeStopping(failures);
  TestMessages(failures);
  TestAutomaticMedium(failures);
  TestSettings(failures);
  TestLabels(failures);
  TestRegion(failures);
  TestImageContrast(failures);
  TestBrightness(failures);
  std::printf("%d failure(s)\n", failures);
  return failures == 0 ? 0 : 1;
}
