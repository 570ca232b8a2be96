// SPDX-License-Identifier: BSD-3-Clause
#include "ldOpenCLSolver.h"

#include "ldOpenCLKernels.h"
#include "ldOpenCLResources.h"
#include "ldOpenCLStepper.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <vector>

namespace ld
{

namespace
{
// The largest finite value of a field (1 when there is none), by which half storage divides it.
double FieldScale(const std::vector<float>& v)
{
  double m = 0.0;
  for (float x : v)
  {
    if (std::isfinite(x))
    {
      m = std::max(m, static_cast<double>(x));
    }
  }
  return m > 0.0 ? m : 1.0;
}


}

OpenCLSolver::OpenCLSolver()
  : Res(new OpenCLResources(this->Error))
  , Stepper(new OpenCLStepper(*this->Res))
{
}

OpenCLSolver::~OpenCLSolver() = default;

bool OpenCLSolver::Configure(const std::string& deviceRequest, Precision precision)
{
  this->Error.clear();
  OpenCLContext& cl = this->Res->GetContext();
  const cl_device_id before = cl.IsReady() ? cl.GetDevice().Device : nullptr;
  if (!cl.Select(deviceRequest, this->Error))
  {
    return false;
  }
  if (cl.GetDevice().Device != before)
  {
    // Kernels and buffers belong to the old context.
    this->Res->ReleaseAll();
  }
  if (precision == Precision::Double && !cl.GetDevice().HasDouble)
  {
    this->Error = "double precision was requested but " + cl.GetDevice().Describe() +
      " does not support cl_khr_fp64; choose single precision";
    return false;
  }
  this->Res->SetPrecision(precision);
  return true;
}

std::string OpenCLSolver::GetDeviceName() const
{
  return this->Res->GetDeviceName();
}

std::int64_t OpenCLSolver::GetStateBytes() const
{
  return this->Res->GetStateBytes();
}

const OpenCLContext& OpenCLSolver::GetContext() const
{
  return this->Res->GetContext();
}

void OpenCLSolver::SetKernelShape(KernelShape k)
{
  this->Stepper->Requested.Shape = k;
}

void OpenCLSolver::SetFusedTile(int rows, int planes, int steps)
{
  this->Stepper->Requested.FusedRows = rows;
  this->Stepper->Requested.FusedPlanes = planes;
  this->Stepper->Requested.FusedSteps = steps;
}

void OpenCLSolver::SetCPUPrefetch(bool on)
{
  this->Stepper->Requested.CPUPrefetch = on;
}

bool OpenCLSolver::GetCPUPrefetch() const
{
  return this->Stepper->Requested.CPUPrefetch;
}

int OpenCLSolver::GetFusedRows() const
{
  return this->Stepper->GetFusedRows();
}

int OpenCLSolver::GetFusedPlanes() const
{
  return this->Stepper->GetFusedPlanes();
}

int OpenCLSolver::GetFusedSteps() const
{
  return this->Stepper->GetFusedSteps();
}

const char* OpenCLSolver::GetStepKernelName() const
{
  return this->Stepper->GetKernelName();
}

std::uint64_t OpenCLSolver::RequiredBytes(const Problem& p) const
{
  const std::uint64_t n = static_cast<std::uint64_t>(p.NumberOfPoints());
  std::uint64_t fields = 2; // the two fluence buffers
  fields += p.HasDField() ? 1 : 0;
  fields += p.AbsorptionKind == Absorption::Field ? 1 : 0;
  return n * fields * this->Res->StoreSize() +
    p.Sources.size() * (sizeof(cl_long) + this->Res->RealSize());
}

namespace
{
// LD_KA_MODE of the kernels (see Kernels/ldKernels.cl): 0 none, 1 constant, 2 from the albedo
// with a D field, 3 a Ka field.
int KaMode(const Problem& p)
{
  if (!p.HasAbsorption())
  {
    return 0;
  }
  return p.AbsorptionKind == Absorption::Field
    ? 3
    : (p.AbsorptionKind == Absorption::FromAlbedo && p.HasDField() ? 2 : 1);
}
}

bool OpenCLSolver::Initialize()
{
  if (!this->Res->GetContext().IsReady())
  {
    this->Error = "the OpenCL backend was not configured with a device";
    return false;
  }
  const Problem& p = this->GetProblem();
  if (!this->CheckMemory(p) || !this->Res->CreateKernels(this->ProgramOptions(p)))
  {
    return false;
  }
  // The conjugate-gradient vectors exist only while a steady state is solved for.
  this->Res->Release(OpenCLResources::Role::Steady);
  if (!this->UploadFields(p) || !this->UploadSources(p))
  {
    return false;
  }
  return this->Stepper->Prepare(p, this->GetTimeStep()) && this->Res->Finish();
}

bool OpenCLSolver::CheckMemory(const Problem& p)
{
  const std::uint64_t need = this->RequiredBytes(p);
  const OpenCLDeviceInfo& dev = this->Res->GetDevice();
  const std::uint64_t limit = this->MemoryLimit > 0 ? this->MemoryLimit : dev.GlobalMemory;
  const std::uint64_t field =
    static_cast<std::uint64_t>(p.NumberOfPoints()) * this->Res->StoreSize();
  if (need <= limit && field <= dev.MaxAllocation)
  {
    return true;
  }
  std::ostringstream os;
  os << "the problem needs " << need << " bytes of device memory (buffers of " << field
     << " bytes) but " << this->GetDeviceName() << " allows " << limit << " in all"
     << (this->MemoryLimit > 0 ? " (the memory limit set)" : "") << " and " << dev.MaxAllocation
     << " per buffer";
  this->Error = os.str();
  return false;
}

std::string OpenCLSolver::ProgramOptions(const Problem& p) const
{
  std::ostringstream opts;
  opts << "-DLD_DOUBLE=" << (this->Res->IsDouble() ? 1 : 0)
       << " -DLD_HALF=" << (this->Res->IsHalf() ? 1 : 0)
       << " -DLD_D_FIELD=" << (p.HasDField() ? 1 : 0) << " -DLD_KA_MODE=" << KaMode(p)
       << " -DLD_VACUUM=" << (p.BoundaryKind == Boundary::Vacuum ? 1 : 0)
       << " -DLD_VW=" << this->Stepper->VectorWidth() << " -cl-denorms-are-zero";
  // Software prefetch in the fused kernel's first step (CPUs only: the x86 instruction; on
  // PoCL the OpenCL prefetch() built-in does nothing).
  opts << " -DLD_CPU_PREFETCH=" << (this->Stepper->CPUPrefetch() ? 1 : 0);
  return opts.str();
}

bool OpenCLSolver::UploadFields(const Problem& p)
{
  // Half storage divides D and Ka by their maxima, so that both lie in [0, 1] (half's largest
  // value is 65504, its smallest normal 6.1e-5); the sources and the initial fluence are
  // already scaled to a unit maximum by SetProblem.
  const bool kaField = KaMode(p) == 3;
  this->Res->DScale = this->Res->IsHalf() && p.HasDField() ? FieldScale(p.DField) : 1.0;
  this->Res->KaScale = this->Res->IsHalf() && kaField ? FieldScale(p.KaField) : 1.0;
  const std::size_t bytes = static_cast<std::size_t>(p.NumberOfPoints()) * this->Res->StoreSize();
  for (BufferId b : { BufferId::Phi0, BufferId::Phi1 })
  {
    if (b == BufferId::Phi0 && !p.InitialFluence.empty())
    {
      if (!this->Res->UploadField(b, p.InitialFluence, 1.0, false))
      {
        return false;
      }
    }
    else if (!this->Res->Ensure(b, bytes) ||
      !this->Res->Zero(this->Res->Mem(b), this->Res->StoreSize(), bytes))
    {
      return false;
    }
  }
  this->Res->ResetState();
  // D rounds toward zero, so that the stored D never exceeds the D from which the stability
  // limit was computed.
  if (!p.HasDField())
  {
    this->Res->Release(BufferId::DField);
  }
  else if (!this->Res->UploadField(BufferId::DField, p.DField, this->Res->DScale, true))
  {
    return false;
  }
  if (!kaField)
  {
    this->Res->Release(BufferId::KaField);
    return true;
  }
  return this->Res->UploadField(BufferId::KaField, p.KaField, this->Res->KaScale, false);
}

bool OpenCLSolver::UploadSources(const Problem& p)
{
  const std::size_t ns = p.Sources.size();
  if (ns == 0)
  {
    this->Res->Release(BufferId::SourceIndex);
    this->Res->Release(BufferId::SourceValue);
    return true;
  }
  std::vector<cl_long> idx(ns);
  std::vector<double> value(ns);
  const bool impulse = p.EmissionKind == Emission::Impulse;
  // In index order (Solver::SetProblem sorts them), so that the sources of each z-plane are
  // consecutive for the fused kernel.
  for (std::size_t s = 0; s < ns; ++s)
  {
    idx[s] = p.Sources[s].Index;
    value[s] = impulse ? p.Sources[s].Rate : this->GetSourceIncrements()[s];
  }
  if (!this->Res->Upload(BufferId::SourceIndex, idx.data(), ns * sizeof(cl_long)) ||
    !this->Res->UploadReals(BufferId::SourceValue, value))
  {
    return false;
  }
  // The impulse adds to the initial state (zero, or the given initial fluence).
  return !impulse || this->Res->AddAtSources(this->Res->State(), BufferId::SourceValue, ns);
}

bool OpenCLSolver::Iterate(int n)
{
  auto boxOf = [this](int s, int lo[3], int hi[3]) { this->ActiveBox(this->IterationsDone + s, lo, hi); };
  return this->Stepper->Iterate(this->GetProblem(), n, this->PreviousStateNeeded, boxOf);
}

void OpenCLSolver::OperatorScalars(double values[6]) const
{
  const Problem& p = this->GetProblem();
  const double ka = p.AbsorptionKind == Absorption::Constant ? p.KaConstant
    : (p.AbsorptionKind == Absorption::FromAlbedo && !p.HasDField()) ? p.Ka(0)
                                                                    : 0.0;
  values[0] = p.DConstant;
  values[1] = std::isinf(ka) ? 0.0 : ka;
  values[2] = p.AbsorptionKind == Absorption::FromAlbedo ? (1.0 - p.Albedo) / 3.0 : 0.0;
  for (int a = 0; a < 3; ++a)
  {
    values[3 + a] = p.InverseSpacingSquared(a);
  }
}

void OpenCLSolver::StorageScalars(double values[6]) const
{
  // See SetCommonKernels: half storage holds D / DScale and Ka / KaScale.
  this->OperatorScalars(values);
  if (this->Res->IsHalf() && this->GetProblem().AbsorptionKind == Absorption::Field)
  {
    values[1] = this->Res->KaScale; // ld_absorption's field mode multiplies by ka0
  }
  values[2] /= this->Res->DScale;
  for (int a = 3; a < 6; ++a)
  {
    values[a] *= this->Res->DScale;
  }
}

bool OpenCLSolver::MeasureEnergy(EnergySums& sums)
{
  sums = EnergySums();
  int lo[3], hi[3];
  this->MeasuredBox(std::max(1, this->IterationsDone), lo, hi);
  const int box[3] = { hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2] };
  if (box[0] <= 0 || box[1] <= 0 || box[2] <= 0)
  {
    return true;
  }
  const Problem& p = this->GetProblem();
  const std::size_t rows = static_cast<std::size_t>(box[1]) * box[2];
  if (!this->Res->Ensure(BufferId::Partial, 3 * rows * this->Res->RealSize()))
  {
    return false;
  }
  double values[6]; // d0, ka0, kalb3, cx, cy, cz
  this->StorageScalars(values);
  KernelArgs args = this->Res->Args(KernelId::EnergyRows);
  args.Mem(EnergyRowsArgs::Before, this->Res->Previous())
    .Mem(EnergyRowsArgs::After, this->Res->State())
    .Mem(EnergyRowsArgs::DField, this->Res->Mem(BufferId::DField))
    .Mem(EnergyRowsArgs::KaField, this->Res->Mem(BufferId::KaField))
    .Mem(EnergyRowsArgs::Partial, this->Res->Mem(BufferId::Partial))
    .Reals(EnergyRowsArgs::D0, values, 6)
    .Int3(EnergyRowsArgs::Nx, p.Dims)
    .Int3(EnergyRowsArgs::Ox, lo)
    .Int3(EnergyRowsArgs::Bx, box);
  const std::size_t global[2] = { static_cast<std::size_t>(box[1]), static_cast<std::size_t>(box[2]) };
  std::vector<double> partial;
  if (!this->Res->Launch(KernelId::EnergyRows, args, 2, global, nullptr) ||
    !this->Res->ReadReals(BufferId::Partial, 3 * rows, partial))
  {
    return false;
  }
  for (std::size_t r = 0; r < rows; ++r)
  {
    sums.Total += partial[3 * r];
    sums.AbsorptionRate += partial[3 * r + 1];
    sums.OutflowRate += partial[3 * r + 2];
  }
  return true;
}

bool OpenCLSolver::MeasureLastStep(double& change2, double& norm2)
{
  change2 = norm2 = 0.0;
  int lo[3], hi[3];
  this->MeasuredBox(this->IterationsDone, lo, hi);
  const int box[3] = { hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2] };
  if (box[0] <= 0 || box[1] <= 0 || box[2] <= 0)
  {
    return true;
  }
  const std::size_t rows = static_cast<std::size_t>(box[1]) * box[2];
  if (!this->Res->Ensure(BufferId::Partial, 2 * rows * this->Res->RealSize()))
  {
    return false;
  }
  const Problem& p = this->GetProblem();
  KernelArgs args = this->Res->Args(KernelId::ChangeRows);
  args.Mem(ChangeRowsArgs::A, this->Res->Previous())
    .Mem(ChangeRowsArgs::B, this->Res->State())
    .Mem(ChangeRowsArgs::Partial, this->Res->Mem(BufferId::Partial))
    .Int(ChangeRowsArgs::Nx, p.Dims[0])
    .Int(ChangeRowsArgs::Ny, p.Dims[1])
    .Int3(ChangeRowsArgs::Ox, lo)
    .Int3(ChangeRowsArgs::Bx, box);
  const std::size_t global[2] = { static_cast<std::size_t>(box[1]), static_cast<std::size_t>(box[2]) };
  std::vector<double> sums;
  if (!this->Res->Launch(KernelId::ChangeRows, args, 2, global, nullptr) ||
    !this->Res->ReadReals(BufferId::Partial, 2 * rows, sums))
  {
    return false;
  }
  for (std::size_t r = 0; r < rows; ++r)
  {
    change2 += sums[2 * r];
    norm2 += sums[2 * r + 1];
  }
  return true;
}

bool OpenCLSolver::RunConjugateGradient(const SteadyOptions& options, SteadyResult& result)
{
  if (this->Res->IsHalf())
  {
    // CG's residual must fall far below half's 2^-11 relative precision, and its vectors
    // would double the memory that half storage saves.
    this->Error = "the steady-state solver needs single or double precision; half storage is "
                  "for time stepping (choose Precision = Single, or the time-stepping solver)";
    return false;
  }
  const Problem& p = this->GetProblem();
  cl_command_queue q = this->Res->GetContext().GetQueue();
  const std::size_t n = static_cast<std::size_t>(p.NumberOfPoints());
  const std::size_t bytes = n * this->Res->RealSize();
  const cl_int rows = p.Dims[1] * p.Dims[2];
  const double zero = 0.0;
  if (!this->Res->Ensure(BufferId::CGR, bytes) || !this->Res->Ensure(BufferId::CGP, bytes) ||
    !this->Res->Ensure(BufferId::CGQ, bytes) || !this->Res->Ensure(BufferId::CGInvDiag, bytes) ||
    !this->Res->Ensure(BufferId::CGScalars, 8 * this->Res->RealSize()) ||
    !this->Res->Ensure(BufferId::CGPartial, 2 * static_cast<std::size_t>(rows) * this->Res->RealSize()))
  {
    return false;
  }
  cl_mem x = this->Res->State();
  for (cl_mem m : { x, this->Res->Mem(BufferId::CGR), this->Res->Mem(BufferId::CGScalars) })
  {
    const std::size_t size = m == this->Res->Mem(BufferId::CGScalars) ? 8 * this->Res->RealSize() : bytes;
    if (!this->Res->Check(clEnqueueFillBuffer(q, m, &zero, this->Res->RealSize(), 0, size, 0, nullptr, nullptr),
          "clEnqueueFillBuffer"))
    {
      return false;
    }
  }
  // r = b: the (scaled) source rates scattered into the zeroed residual.
  const std::size_t ns = p.Sources.size();
  if (ns > 0)
  {
    std::vector<double> rate(ns);
    for (std::size_t i = 0; i < ns; ++i)
    {
      rate[i] = p.Sources[i].Rate;
    }
    bool ok;
    if (this->Res->GetPrecision() == Precision::Single)
    {
      const std::vector<float> f(rate.begin(), rate.end());
      ok = this->Res->Upload(BufferId::SourceRate, f.data(), ns * sizeof(float));
    }
    else
    {
      ok = this->Res->Upload(BufferId::SourceRate, rate.data(), ns * sizeof(double));
    }
    const std::size_t global = RoundUp(ns, 64);
    if (!ok ||
      !this->Res->Check(KernelArgs(this->Res->Kernel(KernelId::AddSources), false)
                     .Mem(AddSourcesArgs::Out, this->Res->Mem(BufferId::CGR))
                     .Mem(AddSourcesArgs::Idx, this->Res->Mem(BufferId::SourceIndex))
                     .Mem(AddSourcesArgs::Inc, this->Res->Mem(BufferId::SourceRate))
                     .Int(AddSourcesArgs::SourceCount, static_cast<int>(ns))
                     .Error(),
        "clSetKernelArg(ld_add_sources)") ||
      !this->Res->Launch(KernelId::AddSources, 1, &global, nullptr))
    {
      return false;
    }
  }

  double values[6];
  this->OperatorScalars(values);
  const std::size_t rs = this->Res->RealSize();
  const bool dbl = this->Res->IsDouble();
  const cl_int nx = p.Dims[0], ny = p.Dims[1];
  // y = A x: 16-wide (8 in fp64) vectors marching up z where the vector step runs (the same
  // bits as ld_apply; measured 2.4x faster at 128^3), ld_apply for the diagonal and else.
  const bool vectorApply = this->Stepper->UsesVector() && nx >= this->Stepper->VectorWidth();
  std::size_t vglobal[3], vlocal[3], aglobal[3], alocal[3];
  this->Stepper->VectorRange(p.Dims, vglobal, vlocal);
  PointRange(p.Dims, aglobal, alocal);
  auto apply = [&](cl_mem in, cl_mem out, cl_int diagonal) {
    if (vectorApply && !diagonal)
    {
      KernelArgs args(this->Res->Kernel(KernelId::ApplyVector), dbl);
      args.Mem(ApplyVectorArgs::Phi, in)
        .Mem(ApplyVectorArgs::Y, out)
        .Mem(ApplyVectorArgs::DField, this->Res->Mem(BufferId::DField))
        .Mem(ApplyVectorArgs::KaField, this->Res->Mem(BufferId::KaField));
      for (int i = 0; i < 6; ++i)
      {
        args.Real(ApplyVectorArgs::D0 + i, values[i]); // d0, ka0, kalb3, cx, cy, cz
      }
      args.Int3(ApplyVectorArgs::Nx, p.Dims).Int(ApplyVectorArgs::KSeg, OpenCLStepper::VectorPlanes);
      return this->Res->Check(args.Error(), "clSetKernelArg(ld_apply_vector)") &&
        this->Res->Launch(KernelId::ApplyVector, 3, vglobal, vlocal);
    }
    KernelArgs args(this->Res->Kernel(KernelId::Apply), dbl);
    args.Mem(ApplyArgs::Phi, in)
      .Mem(ApplyArgs::Y, out)
      .Mem(ApplyArgs::DField, this->Res->Mem(BufferId::DField))
      .Mem(ApplyArgs::KaField, this->Res->Mem(BufferId::KaField))
      .Mem(ApplyArgs::InvDiag, this->Res->Mem(BufferId::CGInvDiag));
    for (int i = 0; i < 6; ++i)
    {
      args.Real(ApplyArgs::D0 + i, values[i]);
    }
    args.Int3(ApplyArgs::Nx, p.Dims).Int(ApplyArgs::Diagonal, diagonal);
    return this->Res->Check(args.Error(), "clSetKernelArg(ld_apply)") &&
      this->Res->Launch(KernelId::Apply, 3, aglobal, alocal);
  };
  // Sums a.b (or, weighted, r.invdiag r and r.r) into the scalar slots.
  auto dot = [&](cl_mem a, cl_mem b, cl_int weighted, cl_int slot0, cl_int slot1) {
    const std::size_t rowGlobal = static_cast<std::size_t>(rows);
    const std::size_t one = 256;
    return this->Res->Check(KernelArgs(this->Res->Kernel(KernelId::DotRows), dbl)
                         .Mem(DotRowsArgs::A, a)
                         .Mem(DotRowsArgs::B, b)
                         .Mem(DotRowsArgs::Partial, this->Res->Mem(BufferId::CGPartial))
                         .Int(DotRowsArgs::Nx, nx)
                         .Int(DotRowsArgs::Rows, rows)
                         .Int(DotRowsArgs::Weighted, weighted)
                         .Error(),
             "clSetKernelArg(ld_dot_rows)") &&
      this->Res->Launch(KernelId::DotRows, 1, &rowGlobal, nullptr) &&
      this->Res->Check(KernelArgs(this->Res->Kernel(KernelId::ReducePairs), dbl)
                    .Mem(ReducePairsArgs::Partial, this->Res->Mem(BufferId::CGPartial))
                    .Int(ReducePairsArgs::Rows, rows)
                    .Mem(ReducePairsArgs::S, this->Res->Mem(BufferId::CGScalars))
                    .Int(ReducePairsArgs::Slot0, slot0)
                    .Int(ReducePairsArgs::Slot1, slot1)
                    .Local(ReducePairsArgs::Scratch, 2 * one * rs)
                    .Error(),
        "clSetKernelArg(ld_reduce_pairs)") &&
      this->Res->Launch(KernelId::ReducePairs, 1, &one, &one);
  };
  // Distributed: the same sums over the owned points only, added over rows (in double) and
  // ranks on the host, and written back to the scalar slots the update kernels read.
  Distribution* dist = this->GetDistribution();
  int olo[3], ohi[3];
  this->OwnedBox(olo, ohi);
  const int obox[3] = { ohi[0] - olo[0], ohi[1] - olo[1], ohi[2] - olo[2] };
  const std::size_t orows = static_cast<std::size_t>(obox[1]) * obox[2];
  if (dist && !this->Res->Ensure(BufferId::CGPartial,
                std::max<std::size_t>(2 * static_cast<std::size_t>(rows), 2 * orows + 2) * this->Res->RealSize()))
  {
    return false;
  }
  auto writeScalar = [&](cl_int slot, double v) {
    const float fl = static_cast<float>(v);
    const void* source = this->Res->GetPrecision() == Precision::Single ? static_cast<const void*>(&fl) : &v;
    return this->Res->Check(clEnqueueWriteBuffer(q, this->Res->Mem(BufferId::CGScalars), CL_TRUE, slot * rs, rs, source,
                         0, nullptr, nullptr),
      "clEnqueueWriteBuffer(scalars)");
  };
  std::vector<char> raw(2 * orows * rs); // the owned rows' partial sums, read every iteration
  auto dotOwned = [&](cl_mem a, cl_mem b, cl_int weighted, cl_int slot0, cl_int slot1) {
    double sums[2] = { 0.0, 0.0 };
    if (orows > 0 && obox[0] > 0)
    {
      const std::size_t g2[2] = { static_cast<std::size_t>(obox[1]), static_cast<std::size_t>(obox[2]) };
      if (!this->Res->Check(KernelArgs(this->Res->Kernel(KernelId::DotBox), dbl)
                         .Mem(DotBoxArgs::A, a)
                         .Mem(DotBoxArgs::B, b)
                         .Mem(DotBoxArgs::Partial, this->Res->Mem(BufferId::CGPartial))
                         .Int(DotBoxArgs::Nx, nx)
                         .Int(DotBoxArgs::Ny, ny)
                         .Int3(DotBoxArgs::Ox, olo)
                         .Int3(DotBoxArgs::Bx, obox)
                         .Int(DotBoxArgs::Weighted, weighted)
                         .Error(),
            "clSetKernelArg(ld_dot_box)") ||
        !this->Res->Launch(KernelId::DotBox, 2, g2, nullptr))
      {
        return false;
      }
      if (!this->Res->Check(clEnqueueReadBuffer(q, this->Res->Mem(BufferId::CGPartial), CL_TRUE, 0, raw.size(), raw.data(),
                         0, nullptr, nullptr),
            "clEnqueueReadBuffer(partial sums)"))
      {
        return false;
      }
      for (std::size_t i = 0; i < 2 * orows; ++i)
      {
        sums[i & 1] += this->Res->GetPrecision() == Precision::Single
          ? static_cast<double>(reinterpret_cast<const float*>(raw.data())[i])
          : reinterpret_cast<const double*>(raw.data())[i];
      }
    }
    dist->SumAll(sums, 2);
    return writeScalar(slot0, sums[0]) && (slot1 < 0 || writeScalar(slot1, sums[1]));
  };
  auto anyDot = [&](cl_mem a, cl_mem b, cl_int weighted, cl_int slot0, cl_int slot1) {
    return dist ? dotOwned(a, b, weighted, slot0, slot1) : dot(a, b, weighted, slot0, slot1);
  };
  auto exchangeP = [&]() {
    if (!dist)
    {
      return true;
    }
    this->Res->BoxTarget = this->Res->Mem(BufferId::CGP);
    const bool ok = this->ExchangeGhosts(false, true);
    this->Res->BoxTarget = nullptr;
    return ok;
  };
  const cl_long count = static_cast<cl_long>(n);
  const std::size_t global = RoundUp(n, 256);
  auto updateP = [&](cl_int rzOld, cl_int rzNew, cl_int first) {
    return this->Res->Check(KernelArgs(this->Res->Kernel(KernelId::CGUpdateP), dbl)
                         .Mem(CGPArgs::P, this->Res->Mem(BufferId::CGP))
                         .Mem(CGPArgs::R, this->Res->Mem(BufferId::CGR))
                         .Mem(CGPArgs::InvDiag, this->Res->Mem(BufferId::CGInvDiag))
                         .Mem(CGPArgs::S, this->Res->Mem(BufferId::CGScalars))
                         .Int(CGPArgs::RZOld, rzOld)
                         .Int(CGPArgs::RZNew, rzNew)
                         .Int(CGPArgs::First, first)
                         .Long(CGPArgs::N, count)
                         .Error(),
             "clSetKernelArg(ld_cg_p)") &&
      this->Res->Launch(KernelId::CGUpdateP, 1, &global, nullptr);
  };
  auto readScalar = [&](int slot, double& v) {
    double d = 0.0;
    float fl = 0.0f;
    void* target = this->Res->GetPrecision() == Precision::Single ? static_cast<void*>(&fl) : &d;
    if (!this->Res->Check(clEnqueueReadBuffer(q, this->Res->Mem(BufferId::CGScalars), CL_TRUE, slot * rs, rs, target, 0,
                       nullptr, nullptr),
          "clEnqueueReadBuffer(scalars)"))
    {
      return false;
    }
    v = this->Res->GetPrecision() == Precision::Single ? static_cast<double>(fl) : d;
    return true;
  };

  // Slots: 1 = p.Ap; 2, 3 = r.z of alternate iterations; 4 = r.r.
  double bb = 0.0;
  if (!apply(x, this->Res->Mem(BufferId::CGQ), 1) || !anyDot(this->Res->Mem(BufferId::CGR), this->Res->Mem(BufferId::CGInvDiag), 1, 2, 4) ||
    !updateP(2, 2, 1) || !readScalar(4, bb))
  {
    return false;
  }
  const double bnorm = std::sqrt(bb);
  if (bnorm == 0.0)
  {
    result.Converged = true;
    result.RelativeResidual = 0.0;
    return true;
  }
  const int interval = std::max(1, options.CheckInterval);
  for (int k = 0; k < options.MaxIterations; ++k)
  {
    const cl_int rzOld = 2 + (k & 1), rzNew = 2 + ((k + 1) & 1);
    if (!exchangeP() || !apply(this->Res->Mem(BufferId::CGP), this->Res->Mem(BufferId::CGQ), 0) ||
      !anyDot(this->Res->Mem(BufferId::CGP), this->Res->Mem(BufferId::CGQ), 0, 1, -1) ||
      !this->Res->Check(KernelArgs(this->Res->Kernel(KernelId::CGUpdateXR), dbl)
                     .Mem(CGXRArgs::X, x)
                     .Mem(CGXRArgs::R, this->Res->Mem(BufferId::CGR))
                     .Mem(CGXRArgs::P, this->Res->Mem(BufferId::CGP))
                     .Mem(CGXRArgs::Q, this->Res->Mem(BufferId::CGQ))
                     .Mem(CGXRArgs::S, this->Res->Mem(BufferId::CGScalars))
                     .Int(CGXRArgs::RZ, rzOld)
                     .Long(CGXRArgs::N, count)
                     .Error(),
        "clSetKernelArg(ld_cg_xr)") ||
      !this->Res->Launch(KernelId::CGUpdateXR, 1, &global, nullptr) ||
      !anyDot(this->Res->Mem(BufferId::CGR), this->Res->Mem(BufferId::CGInvDiag), 1, rzNew, 4) || !updateP(rzOld, rzNew, 0))
    {
      return false;
    }
    result.Iterations = k + 1;
    if ((k + 1) % interval == 0 || k + 1 == options.MaxIterations)
    {
      double rr = 0.0;
      if (!readScalar(4, rr))
      {
        return false;
      }
      result.RelativeResidual = std::sqrt(std::max(rr, 0.0)) / bnorm;
      if (result.RelativeResidual < options.Tolerance)
      {
        result.Converged = true;
        break;
      }
      double abort = options.Progress && options.Progress(k + 1) ? 1.0 : 0.0;
      if (dist)
      {
        dist->SumAll(&abort, 1);
      }
      if (abort > 0.0)
      {
        result.Aborted = true;
        break;
      }
    }
  }
  return this->Res->Check(
           KernelArgs(this->Res->Kernel(KernelId::Clamp), dbl).Mem(ClampArgs::X, x).Long(ClampArgs::N, count).Error(),
           "clSetKernelArg(ld_clamp)") &&
    this->Res->Launch(KernelId::Clamp, 1, &global, nullptr) &&
    this->Res->Check(clFinish(q), "clFinish");
}

template <typename T>
bool OpenCLSolver::ReadState(T* out, double scale)
{
  const std::size_t n = static_cast<std::size_t>(this->GetProblem().NumberOfPoints());
  cl_command_queue q = this->Res->GetContext().GetQueue();
  cl_mem phi = this->Res->State();
  if (sizeof(T) == this->Res->StoreSize() && !this->Res->IsHalf())
  {
    // Same type: read straight into the output, then scale in place.
    if (!this->Res->Check(clEnqueueReadBuffer(q, phi, CL_TRUE, 0, n * sizeof(T), out, 0, nullptr,
                       nullptr),
          "clEnqueueReadBuffer(fluence)"))
    {
      return false;
    }
    if (scale != 1.0)
    {
      for (std::size_t i = 0; i < n; ++i)
      {
        out[i] = static_cast<T>(scale * out[i]);
      }
    }
    return true;
  }
  // Another type: convert slice by slice, so the host never holds a second full-size copy.
  const std::size_t slice = std::size_t(1) << 20;
  const std::size_t ss = this->Res->StoreSize();
  std::vector<char> tmp(std::min(n, slice) * ss);
  for (std::size_t first = 0; first < n; first += slice)
  {
    const std::size_t count = std::min(slice, n - first);
    if (!this->Res->Check(clEnqueueReadBuffer(q, phi, CL_TRUE, first * ss, count * ss, tmp.data(), 0,
                       nullptr, nullptr),
          "clEnqueueReadBuffer(fluence)"))
    {
      return false;
    }
    for (std::size_t i = 0; i < count; ++i)
    {
      const double v = this->Res->IsDouble()
        ? reinterpret_cast<const double*>(tmp.data())[i]
        : this->Res->IsHalf()
        ? FromHalf(reinterpret_cast<const std::uint16_t*>(tmp.data())[i])
        : static_cast<double>(reinterpret_cast<const float*>(tmp.data())[i]);
      out[first + i] = static_cast<T>(scale * v);
    }
  }
  return true;
}

bool OpenCLSolver::TransferBox(const int lo[3], const int hi[3], void* host, bool write)
{
  const int* n = this->GetProblem().Dims;
  const std::size_t ss = this->Res->StoreSize();
  const std::size_t origin[3] = { static_cast<std::size_t>(lo[0]) * ss,
    static_cast<std::size_t>(lo[1]), static_cast<std::size_t>(lo[2]) };
  const std::size_t region[3] = { static_cast<std::size_t>(hi[0] - lo[0]) * ss,
    static_cast<std::size_t>(hi[1] - lo[1]), static_cast<std::size_t>(hi[2] - lo[2]) };
  const std::size_t count = region[0] / ss * region[1] * region[2];
  if (region[0] / ss < 8 && count >= 64)
  {
    // A y-z face: a rect transfer would copy one short row per (y, z), which dominated the
    // exchange (5 ms per 256^2 face on PoCL); pack it on the device and move it in one piece.
    return this->TransferPacked(lo, hi, host, write);
  }
  const std::size_t row = static_cast<std::size_t>(n[0]) * ss, slice = row * static_cast<std::size_t>(n[1]);
  const std::size_t zero[3] = { 0, 0, 0 };
  cl_mem m = this->Res->BoxTarget ? this->Res->BoxTarget : this->Res->State();
  cl_command_queue q = this->Res->GetQueue();
  const cl_int err = write
    ? clEnqueueWriteBufferRect(q, m, CL_TRUE, origin, zero, region, row, slice, region[0],
        region[0] * region[1], host, 0, nullptr, nullptr)
    : clEnqueueReadBufferRect(q, m, CL_TRUE, origin, zero, region, row, slice, region[0],
        region[0] * region[1], host, 0, nullptr, nullptr);
  return this->Res->Check(err, write ? "clEnqueueWriteBufferRect(ghost points)"
                                     : "clEnqueueReadBufferRect(ghost points)");
}

bool OpenCLSolver::TransferPacked(const int lo[3], const int hi[3], void* host, bool write)
{
  const int* n = this->GetProblem().Dims;
  const std::size_t ss = this->Res->StoreSize();
  const int size[3] = { hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2] };
  const std::size_t global[3] = { static_cast<std::size_t>(size[0]),
    static_cast<std::size_t>(size[1]), static_cast<std::size_t>(size[2]) };
  const std::size_t bytes = global[0] * global[1] * global[2] * ss;
  if (!this->Res->Ensure(BufferId::Packed, bytes))
  {
    return false;
  }
  cl_mem packed = this->Res->Mem(BufferId::Packed);
  KernelArgs args = this->Res->Args(KernelId::PackBox);
  args.Mem(PackBoxArgs::Grid, this->Res->BoxTarget ? this->Res->BoxTarget : this->Res->State())
    .Mem(PackBoxArgs::Packed, packed)
    .Int(PackBoxArgs::Nx, n[0])
    .Int(PackBoxArgs::Ny, n[1])
    .Int3(PackBoxArgs::Ox, lo)
    .Int3(PackBoxArgs::Bx, size)
    .Int(PackBoxArgs::Units, static_cast<int>(ss / 2))
    .Int(PackBoxArgs::Unpack, write ? 1 : 0);
  cl_command_queue q = this->Res->GetQueue();
  if (write)
  {
    return this->Res->Check(clEnqueueWriteBuffer(q, packed, CL_TRUE, 0, bytes, host, 0, nullptr,
                              nullptr),
             "clEnqueueWriteBuffer(ghost points)") &&
      this->Res->Launch(KernelId::PackBox, args, 3, global, nullptr);
  }
  return this->Res->Launch(KernelId::PackBox, args, 3, global, nullptr) &&
    this->Res->Check(
      clEnqueueReadBuffer(q, packed, CL_TRUE, 0, bytes, host, 0, nullptr, nullptr),
      "clEnqueueReadBuffer(ghost points)");
}

// Ghost values travel as doubles; single and half values are exact in double and back (ToHalf
// of a half value is that value), so the ranks' states stay bit-identical to a serial one.
bool OpenCLSolver::ReadStateBox(const int lo[3], const int hi[3], double* out)
{
  const std::size_t count = static_cast<std::size_t>(hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
  if (count == 0 || this->Res->IsDouble())
  {
    return count == 0 || this->TransferBox(lo, hi, out, false);
  }
  this->BoxBytes.resize(count * this->Res->StoreSize());
  if (!this->TransferBox(lo, hi, this->BoxBytes.data(), false))
  {
    return false;
  }
  if (this->Res->IsHalf())
  {
    const std::uint16_t* h = reinterpret_cast<const std::uint16_t*>(this->BoxBytes.data());
    std::transform(h, h + count, out, [](std::uint16_t v) { return FromHalf(v); });
  }
  else
  {
    const float* f = reinterpret_cast<const float*>(this->BoxBytes.data());
    std::copy(f, f + count, out);
  }
  return true;
}

bool OpenCLSolver::WriteStateBox(const int lo[3], const int hi[3], const double* in)
{
  const std::size_t count = static_cast<std::size_t>(hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
  if (count == 0 || this->Res->IsDouble())
  {
    return count == 0 || this->TransferBox(lo, hi, const_cast<double*>(in), true);
  }
  this->BoxBytes.resize(count * this->Res->StoreSize());
  if (this->Res->IsHalf())
  {
    std::uint16_t* h = reinterpret_cast<std::uint16_t*>(this->BoxBytes.data());
    std::transform(in, in + count, h, [](double v) { return ToHalf(v, false); });
  }
  else
  {
    float* f = reinterpret_cast<float*>(this->BoxBytes.data());
    std::transform(in, in + count, f, [](double v) { return static_cast<float>(v); });
  }
  return this->TransferBox(lo, hi, this->BoxBytes.data(), true);
}

bool OpenCLSolver::ReadFluence(float* out, double scale)
{
  return this->ReadState(out, scale);
}

bool OpenCLSolver::ReadFluence(double* out, double scale)
{
  return this->ReadState(out, scale);
}

bool OpenCLSolver::ReadIrradiance(float* out, double scale)
{
  const Problem& p = this->GetProblem();
  const std::size_t n = static_cast<std::size_t>(p.NumberOfPoints());
  // Transient: 12 bytes per point for the time of one kernel and one read.
  if (!this->Res->Ensure(BufferId::Scratch, 3 * n * sizeof(float)))
  {
    return false;
  }
  KernelArgs args = this->Res->Args(KernelId::Irradiance);
  args.Mem(IrradianceArgs::Phi, this->Res->State())
    .Mem(IrradianceArgs::DField, this->Res->Mem(BufferId::DField))
    .Mem(IrradianceArgs::E, this->Res->Mem(BufferId::Scratch))
    .Real(IrradianceArgs::D0, p.DConstant);
  for (int a = 0; a < 3; ++a)
  {
    // Half storage: D / DScale is stored, and the flux is linear in the face D.
    args.Real(IrradianceArgs::Ihx + a, p.Dims[a] > 1 ? this->Res->DScale / p.Spacing[a] : 0.0);
  }
  args.Int3(IrradianceArgs::Nx, p.Dims);
  std::size_t local[3], global[3];
  PointRange(p.Dims, global, local);
  const bool ok = this->Res->Launch(KernelId::Irradiance, args, 3, global, local) &&
    this->Res->Check(clEnqueueReadBuffer(this->Res->GetQueue(), this->Res->Mem(BufferId::Scratch),
                       CL_TRUE, 0, 3 * n * sizeof(float), out, 0, nullptr, nullptr),
      "clEnqueueReadBuffer(irradiance)");
  this->Res->Release(BufferId::Scratch);
  if (ok && scale != 1.0)
  {
    for (std::size_t i = 0; i < 3 * n; ++i)
    {
      out[i] = static_cast<float>(scale * out[i]);
    }
  }
  return ok;
}

} // namespace ld
