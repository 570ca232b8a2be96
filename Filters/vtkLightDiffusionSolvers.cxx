// SPDX-License-Identifier: BSD-3-Clause
#include "vtkLightDiffusionSolvers.h"

#include "ldOpenCLSolver.h"
#include "ldProblem.h"
#include "ldReferenceSolver.h"
#include "ldSettings.h"
#include "ldStepTuning.h"
#include "vtkLightDiffusionHalo.h"

#include "vtkAlgorithm.h"
#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkMatrix3x3.h"
#include "vtkObject.h"
#include "vtkPointData.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <string>

namespace
{
// The run's Precision as the OpenCL backend names it (one mapping for the run and its relays).
ld::OpenCLSolver::Precision OpenCLPrecision(const ld::Settings& s)
{
  return s.Precision == ld::Settings::PrecisionDouble ? ld::OpenCLSolver::Precision::Double
    : s.Precision == ld::Settings::PrecisionHalf      ? ld::OpenCLSolver::Precision::Half
                                                      : ld::OpenCLSolver::Precision::Single;
}

// Progress of a solve, and whether the user asked to stop it.
std::function<bool(int)> ProgressOf(vtkAlgorithm* filter, int total)
{
  return [filter, total](int done) {
    filter->UpdateProgress(static_cast<double>(done) / total);
    return filter->CheckAbort();
  };
}
}

vtkLightDiffusionSolvers::vtkLightDiffusionSolvers() = default;

std::vector<vtkMTimeType> vtkLightDiffusionSolvers::KeyOf(vtkMTimeType filter, vtkMTimeType seeds,
  vtkDataArray* const arrays[4], vtkImageData* input, const int extent[6], const double spacing[3])
{
  std::vector<vtkMTimeType> key = { filter, seeds };
  for (int index = 0; index < 4; ++index)
  {
    vtkDataArray* a = arrays[index];
    key.push_back(a ? a->GetMTime() : 0);
    key.push_back(a ? static_cast<vtkMTimeType>(reinterpret_cast<std::uintptr_t>(a)) : 0);
  }
  if (vtkDataArray* active = input->GetPointData()->GetScalars())
  {
    key.push_back(active->GetMTime());
  }
  for (int a = 0; a < 6; ++a)
  {
    key.push_back(static_cast<vtkMTimeType>(extent[a]));
  }
  // The bits of the spacing and the origin: any change restarts.
  for (int a = 0; a < 3; ++a)
  {
    double h[2] = { spacing[a], input->GetOrigin()[a] };
    vtkMTimeType bits[2];
    std::memcpy(bits, h, sizeof bits);
    key.push_back(bits[0]);
    key.push_back(bits[1]);
  }
  // And of the direction matrix: a rotated image places its seeds elsewhere.
  const double* direction = input->GetDirectionMatrix()->GetData();
  for (int e = 0; e < 9; ++e)
  {
    vtkMTimeType bits;
    static_assert(sizeof bits == sizeof(double), "the key holds a double's bits");
    std::memcpy(&bits, direction + e, sizeof bits);
    key.push_back(bits);
  }
  return key;
}

vtkLightDiffusionSolvers::~vtkLightDiffusionSolvers() = default;

std::string vtkLightDiffusionSolvers::DescribeStepKernel() const
{
  if (!this->OpenCL || this->Current != this->OpenCL.get())
  {
    return std::string();
  }
  return this->OpenCL->GetStepKernelChoice() + " (" + this->OpenCL->GetStepKernelOrigin() + ")";
}

bool vtkLightDiffusionSolvers::Choose(
  vtkObject* filter, const ld::Settings& s, vtkLightDiffusionHalo* halo)
{
  this->Current = nullptr;
  if (s.Backend == ld::Settings::BackendOpenCL)
  {
    std::vector<ld::OpenCLDeviceInfo> devices;
    std::string why;
    if (!ld::OpenCLContext::ListDevices(devices, why))
    {
      vtkWarningWithObjectMacro(
        filter, "OpenCL is not available (" << why << "); using the C++ reference backend.");
    }
    else
    {
      if (!this->OpenCL)
      {
        this->OpenCL.reset(new ld::OpenCLSolver);
      }
      const bool configured = this->OpenCL->Configure(s.Device, OpenCLPrecision(s));
      if (!configured)
      {
        vtkErrorWithObjectMacro(filter, "OpenCL: " << this->OpenCL->GetError());
      }
      if (!vtkLightDiffusionHalo::Agree(halo, filter, configured, "set up its OpenCL device"))
      {
        return false;
      }
      // Refused when NaN or negative on every backend (ld::Settings::CheckChoices).
      this->OpenCL->SetMemoryLimit(static_cast<std::uint64_t>(s.DeviceMemoryBytes()));
      ld::StepChoice kernel;
      if (!s.StepKernel.empty() && !ld::StepChoice::Parse(s.StepKernel, kernel))
      {
        vtkErrorWithObjectMacro(filter, "StepKernel \"" << s.StepKernel
                                  << "\" is not a step kernel: leave it empty (chosen by "
                                     "measurement) or give points, split, vector, fused, "
                                     "fused:STEPS, fused:STEPS:ROWS or faces in those forms.");
        return false;
      }
      this->OpenCL->SetKernelShape(static_cast<ld::OpenCLSolver::KernelShape>(kernel.Shape));
      this->OpenCL->SetFusedTile(kernel.Rows, 0, kernel.Steps);
      this->Current = this->OpenCL.get();
    }
  }
  else if (s.Backend != ld::Settings::BackendReference)
  {
    vtkErrorWithObjectMacro(filter, "Unknown Backend " << s.Backend << ".");
    return false;
  }
  if (!this->Current)
  {
    if (!this->Reference)
    {
      this->Reference.reset(new ld::ReferenceSolver);
    }
    this->Current = this->Reference.get();
  }
  if (s.Precision == ld::Settings::PrecisionHalf && this->Current == this->Reference.get())
  {
    // The reference backend is the test oracle and stays double only; computing more
    // accurately than asked for is a safe fallback, but the memory saving is not there.
    vtkWarningWithObjectMacro(filter,
      "Precision is Half (storage), which only the OpenCL backend has; the C++ reference "
      "backend computes in double precision (8 bytes per field and voxel).");
  }
  return true;
}

ld::Solver* vtkLightDiffusionSolvers::GetRelaySolver(const ld::Settings& s)
{
  if (!this->Current)
  {
    return nullptr;
  }
  if (this->OpenCL && this->Current == this->OpenCL.get())
  {
    // The steady solver refuses half storage: half-precision runs relay in single.
    const auto precision = s.Precision == ld::Settings::PrecisionHalf
      ? ld::OpenCLSolver::Precision::Single
      : OpenCLPrecision(s);
    if (!this->RelayOpenCL)
    {
      this->RelayOpenCL.reset(new ld::OpenCLSolver);
      // A steady solve runs no time steps: a requested kernel spares the step kernel's timing.
      this->RelayOpenCL->SetKernelShape(ld::OpenCLSolver::KernelShape::Points);
    }
    const bool same =
      this->RelayDevice == s.Device && this->RelayPrecision == static_cast<int>(precision);
    if (same || this->RelayOpenCL->Configure(s.Device, precision))
    {
      this->RelayDevice = s.Device;
      this->RelayPrecision = static_cast<int>(precision);
      this->RelayOpenCL->SetMemoryLimit(static_cast<std::uint64_t>(s.DeviceMemoryBytes()));
      return this->RelayOpenCL.get();
    }
    this->RelayPrecision = -1;
  }
  if (!this->RelayReference)
  {
    this->RelayReference.reset(new ld::ReferenceSolver);
  }
  return this->RelayReference.get();
}

double vtkLightDiffusionSolvers::RelayTolerance(const ld::Settings& s)
{
  return s.Solver == ld::Settings::SolverSteadyState ? s.SteadyTolerance() : 1e-6;
}

ld::Solver* vtkLightDiffusionSolvers::UseReference(
  vtkLightDiffusionHalo* halo, const ld::Box& sources, double maximum)
{
  if (!this->Reference)
  {
    this->Reference.reset(new ld::ReferenceSolver);
  }
  this->Current = this->Reference.get();
  this->Current->SetDistribution(halo, sources, maximum);
  return this->Current;
}

bool vtkLightDiffusionSolvers::SetUp(vtkObject* filter, ld::Problem& problem, double dt,
  vtkLightDiffusionHalo* halo, const ld::Box& sources, double maximum)
{
  ld::OpenCLSolver* opencl = this->OpenCL.get();
  this->Current->SetDistribution(halo, sources, maximum);
  // Distributed, a copy in case another rank has to fall back to the C++ backend (below).
  ld::Problem spare;
  if (halo && this->Current == opencl)
  {
    spare = problem;
  }
  if (this->Current == opencl)
  {
    const std::uint64_t need = opencl->RequiredBytes(problem);
    if (!opencl->SetProblem(problem, dt))
    {
      // Too large for the device (or its allocation failed): the C++ backend holds it in host
      // memory instead, single-threaded and slower, but correct.
      vtkWarningWithObjectMacro(filter,
        "OpenCL cannot hold this problem (" << opencl->GetError() << "; " << need
                                            << " bytes); using the C++ reference backend instead.");
      this->UseReference(halo, sources, maximum);
    }
    else
    {
      problem = ld::Problem(); // the solver holds its own copy
    }
  }
  bool ready = this->Current == opencl || this->Current->SetProblem(std::move(problem), dt);
  if (!ready)
  {
    vtkErrorWithObjectMacro(
      filter, << this->Current->GetBackendName() << ": " << this->Current->GetError());
  }
  if (halo)
  {
    // The backends differ in when they test convergence: all ranks must run the same one, so
    // if one fell back to the C++ backend (no OpenCL there, or too little device memory), all
    // do.
    if (!vtkLightDiffusionHalo::Agree(halo, filter, ready, "set up its solver"))
    {
      return false;
    }
    const bool onOpenCL = this->Current == opencl;
    if (!halo->AllTrue(onOpenCL) && onOpenCL)
    {
      vtkWarningWithObjectMacro(filter,
        "Another rank runs the C++ reference backend: this one "
        "does too, so that all ranks iterate alike.");
      ready = this->UseReference(halo, sources, maximum)->SetProblem(std::move(spare), dt);
      if (!ready)
      {
        vtkErrorWithObjectMacro(
          filter, << this->Current->GetBackendName() << ": " << this->Current->GetError());
      }
    }
  }
  return vtkLightDiffusionHalo::Agree(halo, filter, ready, "set up its solver");
}

bool vtkLightDiffusionSolvers::RunSteadyState(vtkAlgorithm* filter, ld::Solver* solver,
  const ld::Settings& s, const int dims[3], ld::RunResult& result)
{
  ld::SteadyOptions options;
  options.MaxIterations = s.SteadyIterations(dims);
  options.Tolerance = s.SteadyTolerance();
  options.CheckInterval = s.ConvergenceCheckInterval;
  options.Progress = ProgressOf(filter, options.MaxIterations);
  options.Preconditioning = s.Preconditioner == ld::Settings::PreconditionerJacobi
    ? ld::Preconditioner::Jacobi
    : ld::Preconditioner::Multigrid;
  if (solver->IsDistributed() && options.Preconditioning == ld::Preconditioner::Multigrid)
  {
    // Multigrid is serial (ld::Solver refuses it distributed); every rank switches alike.
    vtkWarningWithObjectMacro(filter,
      "The multigrid preconditioner runs on one process only: this distributed steady state "
      "uses the Jacobi preconditioner (set Preconditioner = Jacobi to silence this warning).");
    options.Preconditioning = ld::Preconditioner::Jacobi;
  }
  ld::SteadyResult steady;
  this->Active = nullptr; // a steady state is not continued in time
  if (!solver->SolveSteady(options, steady))
  {
    vtkErrorWithObjectMacro(filter, << solver->GetBackendName() << ": " << solver->GetError());
    return false;
  }
  if (!steady.Warning.empty())
  {
    vtkWarningWithObjectMacro(filter, "The steady-state solve stopped after "
        << steady.Iterations << " iterations: " << steady.Warning << ".");
  }
  else if (!steady.Converged && !steady.Aborted)
  {
    vtkWarningWithObjectMacro(filter,
      "The steady-state solve stopped after "
        << steady.Iterations << " iterations at a relative residual of " << steady.RelativeResidual
        << ", above the tolerance " << options.Tolerance << "; raise NumberOfIterations.");
  }
  result.Iterations = steady.Iterations;
  result.RelativeChange = steady.RelativeResidual;
  result.Converged = steady.Converged;
  result.Aborted = steady.Aborted;
  const int* solved = this->SolvedDims;
  result.PointUpdates =
    static_cast<std::int64_t>(steady.Iterations) * solved[0] * solved[1] * solved[2];
  return true;
}

bool vtkLightDiffusionSolvers::RunTimeStepping(vtkAlgorithm* filter, ld::Solver* solver,
  const ld::Settings& s, int target, bool timed, ld::RunResult& result, int& ran)
{
  ld::RunOptions options;
  const int remaining = target - solver->GetIterationsDone();
  options.Iterations = remaining;
  // Every frame must be the iteration it names: no early stop with time steps.
  options.Tolerance = timed ? 0.0 : s.ConvergenceTolerance;
  options.CheckInterval = s.ConvergenceCheckInterval;
  options.Progress = ProgressOf(filter, std::max(1, remaining));
  bool energyOk = true;
  if (s.ComputeHistory)
  {
    const double dt = solver->GetTimeStep(), voxel = solver->GetProblem().VoxelVolume();
    ld::History& history = this->History;
    options.Record = [&history, solver, dt, voxel, &energyOk](int done, double change, int chunk) {
      ld::EnergySums e;
      energyOk = energyOk && solver->GetEnergy(e);
      history.Record(done, change, chunk, e, dt, voxel);
    };
  }
  if (!solver->Advance(options, result) || !energyOk)
  {
    vtkErrorWithObjectMacro(filter, << solver->GetBackendName() << ": " << solver->GetError());
    this->Active = nullptr;
    return false;
  }
  ran = result.Iterations;
  result.Iterations = solver->GetIterationsDone();
  return true;
}
