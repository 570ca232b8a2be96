// SPDX-License-Identifier: BSD-3-Clause
#include "ldAnchorHypre.h"

#include <mpi.h>

#include "HYPRE_struct_ls.h"
#include "HYPRE_utilities.h"

#include <chrono>
#include <sstream>

namespace anchor
{

namespace
{
double Since(std::chrono::steady_clock::time_point t0)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The 7 stencil entries: the centre, then -x, +x, -y, +y, -z, +z.
const int Offsets[7][3] = { { 0, 0, 0 }, { -1, 0, 0 }, { 1, 0, 0 }, { 0, -1, 0 }, { 0, 1, 0 },
  { 0, 0, -1 }, { 0, 0, 1 } };

// The box values of the matrix, entries fastest (HYPRE_StructMatrixSetBoxValues' order).
std::vector<double> BoxValues(const System& s)
{
  const std::int64_t n = static_cast<std::int64_t>(s.Size());
  const int* d = s.Dims;
  const std::int64_t sy = d[0], sz = static_cast<std::int64_t>(d[0]) * d[1];
  std::vector<double> v(static_cast<std::size_t>(7 * n), 0.0);
  std::int64_t q = 0;
  for (int k = 0; k < d[2]; ++k)
  {
    for (int j = 0; j < d[1]; ++j)
    {
      for (int i = 0; i < d[0]; ++i, ++q)
      {
        double* e = &v[static_cast<std::size_t>(7 * q)];
        e[0] = s.Diag[q];
        e[1] = i > 0 ? s.Xp[q - 1] : 0.0;
        e[2] = i < d[0] - 1 ? s.Xp[q] : 0.0;
        e[3] = j > 0 ? s.Yp[q - sy] : 0.0;
        e[4] = j < d[1] - 1 ? s.Yp[q] : 0.0;
        e[5] = k > 0 ? s.Zp[q - sz] : 0.0;
        e[6] = k < d[2] - 1 ? s.Zp[q] : 0.0;
      }
    }
  }
  return v;
}

struct Objects
{
  HYPRE_StructGrid Grid = nullptr;
  HYPRE_StructStencil Stencil = nullptr;
  HYPRE_StructMatrix A = nullptr;
  HYPRE_StructVector B = nullptr, X = nullptr;
  HYPRE_StructSolver Pcg = nullptr, Pfmg = nullptr;
  ~Objects()
  {
    if (this->Pfmg)
      HYPRE_StructPFMGDestroy(this->Pfmg);
    if (this->Pcg)
      HYPRE_StructPCGDestroy(this->Pcg);
    if (this->X)
      HYPRE_StructVectorDestroy(this->X);
    if (this->B)
      HYPRE_StructVectorDestroy(this->B);
    if (this->A)
      HYPRE_StructMatrixDestroy(this->A);
    if (this->Stencil)
      HYPRE_StructStencilDestroy(this->Stencil);
    if (this->Grid)
      HYPRE_StructGridDestroy(this->Grid);
  }
};

void Build(const System& s, Objects& o, int lower[3], int upper[3])
{
  for (int a = 0; a < 3; ++a)
  {
    lower[a] = 0;
    upper[a] = s.Dims[a] - 1;
  }
  HYPRE_StructGridCreate(MPI_COMM_WORLD, 3, &o.Grid);
  HYPRE_StructGridSetExtents(o.Grid, lower, upper);
  HYPRE_StructGridAssemble(o.Grid);
  HYPRE_StructStencilCreate(3, 7, &o.Stencil);
  for (int e = 0; e < 7; ++e)
  {
    HYPRE_StructStencilSetElement(o.Stencil, e, const_cast<int*>(Offsets[e]));
  }
  HYPRE_StructMatrixCreate(MPI_COMM_WORLD, o.Grid, o.Stencil, &o.A);
  HYPRE_StructMatrixInitialize(o.A);
  int entries[7] = { 0, 1, 2, 3, 4, 5, 6 };
  std::vector<double> values = BoxValues(s);
  HYPRE_StructMatrixSetBoxValues(o.A, lower, upper, 7, entries, values.data());
  HYPRE_StructMatrixAssemble(o.A);
  std::vector<double> zero(s.Size(), 0.0), b = s.B;
  HYPRE_StructVectorCreate(MPI_COMM_WORLD, o.Grid, &o.B);
  HYPRE_StructVectorInitialize(o.B);
  HYPRE_StructVectorSetBoxValues(o.B, lower, upper, b.data());
  HYPRE_StructVectorAssemble(o.B);
  HYPRE_StructVectorCreate(MPI_COMM_WORLD, o.Grid, &o.X);
  HYPRE_StructVectorInitialize(o.X);
  HYPRE_StructVectorSetBoxValues(o.X, lower, upper, zero.data());
  HYPRE_StructVectorAssemble(o.X);
}

void Configure(Objects& o, double tolerance, const PfmgSettings& settings)
{
  HYPRE_StructPCGCreate(MPI_COMM_WORLD, &o.Pcg);
  HYPRE_StructPCGSetMaxIter(o.Pcg, 1000);
  HYPRE_StructPCGSetTol(o.Pcg, tolerance);
  // ||r||_2 / ||b||_2, the norm of the project's solvers (hypre's default is the
  // preconditioned norm).
  HYPRE_StructPCGSetTwoNorm(o.Pcg, 1);
  HYPRE_StructPCGSetRelChange(o.Pcg, 0);
  HYPRE_StructPCGSetLogging(o.Pcg, 1);
  HYPRE_StructPCGSetPrintLevel(o.Pcg, 0);
  // One V-cycle from a zero guess per preconditioning.
  HYPRE_StructPFMGCreate(MPI_COMM_WORLD, &o.Pfmg);
  HYPRE_StructPFMGSetMaxIter(o.Pfmg, 1);
  HYPRE_StructPFMGSetTol(o.Pfmg, 0.0);
  HYPRE_StructPFMGSetZeroGuess(o.Pfmg);
  HYPRE_StructPFMGSetRAPType(o.Pfmg, settings.RapType);
  HYPRE_StructPFMGSetRelaxType(o.Pfmg, settings.RelaxType);
  HYPRE_StructPFMGSetNumPreRelax(o.Pfmg, settings.PreRelax);
  HYPRE_StructPFMGSetNumPostRelax(o.Pfmg, settings.PostRelax);
  HYPRE_StructPFMGSetSkipRelax(o.Pfmg, settings.SkipRelax);
  HYPRE_StructPFMGSetLogging(o.Pfmg, 0);
  HYPRE_StructPFMGSetPrintLevel(o.Pfmg, 0);
  HYPRE_StructPCGSetPrecond(o.Pcg, HYPRE_StructPFMGSolve, HYPRE_StructPFMGSetup, o.Pfmg);
}
}

std::string PfmgSettings::Describe() const
{
  static const char* relax[] = { "Jacobi", "weighted Jacobi", "symmetric R/B Gauss-Seidel",
    "R/B Gauss-Seidel" };
  std::ostringstream os;
  os << (this->RapType == 0 ? "Galerkin" : "non-Galerkin") << " coarse grids, "
     << (this->RelaxType >= 0 && this->RelaxType < 4 ? relax[this->RelaxType] : "?") << " ("
     << this->PreRelax << "," << this->PostRelax << ")"
     << (this->SkipRelax ? ", skip relax" : "");
  return os.str();
}

void Initialize(int* argc, char*** argv)
{
  MPI_Init(argc, argv);
  HYPRE_Init();
}

void Finalize()
{
  HYPRE_Finalize();
  MPI_Finalize();
}

HypreRun SolveWithHypre(const System& s, double tolerance, const PfmgSettings& settings)
{
  HypreRun run;
  Objects o;
  int lower[3], upper[3];
  auto t0 = std::chrono::steady_clock::now();
  Build(s, o, lower, upper);
  Configure(o, tolerance, settings);
  if (HYPRE_StructPCGSetup(o.Pcg, o.A, o.B, o.X))
  {
    run.Error = "HYPRE_StructPCGSetup failed";
    HYPRE_ClearAllErrors();
    return run;
  }
  run.SetupSeconds = Since(t0);
  t0 = std::chrono::steady_clock::now();
  // A code here means "not converged within MaxIter" as well as a failure: the caller judges
  // the answer by its true residual.
  HYPRE_StructPCGSolve(o.Pcg, o.A, o.B, o.X);
  run.SolveSeconds = Since(t0);
  HYPRE_ClearAllErrors();
  HYPRE_Int iterations = 0;
  HYPRE_StructPCGGetNumIterations(o.Pcg, &iterations);
  run.Iterations = iterations;
  HYPRE_StructPCGGetFinalRelativeResidualNorm(o.Pcg, &run.ReportedResidual);
  run.X.assign(s.Size(), 0.0);
  HYPRE_StructVectorGetBoxValues(o.X, lower, upper, run.X.data());
  return run;
}

} // namespace anchor
