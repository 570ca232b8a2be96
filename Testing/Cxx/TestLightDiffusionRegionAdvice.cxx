// SPDX-License-Identifier: BSD-3-Clause
// ld::Region::Diagnose on synthetic fields whose right advice is known by construction: a slab
// along x (h = 1) whose fluence, D, walls, background and region are set by
// hand so that exactly one cause (or two) explains where the region ends.
// Geometry: 24 x 4 x 2 points; the structure for x < 12, a wall across the slab at x = 12,
// background (unlike the structure, fully absorbing, dark) beyond it.
#include "ldRegion.h"
#include "ldTestUtilities.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

namespace
{
const int Dims[3] = { 24, 4, 2 };
const double H[3] = { 1.0, 1.0, 1.0 };
const int N = 24 * 4 * 2;

struct Field
{
  std::vector<float> Phi = std::vector<float>(N, 1.0f);
  std::vector<unsigned char> Region = std::vector<unsigned char>(N, 0);
  ld::Region::Evidence E;
};

// f(i, j, k) for every point, in VTK order.
template <class T>
void Fill(std::vector<T>& v, const std::function<T(int, int, int)>& f)
{
  v.resize(N);
  for (int k = 0; k < Dims[2]; ++k)
    for (int j = 0; j < Dims[1]; ++j)
      for (int i = 0; i < Dims[0]; ++i)
      {
        v[i + Dims[0] * (j + Dims[1] * k)] = f(i, j, k);
      }
}

// D0 = 1, D = d in the structure, 1e-3 at the wall, 1 beyond; the fluence exp(-fall x) up to
// the wall, 0 beyond; the region x < end.
Field Slab(double d, double fall, int end)
{
  Field f;
  Fill<float>(f.E.D, [d](int i, int, int) {
    return i == 12 ? 1e-3f : (i < 12 ? static_cast<float>(d) : 1.0f);
  });
  Fill<unsigned char>(f.E.Edge, [](int i, int, int) { return i == 12 ? 1 : 0; });
  Fill<unsigned char>(f.E.Like, [](int i, int, int) { return i < 12 ? 1 : 0; });
  Fill<unsigned char>(f.E.Background, [](int i, int, int) { return i > 12 ? 1 : 0; });
  Fill<float>(f.Phi,
    [fall](int i, int, int) { return i <= 12 ? static_cast<float>(std::exp(-fall * i)) : 0.0f; });
  Fill<unsigned char>(f.Region, [end](int i, int, int) { return i < end ? 1 : 0; });
  f.E.Absorption = 3e-4;
  return f;
}

bool Has(const ld::Region::Diagnostics& d, const std::string& action)
{
  return std::find(d.Actions.begin(), d.Actions.end(), action) != d.Actions.end();
}

bool Says(const ld::Region::Diagnostics& d, const std::string& verdict,
  const std::vector<std::string>& actions)
{
  std::vector<std::string> a = d.Actions, b = actions;
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  return d.Advice.compare(0, verdict.size() + 1, verdict + ":") == 0 && a == b;
}

ld::Region::Diagnostics Run(const Field& f)
{
  return ld::Region::Diagnose(f.Phi.data(), Dims, H, f.Region, f.E);
}

std::string Show(const ld::Region::Diagnostics& d)
{
  return " (\"" + d.Advice + "\"; open " + std::to_string(d.OpenBoundaryFraction) + ", dark " +
    std::to_string(d.DarkFraction) + ", D " + std::to_string(d.RegionDiffusion) + ", fall " +
    std::to_string(d.MediumFall) + ", edge flow " + std::to_string(d.EdgeFlowFraction) +
    ", background " + std::to_string(d.BackgroundFraction) + ")";
}
}

int TestLightDiffusionRegionAdvice(int, char*[])
{
  int failures = 0;
  {
    // The region fills the structure up to its wall: every boundary face is walled.
    const auto d = Run(Slab(0.2, 0.02, 12));
    ldtest::Check(Says(d, "ok", {}) && d.OpenBoundaryFraction == 0.0,
      "a region that ends at the wall is ok" + Show(d), failures);
  }
  {
    // It ends at x = 6 where the fluence drops to 1e-9 of its peak: the light does not reach.
    Field f = Slab(0.2, 0.02, 6);
    Fill<float>(f.Phi, [](int i, int, int) { return i < 6 ? std::exp(-0.02f * i) : 1e-9f; });
    auto d = Run(f);
    ldtest::Check(Says(d, "stops short", { "lower AbsorptionCoefficient", "use Precision Double" }) &&
        d.DarkFraction == 1.0,
      "a region ending where the fluence is below 1e-7 of its peak" + Show(d), failures);
    f.E.DoublePrecision = true;
    d = Run(f);
    ldtest::Check(Says(d, "stops short", { "lower AbsorptionCoefficient" }),
      "the same in double precision asks for less absorption only" + Show(d), failures);
  }
  {
    // D = 1e-3 D0 inside (below 3 %): the contrast is too low; sqrt(Ka/D) = 0.55 per voxel.
    const auto d = Run(Slab(1e-3, 0.55, 3));
    ldtest::Check(Says(d, "stops short", { "raise GradientContrast" }),
      "D suppressed inside the structure: raise the contrast" + Show(d), failures);
  }
  {
    // D = 0.2 D0 and Ka = 0.3: sqrt(Ka/D) = 1.2 per voxel, the absorption is too high.
    Field f = Slab(0.2, 1.2, 3);
    f.E.Absorption = 0.3;
    const auto d = Run(f);
    ldtest::Check(Says(d, "stops short", { "lower AbsorptionCoefficient" }),
      "absorption inside faster than RegionDecay allows: lower it" + Show(d), failures);
  }
  {
    // The medium lets light on (sqrt(Ka/D) = 0.04) but the criterion allows 0.1 per voxel
    // only: the region ended where the fall is 0.15 (near a source, say).
    Field f = Slab(0.2, 0.15, 6);
    f.E.Decay = 0.1;
    auto d = Run(f);
    ldtest::Check(Says(d, "stops short", { "raise RegionDecay" }),
      "a criterion stricter than the light's fall: raise RegionDecay" + Show(d), failures);
    // No open face yet, but RegionDecay 0.15 is under 5 times the medium's fall of 0.039.
    Field g = Slab(0.2, 0.02, 12);
    g.E.Decay = 0.15;
    d = Run(g);
    ldtest::Check(Says(d, "stops short", { "raise RegionDecay" }),
      "a criterion leaving no room above the medium's fall: raise RegionDecay" + Show(d), failures);
    g.E.Decay = 0.25;
    d = Run(g);
    ldtest::Check(Says(d, "ok", {}), "... and ok above 5 times it" + Show(d), failures);
    f.E.RegionScale = ld::Region::Scale::Linear;
    d = Run(f);
    ldtest::Check(Says(d, "stops short", { "lower RegionThreshold" }),
      "the same with a threshold on phi / max phi: lower RegionThreshold" + Show(d), failures);
  }
  {
    // The same stop with D = D0 all through the region: a contrast that sees no noise sees
    // little of the walls either, so the light leaves through them.
    const auto d = Run(Slab(1.0, 0.15, 6));
    ldtest::Check(Says(d, "overflow and stops short", { "lower GradientContrast" }),
      "a region stopping short with D = D0 inside: lower the contrast" + Show(d), failures);
  }
  {
    // Walls at x = 8, 9 whose D is D0 (an open contrast): the light falls by 6 decades across
    // them and is flat elsewhere, so all the flow crosses walls; the region ends at the wall.
    Field f = Slab(1.0, 0.0, 8);
    Fill<float>(f.E.D, [](int, int, int) { return 1.0f; });
    Fill<unsigned char>(f.E.Edge, [](int i, int, int) { return i == 8 || i == 9 ? 1 : 0; });
    Fill<float>(f.Phi, [](int i, int, int) { return i < 8 ? 1.0f : (i < 10 ? 1e-3f : 1e-6f); });
    const auto d = Run(f);
    ldtest::Check(Says(d, "overflow", { "lower GradientContrast" }) && d.EdgeFlowFraction > 0.99,
      "light flow through walls: lower the contrast" + Show(d), failures);
    // The same where the structure ends at the walls (nothing like it beyond x = 8): the
    // region holds no background, no boundary face is open and it ends where the structure
    // does, so the light crossed the walls without harm: ok.
    Fill<unsigned char>(f.E.Like, [](int i, int, int) { return i < 8 ? 1 : 0; });
    const auto sealed = Run(f);
    ldtest::Check(Says(sealed, "ok", {}) && sealed.UnlikeBoundaryFraction == 1.0,
      "light through walls, region sealed where the structure ends: ok" + Show(sealed), failures);
    // One region point in the background is the light's doing: overflow again.
    Fill<unsigned char>(f.E.Background, [](int i, int j, int k) {
      return i > 12 || (i == 0 && j == 0 && k == 0) ? 1 : 0;
    });
    const auto leaked = Run(f);
    ldtest::Check(Says(leaked, "overflow", { "lower GradientContrast" }),
      "light through walls, a region point in the background: lower the contrast" + Show(leaked),
      failures);
  }
  {
    // Background also at j >= 2 beside the structure; the region x < 12 covers it (half its
    // points) and ends at the wall: lower RegionDecay.
    Field f = Slab(0.2, 0.02, 12);
    Fill<unsigned char>(f.E.Background, [](int i, int j, int) { return i > 12 || j >= 2 ? 1 : 0; });
    Fill<unsigned char>(f.E.Like, [](int i, int j, int) { return i < 12 && j < 2 ? 1 : 0; });
    auto d = Run(f);
    ldtest::Check(Says(d, "overflow", { "lower RegionDecay" }) && d.BackgroundFraction == 0.5,
      "a region over background: lower RegionDecay" + Show(d), failures);
    // Both at once: the same, ending at x = 6 in the dark within the structure.
    Fill<float>(f.Phi, [](int i, int, int) { return i < 6 ? 1.0f : 1e-9f; });
    Fill<unsigned char>(f.Region, [](int i, int, int) { return i < 6 ? 1 : 0; });
    d = Run(f);
    ldtest::Check(Says(d, "overflow and stops short",
                    { "lower RegionDecay", "lower AbsorptionCoefficient", "use Precision Double" }),
      "over background and short in the dark: both named" + Show(d), failures);
  }
  {
    // A region over most of the volume with no background mask: overflow all the same.
    Field f = Slab(0.2, 0.02, 20);
    f.E.Background.clear();
    const auto d = Run(f);
    ldtest::Check(Has(d, "lower RegionDecay") && d.VolumeFraction > 0.8,
      "a region over 83 % of the volume overflows" + Show(d), failures);
  }
  {
    Field f = Slab(1.0, 0.02, 6);
    f.E.D.clear();
    f.E.Edge.clear();
    const auto d = Run(f);
    ldtest::Check(d.Advice.find("no edges (constant D)") == 0 && d.Actions.empty(),
      "constant D with no walls: no advice on the contrast" + Show(d), failures);
  }
  return failures ? 1 : 0;
}
