// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file    ldOpenCLKernels.h
 * @brief   The kernels of Kernels/ldKernels.cl as the host addresses them: ids and argument
 *          positions.
 *
 * One enum per kernel signature, in the order of its parameters, named after them, so that a
 * clSetKernelArg call says which parameter it sets. Count is the number of parameters: the
 * host checks it against the compiled kernel (OpenCLResources::CreateKernels), so an enum that
 * falls out of step with its signature fails at kernel creation instead of passing a value to
 * the wrong parameter.
 */
#ifndef ldOpenCLKernels_h
#define ldOpenCLKernels_h

namespace ld
{

/// The kernels the host creates, all from one program (their names and parameter counts are
/// OpenCLResources' table).
enum class KernelId : int
{
  Step,
  StepInterior,
  StepVector,
  StepFused,
  StepFusedFaces,
  Faces,
  AddSources,
  ChangeRows,
  Irradiance,
  EnergyRows,
  Apply,
  ApplyVector,
  DotRows,
  ReducePairs,
  CGUpdateXR,
  CGUpdateP,
  Clamp,
  DotBox,
  PackBox,
  CGResidual,
  MGSmooth,
  MGRestrictResidual,
  MGCorrect,
  MGApplyRows,
  MGCoarsest,
  Count
};

/// The parameters every time-step kernel starts with: the state in and out, the medium, the
/// real scalars and the grid. A kernel's own parameters follow from Count on; its struct
/// derives from this one, so that StepArgs::Phi and FusedArgs::Phi are the same position.
struct StepHeadArgs
{
  enum : unsigned int
  {
    Phi,
    Out,
    DField,
    KaField,
    D0,
    KInv,
    KAlb,
    Dt,
    Cx,
    Cy,
    Cz,
    Nx,
    Ny,
    Nz,
    Count
  };
};

/// ld_step and ld_step_interior; ld_step_vector takes KSeg (z-planes per work-item) after Bz.
struct StepArgs : StepHeadArgs
{
  enum : unsigned int
  {
    Ox = StepHeadArgs::Count,
    Oy,
    Oz,
    Bx,
    By,
    Bz,
    Count,
    KSeg = Count,
    VectorCount
  };
};

/// ld_step_fused: the step arguments up to Nz, then its tile and its sources.
struct FusedArgs : StepHeadArgs
{
  enum : unsigned int
  {
    Rows = StepHeadArgs::Count,
    Planes,
    YTiles,
    SrcIdx,
    SrcInc,
    PlaneStart,
    Sources,
    Ring,
    K,
    Count
  };
};

/// ld_step_fused_faces: ld_step_fused's arguments, then the stored faces and the points per
/// face array.
struct FusedFacesArgs : FusedArgs
{
  enum : unsigned int
  {
    Faces = FusedArgs::Count,
    FacePoints,
    Count
  };
};

/// ld_faces
struct FacesArgs
{
  enum : unsigned int
  {
    DField,
    Faces,
    Nx,
    Ny,
    Nz,
    Count
  };
};

/// ld_add_sources
struct AddSourcesArgs
{
  enum : unsigned int
  {
    Out,
    Idx,
    Inc,
    SourceCount,
    Count
  };
};

/// ld_change_rows
struct ChangeRowsArgs
{
  enum : unsigned int
  {
    A,
    B,
    Partial,
    Nx,
    Ny,
    Ox,
    Oy,
    Oz,
    Bx,
    By,
    Bz,
    Count
  };
};

/// ld_irradiance
struct IrradianceArgs
{
  enum : unsigned int
  {
    Phi,
    DField,
    E,
    D0,
    Ihx,
    Ihy,
    Ihz,
    Nx,
    Ny,
    Nz,
    Count
  };
};

/// The parameters the steady operator's kernels start with: phi in, A phi out, the medium, the
/// real scalars and the grid.
struct ApplyHeadArgs
{
  enum : unsigned int
  {
    Phi,
    Y,
    DField,
    KaField,
    D0,
    Ka0,
    KAlb3,
    Cx,
    Cy,
    Cz,
    Nx,
    Ny,
    Nz,
    Count
  };
};

/// ld_apply: the operator, then the inverse diagonal it writes when Diagonal is set.
struct ApplyArgs : ApplyHeadArgs
{
  enum : unsigned int
  {
    InvDiag = ApplyHeadArgs::Count,
    Diagonal,
    Count
  };
};

/// ld_apply_vector: the operator, then the z-planes per work-item.
struct ApplyVectorArgs : ApplyHeadArgs
{
  enum : unsigned int
  {
    KSeg = ApplyHeadArgs::Count,
    Count
  };
};

/// ld_dot_rows
struct DotRowsArgs
{
  enum : unsigned int
  {
    A,
    B,
    Partial,
    Nx,
    Rows,
    Weighted,
    Count
  };
};

/// ld_reduce_pairs
struct ReducePairsArgs
{
  enum : unsigned int
  {
    Partial,
    Rows,
    S,
    Slot0,
    Slot1,
    Scratch,
    Count
  };
};

/// ld_cg_xr
struct CGXRArgs
{
  enum : unsigned int
  {
    X,
    R,
    P,
    Q,
    S,
    RZ,
    N,
    Count
  };
};

/// ld_cg_p
struct CGPArgs
{
  enum : unsigned int
  {
    P,
    R,
    InvDiag,
    S,
    RZOld,
    RZNew,
    First,
    Scaled,
    N,
    Count
  };
};

/// ld_cg_residual
struct CGResidualArgs
{
  enum : unsigned int
  {
    R,
    Q,
    N,
    Count
  };
};

/// The multigrid level's operator (face weights and diagonal), right-hand side and iterate:
/// the first parameters of ld_mg_smooth, ld_mg_restrict_residual and ld_mg_correct.
struct MGLevelArgs
{
  enum : unsigned int
  {
    W0,
    W1,
    W2,
    Diag,
    B,
    X,
    Count
  };
};

/// ld_mg_smooth
struct MGSmoothArgs : MGLevelArgs
{
  enum : unsigned int
  {
    Y = MGLevelArgs::Count,
    Nx,
    Ny,
    Nz,
    Omega0,
    Omega,
    FromZero,
    Count
  };
};

/// ld_mg_restrict_residual
struct MGRestrictResidualArgs : MGLevelArgs
{
  enum : unsigned int
  {
    BC = MGLevelArgs::Count,
    Nx,
    Ny,
    Nz,
    Rx,
    Ry,
    Rz,
    Cx,
    Cy,
    Cz,
    Count
  };
};

/// ld_mg_correct
struct MGCorrectArgs : MGLevelArgs
{
  enum : unsigned int
  {
    XC = MGLevelArgs::Count,
    Y,
    Nx,
    Ny,
    Nz,
    Rx,
    Ry,
    Rz,
    Cx,
    Cy,
    Omega,
    Count
  };
};

/// ld_mg_apply_rows
struct MGApplyRowsArgs
{
  enum : unsigned int
  {
    W0,
    W1,
    W2,
    Diag,
    X,
    Y,
    Partial,
    Nx,
    Ny,
    Nz,
    Unit,
    Count
  };
};

/// ld_mg_coarsest
struct MGCoarsestArgs
{
  enum : unsigned int
  {
    Factor,
    Diag,
    B,
    X,
    M,
    Count
  };
};

/// ld_clamp
struct ClampArgs
{
  enum : unsigned int
  {
    X,
    N,
    Count
  };
};

/// ld_energy_rows
struct EnergyRowsArgs
{
  enum : unsigned int
  {
    Before,
    After,
    DField,
    KaField,
    Partial,
    D0,
    Ka0,
    KAlb3,
    Cx,
    Cy,
    Cz,
    Nx,
    Ny,
    Nz,
    Ox,
    Oy,
    Oz,
    Bx,
    By,
    Bz,
    Count
  };
};

/// ld_dot_box: ld_change_rows' parameters, then whether the sum is weighted.
struct DotBoxArgs : ChangeRowsArgs
{
  enum : unsigned int
  {
    Weighted = ChangeRowsArgs::Count,
    Count
  };
};

/// ld_pack_box
struct PackBoxArgs
{
  enum : unsigned int
  {
    Grid,
    Packed,
    Nx,
    Ny,
    Ox,
    Oy,
    Oz,
    Bx,
    By,
    Bz,
    Units,
    Unpack,
    Count
  };
};

// The host sets the scalars d0 .. cz from one array (7 of the step kernels, 6 of the operator
// and energy kernels), so they must stay consecutive.
static_assert(StepArgs::Cz - StepArgs::D0 == 6 && FusedArgs::Cz - FusedArgs::D0 == 6 &&
    ApplyArgs::Cz - ApplyArgs::D0 == 5 && ApplyVectorArgs::Cz - ApplyVectorArgs::D0 == 5 &&
    EnergyRowsArgs::Cz - EnergyRowsArgs::D0 == 5,
  "the real scalars d0 .. cz are consecutive arguments");

} // namespace ld

#endif
