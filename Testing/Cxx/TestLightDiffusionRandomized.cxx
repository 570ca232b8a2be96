// SPDX-License-Identifier: BSD-3-Clause
// Randomised but reproducible (fixed seed) problems: grid shape, spacing, media with zeros
// and contrast, every absorption model, both boundaries, both emission modes, time steps up to
// the limit. Invariants for each: the fluence is finite and non-negative; no energy is created
// (and, reflective without absorption, none is lost); OpenCL and the C++ reference agree.
#include "ldOpenCLSolver.h"
#include "ldReferenceSolver.h"
#include "ldTestUtilities.h"

#include <algorithm>
#include <random>
#include <sstream>

int TestLightDiffusionRandomized(int, char*[])
{
  int failures = 0;
  std::vector<ld::OpenCLDeviceInfo> devices;
  std::string why;
  const bool haveCL = ld::OpenCLContext::ListDevices(devices, why);
  std::mt19937 rng(20181101);
  auto uniform = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  auto integer = [&](int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); };
  for (int c = 0; c < 40; ++c)
  {
    ld::Problem p;
    for (int a = 0; a < 3; ++a)
    {
      p.Dims[a] = integer(1, 18);
      p.Spacing[a] = std::exp(uniform(std::log(0.2), std::log(5.0)));
    }
    const std::int64_t n = p.NumberOfPoints();
    p.BoundaryKind = integer(0, 1) ? ld::Boundary::Reflective : ld::Boundary::Vacuum;
    p.EmissionKind = integer(0, 1) ? ld::Emission::Impulse : ld::Emission::Continuous;
    const int medium = integer(0, 2);
    p.DConstant = uniform(0.1, 3.0);
    if (medium > 0)
    {
      p.DField.resize(n);
      for (auto& d : p.DField)
      {
        d = static_cast<float>(integer(0, 9) == 0 ? 0.0 : std::exp(uniform(-4.0, 2.0)));
      }
    }
    const int absorption = integer(0, 2);
    p.AbsorptionKind = static_cast<ld::Absorption>(absorption);
    p.KaConstant = integer(0, 1) ? 0.0 : uniform(0.0, 2.0);
    p.Albedo = uniform(0.0, 1.0);
    if (p.AbsorptionKind == ld::Absorption::Field)
    {
      p.KaField.resize(n);
      for (auto& k : p.KaField)
      {
        k = static_cast<float>(uniform(0.0, 1.0));
      }
    }
    const int sources = integer(1, 5);
    std::vector<std::int64_t> where;
    for (int s = 0; s < sources; ++s)
    {
      where.push_back(integer(0, static_cast<int>(n - 1)));
    }
    std::sort(where.begin(), where.end());
    where.erase(std::unique(where.begin(), where.end()), where.end());
    for (std::int64_t w : where)
    {
      p.Sources.push_back({ w, std::exp(uniform(-5.0, 5.0)) });
    }
    const double limit = p.StabilityLimit();
    const double dt = std::isfinite(limit) ? uniform(0.1, 1.0) * limit : uniform(0.1, 2.0);
    const int iterations = integer(1, 200);
    std::ostringstream name;
    name << "case " << c << ": " << p.Dims[0] << "x" << p.Dims[1] << "x" << p.Dims[2]
         << (p.BoundaryKind == ld::Boundary::Vacuum ? " vacuum" : " reflective")
         << (p.EmissionKind == ld::Emission::Impulse ? " impulse" : " continuous") << " D"
         << (medium ? "field" : "const") << " Ka" << absorption << ", " << iterations << " steps";

    ld::RunOptions o;
    o.Iterations = iterations;
    ld::RunResult r;
    ld::ReferenceSolver ref;
    std::vector<double> phi(static_cast<std::size_t>(n));
    const bool ran = ref.SetProblem(p, dt) && ref.Advance(o, r) && ref.GetFluence(phi.data());
    bool finite = ran, nonNegative = ran;
    double total = 0.0;
    for (double v : phi)
    {
      finite = finite && std::isfinite(v);
      nonNegative = nonNegative && v >= 0.0;
      total += v;
    }
    double injected = 0.0;
    for (const auto& s : p.Sources)
    {
      injected += s.Rate;
    }
    if (p.EmissionKind == ld::Emission::Continuous)
    {
      injected *= iterations * dt;
    }
    const bool closed = p.BoundaryKind == ld::Boundary::Reflective && !p.HasAbsorption();
    const bool energy = total <= injected * (1 + 1e-9) &&
      (!closed || std::abs(total - injected) <= 1e-9 * injected);
    double agreement = 0.0;
    bool clRan = true;
    if (haveCL)
    {
      ld::OpenCLSolver cl;
      std::vector<double> clphi(static_cast<std::size_t>(n));
      clRan = cl.Configure("", ld::OpenCLSolver::Precision::Single) && cl.SetProblem(p, dt) &&
        cl.Advance(o, r) && cl.GetFluence(clphi.data());
      agreement = ldtest::RelativeL2(clphi, phi);
    }
    std::ostringstream m;
    m << name.str() << ": finite " << finite << ", >= 0 " << nonNegative << ", energy "
      << total << " of " << injected << ", OpenCL vs C++ " << agreement;
    ldtest::Check(finite && nonNegative && energy && clRan && agreement < 2e-5, m.str(), failures);
  }
  return failures == 0 ? 0 : 1;
}
