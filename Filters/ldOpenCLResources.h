// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::OpenCLResources
 * @brief   The OpenCL solver's device, kernels and buffers, and the storage format of its fields.
 *
 * Kernels and buffers are tables indexed by KernelId and BufferId: creation, release (all of
 * them when the device changes, the steady-state vectors at each new problem) and the byte
 * count of GetStateBytes are loops over them, so no list of members has to be kept in step by
 * hand. Every kernel comes from one program, built for the scene's options.
 * Errors are written to the string given at construction (the solver's).
 */
#ifndef ldOpenCLResources_h
#define ldOpenCLResources_h

#include "ldOpenCLContext.h"
#include "ldOpenCLKernels.h"
#include "ldOpenCLSolver.h"

#define CL_TARGET_OPENCL_VERSION 120
#ifdef __APPLE__
#include <OpenCL/cl.h>
#else
#include <CL/cl.h>
#endif

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace ld
{

/// The device buffers of the solver (see OpenCLResources::Role for their lifetimes).
enum class BufferId : int
{
  Phi0,        // the two fluence buffers (ping-pong)
  Phi1,
  DField,      // D per point, only when D varies
  KaField,     // Ka per point, only when it is a field
  SourceIndex, // source voxels: index, and the increment per step (or the impulse)
  SourceValue,
  PlaneStart,  // the first source of each z-plane, for the fused kernel's continuous sources
  Faces,       // the x-, y- and z- faces of every point, only while ld_step_fused_faces runs
  Partial,     // per-row partial sums of the measurements
  CGR,         // conjugate gradients: residual, direction, A p, 1/diag(A), scalar slots,
  CGP,         // per-row partial sums, and the source rates
  CGQ,
  CGInvDiag,
  CGScalars,
  CGPartial,
  SourceRate,
  CGZ,         // the preconditioned residual z = M^-1 r (multigrid only)
  Scratch,     // the irradiance, for the time of one read
  Packed,      // a y-z face of ghost points, packed for one transfer
  Count
};

/// Sets the arguments of one kernel by position (the enums of ldOpenCLKernels.h) and keeps the
/// first error. Real values are converted to the device's arithmetic type.
class KernelArgs
{
public:
  KernelArgs(cl_kernel k, bool doubleReal)
    : K(k)
    , DoubleReal(doubleReal)
  {
  }
  /// A null buffer is passed as a null argument (a field the program does not read).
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
  /// `count` consecutive real arguments from `first`.
  KernelArgs& Reals(cl_uint first, const double* v, int count)
  {
    for (int i = 0; i < count; ++i)
    {
      this->Real(first + i, v[i]);
    }
    return *this;
  }
  /// Local memory of `bytes`.
  KernelArgs& Local(cl_uint i, std::size_t bytes) { return this->Raw(i, bytes, nullptr); }
  /// Three consecutive int arguments from `first`, e.g. a box origin.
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

class OpenCLResources
{
public:
  using Precision = OpenCLSolver::Precision;

  /// Buffers by lifetime. State: the time-stepping state and the medium, reused across
  /// SetProblem while they fit. Steady: the conjugate-gradient vectors, from a steady solve to
  /// the next problem. Both count as the solver's state (GetStateBytes). Staging: transfers to
  /// the host, not counted.
  enum class Role
  {
    State,
    Steady,
    Staging
  };

  explicit OpenCLResources(std::string& error);
  ~OpenCLResources();
  OpenCLResources(const OpenCLResources&) = delete;
  OpenCLResources& operator=(const OpenCLResources&) = delete;

  OpenCLContext& GetContext() { return this->CL; }
  const OpenCLContext& GetContext() const { return this->CL; }
  const OpenCLDeviceInfo& GetDevice() const { return this->CL.GetDevice(); }
  cl_command_queue GetQueue() const { return this->CL.GetQueue(); }
  std::string GetDeviceName() const;

  /// Sets the storage: the arithmetic type and the type of a stored per-point value.
  void SetPrecision(Precision precision);
  bool IsDouble() const { return this->Real == Precision::Double; }
  bool IsHalf() const { return this->Real == Precision::Half; }
  /// Bytes of the arithmetic type (scalars, sums) and of a stored per-point value.
  std::size_t RealSize() const { return this->RealBytes; }
  std::size_t StoreSize() const { return this->StoreBytes; }
  /// The device holds D / DScale and Ka / KaScale, both O(1): half storage divides the fields
  /// by their maxima (half's range), single and double by powers of two near them (exact, so
  /// that ordinary media keep their bits; D0 = 1e39 or Ka = 1e45 fit). A constant D is passed
  /// as D0 / DScale (D0Stored). The kernels' scalar arguments, formed in double, undo it.
  double DScale = 1.0;
  double KaScale = 1.0;
  double D0Stored = 1.0;

  /// Creates every kernel from the program for these build options (nothing when they are the
  /// options of the kernels there are). Checks each kernel's parameter count against the host's
  /// argument enums.
  bool CreateKernels(const std::string& options);
  cl_kernel Kernel(KernelId k) const { return this->Kernels[static_cast<int>(k)]; }
  KernelArgs Args(KernelId k) const { return KernelArgs(this->Kernel(k), this->IsDouble()); }
  static const char* KernelName(KernelId k);
  /// Enqueues a kernel whose arguments are set (local may be null).
  bool Launch(KernelId k, unsigned int dims, const std::size_t* global, const std::size_t* local);
  /// Checks the arguments set on kernel k, then enqueues it.
  bool Launch(KernelId k, const KernelArgs& args, unsigned int dims, const std::size_t* global,
    const std::size_t* local);

  /// out[index] += values[s] for the source voxels s (ld_add_sources over SourceIndex).
  bool AddAtSources(cl_mem out, BufferId values, std::size_t count);

  cl_mem Mem(BufferId b) const { return this->Buffers[static_cast<int>(b)].Mem; }
  /// A buffer of at least `bytes` (its contents are undefined after a reallocation).
  bool Ensure(BufferId b, std::size_t bytes);
  bool Upload(BufferId b, const void* data, std::size_t bytes);
  /// Uploads values in the arithmetic type.
  bool UploadReals(BufferId b, const std::vector<double>& values);
  /// Uploads a field in the storage type, divided by scale; truncate rounds toward zero.
  bool UploadField(BufferId b, const std::vector<float>& values, double scale, bool truncate);
  /// Fills `bytes` of a buffer with zeros of `unit` bytes.
  bool Zero(cl_mem m, std::size_t unit, std::size_t bytes);
  /// Reads `count` values of the arithmetic type from b into doubles.
  bool ReadReals(BufferId b, std::size_t count, std::vector<double>& out);
  /// Reads or writes one value of the arithmetic type at index `slot` of b.
  bool ReadReal(BufferId b, int slot, double& value);
  bool WriteReal(BufferId b, int slot, double value);
  void Release(BufferId b);
  void Release(Role role);
  /// Every kernel and buffer: they belong to the context they were made in.
  void ReleaseAll();
  /// Bytes of the buffers of the State and Steady roles.
  std::int64_t GetStateBytes() const;

  /// Which fluence buffer holds the state; the other holds the state before the last step.
  cl_mem State() const { return this->Mem(this->Current ? BufferId::Phi1 : BufferId::Phi0); }
  cl_mem Previous() const { return this->Mem(this->Current ? BufferId::Phi0 : BufferId::Phi1); }
  void Swap() { this->Current = 1 - this->Current; }
  void ResetState() { this->Current = 0; }
  /// What ReadStateBox and WriteStateBox address instead of the state, when not null (a
  /// conjugate-gradient vector whose ghost points are refreshed).
  cl_mem BoxTarget = nullptr;

  /// Reports a failed call (false) in the error string, with the device and the error's name.
  bool Check(int err, const char* what);
  /// Sets the error to message and returns false.
  bool Fail(const std::string& message)
  {
    this->Error = message;
    return false;
  }
  /// The build options of the program the kernels come from.
  const std::string& GetOptions() const { return this->Options; }
  bool Finish();

private:
  struct Buffer
  {
    cl_mem Mem = nullptr;
    std::size_t Bytes = 0;
  };
  Buffer& Get(BufferId b) { return this->Buffers[static_cast<int>(b)]; }
  void ReleaseKernels();

  std::string& Error;
  OpenCLContext CL;
  Precision Real = Precision::Single;
  std::size_t RealBytes = 4;
  std::size_t StoreBytes = 4;
  std::string Options;
  cl_kernel Kernels[static_cast<int>(KernelId::Count)] = {};
  Buffer Buffers[static_cast<int>(BufferId::Count)];
  int Current = 0;
};

/// IEEE binary16 from a double, rounded to nearest even or (truncate) toward zero, and back.
std::uint16_t ToHalf(double v, bool truncate);
double FromHalf(std::uint16_t h);

/// a rounded up to a multiple of m.
inline std::size_t RoundUp(std::size_t v, std::size_t m)
{
  return (v + m - 1) / m * m;
}

/// The NDRange of a kernel with one work-item per point of a box: x is the fastest axis, and a
/// long x run per work-group lets PoCL vectorise along it.
void PointRange(const int box[3], std::size_t global[3], std::size_t local[3]);

} // namespace ld

#endif
