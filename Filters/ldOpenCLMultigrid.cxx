// SPDX-License-Identifier: BSD-3-Clause
#include "ldOpenCLMultigrid.h"

#include <algorithm>
#include <cmath>

namespace ld
{

namespace
{
constexpr std::size_t RowGroup = 8;
}

OpenCLMultigrid::~OpenCLMultigrid()
{
  this->Release();
}

void OpenCLMultigrid::Release()
{
  for (Level& L : this->Levels)
  {
    for (cl_mem m : { L.W[0], L.W[1], L.W[2], L.Diag, L.B, L.X, L.R, L.T })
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

bool OpenCLMultigrid::Upload(const Multigrid& mg, bool rebuilt)
{
  this->Weights = mg.GetWeights();
  if (!rebuilt && !this->Levels.empty())
  {
    return true;
  }
  this->Release();
  this->Failed = false;
  // One power of two for all levels: the finest diagonal's maximum becomes O(1).
  const std::vector<double>& fineDiag = mg.GetLevel(0).Diag;
  const double top = fineDiag.empty() ? 1.0 : *std::max_element(fineDiag.begin(), fineDiag.end());
  this->Scale = top > 0.0 ? 1.0 / Problem::PowerOfTwo(top) : 1.0;
  const int levels = mg.GetNumberOfLevels();
  for (int l = 0; l < levels && !this->Failed; ++l)
  {
    const MultigridLevel& H = mg.GetLevel(l);
    Level L;
    std::copy(H.Dims, H.Dims + 3, L.Dims);
    std::copy(H.Ratio, H.Ratio + 3, L.Ratio);
    const std::size_t n = static_cast<std::size_t>(H.Size());
    this->Levels.push_back(L);
    Level& D = this->Levels.back();
    for (int a = 0; a < 3; ++a)
    {
      D.W[a] = this->Buffer(H.W[a], this->Scale);
    }
    D.Diag = this->Buffer(H.Diag, this->Scale);
    // The finest level's b and x are the caller's r and z; the coarsest needs no residual.
    D.B = l > 0 ? this->Buffer(n) : nullptr;
    D.X = l > 0 ? this->Buffer(n) : nullptr;
    D.R = l + 1 < levels ? this->Buffer(n) : nullptr;
    D.T = l + 1 < levels ? this->Buffer(n) : nullptr;
  }
  // L L^T = A_c, so sqrt(Scale) L is the factor of Scale A_c.
  this->Factor = this->Failed ? nullptr : this->Buffer(mg.GetCoarsestFactor(), std::sqrt(this->Scale));
  return !this->Failed;
}

void OpenCLMultigrid::Range(const int n[3], std::size_t global[2], std::size_t local[2])
{
  // One work-item per x-row, in work-groups of one fixed shape: PoCL compiles a kernel once per
  // work-group shape, and a shape of its own choosing would differ from level to level.
  local[0] = RowGroup;
  local[1] = 1;
  global[0] = RoundUp(static_cast<std::size_t>(n[1]), RowGroup);
  global[1] = static_cast<std::size_t>(n[2]);
}

bool OpenCLMultigrid::Step(
  const Level& L, cl_mem b, cl_mem x, cl_mem y, double omega, double omega0)
{
  std::size_t global[2], local[2];
  Range(L.Dims, global, local);
  KernelArgs args = this->Res.Args(KernelId::MGSmooth);
  // From x = 0 the kernel reads no x: y stands in for it.
  args.Mem(MGSmoothArgs::W0, L.W[0])
    .Mem(MGSmoothArgs::W1, L.W[1])
    .Mem(MGSmoothArgs::W2, L.W[2])
    .Mem(MGSmoothArgs::Diag, L.Diag)
    .Mem(MGSmoothArgs::B, b)
    .Mem(MGSmoothArgs::X, x ? x : y)
    .Mem(MGSmoothArgs::Y, y)
    .Int3(MGSmoothArgs::Nx, L.Dims)
    .Real(MGSmoothArgs::Omega0, omega0)
    .Real(MGSmoothArgs::Omega, omega)
    .Int(MGSmoothArgs::FromZero, x ? 0 : (omega0 > 0.0 ? 2 : 1));
  return this->Res.Launch(KernelId::MGSmooth, args, 2, global, local);
}

bool OpenCLMultigrid::Smooth(const Level& L, cl_mem b, cl_mem x, bool fromZero)
{
  const int steps = static_cast<int>(this->Weights.size());
  bool ok = true;
  int s = 0;
  if (fromZero && steps >= 2)
  {
    // The first two steps in one pass, written where the second would write.
    ok = this->Step(L, b, nullptr, (steps - 2) % 2 == 0 ? x : L.T, this->Weights[1],
      this->Weights[0]);
    s = 2;
  }
  for (; s < steps && ok; ++s)
  {
    cl_mem out = (steps - 1 - s) % 2 == 0 ? x : L.T;
    cl_mem in = s == 0 && fromZero ? nullptr : (out == x ? L.T : x);
    ok = this->Step(L, b, in, out, this->Weights[static_cast<std::size_t>(s)]);
  }
  return ok;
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

bool OpenCLMultigrid::Cycle(std::size_t l, cl_mem b, cl_mem x)
{
  const Level& L = this->Levels[l];
  if (l + 1 == this->Levels.size())
  {
    return this->Coarsest(L, b, x);
  }
  bool ok = this->Smooth(L, b, x, true);
  std::size_t global[2], local[2];
  Range(L.Dims, global, local);
  KernelArgs res = this->Res.Args(KernelId::MGResidual);
  res.Mem(MGResidualArgs::W0, L.W[0])
    .Mem(MGResidualArgs::W1, L.W[1])
    .Mem(MGResidualArgs::W2, L.W[2])
    .Mem(MGResidualArgs::Diag, L.Diag)
    .Mem(MGResidualArgs::B, b)
    .Mem(MGResidualArgs::X, x)
    .Mem(MGResidualArgs::R, L.R)
    .Int3(MGResidualArgs::Nx, L.Dims);
  ok = ok && this->Res.Launch(KernelId::MGResidual, res, 2, global, local);
  const Level& C = this->Levels[l + 1];
  std::size_t cglobal[2], clocal[2];
  Range(C.Dims, cglobal, clocal);
  KernelArgs restrict = this->Res.Args(KernelId::MGRestrict);
  restrict.Mem(MGRestrictArgs::R, L.R)
    .Mem(MGRestrictArgs::BC, C.B)
    .Int3(MGRestrictArgs::Nx, L.Dims)
    .Int3(MGRestrictArgs::Rx, L.Ratio)
    .Int3(MGRestrictArgs::Cx, C.Dims);
  ok = ok && this->Res.Launch(KernelId::MGRestrict, restrict, 2, cglobal, clocal) &&
    this->Cycle(l + 1, C.B, C.X);
  KernelArgs prolong = this->Res.Args(KernelId::MGProlong);
  // Into where the smoothing after the correction starts (see Smooth).
  prolong.Mem(MGProlongArgs::Diag, L.Diag)
    .Mem(MGProlongArgs::XC, C.X)
    .Mem(MGProlongArgs::X, x)
    .Mem(MGProlongArgs::Y, this->Weights.size() % 2 ? L.T : x)
    .Int3(MGProlongArgs::Nx, L.Dims)
    .Int3(MGProlongArgs::Rx, L.Ratio)
    .Int(MGProlongArgs::Cx, C.Dims[0])
    .Int(MGProlongArgs::Cy, C.Dims[1]);
  ok = ok && this->Res.Launch(KernelId::MGProlong, prolong, 2, global, local);
  // The same polynomial after the correction: the cycle is symmetric.
  return ok && this->Smooth(L, b, x, false);
}

bool OpenCLMultigrid::Precondition(cl_mem r, cl_mem z)
{
  return !this->Levels.empty() && this->Cycle(0, r, z);
}

} // namespace ld
