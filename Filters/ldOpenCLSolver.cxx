// SPDX-License-Identifier: BSD-3-Clause
#include "ldOpenCLSolver.h"

#include "ldOpenCLKernels.h"

#define CL_TARGET_OPENCL_VERSION 120
#ifdef __APPLE__
#include <OpenCL/cl.h>
#else
#include <CL/cl.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <vector>

namespace ld
{

namespace
{
std::size_t RoundUp(std::size_t v, std::size_t m)
{
  return (v + m - 1) / m * m;
}

// IEEE binary16 from a double, rounded to nearest even or (truncate) toward zero. Exact
// power-of-two scaling and nearbyint/trunc keep it obviously correct; speed is not critical
// (once per upload). Subnormal halves (down to 2^-24) are kept; NaN becomes a quiet NaN.
std::uint16_t ToHalf(double v, bool truncate)
{
  const std::uint16_t sign = std::signbit(v) ? 0x8000 : 0;
  const double a = std::fabs(v);
  if (std::isnan(v))
  {
    return 0x7e00;
  }
  if (a == 0.0)
  {
    return sign;
  }
  int e = 0;
  std::frexp(a, &e); // a = f 2^e, f in [0.5, 1)
  e -= 1;            // a = g 2^e, g in [1, 2)
  auto round = [truncate](double x) { return truncate ? std::trunc(x) : std::nearbyint(x); };
  if (e < -14)
  {
    // Subnormal: a multiple of 2^-24 (1024 is the smallest normal, whose bits are the same).
    return static_cast<std::uint16_t>(sign | static_cast<std::uint16_t>(round(std::ldexp(a, 24))));
  }
  double m = round(std::ldexp(a, 10 - e)); // in [1024, 2048]
  if (m >= 2048.0)
  {
    m = 1024.0;
    ++e;
  }
  if (e > 15)
  {
    return static_cast<std::uint16_t>(sign | (truncate && std::isfinite(a) ? 0x7bff : 0x7c00));
  }
  return static_cast<std::uint16_t>(
    sign | ((e + 15) << 10) | (static_cast<std::uint16_t>(m) - 1024));
}

double FromHalf(std::uint16_t h)
{
  const int e = (h >> 10) & 0x1f, m = h & 0x3ff;
  const double s = (h & 0x8000) ? -1.0 : 1.0;
  if (e == 0)
  {
    return s * std::ldexp(static_cast<double>(m), -24);
  }
  if (e == 31)
  {
    return m ? std::nan("") : s * HUGE_VAL;
  }
  return s * std::ldexp(static_cast<double>(1024 + m), e - 25);
}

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

// x is the fastest axis: a long x run per work-group lets PoCL vectorise along it.
void LocalSize(const int box[3], std::size_t local[3])
{
  std::size_t lx = 1;
  while (lx < static_cast<std::size_t>(box[0]) && lx < 64)
  {
    lx *= 2;
  }
  local[0] = lx;
  local[1] = box[1] > 1 ? std::min<std::size_t>(4, 256 / lx) : 1;
  local[2] = 1;
}

// The split kernels' work-groups. Measured on PoCL 3.1: 16 x 16 runs the interior
// kernel 1.7x faster at 64^3 and 128^3 than LocalSize's 64 x 4, and the same at 256^3 (the
// point kernel, on the contrary, is 1.3x slower with it); a slab one point thick in x (the
// split's x faces) gets a long y run instead.
void SplitLocalSize(const int box[3], std::size_t local[3])
{
  auto pow2 = [](int n, std::size_t cap) {
    std::size_t v = 1;
    while (v < static_cast<std::size_t>(n) && v < cap)
    {
      v *= 2;
    }
    return v;
  };
  local[0] = pow2(box[0], 16);
  local[1] = pow2(box[1], std::min<std::size_t>(64, 256 / local[0]));
  local[2] = 1;
}

// ld_step_fused takes the step kernels' leading arguments, so that one loop sets them for all.
constexpr bool SameArgs(unsigned int fused, unsigned int step)
{
  return fused == step;
}
static_assert(SameArgs(FusedArgs::Phi, StepArgs::Phi) && SameArgs(FusedArgs::Out, StepArgs::Out) &&
    SameArgs(FusedArgs::DField, StepArgs::DField) &&
    SameArgs(FusedArgs::KaField, StepArgs::KaField) && SameArgs(FusedArgs::D0, StepArgs::D0) &&
    SameArgs(FusedArgs::Cz, StepArgs::Cz) && SameArgs(FusedArgs::Nx, StepArgs::Nx) &&
    SameArgs(FusedArgs::Nz, StepArgs::Nz),
  "ld_step_fused's leading arguments are those of ld_step");

// Sets the arguments of one kernel by position (the enums of ldOpenCLKernels.h) and keeps the
// first error. Real values are converted to the device's arithmetic type.
class KernelArgs
{
public:
  KernelArgs(cl_kernel k, bool doubleReal)
    : K(k)
    , DoubleReal(doubleReal)
  {
  }
  KernelArgs& Mem(cl_uint i, cl_mem m) { return this->Raw(i, sizeof(cl_mem), m ? &m : nullptr); }
  KernelArgs& Int(cl_uint i, int v)
  {
    const cl_int x = v;
    return this->Raw(i, sizeof(cl_int), &x);
  }
  KernelArgs& Long(cl_uint i, std::int64_t v)
  {
    const cl_long x = v;
    return this->Raw(i, sizeof(cl_long), &x);
  }
  KernelArgs& Real(cl_uint i, double v)
  {
    const float f = static_cast<float>(v);
    return this->DoubleReal ? this->Raw(i, sizeof(double), &v) : this->Raw(i, sizeof(float), &f);
  }
  /// Local memory of `bytes`.
  KernelArgs& Local(cl_uint i, std::size_t bytes) { return this->Raw(i, bytes, nullptr); }
  /// Three consecutive int arguments from first, e.g. a box origin.
  KernelArgs& Int3(cl_uint first, const int v[3])
  {
    return this->Int(first, v[0]).Int(first + 1, v[1]).Int(first + 2, v[2]);
  }
  cl_int Error() const { return this->Err; }

private:
  KernelArgs& Raw(cl_uint i, std::size_t size, const void* value)
  {
    const cl_int err = clSetKernelArg(this->K, i, size, value);
    this->Err = this->Err == CL_SUCCESS ? err : this->Err;
    return *this;
  }
  cl_kernel K;
  bool DoubleReal;
  cl_int Err = CL_SUCCESS;
};

// The box arguments (origin o, size b) of ld_step, ld_step_interior and ld_step_vector.
cl_int SetBoxArgs(cl_kernel k, const int o[3], const int b[3])
{
  return KernelArgs(k, false).Int3(StepArgs::Ox, o).Int3(StepArgs::Bx, b).Error();
}
}

OpenCLSolver::OpenCLSolver()
  : CL(new OpenCLContext)
{
}

OpenCLSolver::~OpenCLSolver()
{
  for (cl_kernel k : { this->StepKernel, this->SourceKernel, this->ChangeKernel,
         this->IrradianceKernel, this->EnergyKernel, this->InteriorKernel, this->PackKernel,
         this->VectorKernel, this->FusedKernel })
  {
    if (k)
    {
      clReleaseKernel(k);
    }
  }
  for (Buffer* b : { &this->Phi[0], &this->Phi[1], &this->DBuffer, &this->KaBuffer,
         &this->SourceIndex, &this->SourceValue, &this->Partial, &this->Scratch,
         &this->CGR, &this->CGP, &this->CGQ, &this->CGInvDiag, &this->CGScalars, &this->CGPartial,
         &this->SourceRate, &this->Packed, &this->PlaneStart })
  {
    this->ReleaseBuffer(*b);
  }
  for (cl_kernel k : this->CG)
  {
    if (k)
    {
      clReleaseKernel(k);
    }
  }
}

bool OpenCLSolver::Configure(const std::string& deviceRequest, Precision precision)
{
  this->Error.clear();
  const cl_device_id before = this->CL->IsReady() ? this->CL->GetDevice().Device : nullptr;
  if (!this->CL->Select(deviceRequest, this->Error))
  {
    return false;
  }
  if (this->CL->GetDevice().Device != before)
  {
    // Kernels and buffers belong to the old context.
    for (cl_kernel* k : { &this->StepKernel, &this->SourceKernel,
           &this->ChangeKernel, &this->IrradianceKernel, &this->EnergyKernel, &this->InteriorKernel,
           &this->PackKernel, &this->VectorKernel, &this->FusedKernel })
    {
      if (*k)
      {
        clReleaseKernel(*k);
        *k = nullptr;
      }
    }
    for (Buffer* b : { &this->Phi[0], &this->Phi[1], &this->DBuffer, &this->KaBuffer,
           &this->SourceIndex, &this->SourceValue, &this->Partial, &this->Scratch,
           &this->CGR, &this->CGP, &this->CGQ, &this->CGInvDiag,
           &this->CGScalars, &this->CGPartial, &this->SourceRate, &this->Packed, &this->PlaneStart })
    {
      this->ReleaseBuffer(*b);
    }
    for (cl_kernel& k : this->CG)
    {
      if (k)
      {
        clReleaseKernel(k);
        k = nullptr;
      }
    }
    this->ProgramOptions.clear();
    this->CGOptions.clear();
    this->PackOptions.clear();
  }
  if (precision == Precision::Double && !this->CL->GetDevice().HasDouble)
  {
    this->Error = "double precision was requested but " + this->CL->GetDevice().Describe() +
      " does not support cl_khr_fp64; choose single precision";
    return false;
  }
  this->Real = precision;
  this->RealSize = precision == Precision::Double ? sizeof(double) : sizeof(float);
  this->StoreSize = precision == Precision::Half ? 2 : this->RealSize;
  return true;
}

std::string OpenCLSolver::GetDeviceName() const
{
  return this->CL->IsReady() ? this->CL->GetDevice().Describe() : std::string("(none)");
}

std::int64_t OpenCLSolver::GetStateBytes() const
{
  std::int64_t total = 0;
  for (const Buffer* b : { &this->Phi[0], &this->Phi[1], &this->DBuffer, &this->KaBuffer,
         &this->SourceIndex, &this->SourceValue, &this->Partial, &this->CGR,
         &this->CGP, &this->CGQ, &this->CGInvDiag, &this->CGScalars, &this->CGPartial,
         &this->SourceRate, &this->PlaneStart })
  {
    total += static_cast<std::int64_t>(b->Bytes);
  }
  return total;
}

bool OpenCLSolver::Check(int err, const char* what)
{
  if (err == CL_SUCCESS)
  {
    return true;
  }
  this->Error = std::string(what) + " failed on " + this->GetDeviceName() + ": " +
    OpenCLContext::ErrorName(err);
  return false;
}

void OpenCLSolver::ReleaseBuffer(Buffer& b)
{
  if (b.Mem)
  {
    clReleaseMemObject(b.Mem);
  }
  b = Buffer();
}

bool OpenCLSolver::EnsureBuffer(Buffer& b, std::size_t bytes)
{
  bytes = std::max<std::size_t>(bytes, 16);
  // Reused while it fits without wasting more than half of it (the active box grows).
  if (b.Mem && b.Bytes >= bytes && b.Bytes <= 2 * bytes)
  {
    return true;
  }
  this->ReleaseBuffer(b);
  if (bytes > this->CL->GetDevice().MaxAllocation)
  {
    std::ostringstream os;
    os << "a buffer of " << bytes << " bytes exceeds the largest allocation of "
       << this->GetDeviceName() << " (" << this->CL->GetDevice().MaxAllocation << " bytes)";
    this->Error = os.str();
    return false;
  }
  cl_int err = CL_SUCCESS;
  b.Mem = clCreateBuffer(this->CL->GetContext(), CL_MEM_READ_WRITE, bytes, nullptr, &err);
  if (err != CL_SUCCESS)
  {
    b.Mem = nullptr;
    return this->Check(err, "clCreateBuffer");
  }
  b.Bytes = bytes;
  return true;
}

bool OpenCLSolver::Upload(Buffer& b, const void* data, std::size_t bytes)
{
  return this->EnsureBuffer(b, bytes) &&
    this->Check(clEnqueueWriteBuffer(
                  this->CL->GetQueue(), b.Mem, CL_TRUE, 0, bytes, data, 0, nullptr, nullptr),
      "clEnqueueWriteBuffer");
}

std::uint64_t OpenCLSolver::RequiredBytes(const Problem& p) const
{
  const std::uint64_t n = static_cast<std::uint64_t>(p.NumberOfPoints());
  std::uint64_t fields = 2; // the two fluence buffers
  fields += p.HasDField() ? 1 : 0;
  fields += p.AbsorptionKind == Absorption::Field ? 1 : 0;
  return n * fields * this->StoreSize +
    p.Sources.size() * (sizeof(cl_long) + this->RealSize);
}

bool OpenCLSolver::Initialize()
{
  if (!this->CL->IsReady())
  {
    this->Error = "the OpenCL backend was not configured with a device";
    return false;
  }
  const Problem& p = this->GetProblem();
  {
    const std::uint64_t need = this->RequiredBytes(p);
    const OpenCLDeviceInfo& dev = this->CL->GetDevice();
    const std::uint64_t limit = this->MemoryLimit > 0 ? this->MemoryLimit : dev.GlobalMemory;
    const std::uint64_t field = static_cast<std::uint64_t>(p.NumberOfPoints()) * this->StoreSize;
    if (need > limit || field > dev.MaxAllocation)
    {
      std::ostringstream os;
      os << "the problem needs " << need << " bytes of device memory (buffers of " << field
         << " bytes) but " << this->GetDeviceName() << " allows " << limit << " in all"
         << (this->MemoryLimit > 0 ? " (the memory limit set)" : "") << " and "
         << dev.MaxAllocation << " per buffer";
      this->Error = os.str();
      return false;
    }
  }
  const bool dfield = p.HasDField();
  int kaMode = 0;
  if (p.HasAbsorption())
  {
    kaMode = p.AbsorptionKind == Absorption::Field ? 3
                                                   : (p.AbsorptionKind == Absorption::FromAlbedo && dfield ? 2 : 1);
  }
  std::ostringstream opts;
  opts << "-DLD_DOUBLE=" << (this->Real == Precision::Double ? 1 : 0)
       << " -DLD_HALF=" << (this->Real == Precision::Half ? 1 : 0)
       << " -DLD_D_FIELD=" << (dfield ? 1 : 0) << " -DLD_KA_MODE=" << kaMode
       << " -DLD_VACUUM=" << (p.BoundaryKind == Boundary::Vacuum ? 1 : 0)
       << " -DLD_VW=" << this->VectorWidth() << " -cl-denorms-are-zero";
  // Software prefetch in the fused kernel's first step (CPUs only: the x86 instruction; on
  // PoCL the OpenCL prefetch() built-in does nothing).
  opts << " -DLD_CPU_PREFETCH=" << (this->CPUPrefetch && !this->CL->GetDevice().IsGPU ? 1 : 0);
  if (opts.str() != this->ProgramOptions || !this->StepKernel)
  {
    cl_program program = this->CL->GetProgram(opts.str(), this->Error);
    if (!program)
    {
      return false;
    }
    cl_kernel* kernels[] = { &this->StepKernel, &this->SourceKernel,
      &this->ChangeKernel, &this->IrradianceKernel, &this->EnergyKernel, &this->InteriorKernel,
      &this->VectorKernel, &this->FusedKernel };
    const char* names[] = { "ld_step", "ld_add_sources", "ld_change_rows", "ld_irradiance",
      "ld_energy_rows", "ld_step_interior", "ld_step_vector", "ld_step_fused" };
    for (int i = 0; i < 8; ++i)
    {
      if (*kernels[i])
      {
        clReleaseKernel(*kernels[i]);
      }
      cl_int err = CL_SUCCESS;
      *kernels[i] = clCreateKernel(program, names[i], &err);
      if (err != CL_SUCCESS)
      {
        *kernels[i] = nullptr;
        return this->Check(err, names[i]);
      }
    }
    this->ProgramOptions = opts.str();
  }

  const std::size_t n = static_cast<std::size_t>(p.NumberOfPoints());
  cl_command_queue q = this->CL->GetQueue();
  const double zero = 0.0;
  // The conjugate-gradient vectors exist only while a steady state is solved for.
  for (Buffer* b : { &this->CGR, &this->CGP, &this->CGQ, &this->CGInvDiag, &this->CGScalars,
         &this->CGPartial, &this->SourceRate })
  {
    this->ReleaseBuffer(*b);
  }
  // Half storage divides D and Ka by their maxima, so that both lie in [0, 1] (half's largest
  // value is 65504, its smallest normal 6.1e-5); the sources and the initial fluence are
  // already scaled to a unit maximum by SetProblem.
  this->DScale = this->Real == Precision::Half && dfield ? FieldScale(p.DField) : 1.0;
  this->KaScale = this->Real == Precision::Half && kaMode == 3 ? FieldScale(p.KaField) : 1.0;
  // Converts a host field to the device's storage type (divided by scale) and uploads it.
  // truncate rounds toward zero: used for D, so that the stored D never exceeds the D from
  // which the stability limit was computed.
  auto uploadField = [&](Buffer& b, const std::vector<float>& v, double scale, bool truncate) {
    if (this->Real == Precision::Single)
    {
      return this->Upload(b, v.data(), v.size() * sizeof(float));
    }
    if (this->Real == Precision::Half)
    {
      std::vector<std::uint16_t> h(v.size());
      for (std::size_t i = 0; i < v.size(); ++i)
      {
        h[i] = ToHalf(static_cast<double>(v[i]) / scale, truncate);
      }
      return this->Upload(b, h.data(), h.size() * sizeof(std::uint16_t));
    }
    const std::vector<double> d(v.begin(), v.end());
    return this->Upload(b, d.data(), d.size() * sizeof(double));
  };
  for (int b = 0; b < 2; ++b)
  {
    Buffer& buffer = this->Phi[b];
    if (b == 0 && !p.InitialFluence.empty())
    {
      if (!uploadField(buffer, p.InitialFluence, 1.0, false))
      {
        return false;
      }
    }
    else if (!this->EnsureBuffer(buffer, n * this->StoreSize) ||
      !this->Check(clEnqueueFillBuffer(q, buffer.Mem, &zero, this->StoreSize, 0,
                     n * this->StoreSize, 0, nullptr, nullptr),
        "clEnqueueFillBuffer"))
    {
      return false;
    }
  }
  this->Current = 0;
  if (dfield)
  {
    if (!uploadField(this->DBuffer, p.DField, this->DScale, true))
    {
      return false;
    }
  }
  else
  {
    this->ReleaseBuffer(this->DBuffer);
  }
  if (kaMode == 3)
  {
    if (!uploadField(this->KaBuffer, p.KaField, this->KaScale, false))
    {
      return false;
    }
  }
  else
  {
    this->ReleaseBuffer(this->KaBuffer);
  }

  const std::size_t ns = p.Sources.size();
  if (ns > 0)
  {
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
    bool ok = this->Upload(this->SourceIndex, idx.data(), ns * sizeof(cl_long));
    if (this->Real != Precision::Double)
    {
      const std::vector<float> f(value.begin(), value.end());
      ok = ok && this->Upload(this->SourceValue, f.data(), ns * sizeof(float));
    }
    else
    {
      ok = ok && this->Upload(this->SourceValue, value.data(), ns * sizeof(double));
    }
    if (!ok)
    {
      return false;
    }
    if (impulse)
    {
      // The impulse adds to the initial state (zero, or the given initial fluence).
      const cl_int count = static_cast<cl_int>(ns);
      const std::size_t global = RoundUp(ns, 64);
      cl_kernel k = this->SourceKernel;
      if (!this->Check(KernelArgs(k, false)
                         .Mem(AddSourcesArgs::Out, this->Phi[0].Mem)
                         .Mem(AddSourcesArgs::Idx, this->SourceIndex.Mem)
                         .Mem(AddSourcesArgs::Inc, this->SourceValue.Mem)
                         .Int(AddSourcesArgs::SourceCount, count)
                         .Error(),
            "clSetKernelArg(ld_add_sources)") ||
        !this->Check(clEnqueueNDRangeKernel(q, k, 1, nullptr, &global, nullptr, 0, nullptr, nullptr),
          "clEnqueueNDRangeKernel(ld_add_sources)"))
      {
        return false;
      }
    }
  }
  else
  {
    this->ReleaseBuffer(this->SourceIndex);
    this->ReleaseBuffer(this->SourceValue);
  }
  // Measured on PoCL: fused (vector steps, several per pass)
  // is the fastest in single and double precision on CPUs, so it is their default; split is
  // the GPUs'; points stays selectable for benchmarks. Half storage runs vector and
  // fused too (ld_vload_half: one conversion per chunk), but points for split: PoCL
  // does not vectorise the interior kernel's 16-wide vload_half work-groups (5.5x slower than
  // points at 128^3).
  // Split also needs the six planes that a sweep reuses (phi and D at k-1, k, k+1) to fit the
  // 2 MiB L2 of the machine measured: at 512^3 (6 MiB) its 16 x 16 work-groups, 16 short rows
  // each, were 1.7x slower than points, and in 64 x 4 work-groups still 6 % slower.
  const bool planesFit =
    6.0 * p.Dims[0] * p.Dims[1] * static_cast<double>(this->StoreSize) <= 2.0 * 1024 * 1024;
  // Vector (and fused, built on it: the default on CPUs) keeps only a few planes in use at a
  // time, so it needs no such condition. GPUs get split: one float16 and a z-march per
  // work-item is a CPU layout.
  this->UseVector =
    (this->KernelChoice == KernelShape::Vector || this->KernelChoice == KernelShape::Fused ||
      (this->KernelChoice == KernelShape::Automatic && !this->CL->GetDevice().IsGPU));
  this->UseSplit = this->Real != Precision::Half && planesFit &&
    (this->KernelChoice == KernelShape::Automatic || this->KernelChoice == KernelShape::Split ||
      this->UseVector);
  this->ChooseFusedTile();
  const bool continuous = p.EmissionKind == Emission::Continuous && ns > 0;
  if (this->UseFused && continuous)
  {
    // planestart[k]: the first source (in index order, as uploaded) in z-plane k.
    const std::int64_t sz = static_cast<std::int64_t>(p.Dims[0]) * p.Dims[1];
    std::vector<cl_int> start(static_cast<std::size_t>(p.Dims[2]) + 1);
    for (int k = 0; k <= p.Dims[2]; ++k)
    {
      start[k] = static_cast<cl_int>(std::lower_bound(p.Sources.begin(), p.Sources.end(), k * sz,
                                       [](const SourceVoxel& s, std::int64_t i) { return s.Index < i; }) -
        p.Sources.begin());
    }
    if (!this->Upload(this->PlaneStart, start.data(), start.size() * sizeof(cl_int)))
    {
      return false;
    }
  }
  else
  {
    this->ReleaseBuffer(this->PlaneStart);
  }
  return this->SetCommonKernels() && this->Check(clFinish(q), "clFinish");
}

void OpenCLSolver::ChooseFusedTile()
{
  const Problem& p = this->GetProblem();
  const int* n = p.Dims;
  const OpenCLDeviceInfo& dev = this->CL->GetDevice();
  this->UseFused = this->UseVector && n[0] >= this->VectorWidth() &&
    (this->KernelChoice == KernelShape::Fused ||
      (this->KernelChoice == KernelShape::Automatic && !dev.IsGPU));
  if (!this->UseFused)
  {
    return;
  }
  // Three steps per pass: measured 10-20 % faster than two at 64^3 and
  // 256^3 with 32-row tiles, the same at 512^3; four were no better than three.
  const int steps = this->FusedStepsRequest >= 2 ? this->FusedStepsRequest : 3;
  // Planes of (rows + 2 (steps - 1) + 1) x nx values in the ring (see ld_step_fused).
  const std::size_t ringPlanes =
    static_cast<std::size_t>(p.HasDField() ? 6 * steps - 2 : 3 * (steps - 1));
  auto ringBytes = [&](int rows) {
    return ringPlanes * static_cast<std::size_t>(rows + 2 * steps - 1) *
      static_cast<std::size_t>(n[0]) * this->RealSize;
  };
  int rows = this->FusedRowsRequest;
  if (rows <= 0)
  {
    // Each step but the last also computes the rows and planes that its neighbour tiles
    // compute (the halo: 2 (K - s) of each on a side inside the grid), so tiles are as
    // large as the cache allows: the ring and the planes of phi and D that the sweep reads
    // share a 2 MiB L2, so up to 64 rows where the ring fits in 768 KiB (64 rows up to 128
    // points wide with 3 steps, 32 up to 256, 16 at 512), else fewer.
    rows = std::min(n[1], 64);
    while (rows > 4 && ringBytes(rows) > 768 * 1024)
    {
      rows /= 2;
    }
  }
  rows = std::max(1, std::min(rows, n[1]));
  const int ytiles = (n[1] + rows - 1) / rows;
  int planes = this->FusedPlanesRequest;
  if (planes <= 0)
  {
    // One tile per compute unit at least, and no more z splits than that needs: more and
    // smaller tiles balanced no better and paid more halo (measured: 64^3 in 64 x 32 tiles,
    // 2 of them, 7-9 % faster than 4 or 8).
    const int want = static_cast<int>(dev.ComputeUnits);
    const int zsplit = std::max(1, (want + ytiles - 1) / ytiles);
    planes = (n[2] + zsplit - 1) / zsplit;
  }
  planes = std::max(1, std::min(planes, n[2]));
  const std::size_t bytes = ringBytes(rows);
  if (bytes > dev.LocalMemory)
  {
    this->UseFused = false;
    return;
  }
  this->FusedRows = rows;
  this->FusedPlanes = planes;
  this->FusedSteps = steps;
  this->FusedYTiles = ytiles;
  this->FusedTiles = ytiles * ((n[2] + planes - 1) / planes);
  this->FusedRingBytes = bytes;
}

bool OpenCLSolver::SetCommonKernels()
{
  // Arguments that stay the same for every step of this problem.
  const Problem& p = this->GetProblem();
  const double dt = this->GetTimeStep();
  // A constant Ka (given, or from the albedo with a constant D) is folded into kinv.
  const bool constantKa = p.HasAbsorption() &&
    (p.AbsorptionKind == Absorption::Constant ||
      (p.AbsorptionKind == Absorption::FromAlbedo && !p.HasDField()));
  const double ka = constantKa ? p.Ka(0) : 0.0;
  // Half storage: the kernels see D / DScale and Ka / KaScale. The face D is homogeneous of
  // degree 1 in the two D values, so multiplying dt/h^2 by DScale restores every flux (and
  // the vacuum wall terms, dt/h^2 D_i); the albedo term D/(D + kalb) needs kalb / DScale, and
  // the Ka field term dt Ka needs dt KaScale. Both neighbours of a face read the same stored
  // D, so fluxes stay exactly antisymmetric: the scheme is the fp32 scheme for a medium
  // rounded (toward zero) to half, stepped with half-rounded fluence.
  const double ds = this->DScale;
  const double scalars[7] = { p.DConstant, 1.0 / (1.0 + dt * ka),
    p.AbsorptionKind == Absorption::FromAlbedo ? dt * (1.0 - p.Albedo) / 3.0 / ds : 0.0,
    dt * this->KaScale, dt * ds * p.InverseSpacingSquared(0),
    dt * ds * p.InverseSpacingSquared(1), dt * ds * p.InverseSpacingSquared(2) };
  const bool dbl = this->Real == Precision::Double;
  cl_int err = CL_SUCCESS;
  for (cl_kernel k :
    { this->StepKernel, this->InteriorKernel, this->VectorKernel, this->FusedKernel })
  {
    KernelArgs args(k, dbl);
    args.Mem(StepArgs::DField, this->DBuffer.Mem).Mem(StepArgs::KaField, this->KaBuffer.Mem);
    for (int i = 0; i < 7; ++i)
    {
      args.Real(StepArgs::D0 + i, scalars[i]); // d0, kinv, kalb, dt, cx, cy, cz
    }
    args.Int3(StepArgs::Nx, p.Dims);
    err = err == CL_SUCCESS ? args.Error() : err;
  }
  KernelArgs vector(this->VectorKernel, dbl);
  vector.Int(StepArgs::KSeg, VectorPlanes);
  err = err == CL_SUCCESS ? vector.Error() : err;
  if (this->UseFused)
  {
    const bool sources = this->PlaneStart.Mem != nullptr;
    KernelArgs fused(this->FusedKernel, dbl);
    fused.Int(FusedArgs::Rows, this->FusedRows)
      .Int(FusedArgs::Planes, this->FusedPlanes)
      .Int(FusedArgs::YTiles, this->FusedYTiles)
      .Mem(FusedArgs::SrcIdx, sources ? this->SourceIndex.Mem : nullptr)
      .Mem(FusedArgs::SrcInc, sources ? this->SourceValue.Mem : nullptr)
      .Mem(FusedArgs::PlaneStart, sources ? this->PlaneStart.Mem : nullptr)
      .Int(FusedArgs::Sources, sources ? 1 : 0)
      .Local(FusedArgs::Ring, this->FusedRingBytes);
    err = err == CL_SUCCESS ? fused.Error() : err;
  }

  return this->Check(err, "clSetKernelArg(ld_step)");
}

bool OpenCLSolver::Iterate(int n)
{
  const Problem& p = this->GetProblem();
  cl_command_queue q = this->CL->GetQueue();
  const bool continuous = p.EmissionKind == Emission::Continuous && !p.Sources.empty();
  const cl_int count = static_cast<cl_int>(p.Sources.size());
  const std::size_t sourceGlobal = RoundUp(p.Sources.size(), 64);
  for (int s = 1; s <= n; ++s)
  {
    int lo[3], hi[3];
    this->ActiveBox(this->IterationsDone + s, lo, hi);
    const int box[3] = { hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2] };
    cl_mem in = this->Phi[this->Current].Mem;
    cl_mem out = this->Phi[1 - this->Current].Mem;
    // Up to FusedSteps steps in one pass, once the active box is the whole grid (then it stays
    // so); the last step stays apart when the state before it is to be measured.
    const bool whole = box[0] == p.Dims[0] && box[1] == p.Dims[1] && box[2] == p.Dims[2];
    const int left = n - s + 1 - (this->PreviousStateNeeded ? 1 : 0); // steps that may fuse
    int fused = this->UseFused && whole ? std::min(this->FusedSteps, left) : 0;
    if (fused > 2 && left - fused == 1)
    {
      // Not a lone step at the end (a vector step costs 2-3 fused steps): 4 left go as 2 + 2.
      --fused;
    }
    const bool fuse = fused >= 2;
    if (fuse)
    {
      if (!this->LaunchFused(in, out, fused))
      {
        return false;
      }
      s += fused - 1;
    }
    else if (this->UseVector && box[0] >= this->VectorWidth() && box[1] > 0 && box[2] > 0)
    {
      // One launch for the whole box, grid faces included.
      cl_kernel k = this->VectorKernel;
      if (!this->Check(KernelArgs(k, false).Mem(StepArgs::Phi, in).Mem(StepArgs::Out, out).Error(),
            "clSetKernelArg(ld_step_vector)") ||
        !this->LaunchVector(lo, box))
      {
        return false;
      }
    }
    else if (box[0] > 0 && box[1] > 0 && box[2] > 0 && this->UseSplit)
    {
      // The interior (all six neighbours inside the grid; an axis with one point has none)
      // without boundary tests, then the slabs of the box at the grid's faces with them:
      // z slabs over the whole box, y slabs between them, x slabs between those.
      int ilo[3], ihi[3];
      for (int a = 0; a < 3; ++a)
      {
        ilo[a] = p.Dims[a] > 1 ? std::max(lo[a], 1) : lo[a];
        ihi[a] = p.Dims[a] > 1 ? std::min(hi[a], p.Dims[a] - 1) : hi[a];
      }
      cl_int err = CL_SUCCESS;
      for (cl_kernel k : { this->StepKernel, this->InteriorKernel })
      {
        const cl_int e = KernelArgs(k, false).Mem(StepArgs::Phi, in).Mem(StepArgs::Out, out).Error();
        err = err == CL_SUCCESS ? e : err;
      }
      if (!this->Check(err, "clSetKernelArg(ld_step)"))
      {
        return false;
      }
      if (ilo[0] >= ihi[0] || ilo[1] >= ihi[1] || ilo[2] >= ihi[2])
      {
        if (!this->LaunchStep(this->StepKernel, lo, box))
        {
          return false;
        }
      }
      else
      {
        const int inner[3] = { ihi[0] - ilo[0], ihi[1] - ilo[1], ihi[2] - ilo[2] };
        if (!this->LaunchStep(this->InteriorKernel, ilo, inner))
        {
          return false;
        }
        for (int a = 2; a >= 0; --a)
        {
          // Along axis a: [lo, ilo) and [ihi, hi); the axes above a span the interior, those
          // below the whole box.
          int o[3], b[3];
          for (int c = 0; c < 3; ++c)
          {
            o[c] = c < a ? lo[c] : ilo[c];
            b[c] = c < a ? box[c] : inner[c];
          }
          const int ends[2][2] = { { lo[a], ilo[a] }, { ihi[a], hi[a] } };
          for (const auto& e : ends)
          {
            o[a] = e[0];
            b[a] = e[1] - e[0];
            if (b[a] > 0 && !this->LaunchStep(this->StepKernel, o, b))
            {
              return false;
            }
          }
        }
      }
    }
    else if (box[0] > 0 && box[1] > 0 && box[2] > 0)
    {
      cl_kernel k = this->StepKernel;
      const cl_int err = KernelArgs(k, false)
                           .Mem(StepArgs::Phi, in)
                           .Mem(StepArgs::Out, out)
                           .Int3(StepArgs::Ox, lo)
                           .Int3(StepArgs::Bx, box)
                           .Error();
      std::size_t local[3], global[3];
      LocalSize(box, local);
      for (int a = 0; a < 3; ++a)
      {
        global[a] = RoundUp(static_cast<std::size_t>(box[a]), local[a]);
      }
      if (!this->Check(err, "clSetKernelArg(ld_step)") ||
        !this->Check(clEnqueueNDRangeKernel(q, k, 3, nullptr, global, local, 0, nullptr, nullptr),
          "clEnqueueNDRangeKernel(ld_step)"))
      {
        return false;
      }
    }
    if (continuous && !fuse)
    {
      cl_kernel k = this->SourceKernel;
      const cl_int err = KernelArgs(k, false)
                           .Mem(AddSourcesArgs::Out, out)
                           .Mem(AddSourcesArgs::Idx, this->SourceIndex.Mem)
                           .Mem(AddSourcesArgs::Inc, this->SourceValue.Mem)
                           .Int(AddSourcesArgs::SourceCount, count)
                           .Error();
      if (!this->Check(err, "clSetKernelArg(ld_add_sources)") ||
        !this->Check(
          clEnqueueNDRangeKernel(q, k, 1, nullptr, &sourceGlobal, nullptr, 0, nullptr, nullptr),
          "clEnqueueNDRangeKernel(ld_add_sources)"))
      {
        return false;
      }
    }
    this->Current = 1 - this->Current;
  }
  return this->Check(clFinish(q), "clFinish");
}

bool OpenCLSolver::LaunchStep(cl_kernel k, const int o[3], const int b[3])
{
  const cl_int err = SetBoxArgs(k, o, b);
  std::size_t local[3], global[3];
  SplitLocalSize(b, local);
  for (int a = 0; a < 3; ++a)
  {
    global[a] = RoundUp(static_cast<std::size_t>(b[a]), local[a]);
  }
  return this->Check(err, "clSetKernelArg(ld_step)") &&
    this->Launch(k, 3, global, local, "ld_step");
}

bool OpenCLSolver::LaunchVector(const int o[3], const int b[3])
{
  cl_kernel k = this->VectorKernel;
  const cl_int err = SetBoxArgs(k, o, b);
  std::size_t global[3], local[3];
  this->VectorRange(b, global, local);
  return this->Check(err, "clSetKernelArg(ld_step_vector)") &&
    this->Launch(k, 3, global, local, "ld_step_vector");
}

void OpenCLSolver::VectorRange(const int b[3], std::size_t global[3], std::size_t local[3]) const
{
  // One work-item per chunk of VectorWidth() points of a row and per VectorPlanes planes; a
  // work-group is (up to 64 chunks of) one row, so the rows next to it in y are still in L1
  // when the next work-group of the same thread reads them.
  const std::size_t chunks = (static_cast<std::size_t>(b[0]) + this->VectorWidth() - 1) /
    static_cast<std::size_t>(this->VectorWidth());
  local[0] = std::min<std::size_t>(chunks, 64);
  local[1] = local[2] = 1;
  global[0] = RoundUp(chunks, local[0]);
  global[1] = static_cast<std::size_t>(b[1]);
  global[2] = (static_cast<std::size_t>(b[2]) + VectorPlanes - 1) / VectorPlanes;
}

bool OpenCLSolver::LaunchFused(cl_mem in, cl_mem out, int steps)
{
  cl_kernel k = this->FusedKernel;
  const cl_int err = KernelArgs(k, false)
                       .Mem(FusedArgs::Phi, in)
                       .Mem(FusedArgs::Out, out)
                       .Int(FusedArgs::K, steps)
                       .Error();
  // A work-group of one work-item per tile: it sweeps its tile alone, through its own ring.
  const std::size_t global = static_cast<std::size_t>(this->FusedTiles), local = 1;
  return this->Check(err, "clSetKernelArg(ld_step_fused)") &&
    this->Launch(k, 1, &global, &local, "ld_step_fused");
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
  if (this->Real == Precision::Half && this->GetProblem().AbsorptionKind == Absorption::Field)
  {
    values[1] = this->KaScale; // ld_absorption's field mode multiplies by ka0
  }
  values[2] /= this->DScale;
  for (int a = 3; a < 6; ++a)
  {
    values[a] *= this->DScale;
  }
}

bool OpenCLSolver::ReadPartials(std::size_t count, std::vector<double>& out)
{
  out.resize(count);
  cl_command_queue q = this->CL->GetQueue();
  if (this->Real == Precision::Double)
  {
    return this->Check(clEnqueueReadBuffer(q, this->Partial.Mem, CL_TRUE, 0, count * sizeof(double),
                         out.data(), 0, nullptr, nullptr),
      "clEnqueueReadBuffer(partial sums)");
  }
  std::vector<float> f(count);
  if (!this->Check(clEnqueueReadBuffer(q, this->Partial.Mem, CL_TRUE, 0, count * sizeof(float),
                     f.data(), 0, nullptr, nullptr),
        "clEnqueueReadBuffer(partial sums)"))
  {
    return false;
  }
  std::copy(f.begin(), f.end(), out.begin());
  return true;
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
  if (!this->EnsureBuffer(this->Partial, 3 * rows * this->RealSize))
  {
    return false;
  }
  double values[6];
  this->StorageScalars(values);
  KernelArgs args(this->EnergyKernel, this->Real == Precision::Double);
  args.Mem(EnergyRowsArgs::Before, this->Phi[1 - this->Current].Mem)
    .Mem(EnergyRowsArgs::After, this->Phi[this->Current].Mem)
    .Mem(EnergyRowsArgs::DField, this->DBuffer.Mem)
    .Mem(EnergyRowsArgs::KaField, this->KaBuffer.Mem)
    .Mem(EnergyRowsArgs::Partial, this->Partial.Mem);
  for (int i = 0; i < 6; ++i)
  {
    args.Real(EnergyRowsArgs::D0 + i, values[i]); // d0, ka0, kalb3, cx, cy, cz
  }
  args.Int3(EnergyRowsArgs::Nx, p.Dims).Int3(EnergyRowsArgs::Ox, lo).Int3(EnergyRowsArgs::Bx, box);
  const std::size_t global[2] = { static_cast<std::size_t>(box[1]), static_cast<std::size_t>(box[2]) };
  if (!this->Check(args.Error(), "clSetKernelArg(ld_energy_rows)") ||
    !this->Launch(this->EnergyKernel, 2, global, nullptr, "ld_energy_rows"))
  {
    return false;
  }
  std::vector<double> values3;
  if (!this->ReadPartials(3 * rows, values3))
  {
    return false;
  }
  for (std::size_t r = 0; r < rows; ++r)
  {
    sums.Total += values3[3 * r];
    sums.AbsorptionRate += values3[3 * r + 1];
    sums.OutflowRate += values3[3 * r + 2];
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
  if (!this->EnsureBuffer(this->Partial, 2 * rows * this->RealSize))
  {
    return false;
  }
  const Problem& p = this->GetProblem();
  cl_kernel k = this->ChangeKernel;
  const cl_int err = KernelArgs(k, false)
                       .Mem(ChangeRowsArgs::A, this->Phi[1 - this->Current].Mem)
                       .Mem(ChangeRowsArgs::B, this->Phi[this->Current].Mem)
                       .Mem(ChangeRowsArgs::Partial, this->Partial.Mem)
                       .Int(ChangeRowsArgs::Nx, p.Dims[0])
                       .Int(ChangeRowsArgs::Ny, p.Dims[1])
                       .Int3(ChangeRowsArgs::Ox, lo)
                       .Int3(ChangeRowsArgs::Bx, box)
                       .Error();
  const std::size_t global[2] = { static_cast<std::size_t>(box[1]),
    static_cast<std::size_t>(box[2]) };
  if (!this->Check(err, "clSetKernelArg(ld_change_rows)") ||
    !this->Check(clEnqueueNDRangeKernel(
                   this->CL->GetQueue(), k, 2, nullptr, global, nullptr, 0, nullptr, nullptr),
      "clEnqueueNDRangeKernel(ld_change_rows)"))
  {
    return false;
  }
  std::vector<double> sums;
  if (!this->ReadPartials(2 * rows, sums))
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

bool OpenCLSolver::Launch(cl_kernel k, unsigned int dims, const std::size_t* global,
  const std::size_t* local, const char* what)
{
  return this->Check(
    clEnqueueNDRangeKernel(this->CL->GetQueue(), k, dims, nullptr, global, local, 0, nullptr, nullptr),
    what);
}

bool OpenCLSolver::RunConjugateGradient(const SteadyOptions& options, SteadyResult& result)
{
  if (this->Real == Precision::Half)
  {
    // CG's residual must fall far below half's 2^-11 relative precision, and its vectors
    // would double the memory that half storage saves.
    this->Error = "the steady-state solver needs single or double precision; half storage is "
                  "for time stepping (choose Precision = Single, or the time-stepping solver)";
    return false;
  }
  const Problem& p = this->GetProblem();
  cl_command_queue q = this->CL->GetQueue();
  if (this->CGOptions != this->ProgramOptions)
  {
    cl_program program = this->CL->GetProgram(this->ProgramOptions, this->Error);
    if (!program)
    {
      return false;
    }
    const char* names[CGKernelCount] = { "ld_apply", "ld_dot_rows", "ld_reduce_pairs", "ld_cg_xr",
      "ld_cg_p", "ld_clamp", "ld_dot_box", "ld_apply_vector" };
    for (int i = 0; i < CGKernelCount; ++i)
    {
      if (this->CG[i])
      {
        clReleaseKernel(this->CG[i]);
      }
      cl_int err = CL_SUCCESS;
      this->CG[i] = clCreateKernel(program, names[i], &err);
      if (err != CL_SUCCESS)
      {
        this->CG[i] = nullptr;
        return this->Check(err, names[i]);
      }
    }
    this->CGOptions = this->ProgramOptions;
  }

  const std::size_t n = static_cast<std::size_t>(p.NumberOfPoints());
  const std::size_t bytes = n * this->RealSize;
  const cl_int rows = p.Dims[1] * p.Dims[2];
  const double zero = 0.0;
  if (!this->EnsureBuffer(this->CGR, bytes) || !this->EnsureBuffer(this->CGP, bytes) ||
    !this->EnsureBuffer(this->CGQ, bytes) || !this->EnsureBuffer(this->CGInvDiag, bytes) ||
    !this->EnsureBuffer(this->CGScalars, 8 * this->RealSize) ||
    !this->EnsureBuffer(this->CGPartial, 2 * static_cast<std::size_t>(rows) * this->RealSize))
  {
    return false;
  }
  cl_mem x = this->Phi[this->Current].Mem;
  for (cl_mem m : { x, this->CGR.Mem, this->CGScalars.Mem })
  {
    const std::size_t size = m == this->CGScalars.Mem ? 8 * this->RealSize : bytes;
    if (!this->Check(clEnqueueFillBuffer(q, m, &zero, this->RealSize, 0, size, 0, nullptr, nullptr),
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
    if (this->Real == Precision::Single)
    {
      const std::vector<float> f(rate.begin(), rate.end());
      ok = this->Upload(this->SourceRate, f.data(), ns * sizeof(float));
    }
    else
    {
      ok = this->Upload(this->SourceRate, rate.data(), ns * sizeof(double));
    }
    const std::size_t global = RoundUp(ns, 64);
    if (!ok ||
      !this->Check(KernelArgs(this->SourceKernel, false)
                     .Mem(AddSourcesArgs::Out, this->CGR.Mem)
                     .Mem(AddSourcesArgs::Idx, this->SourceIndex.Mem)
                     .Mem(AddSourcesArgs::Inc, this->SourceRate.Mem)
                     .Int(AddSourcesArgs::SourceCount, static_cast<int>(ns))
                     .Error(),
        "clSetKernelArg(ld_add_sources)") ||
      !this->Launch(this->SourceKernel, 1, &global, nullptr, "ld_add_sources"))
    {
      return false;
    }
  }

  double values[6];
  this->OperatorScalars(values);
  const std::size_t rs = this->RealSize;
  const bool dbl = this->Real == Precision::Double;
  const cl_int nx = p.Dims[0], ny = p.Dims[1];
  // y = A x: 16-wide (8 in fp64) vectors marching up z where the vector step runs (the same
  // bits as ld_apply; measured 2.4x faster at 128^3), ld_apply for the diagonal and else.
  const bool vectorApply = this->UseVector && nx >= this->VectorWidth();
  std::size_t vglobal[3], vlocal[3], aglobal[3], alocal[3];
  this->VectorRange(p.Dims, vglobal, vlocal);
  LocalSize(p.Dims, alocal);
  for (int a = 0; a < 3; ++a)
  {
    aglobal[a] = RoundUp(static_cast<std::size_t>(p.Dims[a]), alocal[a]);
  }
  auto apply = [&](cl_mem in, cl_mem out, cl_int diagonal) {
    if (vectorApply && !diagonal)
    {
      KernelArgs args(this->CG[ApplyVector], dbl);
      args.Mem(ApplyVectorArgs::Phi, in)
        .Mem(ApplyVectorArgs::Y, out)
        .Mem(ApplyVectorArgs::DField, this->DBuffer.Mem)
        .Mem(ApplyVectorArgs::KaField, this->KaBuffer.Mem);
      for (int i = 0; i < 6; ++i)
      {
        args.Real(ApplyVectorArgs::D0 + i, values[i]); // d0, ka0, kalb3, cx, cy, cz
      }
      args.Int3(ApplyVectorArgs::Nx, p.Dims).Int(ApplyVectorArgs::KSeg, VectorPlanes);
      return this->Check(args.Error(), "clSetKernelArg(ld_apply_vector)") &&
        this->Launch(this->CG[ApplyVector], 3, vglobal, vlocal, "ld_apply_vector");
    }
    KernelArgs args(this->CG[Apply], dbl);
    args.Mem(ApplyArgs::Phi, in)
      .Mem(ApplyArgs::Y, out)
      .Mem(ApplyArgs::DField, this->DBuffer.Mem)
      .Mem(ApplyArgs::KaField, this->KaBuffer.Mem)
      .Mem(ApplyArgs::InvDiag, this->CGInvDiag.Mem);
    for (int i = 0; i < 6; ++i)
    {
      args.Real(ApplyArgs::D0 + i, values[i]);
    }
    args.Int3(ApplyArgs::Nx, p.Dims).Int(ApplyArgs::Diagonal, diagonal);
    return this->Check(args.Error(), "clSetKernelArg(ld_apply)") &&
      this->Launch(this->CG[Apply], 3, aglobal, alocal, "ld_apply");
  };
  // Sums a.b (or, weighted, r.invdiag r and r.r) into the scalar slots.
  auto dot = [&](cl_mem a, cl_mem b, cl_int weighted, cl_int slot0, cl_int slot1) {
    const std::size_t rowGlobal = static_cast<std::size_t>(rows);
    const std::size_t one = 256;
    return this->Check(KernelArgs(this->CG[DotRows], dbl)
                         .Mem(DotRowsArgs::A, a)
                         .Mem(DotRowsArgs::B, b)
                         .Mem(DotRowsArgs::Partial, this->CGPartial.Mem)
                         .Int(DotRowsArgs::Nx, nx)
                         .Int(DotRowsArgs::Rows, rows)
                         .Int(DotRowsArgs::Weighted, weighted)
                         .Error(),
             "clSetKernelArg(ld_dot_rows)") &&
      this->Launch(this->CG[DotRows], 1, &rowGlobal, nullptr, "ld_dot_rows") &&
      this->Check(KernelArgs(this->CG[ReducePairs], dbl)
                    .Mem(ReducePairsArgs::Partial, this->CGPartial.Mem)
                    .Int(ReducePairsArgs::Rows, rows)
                    .Mem(ReducePairsArgs::S, this->CGScalars.Mem)
                    .Int(ReducePairsArgs::Slot0, slot0)
                    .Int(ReducePairsArgs::Slot1, slot1)
                    .Local(ReducePairsArgs::Scratch, 2 * one * rs)
                    .Error(),
        "clSetKernelArg(ld_reduce_pairs)") &&
      this->Launch(this->CG[ReducePairs], 1, &one, &one, "ld_reduce_pairs");
  };
  // Distributed: the same sums over the owned points only, added over rows (in double) and
  // ranks on the host, and written back to the scalar slots the update kernels read.
  Distribution* dist = this->GetDistribution();
  int olo[3], ohi[3];
  this->OwnedBox(olo, ohi);
  const int obox[3] = { ohi[0] - olo[0], ohi[1] - olo[1], ohi[2] - olo[2] };
  const std::size_t orows = static_cast<std::size_t>(obox[1]) * obox[2];
  if (dist && !this->EnsureBuffer(this->CGPartial,
                std::max<std::size_t>(2 * static_cast<std::size_t>(rows), 2 * orows + 2) * this->RealSize))
  {
    return false;
  }
  auto writeScalar = [&](cl_int slot, double v) {
    const float fl = static_cast<float>(v);
    const void* source = this->Real == Precision::Single ? static_cast<const void*>(&fl) : &v;
    return this->Check(clEnqueueWriteBuffer(q, this->CGScalars.Mem, CL_TRUE, slot * rs, rs, source,
                         0, nullptr, nullptr),
      "clEnqueueWriteBuffer(scalars)");
  };
  std::vector<char> raw(2 * orows * rs); // the owned rows' partial sums, read every iteration
  auto dotOwned = [&](cl_mem a, cl_mem b, cl_int weighted, cl_int slot0, cl_int slot1) {
    double sums[2] = { 0.0, 0.0 };
    if (orows > 0 && obox[0] > 0)
    {
      const std::size_t g2[2] = { static_cast<std::size_t>(obox[1]), static_cast<std::size_t>(obox[2]) };
      if (!this->Check(KernelArgs(this->CG[DotBox], dbl)
                         .Mem(DotBoxArgs::A, a)
                         .Mem(DotBoxArgs::B, b)
                         .Mem(DotBoxArgs::Partial, this->CGPartial.Mem)
                         .Int(DotBoxArgs::Nx, nx)
                         .Int(DotBoxArgs::Ny, ny)
                         .Int3(DotBoxArgs::Ox, olo)
                         .Int3(DotBoxArgs::Bx, obox)
                         .Int(DotBoxArgs::Weighted, weighted)
                         .Error(),
            "clSetKernelArg(ld_dot_box)") ||
        !this->Launch(this->CG[DotBox], 2, g2, nullptr, "ld_dot_box"))
      {
        return false;
      }
      if (!this->Check(clEnqueueReadBuffer(q, this->CGPartial.Mem, CL_TRUE, 0, raw.size(), raw.data(),
                         0, nullptr, nullptr),
            "clEnqueueReadBuffer(partial sums)"))
      {
        return false;
      }
      for (std::size_t i = 0; i < 2 * orows; ++i)
      {
        sums[i & 1] += this->Real == Precision::Single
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
    this->BoxTarget = this->CGP.Mem;
    const bool ok = this->ExchangeGhosts(false, true);
    this->BoxTarget = nullptr;
    return ok;
  };
  const cl_long count = static_cast<cl_long>(n);
  const std::size_t global = RoundUp(n, 256);
  auto updateP = [&](cl_int rzOld, cl_int rzNew, cl_int first) {
    return this->Check(KernelArgs(this->CG[UpdateP], dbl)
                         .Mem(CGPArgs::P, this->CGP.Mem)
                         .Mem(CGPArgs::R, this->CGR.Mem)
                         .Mem(CGPArgs::InvDiag, this->CGInvDiag.Mem)
                         .Mem(CGPArgs::S, this->CGScalars.Mem)
                         .Int(CGPArgs::RZOld, rzOld)
                         .Int(CGPArgs::RZNew, rzNew)
                         .Int(CGPArgs::First, first)
                         .Long(CGPArgs::N, count)
                         .Error(),
             "clSetKernelArg(ld_cg_p)") &&
      this->Launch(this->CG[UpdateP], 1, &global, nullptr, "ld_cg_p");
  };
  auto readScalar = [&](int slot, double& v) {
    double d = 0.0;
    float fl = 0.0f;
    void* target = this->Real == Precision::Single ? static_cast<void*>(&fl) : &d;
    if (!this->Check(clEnqueueReadBuffer(q, this->CGScalars.Mem, CL_TRUE, slot * rs, rs, target, 0,
                       nullptr, nullptr),
          "clEnqueueReadBuffer(scalars)"))
    {
      return false;
    }
    v = this->Real == Precision::Single ? static_cast<double>(fl) : d;
    return true;
  };

  // Slots: 1 = p.Ap; 2, 3 = r.z of alternate iterations; 4 = r.r.
  double bb = 0.0;
  if (!apply(x, this->CGQ.Mem, 1) || !anyDot(this->CGR.Mem, this->CGInvDiag.Mem, 1, 2, 4) ||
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
    if (!exchangeP() || !apply(this->CGP.Mem, this->CGQ.Mem, 0) ||
      !anyDot(this->CGP.Mem, this->CGQ.Mem, 0, 1, -1) ||
      !this->Check(KernelArgs(this->CG[UpdateXR], dbl)
                     .Mem(CGXRArgs::X, x)
                     .Mem(CGXRArgs::R, this->CGR.Mem)
                     .Mem(CGXRArgs::P, this->CGP.Mem)
                     .Mem(CGXRArgs::Q, this->CGQ.Mem)
                     .Mem(CGXRArgs::S, this->CGScalars.Mem)
                     .Int(CGXRArgs::RZ, rzOld)
                     .Long(CGXRArgs::N, count)
                     .Error(),
        "clSetKernelArg(ld_cg_xr)") ||
      !this->Launch(this->CG[UpdateXR], 1, &global, nullptr, "ld_cg_xr") ||
      !anyDot(this->CGR.Mem, this->CGInvDiag.Mem, 1, rzNew, 4) || !updateP(rzOld, rzNew, 0))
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
  return this->Check(
           KernelArgs(this->CG[Clamp], dbl).Mem(ClampArgs::X, x).Long(ClampArgs::N, count).Error(),
           "clSetKernelArg(ld_clamp)") &&
    this->Launch(this->CG[Clamp], 1, &global, nullptr, "ld_clamp") &&
    this->Check(clFinish(q), "clFinish");
}

template <typename T>
bool OpenCLSolver::ReadState(T* out, double scale)
{
  const std::size_t n = static_cast<std::size_t>(this->GetProblem().NumberOfPoints());
  cl_command_queue q = this->CL->GetQueue();
  cl_mem phi = this->Phi[this->Current].Mem;
  if (sizeof(T) == this->StoreSize && this->Real != Precision::Half)
  {
    // Same type: read straight into the output, then scale in place.
    if (!this->Check(clEnqueueReadBuffer(q, phi, CL_TRUE, 0, n * sizeof(T), out, 0, nullptr,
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
  const std::size_t ss = this->StoreSize;
  std::vector<char> tmp(std::min(n, slice) * ss);
  for (std::size_t first = 0; first < n; first += slice)
  {
    const std::size_t count = std::min(slice, n - first);
    if (!this->Check(clEnqueueReadBuffer(q, phi, CL_TRUE, first * ss, count * ss, tmp.data(), 0,
                       nullptr, nullptr),
          "clEnqueueReadBuffer(fluence)"))
    {
      return false;
    }
    for (std::size_t i = 0; i < count; ++i)
    {
      const double v = this->Real == Precision::Double
        ? reinterpret_cast<const double*>(tmp.data())[i]
        : this->Real == Precision::Half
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
  const std::size_t ss = this->StoreSize;
  const std::size_t origin[3] = { static_cast<std::size_t>(lo[0]) * ss,
    static_cast<std::size_t>(lo[1]), static_cast<std::size_t>(lo[2]) };
  const std::size_t region[3] = { static_cast<std::size_t>(hi[0] - lo[0]) * ss,
    static_cast<std::size_t>(hi[1] - lo[1]), static_cast<std::size_t>(hi[2] - lo[2]) };
  const std::size_t row = static_cast<std::size_t>(n[0]) * ss, slice = row * static_cast<std::size_t>(n[1]);
  const std::size_t zero[3] = { 0, 0, 0 };
  cl_mem m = this->BoxTarget ? this->BoxTarget : this->Phi[this->Current].Mem;
  cl_command_queue q = this->CL->GetQueue();
  const std::size_t count = region[0] / ss * region[1] * region[2];
  if (region[0] / ss < 8 && count >= 64)
  {
    // A y-z face: a rect transfer would copy one short row per (y, z), which dominated the
    // exchange (5 ms per 256^2 face on PoCL); pack it on the device and move it in one piece.
    if (this->PackOptions != this->ProgramOptions || !this->PackKernel)
    {
      cl_program program = this->CL->GetProgram(this->ProgramOptions, this->Error);
      if (!program)
      {
        return false;
      }
      if (this->PackKernel)
      {
        clReleaseKernel(this->PackKernel);
      }
      cl_int err = CL_SUCCESS;
      this->PackKernel = clCreateKernel(program, "ld_pack_box", &err);
      if (err != CL_SUCCESS)
      {
        this->PackKernel = nullptr;
        return this->Check(err, "clCreateKernel(ld_pack_box)");
      }
      this->PackOptions = this->ProgramOptions;
    }
    if (!this->EnsureBuffer(this->Packed, count * ss))
    {
      return false;
    }
    const int size[3] = { hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2] };
    const std::size_t global[3] = { region[0] / ss, region[1], region[2] };
    auto pack = [&]() {
      return this->Check(KernelArgs(this->PackKernel, false)
                           .Mem(PackBoxArgs::Grid, m)
                           .Mem(PackBoxArgs::Packed, this->Packed.Mem)
                           .Int(PackBoxArgs::Nx, n[0])
                           .Int(PackBoxArgs::Ny, n[1])
                           .Int3(PackBoxArgs::Ox, lo)
                           .Int3(PackBoxArgs::Bx, size)
                           .Int(PackBoxArgs::Units, static_cast<int>(ss / 2))
                           .Int(PackBoxArgs::Unpack, write ? 1 : 0)
                           .Error(),
               "clSetKernelArg(ld_pack_box)") &&
        this->Launch(this->PackKernel, 3, global, nullptr, "ld_pack_box");
    };
    if (write)
    {
      return this->Check(clEnqueueWriteBuffer(q, this->Packed.Mem, CL_TRUE, 0, count * ss, host,
                           0, nullptr, nullptr),
               "clEnqueueWriteBuffer(ghost points)") &&
        pack();
    }
    return pack() &&
      this->Check(clEnqueueReadBuffer(q, this->Packed.Mem, CL_TRUE, 0, count * ss, host, 0,
                    nullptr, nullptr),
        "clEnqueueReadBuffer(ghost points)");
  }
  const cl_int err = write
    ? clEnqueueWriteBufferRect(q, m, CL_TRUE, origin, zero, region, row, slice, region[0],
        region[0] * region[1], host, 0, nullptr, nullptr)
    : clEnqueueReadBufferRect(q, m, CL_TRUE, origin, zero, region, row, slice, region[0],
        region[0] * region[1], host, 0, nullptr, nullptr);
  return this->Check(err, write ? "clEnqueueWriteBufferRect(ghost points)"
                                : "clEnqueueReadBufferRect(ghost points)");
}

// Ghost values travel as doubles; single and half values are exact in double and back (ToHalf
// of a half value is that value), so the ranks' states stay bit-identical to a serial one.
bool OpenCLSolver::ReadStateBox(const int lo[3], const int hi[3], double* out)
{
  const std::size_t count = static_cast<std::size_t>(hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
  if (count == 0 || this->Real == Precision::Double)
  {
    return count == 0 || this->TransferBox(lo, hi, out, false);
  }
  this->BoxBytes.resize(count * this->StoreSize);
  if (!this->TransferBox(lo, hi, this->BoxBytes.data(), false))
  {
    return false;
  }
  if (this->Real == Precision::Half)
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
  if (count == 0 || this->Real == Precision::Double)
  {
    return count == 0 || this->TransferBox(lo, hi, const_cast<double*>(in), true);
  }
  this->BoxBytes.resize(count * this->StoreSize);
  if (this->Real == Precision::Half)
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
  if (!this->EnsureBuffer(this->Scratch, 3 * n * sizeof(float)))
  {
    return false;
  }
  cl_kernel k = this->IrradianceKernel;
  KernelArgs args(k, this->Real == Precision::Double);
  args.Mem(IrradianceArgs::Phi, this->Phi[this->Current].Mem)
    .Mem(IrradianceArgs::DField, this->DBuffer.Mem)
    .Mem(IrradianceArgs::E, this->Scratch.Mem)
    .Real(IrradianceArgs::D0, p.DConstant);
  for (int a = 0; a < 3; ++a)
  {
    // Half storage: D / DScale is stored, and the flux is linear in the face D.
    args.Real(IrradianceArgs::Ihx + a, p.Dims[a] > 1 ? this->DScale / p.Spacing[a] : 0.0);
  }
  args.Int3(IrradianceArgs::Nx, p.Dims);
  const cl_int err = args.Error();
  const int dims[3] = { p.Dims[0], p.Dims[1], p.Dims[2] };
  std::size_t local[3], global[3];
  LocalSize(dims, local);
  for (int a = 0; a < 3; ++a)
  {
    global[a] = RoundUp(static_cast<std::size_t>(dims[a]), local[a]);
  }
  cl_command_queue q = this->CL->GetQueue();
  bool ok = this->Check(err, "clSetKernelArg(ld_irradiance)") &&
    this->Check(clEnqueueNDRangeKernel(q, k, 3, nullptr, global, local, 0, nullptr, nullptr),
      "clEnqueueNDRangeKernel(ld_irradiance)") &&
    this->Check(clEnqueueReadBuffer(q, this->Scratch.Mem, CL_TRUE, 0, 3 * n * sizeof(float), out, 0,
                  nullptr, nullptr),
      "clEnqueueReadBuffer(irradiance)");
  this->ReleaseBuffer(this->Scratch);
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
