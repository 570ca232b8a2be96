// SPDX-License-Identifier: BSD-3-Clause
// The OpenCL backend (single and double precision) against the C++ reference backend on a
// heterogeneous volume with anisotropic spacing, for every kernel specialisation, both
// boundary kinds and both emission modes, after hundreds of iterations.
#include "ldOpenCLSolver.h"
#include "ldReferenceSolver.h"
#include "ldTestProblems.h"
#include "ldTestUtilities.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

namespace
{
// The medium every comparison here runs on (ldTestProblems.h).
ld::Problem MakeProblem(bool dfield, ld::Absorption absorption, ld::Boundary boundary,
  ld::Emission emission)
{
  return ldtest::BackendProblem(dfield, absorption, boundary, emission);
}

// Sets the step kernel. Fused gets tiles of 4 rows and 5 planes (8 x 5 of them, the last ones
// partial), so that tile edges, sweep starts and the sources between the steps are all
// exercised, with 2, 4, 5 and 4 steps per pass in turn (the shapes come in pairs: fused at 2
// and 4, FusedFaces, fused with the faces stored once, at 5 and 4, the steps that the
// measurement tries for each; 37 steps per check: shorter passes at the end), at 8 and then 16
// points per vector (both widths stay tested whatever the device's rule picks for the others);
// Automatic keeps the solver's own tile and steps. Returns the steps asked (0: none).
int SetShape(ld::OpenCLSolver& cl, ld::OpenCLSolver::KernelShape shape, int& fusedRuns)
{
  cl.SetKernelShape(shape);
  if (shape != ld::OpenCLSolver::KernelShape::Fused &&
    shape != ld::OpenCLSolver::KernelShape::FusedFaces)
  {
    return 0;
  }
  static const int stepsOfRun[4] = { 2, 4, 5, 4 };
  const int run = fusedRuns++ % 4;
  const bool first = run % 2 == 0;
  const int steps = stepsOfRun[run];
  cl.SetFusedTile(4, 5, steps);
  cl.SetVectorWidth(first ? 8 : 16);
  return steps;
}

// "D field, Ka mode 1, vacuum": the medium and boundary of a case, for the messages.
std::string Describe(bool dfield, ld::Absorption kind, ld::Boundary b)
{
  std::ostringstream os;
  os << "D " << (dfield ? "field" : "const") << ", Ka mode " << static_cast<int>(kind) << ", "
     << (b == ld::Boundary::Vacuum ? "vacuum" : "reflective");
  return os.str();
}

const char* Describe(ld::Emission e)
{
  return e == ld::Emission::Continuous ? "continuous" : "impulse";
}

// The number of points at which two fluences differ in any bit of their float values.
std::size_t CountDiffering(const std::vector<float>& a, const std::vector<float>& b)
{
  std::size_t differ = 0;
  for (std::size_t q = 0; q < a.size(); ++q)
  {
    differ += a[q] != b[q] ? 1 : 0;
  }
  return differ;
}

// The true relative residual ||q - A phi|| / ||q|| of a fluence, in double, with A written out
// here (Solver::SolveSteady's operator: harmonic face D, W = 1 for a vacuum side, rows nothing
// reaches held at 0), and the scale of the rounding in forming it: || |q| + |A| |phi| || / ||q||
// (a residual formed in precision u is within a few u of that of the true one).
void TrueResidual(const ld::Problem& p, const std::vector<double>& phi, double& relative,
  double& roundingScale)
{
  const int* n = p.Dims;
  const std::int64_t stride[3] = { 1, n[0], static_cast<std::int64_t>(n[0]) * n[1] };
  std::vector<double> b(phi.size(), 0.0);
  for (const ld::SourceVoxel& s : p.Sources)
  {
    b[s.Index] += s.Rate;
  }
  double rr = 0.0, bb = 0.0, mm = 0.0;
  for (int k = 0; k < n[2]; ++k)
  {
    for (int j = 0; j < n[1]; ++j)
    {
      for (int i = 0; i < n[0]; ++i)
      {
        const int idx[3] = { i, j, k };
        const std::int64_t q = i + stride[1] * j + stride[2] * k;
        const double dc = p.D(q);
        double d = 0.0, off = 0.0, offAbs = 0.0;
        for (int a = 0; a < 3; ++a)
        {
          if (n[a] < 2)
          {
            continue;
          }
          const double c = p.InverseSpacingSquared(a);
          for (int side = -1; side <= 1; side += 2)
          {
            if (side < 0 ? idx[a] > 0 : idx[a] < n[a] - 1)
            {
              const std::int64_t m = q + side * stride[a];
              const double f = c * ld::Problem::FaceD(dc, p.D(m));
              d += f;
              off += f * phi[m];
              offAbs += f * std::abs(phi[m]);
            }
            else if (p.BoundaryKind == ld::Boundary::Vacuum)
            {
              d += c * dc;
            }
          }
        }
        const double ka = p.Ka(q);
        const bool decoupled = std::isinf(ka) || d + ka == 0.0;
        const double ax = decoupled ? 0.0 : (d + ka) * phi[q] - off;
        const double r = b[q] - ax;
        const double m = std::abs(b[q]) + (decoupled ? 0.0 : (d + ka) * std::abs(phi[q]) + offAbs);
        rr += r * r;
        bb += b[q] * b[q];
        mm += m * m;
      }
    }
  }
  relative = std::sqrt(rr / bb);
  roundingScale = std::sqrt(mm / bb);
}

}

int TestLightDiffusionBackends(int, char*[])
{
  std::vector<ld::OpenCLDeviceInfo> devices;
  std::string why;
  if (!ld::OpenCLContext::ListDevices(devices, why))
  {
    std::printf("skipped: %s\n", why.c_str());
    return ldtest::Skip;
  }
  int failures = 0;
  const int iterations = 400;
  struct Case
  {
    bool DField;
    ld::Absorption Kind;
  };
  const Case cases[] = { { true, ld::Absorption::FromAlbedo }, { true, ld::Absorption::Field },
    { true, ld::Absorption::Constant }, { false, ld::Absorption::FromAlbedo },
    { false, ld::Absorption::Constant } };
  for (const Case& c : cases)
  {
    for (ld::Boundary b : { ld::Boundary::Vacuum, ld::Boundary::Reflective })
    {
      for (ld::Emission e : { ld::Emission::Continuous, ld::Emission::Impulse })
      {
        const ld::Problem problem = MakeProblem(c.DField, c.Kind, b, e);
        const std::string invalid = problem.Validate();
        if (!invalid.empty())
        {
          std::printf("invalid test problem: %s\n", invalid.c_str());
          return 1;
        }
        const double dt = 0.95 * problem.StabilityLimit();
        const std::size_t n = static_cast<std::size_t>(problem.NumberOfPoints());

        ld::RunOptions options;
        options.Iterations = iterations;
        options.CheckInterval = 37; // not a divisor: exercises the last partial chunk
        ld::RunResult result;

        ld::ReferenceSolver reference;
        reference.SetProblem(problem, dt);
        reference.Advance(options, result);
        std::vector<float> refPhi(n), refE(3 * n);
        reference.GetFluence(refPhi.data());
        reference.GetIrradiance(refE.data());

        std::vector<float> splitPhi;
        int fusedRuns = 0;
        for (auto precision : { ld::OpenCLSolver::Precision::Single, ld::OpenCLSolver::Precision::Double })
        for (auto shape : { ld::OpenCLSolver::KernelShape::Split, ld::OpenCLSolver::KernelShape::Points,
               ld::OpenCLSolver::KernelShape::Vector,
               ld::OpenCLSolver::KernelShape::Fused, ld::OpenCLSolver::KernelShape::Fused,
               ld::OpenCLSolver::KernelShape::FusedFaces, ld::OpenCLSolver::KernelShape::FusedFaces,
               ld::OpenCLSolver::KernelShape::Automatic })
        {
          // Automatic: the solver's own tile (one tile in y here) and steps (3).
          ld::OpenCLSolver cl;
          const int steps = SetShape(cl, shape, fusedRuns);
          if (!cl.Configure("", precision))
          {
            std::printf("note: %s\n", cl.GetError().c_str());
            continue;
          }
          std::vector<float> phi(n), e3(3 * n);
          const bool ran = cl.SetProblem(problem, dt) && cl.Advance(options, result) &&
            cl.GetFluence(phi.data()) && cl.GetIrradiance(e3.data());
          std::ostringstream what;
          what << Describe(c.DField, c.Kind, b) << ", " << Describe(e) << ", "
               << (precision == ld::OpenCLSolver::Precision::Single ? "fp32" : "fp64") << ", "
               << cl.GetStepKernelName() << " kernel (" << cl.GetVectorWidth() << " per vector)";
          if (!ldtest::Check(ran, what.str() + " ran (" + cl.GetError() + ")", failures))
          {
            continue;
          }
          const double ePhi = ldtest::RelativeL2(phi, refPhi);
          const double eE = ldtest::RelativeL2(e3, refE);
          double maxPhi = 0.0;
          for (float v : refPhi)
          {
            maxPhi = std::max(maxPhi, static_cast<double>(v));
          }
          std::ostringstream msg;
          msg << what.str() << ": rel. L2 fluence " << ePhi << ", irradiance " << eE
              << " (max phi " << maxPhi << ")";
          ldtest::Check(ePhi < 1e-5 && eE < 1e-5 && maxPhi > 0.0, msg.str(), failures);
          // Split, points, vector and fused evaluate the same expressions at every point (a missing
          // neighbour is the point itself), so they must agree bit for bit (shape order: split
          // runs first in each precision).
          if (shape == ld::OpenCLSolver::KernelShape::Split)
          {
            splitPhi = phi;
          }
          else
          {
            const std::size_t differ = CountDiffering(phi, splitPhi);
            const std::string name = cl.GetStepKernelName();
            // FusedFaces stores faces only with a D field (else it runs fused).
            const char* fusedName =
              shape == ld::OpenCLSolver::KernelShape::FusedFaces && c.DField ? "faces" : "fused";
            const bool named = (shape != ld::OpenCLSolver::KernelShape::Vector || name == "vector") &&
              (steps == 0 ||
                (name == fusedName && cl.GetFusedRows() == 4 && cl.GetFusedPlanes() == 5 &&
                  cl.GetFusedSteps() == steps));
            ldtest::Check(differ == 0 && named,
              what.str() + ": bit-identical to split (" + std::to_string(differ) + " points differ)",
              failures);
          }
        }
        // Half storage: the vector and fused steps (half chunks through ld_vload_half and
        // ld_vstore_half; the fused ring rounds each step to half) must give the point kernel's
        // bits, with SetShape's fused tiles and the automatic one.
        std::vector<float> halfPoints;
        int halfFusedRuns = 0;
        for (auto shape : { ld::OpenCLSolver::KernelShape::Points, ld::OpenCLSolver::KernelShape::Vector,
               ld::OpenCLSolver::KernelShape::Fused, ld::OpenCLSolver::KernelShape::Fused,
               ld::OpenCLSolver::KernelShape::FusedFaces, ld::OpenCLSolver::KernelShape::FusedFaces,
               ld::OpenCLSolver::KernelShape::Automatic })
        {
          ld::OpenCLSolver cl;
          const int steps = SetShape(cl, shape, halfFusedRuns);
          const bool fused = steps > 0;
          if (!cl.Configure("", ld::OpenCLSolver::Precision::Half))
          {
            std::printf("note: %s\n", cl.GetError().c_str());
            continue;
          }
          std::vector<float> phi(n);
          const bool ran =
            cl.SetProblem(problem, dt) && cl.Advance(options, result) && cl.GetFluence(phi.data());
          const std::string name = cl.GetStepKernelName();
          std::ostringstream what;
          what << Describe(c.DField, c.Kind, b) << ", " << Describe(e) << ", half, " << name
               << " kernel (" << cl.GetVectorWidth() << " per vector)";
          if (!ldtest::Check(ran, what.str() + " ran (" + cl.GetError() + ")", failures))
          {
            continue;
          }
          // Half's 11-bit significand against the fp32 reference (TestLightDiffusionHalf
          // checks the filter's half results in detail).
          const double ePhi = ldtest::RelativeL2(phi, refPhi);
          ldtest::Check(ePhi < 2e-2,
            what.str() + ": rel. L2 fluence " + std::to_string(ePhi) + " against fp32", failures);
          if (shape == ld::OpenCLSolver::KernelShape::Points)
          {
            halfPoints = phi;
            ldtest::Check(name == "points", what.str() + ": points asked, points ran", failures);
            continue;
          }
          const std::size_t differ = CountDiffering(phi, halfPoints);
          // Automatic: whichever kernel the measurement chose (a matter of speed, so of the
          // machine's load too), with the same bits.
          const bool named = shape == ld::OpenCLSolver::KernelShape::Vector ? name == "vector"
            // FusedFaces runs fused in half storage (its faces would triple the memory).
            : fused ? (name == "fused" && cl.GetFusedRows() == 4 && cl.GetFusedPlanes() == 5 &&
                        cl.GetFusedSteps() == steps)
                    : true;
          ldtest::Check(differ == 0 && named,
            what.str() + ": bit-identical to points (" + std::to_string(differ) + " points differ)",
            failures);
        }
      }
    }
  }

  // The convergence measure compares the last step with the state before it, so the fused
  // kernel must leave that step unfused: the recorded relative changes (every 6 steps, a
  // multiple of its 3 steps per pass; the first ones while the active box still grows) must be
  // those of the vector kernel, bit for bit.
  {
    const ld::Problem problem =
      MakeProblem(true, ld::Absorption::Constant, ld::Boundary::Vacuum, ld::Emission::Continuous);
    const double dt = 0.95 * problem.StabilityLimit();
    std::vector<std::vector<double>> changes;
    for (auto shape : { ld::OpenCLSolver::KernelShape::Vector, ld::OpenCLSolver::KernelShape::Fused })
    {
      ld::OpenCLSolver cl;
      cl.SetKernelShape(shape);
      if (!cl.Configure("", ld::OpenCLSolver::Precision::Single))
      {
        break;
      }
      std::vector<double> record;
      ld::RunOptions options;
      options.Iterations = 200;
      options.CheckInterval = 6;
      options.Tolerance = 1e-30; // measured, never reached
      options.Record = [&](int, double change, int) { record.push_back(change); };
      ld::RunResult result;
      const bool ran = cl.SetProblem(problem, dt) && cl.Advance(options, result);
      ldtest::Check(ran, std::string("measured run with the ") + cl.GetStepKernelName() + " kernel",
        failures);
      changes.push_back(record);
    }
    if (changes.size() == 2)
    {
      std::ostringstream msg;
      msg << "fused kernel: " << changes[1].size() << " relative changes equal the vector "
          << "kernel's " << changes[0].size() << " (last " << changes[0].back() << ")";
      ldtest::Check(changes[0].size() == 34 && changes[0] == changes[1], msg.str(), failures);
    }
  }

  // Conjugate gradients: where the vector step runs, y = A x runs ld_apply_vector (16 or 8
  // points of a row per work-item, z faces carried, x faces by lane shift); it evaluates
  // ld_apply's expressions in its order, so the solves must agree bit for bit, iterations and
  // residual included, for every medium and boundary, in fp32 and fp64.
  for (const Case& c : cases)
  {
    for (ld::Boundary b : { ld::Boundary::Vacuum, ld::Boundary::Reflective })
    {
      for (auto precision : { ld::OpenCLSolver::Precision::Single, ld::OpenCLSolver::Precision::Double })
      {
        const ld::Problem problem = MakeProblem(c.DField, c.Kind, b, ld::Emission::Continuous);
        const double dt = 0.95 * problem.StabilityLimit();
        const std::size_t n = static_cast<std::size_t>(problem.NumberOfPoints());
        std::vector<float> phi[2];
        ld::SteadyResult results[2];
        bool ran = true;
        for (int v = 0; v < 2 && ran; ++v)
        {
          ld::OpenCLSolver cl;
          cl.SetKernelShape(v ? ld::OpenCLSolver::KernelShape::Vector : ld::OpenCLSolver::KernelShape::Points);
          if (!cl.Configure("", precision))
          {
            ran = false;
            break;
          }
          ld::SteadyOptions options;
          options.Tolerance = precision == ld::OpenCLSolver::Precision::Single ? 1e-5 : 1e-10;
          options.MaxIterations = 400;
          phi[v].resize(n);
          ran = cl.SetProblem(problem, dt) && cl.SolveSteady(options, results[v]) &&
            cl.GetFluence(phi[v].data());
          ldtest::Check(ran, std::string("steady state with the ") + cl.GetStepKernelName() +
              " kernel ran (" + cl.GetError() + ")", failures);
        }
        if (!ran)
        {
          continue;
        }
        const std::size_t differ = CountDiffering(phi[0], phi[1]);
        const double maxPhi = *std::max_element(phi[0].begin(), phi[0].end());
        std::ostringstream msg;
        msg << "steady state, " << Describe(c.DField, c.Kind, b) << ", "
            << (precision == ld::OpenCLSolver::Precision::Single ? "fp32" : "fp64")
            << ": vector operator bit-identical to the point operator (" << differ
            << " points differ; " << results[0].Iterations << " and " << results[1].Iterations
            << " iterations, residual " << results[1].RelativeResidual << ")";
        ldtest::Check(differ == 0 && maxPhi > 0.0 && results[0].Converged &&
            results[0].Iterations == results[1].Iterations &&
            results[0].RelativeResidual == results[1].RelativeResidual,
          msg.str(), failures);
      }
    }
  }
  // The reported residual is the true one, ||q - A phi|| / ||q|| of the fluence returned,
  // recomputed here in double (TrueResidual): equal to within the rounding of forming it in the
  // backend's precision (u times || |q| + |A| |phi| || / ||q||, u its unit roundoff; the fp32
  // differences measured are below 0.2 of that), for the reference, fp64 and
  // fp32; where fp32 is asked for more than its rounding allows (1e-10), it says so: not
  // converged, a residual that is the true one, and a warning.
  {
    struct Run
    {
      const char* Name;
      int Precision; // -1: the reference; else an OpenCLSolver::Precision
      double Tolerance;
      bool Reachable;
      double Unit;
    };
    const Run runs[] = { { "reference", -1, 1e-10, true, 0x1p-53 },
      { "fp64", static_cast<int>(ld::OpenCLSolver::Precision::Double), 1e-10, true, 0x1p-53 },
      { "fp32", static_cast<int>(ld::OpenCLSolver::Precision::Single), 1e-5, true, 0x1p-24 },
      { "fp32", static_cast<int>(ld::OpenCLSolver::Precision::Single), 1e-10, false, 0x1p-24 } };
    for (const Case& c : { cases[0], cases[4] })
    {
      for (ld::Boundary b : { ld::Boundary::Vacuum, ld::Boundary::Reflective })
      {
        const ld::Problem problem = MakeProblem(c.DField, c.Kind, b, ld::Emission::Continuous);
        const double dt = 0.95 * problem.StabilityLimit();
        for (const Run& run : runs)
        {
          std::unique_ptr<ld::Solver> solver;
          if (run.Precision < 0)
          {
            solver.reset(new ld::ReferenceSolver);
          }
          else
          {
            auto* cl = new ld::OpenCLSolver;
            solver.reset(cl);
            if (!cl->Configure("", static_cast<ld::OpenCLSolver::Precision>(run.Precision)))
            {
              std::printf("note: %s\n", cl->GetError().c_str());
              continue;
            }
          }
          ld::SteadyOptions options;
          options.Tolerance = run.Tolerance;
          options.MaxIterations = 2000;
          ld::SteadyResult result;
          std::vector<double> phi(static_cast<std::size_t>(problem.NumberOfPoints()));
          const bool ran = solver->SetProblem(problem, dt) && solver->SolveSteady(options, result) &&
            solver->GetFluence(phi.data());
          double trueResidual = 0.0, scale = 0.0;
          TrueResidual(problem, phi, trueResidual, scale);
          const double rounding = run.Unit * scale;
          std::ostringstream msg;
          msg << "steady state, " << Describe(c.DField, c.Kind, b) << ", " << run.Name
              << ", tolerance " << run.Tolerance << ": reported residual " << result.RelativeResidual
              << ", true " << trueResidual << " (rounding " << rounding << "), "
              << result.Iterations << " iterations, "
              << (result.Converged ? "converged" : "not converged")
              << (result.Warning.empty() ? "" : "; warning: ") << result.Warning;
          const bool honest = ran && std::abs(result.RelativeResidual - trueResidual) <= rounding;
          const bool outcome = run.Reachable
            ? result.Converged && result.Warning.empty() && trueResidual < run.Tolerance + rounding
            : !result.Converged && !result.Warning.empty() &&
              result.RelativeResidual >= run.Tolerance && trueResidual >= run.Tolerance;
          ldtest::Check(honest && outcome, msg.str(), failures);
        }
      }
    }
  }
  return failures == 0 ? 0 : 1;
}
