// SPDX-License-Identifier: BSD-3-Clause
// Issue 20, extreme scales: a problem and its scaled copy (lengths x s, D x s c, Ka x c / s,
// dt x s / c, rates x k c / s) are the same discrete problem, so every backend and storage
// must give k x the fluence wherever that fits float, and refuse with the reason (float's range
// or its smallest normal) where it does not: never a field of zeros, infs or wrong values.
#include "ldOpenCLContext.h"
#include "ldOpenCLSolver.h"
#include "ldReferenceSolver.h"
#include "ldTestUtilities.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <vector>

namespace
{
ld::Problem Canonical(double s, double c, double k, bool dfield, double& dt)
{
  ld::Problem p;
  p.Dims[0] = 17;
  p.Dims[1] = 13;
  p.Dims[2] = 11;
  for (int a = 0; a < 3; ++a)
  {
    p.Spacing[a] = s * (a == 2 ? 1.5 : 1.0);
  }
  p.DConstant = 0.8 * s * c;
  if (dfield)
  {
    // Values far beyond float's range are held as O(1) floats times a double scale.
    p.DFieldScale = ld::Problem::PowerOfTwo(s * c);
    p.DField.resize(static_cast<std::size_t>(p.NumberOfPoints()));
    for (std::size_t i = 0; i < p.DField.size(); ++i)
    {
      p.DField[i] = static_cast<float>(0.8 * s * c / p.DFieldScale * (1.0 + 0.3 * std::sin(0.7 * i)));
    }
  }
  p.AbsorptionKind = ld::Absorption::Constant;
  p.KaConstant = 0.01 * c / s;
  p.Sources.push_back({ 8 + 6 * 17 + 5 * 17 * 13, k * c / s });
  p.Sources.push_back({ 9 + 6 * 17 + 5 * 17 * 13, 0.5 * k * c / s });
  dt = 0.9 * p.StabilityLimit();
  return p;
}

double RelativeL2(const std::vector<float>& a, const std::vector<float>& b, double k)
{
  double d2 = 0.0, n2 = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    const double x = a[i] / k, y = b[i];
    d2 += (x - y) * (x - y);
    n2 += y * y;
  }
  return std::sqrt(d2 / n2);
}

std::unique_ptr<ld::Solver> Make(int backend)
{
  if (backend == 0)
  {
    return std::unique_ptr<ld::Solver>(new ld::ReferenceSolver());
  }
  std::unique_ptr<ld::OpenCLSolver> cl(new ld::OpenCLSolver());
  const auto prec = backend == 1 ? ld::OpenCLSolver::Precision::Single
    : backend == 2             ? ld::OpenCLSolver::Precision::Double
                               : ld::OpenCLSolver::Precision::Half;
  if (!cl->Configure("", prec))
  {
    return nullptr;
  }
  return std::unique_ptr<ld::Solver>(cl.release());
}

const char* Name(int backend)
{
  static const char* names[] = { "reference", "OpenCL single", "OpenCL double", "OpenCL half" };
  return names[backend];
}

// Runs `steps` steps (or the steady state) and reads Fluence and Irradiance; false: refused.
bool Run(ld::Solver& solver, const ld::Problem& p, double dt, bool steady, std::vector<float>& phi,
  std::vector<float>& e)
{
  phi.assign(static_cast<std::size_t>(p.NumberOfPoints()), 0.0f);
  e.assign(3 * phi.size(), 0.0f);
  if (!solver.SetProblem(p, dt))
  {
    return false;
  }
  if (steady)
  {
    ld::SteadyOptions o;
    o.Tolerance = 1e-6;
    ld::SteadyResult r;
    if (!solver.SolveSteady(o, r))
    {
      return false;
    }
  }
  else
  {
    ld::RunOptions o;
    o.Iterations = 60;
    ld::RunResult r;
    if (!solver.Advance(o, r))
    {
      return false;
    }
  }
  return solver.GetFluence(phi.data()) && solver.GetIrradiance(e.data());
}

// Absorption that only lets a step's increment dt q / (1 + dt Ka) ~ q / Ka through, with q
// chosen so that the answer (~1e-4) fits float while q / Ka per unit of dt q_max (1e-44) does
// not: the state's unit must follow the increment. With q 1e-60 times smaller the answer
// (~1e-64) is below float on every backend: refused with the reason, never a field of zeros.
int StiffSources(ld::Solver& solver, int backend, bool dfield, bool steady)
{
  int failures = 0;
  static std::vector<float> expected;
  for (double k : { 1e40, 1e-20 })
  {
    double dt = 0.0;
    ld::Problem p = Canonical(1.0, 1.0, k, dfield, dt);
    p.KaConstant = 1e44;
    std::vector<float> phi, e;
    const bool ran = Run(solver, p, dt, steady, phi, e);
    std::ostringstream what;
    what << Name(backend) << (dfield ? ", D field" : ", D constant")
         << (steady ? ", steady" : ", 60 steps") << ", Ka 1e44, q x " << k;
    if (k > 1.0)
    {
      if (backend == 0 && !steady)
      {
        expected = phi; // the reference, in double
      }
      double largest = 0.0;
      for (float v : phi)
      {
        largest = std::max(largest, static_cast<double>(v));
      }
      const double err = ran && !steady && !expected.empty() ? RelativeL2(phi, expected, 1.0) : 0.0;
      std::ostringstream os;
      os << what.str() << ": ran (" << solver.GetError() << "), largest " << largest
         << ", rel. L2 from the reference " << err;
      // fp32's steady operator cannot hold Ka x the stability limit (~2e43): refused, naming
      // double precision, never a field of zeros.
      const bool fp32Steady = steady && backend == 1;
      const bool refused = !ran && solver.GetError().find("Precision = Double") != std::string::npos;
      ldtest::Check(fp32Steady ? refused : ran && largest > 1e-6 && err < (backend == 3 ? 2e-2 : 1e-5),
        os.str(), failures);
      continue;
    }
    const std::string error = solver.GetError();
    const bool reason = error.find("float's smallest normal") != std::string::npos ||
      (backend == 3 && error.find("half storage's resolution") != std::string::npos) ||
      (steady && backend == 1 && error.find("Precision = Double") != std::string::npos);
    ldtest::Check(!ran && reason, what.str() + ": refused with the reason (" + error + ")", failures);
  }
  return failures;
}
}

int TestLightDiffusionScales(int, char*[])
{
  std::vector<ld::OpenCLDeviceInfo> devices;
  std::string why;
  const bool opencl = ld::OpenCLContext::ListDevices(devices, why);
  int failures = 0;
  // s (lengths), c (D = 0.8 s c), k (fluence): the cases, D0 = 1e34 .. 1e39, h = 1e-20
  // .. 1e20, and the microscopy-like units that half refused (h = 1000, D = 0.8).
  const double scales[][3] = { { 1.0, 1e34, 1.0 }, { 1.0, 1e36, 1.0 }, { 1.0, 1e39, 1.0 },
    { 1e-18, 1e18, 1.0 }, { 1e-20, 1e20, 1.0 }, { 1e-20, 1.0, 1e-10 },
    { 1e20, 1e-20, 1.0 }, { 1e20, 1.0, 1e-21 }, { 1000.0, 1e-3, 1.0 }, { 1e3, 1.0, 1.0 },
    { 1e-3, 1e6, 1e10 } };
  for (int backend = 0; backend < (opencl ? 4 : 1); ++backend)
  {
    for (bool dfield : { false, true })
    {
      for (bool steady : { false, true })
      {
        if (steady && backend == 3)
        {
          continue; // half storage has no steady-state solver
        }
        std::unique_ptr<ld::Solver> solver = Make(backend);
        if (!solver)
        {
          continue; // no double precision on this device
        }
        double dt0 = 0.0;
        std::vector<float> phi0, e0, phi, e;
        const ld::Problem p0 = Canonical(1.0, 1.0, 1.0, dfield, dt0);
        ldtest::Check(Run(*solver, p0, dt0, steady, phi0, e0),
          std::string(Name(backend)) + ": canonical problem ran (" + solver->GetError() + ")",
          failures);
        const double tol = backend == 3 ? 2e-2 : (steady && backend == 1 ? 1e-4 : 1e-5);
        for (const auto& sck : scales)
        {
          double dt = 0.0;
          const ld::Problem p = Canonical(sck[0], sck[1], sck[2], dfield, dt);
          std::ostringstream what;
          what << Name(backend) << (dfield ? ", D field" : ", D constant")
               << (steady ? ", steady" : ", 60 steps") << ", h x " << sck[0] << ", D x "
               << sck[0] * sck[1] << ", fluence x " << sck[2];
          const bool ran = Run(*solver, p, dt, steady, phi, e);
          ldtest::Check(ran, what.str() + ": ran (" + solver->GetError() + ")", failures);
          if (ran)
          {
            const double err = RelativeL2(phi, phi0, sck[2]);
            std::ostringstream os;
            os << what.str() << ": fluence is k x the canonical one (rel. L2 " << err << ")";
            ldtest::Check(err < tol, os.str(), failures);
            // E = -D grad phi scales as k c.
            const double eerr = RelativeL2(e, e0, sck[2] * sck[1]);
            std::ostringstream oe;
            oe << what.str() << ": irradiance is k c x the canonical one (rel. L2 " << eerr << ")";
            ldtest::Check(eerr < 10 * tol, oe.str(), failures);
          }
        }
        // Answers outside float: refused with the reason (the last: D = 1e300, a fluence that
        // fits and an irradiance, k c = 1e300, that does not).
        for (double k : { 1e40, 1e-47, 1.0 })
        {
          double dt = 0.0;
          const ld::Problem p = Canonical(1.0, k == 1.0 ? 1e300 : 1.0, k, dfield, dt);
          const bool ran = Run(*solver, p, dt, steady, phi, e);
          const std::string error = solver->GetError();
          const bool reason = error.find(k >= 1 ? "float's range" : "float's smallest normal") !=
            std::string::npos;
          std::ostringstream os;
          os << Name(backend) << (steady ? ", steady" : ", 60 steps") << ", fluence x " << k
             << ": refused with the reason (" << error << ")";
          ldtest::Check(!ran && reason, os.str(), failures);
        }
        failures += StiffSources(*solver, backend, dfield, steady);
      }
    }
  }
  std::printf("%d failures\n", failures);
  return failures == 0 ? 0 : 1;
}
