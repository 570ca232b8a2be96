// SPDX-License-Identifier: BSD-3-Clause
#include "ldOpenCLSolver.h"

#include "ldOpenCLKernels.h"
#include "ldOpenCLResources.h"
#include "ldOpenCLSteady.h"
#include "ldOpenCLStepper.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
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

// Single and double: the power of two nearest the largest value, unless that would push the
// smallest positive one below 2^-120 (the kernels flush denormals, and a D of 1e-11 next to
// 1e37 still carries light): then the smallest is kept at 2^-120, as long as the largest stays
// below 2^120 (the faces, lo (hi / (a + b)), never exceed the larger value). Ordinary fields
// (a span below 2^120) keep the first choice, and so their bits.
double SpanDivisor(const std::vector<float>& v)
{
  const double largest = FieldScale(v);
  double smallest = largest;
  for (float x : v)
  {
    if (x > 0.0f && std::isfinite(x))
    {
      smallest = std::min(smallest, static_cast<double>(x));
    }
  }
  const double divisor = Problem::PowerOfTwo(largest);
  const double keep = std::ldexp(1.0, -120);
  if (smallest / divisor >= keep)
  {
    return divisor;
  }
  const double lower = Problem::PowerOfTwo(smallest / keep);
  return largest / lower <= std::ldexp(1.0, 120) ? lower : divisor;
}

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

OpenCLSolver::OpenCLSolver()
  : Res(new OpenCLResources(this->Error))
  , Stepper(new OpenCLStepper(*this->Res))
  , Steady(new OpenCLSteady(*this->Res, *this->Stepper))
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
  // The multigrid hierarchy's buffers are of the old context, or of the old arithmetic type.
  this->Steady->ReleaseMultigrid();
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

void OpenCLSolver::SetVectorWidth(int points)
{
  this->Stepper->Requested.VectorWidth = points;
}

int OpenCLSolver::GetVectorWidth() const
{
  return this->Stepper->VectorWidth();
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

std::string OpenCLSolver::GetStepKernelChoice() const
{
  // The tile actually run (the rule's rows where the choice left them to it).
  const std::string name = this->Stepper->GetKernelName();
  return name == "fused" || name == "faces" ? name + ":" + std::to_string(this->Stepper->GetFusedSteps()) + ":" +
      std::to_string(this->Stepper->GetFusedRows())
                         : name;
}

std::string OpenCLSolver::GetStepKernelOrigin() const
{
  return this->Stepper->GetChoiceOrigin();
}

std::string OpenCLSolver::GetStepKernelKey() const
{
  return this->Stepper->GetTuningKey();
}

std::vector<std::pair<std::string, double>> OpenCLSolver::GetStepKernelMeasurements() const
{
  return this->Stepper->GetMeasurements();
}

double OpenCLSolver::GetStepKernelMeasurementMs() const
{
  return this->Stepper->GetMeasurementMs();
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
    this->Stepper->Requested.SpareBytes = limit - need;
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
  // D and Ka go to the device divided by scales near their maxima (see OpenCLResources::DScale):
  // half by the maxima themselves, so that both lie in [0, 1] (half's largest value is 65504,
  // its smallest normal 6.1e-5); single and double by the nearest powers of two. The fields of
  // the problem are already float values times a double scale (Problem::DFieldScale); the
  // sources and the initial fluence are scaled by SetProblem.
  const bool kaField = KaMode(p) == 3;
  const bool half = this->Res->IsHalf();
  auto divisor = [half](const std::vector<float>& v) {
    return half ? FieldScale(v) : SpanDivisor(v);
  };
  const double dDivisor = p.HasDField() ? divisor(p.DField) : 1.0;
  const double kaDivisor = kaField ? divisor(p.KaField) : 1.0;
  this->Res->DScale =
    p.HasDField() ? p.DFieldScale * dDivisor : Problem::PowerOfTwo(p.DConstant);
  this->Res->KaScale = kaField ? p.KaFieldScale * kaDivisor : 1.0;
  this->Res->D0Stored = p.DConstant / this->Res->DScale;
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
  else if (!this->Res->UploadField(BufferId::DField, p.DField, dDivisor, true))
  {
    return false;
  }
  if (!kaField)
  {
    this->Res->Release(BufferId::KaField);
    return true;
  }
  return this->Res->UploadField(BufferId::KaField, p.KaField, kaDivisor, false);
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
  auto boxOf = [this](int s, int lo[3], int hi[3]) {
    this->ActiveBox(this->IterationsDone + s, lo, hi);
  };
  return this->Stepper->Iterate(this->GetProblem(), n, this->PreviousStateNeeded, boxOf);
}

void OpenCLSolver::OperatorScalars(double values[6], double unit) const
{
  // unit x the operator, for the device's D / DScale and Ka / KaScale (see UploadFields): each
  // scalar a product of O(1) factors formed in double (unit D / h^2, unit Ka), so that no
  // float coefficient overflows or flushes at extreme D, Ka or h.
  const Problem& p = this->GetProblem();
  const double ka = p.AbsorptionKind == Absorption::Constant ? p.KaConstant
    : (p.AbsorptionKind == Absorption::FromAlbedo && !p.HasDField()) ? p.Ka(0)
                                                                    : 0.0;
  const double ds = this->Res->DScale;
  values[0] = this->Res->D0Stored;
  // ld_absorption's field mode multiplies the stored Ka by ka0.
  values[1] = p.AbsorptionKind == Absorption::Field ? unit * this->Res->KaScale
                                                    : (std::isinf(ka) ? 0.0 : unit * ka);
  values[2] =
    p.AbsorptionKind == Absorption::FromAlbedo ? unit * ((1.0 - p.Albedo) / 3.0) / ds : 0.0;
  for (int a = 0; a < 3; ++a)
  {
    values[3 + a] = unit * ds * p.InverseSpacingSquared(a);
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
  // The rates in units of the time unit (O(1) coefficients), divided out below in double.
  const double unit = this->GetTimeUnit();
  double values[6]; // d0, ka0, kalb3, cx, cy, cz
  this->OperatorScalars(values, unit);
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
  const std::size_t global[2] = { static_cast<std::size_t>(box[1]),
    static_cast<std::size_t>(box[2]) };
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
  sums.AbsorptionRate /= unit;
  sums.OutflowRate /= unit;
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
  const std::size_t global[2] = { static_cast<std::size_t>(box[1]),
    static_cast<std::size_t>(box[2]) };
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

ConjugateGradientBackend* OpenCLSolver::GetSteadyBackend()
{
  if (this->Res->IsHalf())
  {
    // CG's residual must fall far below half's 2^-11 relative precision, and its vectors
    // would double the memory that half storage saves.
    this->Error = "the steady-state solver needs single or double precision; half storage is "
                  "for time stepping (choose Precision = Single, or the time-stepping solver)";
    return nullptr;
  }
  // The steady equation times the time unit, A phi = q as (unit A) phi = unit q: O(1)
  // coefficients, and (the state being in units of unit q_max) a right-hand side of at most 1.
  double scalars[6];
  this->OperatorScalars(scalars, this->GetTimeUnit());
  double largest = 0.0;
  for (double v : scalars)
  {
    largest = std::max(largest, std::fabs(v));
  }
  if (!this->Res->IsDouble() && !(largest <= std::numeric_limits<float>::max()))
  {
    // One unit cannot make both the diffusion and an absorption this much stronger O(1).
    std::ostringstream os;
    os << "the steady operator's coefficients in units of the stability limit (up to "
       << largest << ", an absorption that strong against the diffusion) exceed float's range "
       << "(3.4e38): choose Precision = Double, or time stepping (its absorption is implicit)";
    this->Error = os.str();
    return nullptr;
  }
  int lo[3], hi[3];
  this->OwnedBox(lo, hi);
  this->Steady->Bind(
    this->GetProblem(), scalars, this->GetTimeUnit(), lo, hi, this->GetDistribution() != nullptr);
  return this->Steady.get();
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
    std::size_t bad = 0;
    for (std::size_t i = 0; i < n; ++i)
    {
      bad += std::isfinite(out[i]) ? 0 : 1;
      out[i] = scale != 1.0 ? static_cast<T>(scale * out[i]) : out[i];
    }
    return this->StateInRange(bad);
  }
  // Another type: convert slice by slice, so the host never holds a second full-size copy.
  const std::size_t slice = std::size_t(1) << 20;
  const std::size_t ss = this->Res->StoreSize();
  std::vector<char> tmp(std::min(n, slice) * ss);
  std::size_t bad = 0;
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
      bad += std::isfinite(v) ? 0 : 1;
      out[first + i] = static_cast<T>(scale * v);
    }
  }
  return this->StateInRange(bad);
}

bool OpenCLSolver::StateInRange(std::size_t bad)
{
  if (bad == 0)
  {
    return true;
  }
  // The state itself overflowed on the device (the scaled output's range is Solver's check).
  std::ostringstream os;
  os << bad << " fluence values overflowed the device's storage during the run: the state, "
     << "held in units of " << this->GetStateScale() << ", exceeded "
     << (this->Res->IsHalf() ? "half precision's largest value (65504); choose single precision"
                             : (this->Res->IsDouble() ? "double precision's range (1.8e308)"
                                                      : "single precision's range (3.4e38)"));
  this->Error = os.str();
  return false;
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

bool OpenCLSolver::FlushesSmallValues() const
{
  return this->Res && this->Res->IsHalf();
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
    .Real(IrradianceArgs::D0, this->Res->D0Stored);
  // D / DScale is stored, and the flux is linear in the face D: the kernel gets DScale / h per
  // axis divided by a power of two near its largest (O(1) factors, exact), and the host's
  // double scale takes that power back.
  double largest = 0.0;
  for (int a = 0; a < 3; ++a)
  {
    largest = std::max(largest, p.Dims[a] > 1 ? this->Res->DScale / p.Spacing[a] : 0.0);
  }
  const double unit = Problem::PowerOfTwo(largest);
  scale *= unit;
  // The kernel writes float. In double precision its factors are double: the scale's power of
  // two goes into them, so that the kernel forms the result at its own magnitude in double and
  // rounds once (a state far below float's range would otherwise be written as a subnormal
  // float and scaled up, keeping a few bits).
  const double folded = this->Res->IsDouble() ? Problem::PowerOfTwo(scale) : 1.0;
  scale /= folded;
  for (int a = 0; a < 3; ++a)
  {
    args.Real(IrradianceArgs::Ihx + a,
      p.Dims[a] > 1 ? this->Res->DScale / p.Spacing[a] / unit * folded : 0.0);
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
