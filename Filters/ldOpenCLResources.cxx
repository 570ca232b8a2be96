// SPDX-License-Identifier: BSD-3-Clause
#include "ldOpenCLResources.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace ld
{

namespace
{
struct KernelInfo
{
  const char* Name;
  unsigned int Arguments;
};

// In the order of KernelId.
const KernelInfo KernelTable[] = {
  { "ld_step", StepArgs::Count },
  { "ld_step_interior", StepArgs::Count },
  { "ld_step_vector", StepArgs::VectorCount },
  { "ld_step_fused", FusedArgs::Count },
  { "ld_step_fused_faces", FusedFacesArgs::Count },
  { "ld_faces", FacesArgs::Count },
  { "ld_add_sources", AddSourcesArgs::Count },
  { "ld_change_rows", ChangeRowsArgs::Count },
  { "ld_irradiance", IrradianceArgs::Count },
  { "ld_energy_rows", EnergyRowsArgs::Count },
  { "ld_apply", ApplyArgs::Count },
  { "ld_apply_vector", ApplyVectorArgs::Count },
  { "ld_dot_rows", DotRowsArgs::Count },
  { "ld_reduce_pairs", ReducePairsArgs::Count },
  { "ld_cg_xr", CGXRArgs::Count },
  { "ld_cg_p", CGPArgs::Count },
  { "ld_clamp", ClampArgs::Count },
  { "ld_dot_box", DotBoxArgs::Count },
  { "ld_pack_box", PackBoxArgs::Count },
  { "ld_cg_residual", CGResidualArgs::Count },
  { "ld_mg_smooth", MGSmoothArgs::Count },
  { "ld_mg_restrict_residual", MGRestrictResidualArgs::Count },
  { "ld_mg_correct", MGCorrectArgs::Count },
  { "ld_mg_apply_rows", MGApplyRowsArgs::Count },
  { "ld_mg_coarsest", MGCoarsestArgs::Count },
};
static_assert(sizeof(KernelTable) / sizeof(KernelTable[0]) == static_cast<int>(KernelId::Count),
  "one entry per KernelId");

// In the order of BufferId.
const OpenCLResources::Role BufferRoles[] = {
  OpenCLResources::Role::State, // Phi0
  OpenCLResources::Role::State, // Phi1
  OpenCLResources::Role::State, // DField
  OpenCLResources::Role::State, // KaField
  OpenCLResources::Role::State, // SourceIndex
  OpenCLResources::Role::State, // SourceValue
  OpenCLResources::Role::State, // PlaneStart
  OpenCLResources::Role::State, // Faces
  OpenCLResources::Role::State, // Partial
  OpenCLResources::Role::Steady, // CGR
  OpenCLResources::Role::Steady, // CGP
  OpenCLResources::Role::Steady, // CGQ
  OpenCLResources::Role::Steady, // CGInvDiag
  OpenCLResources::Role::Steady, // CGScalars
  OpenCLResources::Role::Steady, // CGPartial
  OpenCLResources::Role::Steady, // SourceRate
  OpenCLResources::Role::Steady, // CGZ
  OpenCLResources::Role::Staging, // Scratch
  OpenCLResources::Role::Staging, // Packed
};
static_assert(sizeof(BufferRoles) / sizeof(BufferRoles[0]) == static_cast<int>(BufferId::Count),
  "one role per BufferId");

constexpr int BufferCount = static_cast<int>(BufferId::Count);
}

OpenCLResources::OpenCLResources(std::string& error)
  : Error(error)
{
}

OpenCLResources::~OpenCLResources()
{
  this->ReleaseAll();
}

std::string OpenCLResources::GetDeviceName() const
{
  return this->CL.IsReady() ? this->CL.GetDevice().Describe() : std::string("(none)");
}

void OpenCLResources::SetPrecision(Precision precision)
{
  this->Real = precision;
  this->RealBytes = precision == Precision::Double ? sizeof(double) : sizeof(float);
  this->StoreBytes = precision == Precision::Half ? 2 : this->RealBytes;
}

const char* OpenCLResources::KernelName(KernelId k)
{
  return KernelTable[static_cast<int>(k)].Name;
}

bool OpenCLResources::CreateKernels(const std::string& options)
{
  if (options == this->Options && this->Kernels[0])
  {
    return true;
  }
  cl_program program = this->CL.GetProgram(options, this->Error);
  if (!program)
  {
    return false;
  }
  this->ReleaseKernels();
  for (int i = 0; i < static_cast<int>(KernelId::Count); ++i)
  {
    const KernelInfo& info = KernelTable[i];
    cl_int err = CL_SUCCESS;
    this->Kernels[i] = clCreateKernel(program, info.Name, &err);
    cl_uint arguments = 0;
    if (err == CL_SUCCESS)
    {
      err = clGetKernelInfo(
        this->Kernels[i], CL_KERNEL_NUM_ARGS, sizeof(arguments), &arguments, nullptr);
    }
    if (err != CL_SUCCESS || arguments != info.Arguments)
    {
      if (err == CL_SUCCESS)
      {
        this->Error = std::string(info.Name) + " takes " + std::to_string(arguments) +
          " arguments but the host sets " + std::to_string(info.Arguments) +
          ": Filters/ldOpenCLKernels.h does not match Kernels/ldKernels.cl";
      }
      this->ReleaseKernels();
      return err == CL_SUCCESS ? false : this->Check(err, info.Name);
    }
  }
  this->Options = options;
  return true;
}

void OpenCLResources::ReleaseKernels()
{
  for (cl_kernel& k : this->Kernels)
  {
    if (k)
    {
      clReleaseKernel(k);
      k = nullptr;
    }
  }
  this->Options.clear();
}

bool OpenCLResources::Launch(
  KernelId k, unsigned int dims, const std::size_t* global, const std::size_t* local)
{
  return this->Check(clEnqueueNDRangeKernel(this->CL.GetQueue(), this->Kernel(k), dims, nullptr,
                       global, local, 0, nullptr, nullptr),
    KernelName(k));
}

bool OpenCLResources::Launch(KernelId k, const KernelArgs& args, unsigned int dims,
  const std::size_t* global, const std::size_t* local)
{
  const std::string what = std::string("clSetKernelArg(") + KernelName(k) + ")";
  return this->Check(args.Error(), what.c_str()) && this->Launch(k, dims, global, local);
}

bool OpenCLResources::AddAtSources(cl_mem out, BufferId values, std::size_t count)
{
  const std::size_t global = RoundUp(count, 64);
  KernelArgs args = this->Args(KernelId::AddSources);
  args.Mem(AddSourcesArgs::Out, out)
    .Mem(AddSourcesArgs::Idx, this->Mem(BufferId::SourceIndex))
    .Mem(AddSourcesArgs::Inc, this->Mem(values))
    .Int(AddSourcesArgs::SourceCount, static_cast<int>(count));
  return this->Launch(KernelId::AddSources, args, 1, &global, nullptr);
}

bool OpenCLResources::Check(int err, const char* what)
{
  if (err == CL_SUCCESS)
  {
    return true;
  }
  this->Error = std::string(what) + " failed on " + this->GetDeviceName() + ": " +
    OpenCLContext::ErrorName(err);
  return false;
}

bool OpenCLResources::Finish()
{
  return this->Check(clFinish(this->CL.GetQueue()), "clFinish");
}

void OpenCLResources::Release(BufferId b)
{
  Buffer& buffer = this->Get(b);
  if (buffer.Mem)
  {
    clReleaseMemObject(buffer.Mem);
  }
  buffer = Buffer();
}

void OpenCLResources::Release(Role role)
{
  for (int b = 0; b < BufferCount; ++b)
  {
    if (BufferRoles[b] == role)
    {
      this->Release(static_cast<BufferId>(b));
    }
  }
}

void OpenCLResources::ReleaseAll()
{
  this->ReleaseKernels();
  for (int b = 0; b < BufferCount; ++b)
  {
    this->Release(static_cast<BufferId>(b));
  }
  this->BoxTarget = nullptr;
}

std::int64_t OpenCLResources::GetStateBytes() const
{
  std::int64_t total = 0;
  for (int b = 0; b < BufferCount; ++b)
  {
    const bool counted = BufferRoles[b] != Role::Staging;
    total += counted ? static_cast<std::int64_t>(this->Buffers[b].Bytes) : 0;
  }
  return total;
}

bool OpenCLResources::Ensure(BufferId id, std::size_t bytes)
{
  Buffer& b = this->Get(id);
  bytes = std::max<std::size_t>(bytes, 16);
  // Reused while it fits without wasting more than half of it (the active box grows).
  if (b.Mem && b.Bytes >= bytes && b.Bytes <= 2 * bytes)
  {
    return true;
  }
  this->Release(id);
  if (bytes > this->CL.GetDevice().MaxAllocation)
  {
    std::ostringstream os;
    os << "a buffer of " << bytes << " bytes exceeds the largest allocation of "
       << this->GetDeviceName() << " (" << this->CL.GetDevice().MaxAllocation << " bytes)";
    this->Error = os.str();
    return false;
  }
  cl_int err = CL_SUCCESS;
  b.Mem = clCreateBuffer(this->CL.GetContext(), CL_MEM_READ_WRITE, bytes, nullptr, &err);
  if (err != CL_SUCCESS)
  {
    b.Mem = nullptr;
    return this->Check(err, "clCreateBuffer");
  }
  b.Bytes = bytes;
  return true;
}

bool OpenCLResources::Upload(BufferId b, const void* data, std::size_t bytes)
{
  return this->Ensure(b, bytes) &&
    this->Check(clEnqueueWriteBuffer(
                  this->CL.GetQueue(), this->Mem(b), CL_TRUE, 0, bytes, data, 0, nullptr, nullptr),
      "clEnqueueWriteBuffer");
}

bool OpenCLResources::UploadReals(BufferId b, const std::vector<double>& values)
{
  if (this->IsDouble())
  {
    return this->Upload(b, values.data(), values.size() * sizeof(double));
  }
  const std::vector<float> f(values.begin(), values.end());
  return this->Upload(b, f.data(), f.size() * sizeof(float));
}

bool OpenCLResources::UploadField(
  BufferId b, const std::vector<float>& v, double scale, bool truncate)
{
  if (this->Real == Precision::Single && scale == 1.0)
  {
    return this->Upload(b, v.data(), v.size() * sizeof(float));
  }
  if (this->Real == Precision::Single)
  {
    std::vector<float> f(v.size());
    for (std::size_t i = 0; i < v.size(); ++i)
    {
      f[i] = static_cast<float>(static_cast<double>(v[i]) / scale);
    }
    return this->Upload(b, f.data(), f.size() * sizeof(float));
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
  std::vector<double> d(v.begin(), v.end());
  for (double& x : d)
  {
    x /= scale;
  }
  return this->Upload(b, d.data(), d.size() * sizeof(double));
}

bool OpenCLResources::Zero(cl_mem m, std::size_t unit, std::size_t bytes)
{
  const double zero = 0.0;
  return this->Check(
    clEnqueueFillBuffer(this->CL.GetQueue(), m, &zero, unit, 0, bytes, 0, nullptr, nullptr),
    "clEnqueueFillBuffer");
}

bool OpenCLResources::ReadReals(BufferId b, std::size_t count, std::vector<double>& out)
{
  out.resize(count);
  cl_command_queue q = this->CL.GetQueue();
  if (this->IsDouble())
  {
    return this->Check(clEnqueueReadBuffer(q, this->Mem(b), CL_TRUE, 0, count * sizeof(double),
                         out.data(), 0, nullptr, nullptr),
      "clEnqueueReadBuffer(partial sums)");
  }
  std::vector<float> f(count);
  if (!this->Check(clEnqueueReadBuffer(q, this->Mem(b), CL_TRUE, 0, count * sizeof(float),
                     f.data(), 0, nullptr, nullptr),
        "clEnqueueReadBuffer(partial sums)"))
  {
    return false;
  }
  std::copy(f.begin(), f.end(), out.begin());
  return true;
}

bool OpenCLResources::ReadReal(BufferId b, int slot, double& value)
{
  double d = 0.0;
  float f = 0.0f;
  void* target = this->IsDouble() ? static_cast<void*>(&d) : &f;
  if (!this->Check(clEnqueueReadBuffer(this->CL.GetQueue(), this->Mem(b), CL_TRUE,
                     slot * this->RealBytes, this->RealBytes, target, 0, nullptr, nullptr),
        "clEnqueueReadBuffer(scalars)"))
  {
    return false;
  }
  value = this->IsDouble() ? d : static_cast<double>(f);
  return true;
}

bool OpenCLResources::WriteReal(BufferId b, int slot, double value)
{
  const float f = static_cast<float>(value);
  const void* source = this->IsDouble() ? static_cast<const void*>(&value) : &f;
  return this->Check(clEnqueueWriteBuffer(this->CL.GetQueue(), this->Mem(b), CL_TRUE,
                       slot * this->RealBytes, this->RealBytes, source, 0, nullptr, nullptr),
    "clEnqueueWriteBuffer(scalars)");
}

// Exact power-of-two scaling and nearbyint/trunc keep it obviously correct; speed is not
// critical (once per upload). Subnormal halves (down to 2^-24) are kept; NaN becomes a quiet NaN.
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

void PointRange(const int box[3], std::size_t global[3], std::size_t local[3])
{
  std::size_t lx = 1;
  while (lx < static_cast<std::size_t>(box[0]) && lx < 64)
  {
    lx *= 2;
  }
  local[0] = lx;
  local[1] = box[1] > 1 ? std::min<std::size_t>(4, 256 / lx) : 1;
  local[2] = 1;
  for (int a = 0; a < 3; ++a)
  {
    global[a] = RoundUp(static_cast<std::size_t>(box[a]), local[a]);
  }
}

} // namespace ld
