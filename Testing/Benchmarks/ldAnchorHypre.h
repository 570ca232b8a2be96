// SPDX-License-Identifier: BSD-3-Clause
// hypre's structured multigrid as an anchor: PCG preconditioned by one PFMG V-cycle, on one
// MPI rank, on an anchor::System (one box, a 7-point stencil set with box values).
#ifndef ldAnchorHypre_h
#define ldAnchorHypre_h

#include "ldAnchorSystem.h"

#include <string>
#include <vector>

namespace anchor
{

/// PFMG's settings (HYPRE_StructPFMGSet*; see ldAnchorBenchmark's comment for the choice).
struct PfmgSettings
{
  /// 0: Galerkin coarse operators (R A P), 1: non-Galerkin 7-point averages.
  int RapType = 0;
  /// 0 Jacobi, 1 weighted Jacobi, 2 symmetric red/black Gauss-Seidel.
  int RelaxType = 2;
  int PreRelax = 1;
  int PostRelax = 1;
  /// Skip relaxation on some levels (hypre: for isotropic problems).
  int SkipRelax = 1;
  std::string Describe() const;
};

struct HypreRun
{
  double SetupSeconds = 0.0; ///< grid, stencil, matrix and vectors set and assembled; PCG setup
  double SolveSeconds = 0.0; ///< HYPRE_StructPCGSolve
  int Iterations = 0;
  /// hypre's own: ||r|| / ||b|| of its recurrence (two-norm criterion).
  double ReportedResidual = 0.0;
  std::vector<double> X;
  std::string Error;
};

/// Initializes MPI (a singleton rank) and hypre once for the process; Finalize at the end.
void Initialize(int* argc, char*** argv);
void Finalize();

/// Solves s to ||r||_2 / ||b||_2 < tolerance from x = 0.
HypreRun SolveWithHypre(const System& s, double tolerance, const PfmgSettings& settings);

} // namespace anchor

#endif
