// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::OpenCLSteady
 * @brief   The OpenCL solver's conjugate-gradient primitives (see ld::ConjugateGradient).
 *
 * x is the solver's state buffer; r, p, q, 1/diag(A) and the scalar slots are the CG buffers of
 * OpenCLResources, in the arithmetic type (half storage is refused before this). The scalars
 * stay on the device: the update kernels read alpha and beta's terms from the slots, so an
 * iteration reads nothing back, and the residual is read only at the algorithm's checks.
 * Serial, dot products are summed per row and then in one work-group on the device;
 * distributed, the rows of the owned points are summed in double on the host.
 *
 * With the multigrid preconditioner, z = M^-1 r is one cycle on the device (ld::OpenCLMultigrid,
 * its hierarchy built by ld::Multigrid on the host and kept while the operator is); in fp64
 * q = A p is then the finest level's stored stencil with p.q's row sums in the same pass
 * (forming the faces from D costs more than reading them; see StencilApply), r.z and r.r are
 * one pass, p = z + beta p reads no diagonal, and the residual is read every iteration (a
 * multigrid solve takes few).
 */
#ifndef ldOpenCLSteady_h
#define ldOpenCLSteady_h

#include "ldConjugateGradient.h"
#include "ldMultigrid.h"
#include "ldOpenCLMultigrid.h"
#include "ldOpenCLResources.h"

#include <vector>

namespace ld
{

class OpenCLStepper;

class OpenCLSteady : public ConjugateGradientBackend
{
public:
  OpenCLSteady(OpenCLResources& resources, const OpenCLStepper& stepper)
    : Res(resources)
    , Stepper(stepper)
    , DeviceMG(resources)
  {
  }
  /// Drops the device hierarchy (the context is about to go).
  void ReleaseMultigrid();

  /// The problem to solve next: its operator's scalars (d0, constant Ka, (1 - albedo)/3, 1/h^2
  /// per axis) and, distributed, the box [lo, hi) of the points this rank owns.
  void Bind(const Problem& p, const double scalars[6], double rhsScale, const int ownedLo[3],
    const int ownedHi[3], bool distributed);

  ResidualReads GetResidualReads() const override
  {
    return this->Kind == Preconditioner::Multigrid ? ResidualReads::EveryIteration
                                                   : ResidualReads::AtChecks;
  }
  bool SetPreconditioner(Preconditioner kind) override
  {
    this->Kind = kind;
    return true;
  }
  bool Prepare() override;
  bool Precondition() override;
  bool Apply() override;
  bool Dot(Product what, int slot0, int slot1) override;
  bool DotOwned(Product what, double sums[2]) override;
  bool UpdateSolution(int rz) override;
  bool UpdateDirection(int rzOld, int rzNew, bool first) override;
  bool ReadSlot(int slot, double& value) override;
  bool WriteSlot(int slot, double value) override;
  void AddressDirection(bool on) override;
  bool ClampSolution() override;
  bool Residual() override;
  bool Finish() override;

private:
  /// r = b: the (scaled) source rates scattered into the zeroed residual.
  bool RightHandSide();
  /// out = A in; with `diagonal`, also 1/diag(A) into CGInvDiag (the point kernel only).
  bool ApplyOperator(cl_mem in, cl_mem out, bool diagonal);
  /// Row sums of a.b (weighted 1: a.(b a) and a.a; 2: a.b and a.a) into slot0 and slot1 (-1:
  /// none).
  bool DotInto(cl_mem a, cl_mem b, int weighted, int slot0, int slot1 = -1);
  /// The pairs of row sums in CGPartial summed into slot0 and slot1 (-1: none).
  bool Reduce(int rows, int slot0, int slot1);
  /// The vectors that a product multiplies, and whether it is the weighted one (r.(invdiag r)
  /// and r.r).
  void Operands(Product what, cl_mem& a, cl_mem& b, int& weighted) const;

  /// The multigrid hierarchy for the problem.
  bool PrepareMultigrid();
  /// Whether q = A p is the finest level's stencil: in fp64 only. In fp32 its rounding differs
  /// from the solver's operator's by enough that, where the absorption is weak (A x a small
  /// difference of large terms), the true residual of CG's solution stalls above 1e-4 (the CT
  /// at double resolution): there CG iterates with the operator its residual is measured with.
  bool StencilApply() const
  {
    return this->Kind == Preconditioner::Multigrid && this->Res.IsDouble();
  }

  OpenCLResources& Res;
  Preconditioner Kind = Preconditioner::Jacobi;
  Multigrid MG;
  OpenCLMultigrid DeviceMG;
  const OpenCLStepper& Stepper;
  const Problem* P = nullptr;
  double Scalars[6] = {};
  /// The right-hand side is rhsScale x the (scaled) source rates.
  double RhsScale = 1.0;
  int OwnedLo[3] = { 0, 0, 0 };
  int OwnedSize[3] = { 0, 0, 0 };
  bool Distributed = false;
  /// The NDRanges of the vector and the point operator over the grid.
  std::size_t VectorGlobal[3] = {}, VectorLocal[3] = {}, PointGlobal[3] = {}, PointLocal[3] = {};
};

} // namespace ld

#endif
