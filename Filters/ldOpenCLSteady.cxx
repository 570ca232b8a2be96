// SPDX-License-Identifier: BSD-3-Clause
#include "ldOpenCLSteady.h"

#include "ldOpenCLStepper.h"

#include <algorithm>

namespace ld
{

namespace
{
// The work-group (and work-items) of ld_reduce_pairs: one group sums all rows.
constexpr std::size_t ReduceGroup = 256;
// The work-group multiple of the per-point update kernels.
constexpr std::size_t UpdateGroup = 256;
}

void OpenCLSteady::Bind(const Problem& p, const double scalars[6], double rhsScale,
  const int ownedLo[3], const int ownedHi[3], bool distributed)
{
  this->P = &p;
  this->RhsScale = rhsScale;
  std::copy(scalars, scalars + 6, this->Scalars);
  for (int a = 0; a < 3; ++a)
  {
    this->OwnedLo[a] = ownedLo[a];
    this->OwnedSize[a] = ownedHi[a] - ownedLo[a];
  }
  this->Distributed = distributed;
  this->Stepper.VectorRange(p.Dims, this->VectorGlobal, this->VectorLocal);
  PointRange(p.Dims, this->PointGlobal, this->PointLocal);
}

bool OpenCLSteady::Prepare()
{
  const Problem& p = *this->P;
  const std::size_t rs = this->Res.RealSize();
  const std::size_t bytes = static_cast<std::size_t>(p.NumberOfPoints()) * rs;
  const std::size_t rows = static_cast<std::size_t>(p.Dims[1]) * p.Dims[2];
  // The partial sums: a pair per row (ld_dot_rows), or per chunk of a row where the stencil's
  // apply leaves p.q's (ld_mg_apply_rows).
  const std::size_t pairs = this->StencilApply()
    ? static_cast<std::size_t>(OpenCLMultigrid::Pairs(p.Dims, this->Stepper.VectorWidth()))
    : rows;
  const std::size_t slots = 8 * rs;
  if (!this->Res.Ensure(BufferId::CGR, bytes) || !this->Res.Ensure(BufferId::CGP, bytes) ||
    !this->Res.Ensure(BufferId::CGQ, bytes) || !this->Res.Ensure(BufferId::CGInvDiag, bytes) ||
    !this->Res.Ensure(BufferId::CGScalars, slots) ||
    !this->Res.Ensure(BufferId::CGPartial, 2 * pairs * rs) ||
    !this->Res.Zero(this->Res.State(), rs, bytes) ||
    !this->Res.Zero(this->Res.Mem(BufferId::CGScalars), rs, slots) || !this->RightHandSide())
  {
    return false;
  }
  // Distributed, the owned rows' partial sums (ld_dot_box) share the buffer.
  const std::size_t owned = static_cast<std::size_t>(this->OwnedSize[1]) * this->OwnedSize[2];
  if (this->Distributed &&
    !this->Res.Ensure(BufferId::CGPartial, std::max(2 * pairs, 2 * owned + 2) * rs))
  {
    return false;
  }
  // Jacobi's 1/diag(A); multigrid reads no diagonal of the solver's.
  return this->Kind == Preconditioner::Multigrid
    ? this->PrepareMultigrid()
    : this->ApplyOperator(this->Res.State(), this->Res.Mem(BufferId::CGQ), true);
}

bool OpenCLSteady::PrepareMultigrid()
{
  // The device operator is the time unit times the host one: the same preconditioner.
  const std::size_t n = static_cast<std::size_t>(this->P->NumberOfPoints());
  const bool rebuilt = this->MG.Prepare(*this->P);
  this->DeviceMG.SetHostPoints(OpenCLMultigrid::DefaultHostPoints());
  this->DeviceMG.SetWidth(this->Stepper.VectorWidth());
  return this->DeviceMG.Upload(this->MG, rebuilt) &&
    this->Res.Ensure(BufferId::CGZ, n * this->Res.RealSize());
}

bool OpenCLSteady::Precondition()
{
  return this->Kind != Preconditioner::Multigrid ||
    this->DeviceMG.Precondition(this->Res.Mem(BufferId::CGR), this->Res.Mem(BufferId::CGZ));
}

void OpenCLSteady::ReleaseMultigrid()
{
  this->DeviceMG.Release();
}

bool OpenCLSteady::RightHandSide()
{
  const Problem& p = *this->P;
  const std::size_t rs = this->Res.RealSize();
  const std::size_t bytes = static_cast<std::size_t>(p.NumberOfPoints()) * rs;
  if (!this->Res.Zero(this->Res.Mem(BufferId::CGR), rs, bytes))
  {
    return false;
  }
  const std::size_t ns = p.Sources.size();
  if (ns == 0)
  {
    return true;
  }
  std::vector<double> rate(ns);
  for (std::size_t i = 0; i < ns; ++i)
  {
    rate[i] = this->RhsScale * p.Sources[i].Rate;
  }
  return this->Res.UploadReals(BufferId::SourceRate, rate) &&
    this->Res.AddAtSources(this->Res.Mem(BufferId::CGR), BufferId::SourceRate, ns);
}

bool OpenCLSteady::Residual()
{
  // r = b, q = A x (the vector operator where it runs: the same bits), then r -= q.
  const std::size_t n = static_cast<std::size_t>(this->P->NumberOfPoints());
  const std::size_t global = RoundUp(n, UpdateGroup);
  if (!this->RightHandSide() ||
    !this->ApplyOperator(this->Res.State(), this->Res.Mem(BufferId::CGQ), false))
  {
    return false;
  }
  KernelArgs args = this->Res.Args(KernelId::CGResidual);
  args.Mem(CGResidualArgs::R, this->Res.Mem(BufferId::CGR))
    .Mem(CGResidualArgs::Q, this->Res.Mem(BufferId::CGQ))
    .Long(CGResidualArgs::N, static_cast<std::int64_t>(n));
  return this->Res.Launch(KernelId::CGResidual, args, 1, &global, nullptr);
}

bool OpenCLSteady::ClampSolution()
{
  const std::size_t n = static_cast<std::size_t>(this->P->NumberOfPoints());
  const std::size_t global = RoundUp(n, UpdateGroup);
  KernelArgs args = this->Res.Args(KernelId::Clamp);
  args.Mem(ClampArgs::X, this->Res.State()).Long(ClampArgs::N, static_cast<std::int64_t>(n));
  return this->Res.Launch(KernelId::Clamp, args, 1, &global, nullptr);
}

bool OpenCLSteady::Apply()
{
  if (this->StencilApply())
  {
    // The finest level's stencil is the operator (in the time unit, RhsScale): q = A p and the
    // rows of p.q in one pass, which Dot(PQ) then only sums.
    return this->DeviceMG.Apply(this->Res.Mem(BufferId::CGP), this->Res.Mem(BufferId::CGQ),
      this->Res.Mem(BufferId::CGPartial), this->RhsScale);
  }
  return this->ApplyOperator(this->Res.Mem(BufferId::CGP), this->Res.Mem(BufferId::CGQ), false);
}

bool OpenCLSteady::ApplyOperator(cl_mem in, cl_mem out, bool diagonal)
{
  const int* n = this->P->Dims;
  // Vectors of VectorWidth() points marching up z where the vector step runs (the same bits as
  // ld_apply; measured 2.4x faster at 128^3), ld_apply for the diagonal and else.
  if (!diagonal && this->Stepper.UsesVector() && n[0] >= this->Stepper.VectorWidth())
  {
    KernelArgs args = this->Res.Args(KernelId::ApplyVector);
    args.Mem(ApplyVectorArgs::Phi, in)
      .Mem(ApplyVectorArgs::Y, out)
      .Mem(ApplyVectorArgs::DField, this->Res.Mem(BufferId::DField))
      .Mem(ApplyVectorArgs::KaField, this->Res.Mem(BufferId::KaField))
      .Reals(ApplyVectorArgs::D0, this->Scalars, 6)
      .Int3(ApplyVectorArgs::Nx, n)
      .Int(ApplyVectorArgs::KSeg, OpenCLStepper::VectorPlanes);
    return this->Res.Launch(
      KernelId::ApplyVector, args, 3, this->VectorGlobal, this->VectorLocal);
  }
  KernelArgs args = this->Res.Args(KernelId::Apply);
  args.Mem(ApplyArgs::Phi, in)
    .Mem(ApplyArgs::Y, out)
    .Mem(ApplyArgs::DField, this->Res.Mem(BufferId::DField))
    .Mem(ApplyArgs::KaField, this->Res.Mem(BufferId::KaField))
    .Mem(ApplyArgs::InvDiag, this->Res.Mem(BufferId::CGInvDiag))
    .Reals(ApplyArgs::D0, this->Scalars, 6)
    .Int3(ApplyArgs::Nx, n)
    .Int(ApplyArgs::Diagonal, diagonal ? 1 : 0);
  return this->Res.Launch(KernelId::Apply, args, 3, this->PointGlobal, this->PointLocal);
}

void OpenCLSteady::Operands(Product what, cl_mem& a, cl_mem& b, int& weighted) const
{
  // r.z = r.(invdiag r): the kernels weight by their b operand.
  const bool pq = what == Product::PQ;
  a = this->Res.Mem(pq ? BufferId::CGP : BufferId::CGR);
  b = this->Res.Mem(pq ? BufferId::CGQ : BufferId::CGInvDiag);
  weighted = pq ? 0 : 1;
}

bool OpenCLSteady::Dot(Product what, int slot0, int slot1)
{
  if (what == Product::PQ && this->StencilApply())
  {
    // Apply has left p.q's rows.
    return this->Reduce(this->DeviceMG.Rows(), slot0, -1);
  }
  if (this->Kind == Preconditioner::Multigrid && what == Product::Residual)
  {
    // r.z and r.r in one pass.
    return this->DotInto(this->Res.Mem(BufferId::CGR), this->Res.Mem(BufferId::CGZ), 2, slot0, slot1);
  }
  cl_mem a, b;
  int weighted;
  this->Operands(what, a, b, weighted);
  return this->DotInto(a, b, weighted, slot0, what == Product::PQ ? -1 : slot1);
}

bool OpenCLSteady::DotInto(cl_mem a, cl_mem b, int weighted, int slot0, int slot1)
{
  const int rows = this->P->Dims[1] * this->P->Dims[2];
  const std::size_t rowGlobal = static_cast<std::size_t>(rows);
  cl_mem partial = this->Res.Mem(BufferId::CGPartial);
  KernelArgs dotRows = this->Res.Args(KernelId::DotRows);
  dotRows.Mem(DotRowsArgs::A, a)
    .Mem(DotRowsArgs::B, b)
    .Mem(DotRowsArgs::Partial, partial)
    .Int(DotRowsArgs::Nx, this->P->Dims[0])
    .Int(DotRowsArgs::Rows, rows)
    .Int(DotRowsArgs::Weighted, weighted);
  return this->Res.Launch(KernelId::DotRows, dotRows, 1, &rowGlobal, nullptr) &&
    this->Reduce(rows, slot0, slot1);
}

bool OpenCLSteady::Reduce(int rows, int slot0, int slot1)
{
  KernelArgs reduce = this->Res.Args(KernelId::ReducePairs);
  reduce.Mem(ReducePairsArgs::Partial, this->Res.Mem(BufferId::CGPartial))
    .Int(ReducePairsArgs::Rows, rows)
    .Mem(ReducePairsArgs::S, this->Res.Mem(BufferId::CGScalars))
    .Int(ReducePairsArgs::Slot0, slot0)
    .Int(ReducePairsArgs::Slot1, slot1)
    .Local(ReducePairsArgs::Scratch, 2 * ReduceGroup * this->Res.RealSize());
  return this->Res.Launch(KernelId::ReducePairs, reduce, 1, &ReduceGroup, &ReduceGroup);
}

bool OpenCLSteady::DotOwned(Product what, double sums[2])
{
  sums[0] = sums[1] = 0.0;
  const int* box = this->OwnedSize;
  const std::size_t rows = static_cast<std::size_t>(box[1]) * box[2];
  if (rows == 0 || box[0] <= 0)
  {
    return true;
  }
  cl_mem a, b;
  int weighted;
  this->Operands(what, a, b, weighted);
  KernelArgs args = this->Res.Args(KernelId::DotBox);
  args.Mem(DotBoxArgs::A, a)
    .Mem(DotBoxArgs::B, b)
    .Mem(DotBoxArgs::Partial, this->Res.Mem(BufferId::CGPartial))
    .Int(DotBoxArgs::Nx, this->P->Dims[0])
    .Int(DotBoxArgs::Ny, this->P->Dims[1])
    .Int3(DotBoxArgs::Ox, this->OwnedLo)
    .Int3(DotBoxArgs::Bx, box)
    .Int(DotBoxArgs::Weighted, weighted);
  const std::size_t global[2] = { static_cast<std::size_t>(box[1]),
    static_cast<std::size_t>(box[2]) };
  std::vector<double> partial;
  if (!this->Res.Launch(KernelId::DotBox, args, 2, global, nullptr) ||
    !this->Res.ReadReals(BufferId::CGPartial, 2 * rows, partial))
  {
    return false;
  }
  // In double, row by row: the rows' float sums lose no more on the way.
  for (std::size_t i = 0; i < 2 * rows; ++i)
  {
    sums[i & 1] += partial[i];
  }
  return true;
}

bool OpenCLSteady::UpdateSolution(int rz)
{
  const std::size_t n = static_cast<std::size_t>(this->P->NumberOfPoints());
  const std::size_t global = RoundUp(n, UpdateGroup);
  KernelArgs args = this->Res.Args(KernelId::CGUpdateXR);
  args.Mem(CGXRArgs::X, this->Res.State())
    .Mem(CGXRArgs::R, this->Res.Mem(BufferId::CGR))
    .Mem(CGXRArgs::P, this->Res.Mem(BufferId::CGP))
    .Mem(CGXRArgs::Q, this->Res.Mem(BufferId::CGQ))
    .Mem(CGXRArgs::S, this->Res.Mem(BufferId::CGScalars))
    .Int(CGXRArgs::RZ, rz)
    .Long(CGXRArgs::N, static_cast<std::int64_t>(n));
  return this->Res.Launch(KernelId::CGUpdateXR, args, 1, &global, nullptr);
}

bool OpenCLSteady::UpdateDirection(int rzOld, int rzNew, bool first)
{
  const std::size_t n = static_cast<std::size_t>(this->P->NumberOfPoints());
  const std::size_t global = RoundUp(n, UpdateGroup);
  KernelArgs args = this->Res.Args(KernelId::CGUpdateP);
  args.Mem(CGPArgs::P, this->Res.Mem(BufferId::CGP))
    .Mem(CGPArgs::R, this->Res.Mem(this->Kind == Preconditioner::Multigrid ? BufferId::CGZ : BufferId::CGR))
    .Mem(CGPArgs::InvDiag, this->Res.Mem(BufferId::CGInvDiag))
    .Mem(CGPArgs::S, this->Res.Mem(BufferId::CGScalars))
    .Int(CGPArgs::RZOld, rzOld)
    .Int(CGPArgs::RZNew, rzNew)
    .Int(CGPArgs::First, first ? 1 : 0)
    .Int(CGPArgs::Scaled, this->Kind == Preconditioner::Multigrid ? 0 : 1)
    .Long(CGPArgs::N, static_cast<std::int64_t>(n));
  return this->Res.Launch(KernelId::CGUpdateP, args, 1, &global, nullptr);
}

bool OpenCLSteady::ReadSlot(int slot, double& value)
{
  return this->Res.ReadReal(BufferId::CGScalars, slot, value);
}

bool OpenCLSteady::WriteSlot(int slot, double value)
{
  return this->Res.WriteReal(BufferId::CGScalars, slot, value);
}

void OpenCLSteady::AddressDirection(bool on)
{
  this->Res.BoxTarget = on ? this->Res.Mem(BufferId::CGP) : nullptr;
}

bool OpenCLSteady::Finish()
{
  return this->ClampSolution() && this->Res.Finish();
}

} // namespace ld
