// SPDX-License-Identifier: BSD-3-Clause
#include "ldOpenCLMultigrid.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace ld
{

namespace
{
// Chunks per work-group along x: one shape on every level (PoCL compiles a kernel once per
// work-group shape, and a shape of its own choosing would differ from level to level).
constexpr std::size_t ChunkGroup = 8;
}

OpenCLMultigrid::~OpenCLMultigrid()
{
  this->Release();
}

void OpenCLMultigrid::Release()
{
  for (Level& L : this->Levels)
  {
    for (cl_mem m : { L.W[0], L.W[1], L.W[2], L.Diag, L.B, L.X, L.T })
    {
      if (m)
      {
        clReleaseMemObject(m);
      }
    }
  }
  this->Levels.clear();
  if (this->Factor)
  {
    clReleaseMemObject(this->Factor);
    this->Factor = nullptr;
  }
}

cl_mem OpenCLMultigrid::Buffer(const std::vector<double>& values, double scale)
{
  const bool dbl = this->Res.IsDouble();
  std::vector<double> d;
  std::vector<float> f;
  if (dbl)
  {
    d.resize(values.size());
    std::transform(values.begin(), values.end(), d.begin(), [scale](double v) { return scale * v; });
  }
  else
  {
    f.resize(values.size());
    std::transform(values.begin(), values.end(), f.begin(),
      [scale](double v) { return static_cast<float>(scale * v); });
  }
  cl_int err = CL_SUCCESS;
  void* host = dbl ? static_cast<void*>(d.data()) : static_cast<void*>(f.data());
  cl_mem m = clCreateBuffer(this->Res.GetContext().GetContext(),
    CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, values.size() * this->Res.RealSize(), host, &err);
  this->Failed = this->Failed || !this->Res.Check(err, "clCreateBuffer(multigrid level)");
  return err == CL_SUCCESS ? m : nullptr;
}

cl_mem OpenCLMultigrid::Buffer(std::size_t count)
{
  cl_int err = CL_SUCCESS;
  cl_mem m = clCreateBuffer(this->Res.GetContext().GetContext(), CL_MEM_READ_WRITE,
    count * this->Res.RealSize(), nullptr, &err);
  this->Failed = this->Failed || !this->Res.Check(err, "clCreateBuffer(multigrid vector)");
  return err == CL_SUCCESS ? m : nullptr;
}

std::int64_t OpenCLMultigrid::DefaultHostPoints()
{
  const char* v = std::getenv(HostPointsVariable);
  char* end = nullptr;
  const long long n = v && v[0] ? std::strtoll(v, &end, 10) : -1;
  if (n >= 0 && end && *end == '\0')
  {
    return n;
  }
  return 0;
}

bool OpenCLMultigrid::Upload(Multigrid& mg, bool rebuilt)
{
  this->Host = &mg;
  this->Weights = mg.GetWeights();
  this->Twice.clear();
  const int levels = mg.GetNumberOfLevels();
  for (int l = 0; l < levels; ++l)
  {
    this->Twice.push_back(mg.VisitsTwice(l));
  }
  // The first coarse level small enough for the host (level sizes fall with depth).
  std::size_t hostLevel = 1;
  while (hostLevel < static_cast<std::size_t>(levels) &&
    (this->HostPoints == 0 || mg.GetLevel(static_cast<int>(hostLevel)).Size() > this->HostPoints))
  {
    ++hostLevel;
  }
  hostLevel = std::min(hostLevel, static_cast<std::size_t>(levels));
  if (!rebuilt && !this->Levels.empty() && hostLevel == this->HostLevel)
  {
    return true;
  }
  this->Release();
  this->Failed = false;
  this->HostLevel = hostLevel;
  // One power of two for all levels: the finest diagonal's maximum becomes O(1).
  const std::vector<double>& fineDiag = mg.GetLevel(0).Diag;
  const double top = fineDiag.empty() ? 1.0 : *std::max_element(fineDiag.begin(), fineDiag.end());
  this->Scale = top > 0.0 ? 1.0 / Problem::PowerOfTwo(top) : 1.0;
  const int deviceLevels =
    static_cast<int>(std::min(hostLevel + 1, static_cast<std::size_t>(levels)));
  for (int l = 0; l < deviceLevels && !this->Failed; ++l)
  {
    const MultigridLevel& H = mg.GetLevel(l);
    Level L;
    std::copy(H.Dims, H.Dims + 3, L.Dims);
    std::copy(H.Ratio, H.Ratio + 3, L.Ratio);
    const std::size_t n = static_cast<std::size_t>(H.Size());
    this->Levels.push_back(L);
    Level& D = this->Levels.back();
    D.B = l > 0 ? this->Buffer(n) : nullptr;
    D.X = l > 0 ? this->Buffer(n) : nullptr;
    if (static_cast<std::size_t>(l) == hostLevel)
    {
      // The host runs it: the device holds only what crosses over.
      this->HostB.assign(n, 0.0);
      this->HostX.assign(n, 0.0);
      this->HostFloat.assign(this->Res.IsDouble() ? 0 : n, 0.0f);
      break;
    }
    for (int a = 0; a < 3; ++a)
    {
      D.W[a] = this->Buffer(H.W[a], this->Scale);
    }
    D.Diag = this->Buffer(H.Diag, this->Scale);
    // The finest level's b and x (above) are the caller's r and z; the coarsest needs no
    // smoothing (the residual is never stored).
    D.T = l + 1 < levels ? this->Buffer(n) : nullptr;
  }
  // L L^T = A_c, so sqrt(Scale) L is the factor of Scale A_c (when the device solves it).
  this->Factor = this->Failed || hostLevel < static_cast<std::size_t>(levels)
    ? nullptr
    : this->Buffer(mg.GetCoarsestFactor(), std::sqrt(this->Scale));
  return !this->Failed;
}

void OpenCLMultigrid::Range(const int n[3], std::size_t global[3], std::size_t local[3]) const
{
  const std::size_t w = static_cast<std::size_t>(this->Width);
  local[0] = ChunkGroup;
  local[1] = local[2] = 1;
  global[0] = RoundUp((static_cast<std::size_t>(n[0]) + w - 1) / w, ChunkGroup);
  global[1] = static_cast<std::size_t>(n[1]);
  global[2] = static_cast<std::size_t>(n[2]);
}

int OpenCLMultigrid::Pairs(const int dims[3], int width)
{
  return (dims[0] + width - 1) / width * dims[1] * dims[2];
}

int OpenCLMultigrid::Rows() const
{
  return this->Levels.empty() ? 0 : Pairs(this->Levels[0].Dims, this->Width);
}

bool OpenCLMultigrid::Step(
  const Level& L, cl_mem b, cl_mem x, cl_mem y, double omega, double omega0)
{
  std::size_t global[3], local[3];
  this->Range(L.Dims, global, local);
  // From x = 0 the kernel reads no x: y stands in for it.
  KernelArgs args = this->StencilArgs(KernelId::MGSmooth, L, b, x ? x : y);
  args.Mem(MGSmoothArgs::Y, y)
    .Int3(MGSmoothArgs::Nx, L.Dims)
    .Real(MGSmoothArgs::Omega0, omega0)
    .Real(MGSmoothArgs::Omega, omega)
    .Int(MGSmoothArgs::FromZero, x ? 0 : (omega0 > 0.0 ? 2 : 1));
  return this->Res.Launch(KernelId::MGSmooth, args, 3, global, local);
}

KernelArgs OpenCLMultigrid::StencilArgs(KernelId k, const Level& L, cl_mem b, cl_mem x)
{
  // The kernels that read a level's stencil take it, b and x first, in this order.
  static_assert(MGSmoothArgs::W0 == 0 && MGSmoothArgs::X == 5 &&
      MGRestrictResidualArgs::W0 == 0 && MGRestrictResidualArgs::X == 5 &&
      MGCorrectArgs::W0 == 0 && MGCorrectArgs::X == 5,
    "the stencil's arguments lead");
  KernelArgs args = this->Res.Args(k);
  args.Mem(0, L.W[0]).Mem(1, L.W[1]).Mem(2, L.W[2]).Mem(3, L.Diag).Mem(4, b).Mem(5, x);
  return args;
}

cl_mem OpenCLMultigrid::Output(int s, cl_mem into, cl_mem spare) const
{
  return (static_cast<int>(this->Weights.size()) - 1 - s) % 2 == 0 ? into : spare;
}

bool OpenCLMultigrid::Smooth(
  const Level& L, cl_mem b, cl_mem into, cl_mem spare, int from, cl_mem start)
{
  const int steps = static_cast<int>(this->Weights.size());
  bool ok = true;
  int s = from;
  if (from == 0 && steps >= 2 && !start)
  {
    // The first two steps in one pass, written where the second would write.
    ok = this->Step(L, b, nullptr, this->Output(1, into, spare), this->Weights[1], this->Weights[0]);
    s = 2;
  }
  for (; s < steps && ok; ++s)
  {
    cl_mem in = s == 0 ? start : this->Output(s - 1, into, spare);
    ok = this->Step(L, b, in, this->Output(s, into, spare), this->Weights[static_cast<std::size_t>(s)]);
  }
  return ok;
}

bool OpenCLMultigrid::RestrictResidual(const Level& L, const Level& C, cl_mem b, cl_mem x)
{
  // Chunks of the fine rows' x range, for the coarse rows in y and z.
  const int chunks[3] = { L.Dims[0], C.Dims[1], C.Dims[2] };
  std::size_t global[3], local[3];
  this->Range(chunks, global, local);
  KernelArgs args = this->StencilArgs(KernelId::MGRestrictResidual, L, b, x);
  args.Mem(MGRestrictResidualArgs::BC, C.B)
    .Int3(MGRestrictResidualArgs::Nx, L.Dims)
    .Int3(MGRestrictResidualArgs::Rx, L.Ratio)
    .Int3(MGRestrictResidualArgs::Cx, C.Dims);
  return this->Res.Launch(KernelId::MGRestrictResidual, args, 3, global, local);
}

bool OpenCLMultigrid::Correct(const Level& L, const Level& C, cl_mem b, cl_mem x, cl_mem y)
{
  std::size_t global[3], local[3];
  this->Range(L.Dims, global, local);
  KernelArgs args = this->StencilArgs(KernelId::MGCorrect, L, b, x);
  args.Mem(MGCorrectArgs::XC, C.X)
    .Mem(MGCorrectArgs::Y, y)
    .Int3(MGCorrectArgs::Nx, L.Dims)
    .Int3(MGCorrectArgs::Rx, L.Ratio)
    .Int(MGCorrectArgs::Cx, C.Dims[0])
    .Int(MGCorrectArgs::Cy, C.Dims[1])
    .Real(MGCorrectArgs::Omega, this->Weights[0]);
  return this->Res.Launch(KernelId::MGCorrect, args, 3, global, local);
}

bool OpenCLMultigrid::Coarsest(const Level& L, cl_mem b, cl_mem x)
{
  const int m = L.Dims[0] * L.Dims[1] * L.Dims[2];
  const std::size_t one = 1;
  KernelArgs args = this->Res.Args(KernelId::MGCoarsest);
  args.Mem(MGCoarsestArgs::Factor, this->Factor)
    .Mem(MGCoarsestArgs::Diag, L.Diag)
    .Mem(MGCoarsestArgs::B, b)
    .Mem(MGCoarsestArgs::X, x)
    .Int(MGCoarsestArgs::M, m);
  return this->Res.Launch(KernelId::MGCoarsest, args, 1, &one, nullptr);
}

bool OpenCLMultigrid::Cycle(std::size_t l, cl_mem b, cl_mem x, bool fromZero)
{
  const Level& L = this->Levels[l];
  if (l + 1 == this->Levels.size())
  {
    return this->Coarsest(L, b, x);
  }
  const Level& C = this->Levels[l + 1];
  // After the correction, step 0 reads the smoothed iterate and writes Output(0, x, T), so
  // the smoothing before it ends in the other buffer. Continuing from x, step 0 reads x and
  // writes Output(0, pre, post0), which is never x.
  cl_mem post0 = this->Output(0, x, L.T), pre = post0 == x ? L.T : x;
  return this->Smooth(L, b, pre, post0, 0, fromZero ? nullptr : x) &&
    this->RestrictResidual(L, C, b, pre) && this->Visit(l + 1) &&
    this->Correct(L, C, b, pre, post0) &&
    // The same polynomial after the correction: the cycle is symmetric.
    this->Smooth(L, b, x, L.T, 1);
}

bool OpenCLMultigrid::Visit(std::size_t l)
{
  const Level& C = this->Levels[l];
  if (l == this->HostLevel)
  {
    return this->HostVisit(C, l);
  }
  // The W-cycle's second visit of a coarse level (not the coarsest) continues from the first's.
  return this->Cycle(l, C.B, C.X, true) &&
    (!this->Twice[l - 1] || this->Cycle(l, C.B, C.X, false));
}

bool OpenCLMultigrid::HostVisit(const Level& C, std::size_t l)
{
  const std::size_t n = C.Size();
  cl_command_queue q = this->Res.GetQueue();
  const bool dbl = this->Res.IsDouble();
  void* staging = dbl ? static_cast<void*>(this->HostB.data()) : this->HostFloat.data();
  const std::size_t bytes = n * this->Res.RealSize();
  if (!this->Res.Check(
        clEnqueueReadBuffer(q, C.B, CL_TRUE, 0, bytes, staging, 0, nullptr, nullptr),
        "clEnqueueReadBuffer(multigrid coarse right-hand side)"))
  {
    return false;
  }
  if (!dbl)
  {
    std::copy(this->HostFloat.begin(), this->HostFloat.end(), this->HostB.begin());
  }
  this->Host->Visit(static_cast<int>(l), this->HostB.data(), this->HostX.data());
  // The device's operator is Scale times the host's, so its correction is the host's / Scale
  // (a power of two: exact).
  const double unit = 1.0 / this->Scale;
  if (dbl)
  {
    for (double& v : this->HostX)
      v *= unit;
  }
  else
  {
    std::transform(this->HostX.begin(), this->HostX.end(), this->HostFloat.begin(),
      [unit](double v) { return static_cast<float>(unit * v); });
  }
  staging = dbl ? static_cast<void*>(this->HostX.data()) : this->HostFloat.data();
  // Blocking: the staging vectors are reused by the next visit.
  return this->Res.Check(
    clEnqueueWriteBuffer(q, C.X, CL_TRUE, 0, bytes, staging, 0, nullptr, nullptr),
    "clEnqueueWriteBuffer(multigrid coarse correction)");
}

bool OpenCLMultigrid::Precondition(cl_mem r, cl_mem z)
{
  return !this->Levels.empty() && this->Cycle(0, r, z, true);
}

bool OpenCLMultigrid::Apply(cl_mem x, cl_mem y, cl_mem partial, double unit)
{
  if (this->Levels.empty())
  {
    return false;
  }
  const Level& L = this->Levels[0];
  std::size_t global[3], local[3];
  this->Range(L.Dims, global, local);
  KernelArgs args = this->Res.Args(KernelId::MGApplyRows);
  // The device stencil is Scale A: unit / Scale, a power of two, is exact.
  args.Mem(MGApplyRowsArgs::W0, L.W[0])
    .Mem(MGApplyRowsArgs::W1, L.W[1])
    .Mem(MGApplyRowsArgs::W2, L.W[2])
    .Mem(MGApplyRowsArgs::Diag, L.Diag)
    .Mem(MGApplyRowsArgs::X, x)
    .Mem(MGApplyRowsArgs::Y, y)
    .Mem(MGApplyRowsArgs::Partial, partial)
    .Int3(MGApplyRowsArgs::Nx, L.Dims)
    .Real(MGApplyRowsArgs::Unit, unit / this->Scale);
  return this->Res.Launch(KernelId::MGApplyRows, args, 3, global, local);
}

} // namespace ld
