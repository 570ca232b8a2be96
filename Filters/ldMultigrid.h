// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::Multigrid
 * @brief   A multigrid cycle for the steady operator A (see ld::Solver::SolveSteady): the
 *          preconditioner z = M^-1 r that ld::ConjugateGradient uses in place of Jacobi's.
 *
 * The operator is a 7-point stencil on every level, (A x)_i = diag_i x_i - sum_faces W_f x_nb,
 * so that D jumps and D = 0 walls reach the coarse grids through the face coefficients:
 *
 * - Coarsening merges 2 points along each coarsened axis into one (2x2x2 blocks, or 2x2x1,
 *   ... under semicoarsening). The coarse face between two blocks carries the sum of the fine
 *   faces between them: the Galerkin product P^T A P of piecewise-constant interpolation P,
 *   exactly, for the absorption and the faces of uncoarsened axes; along a coarsened axis it is
 *   halved, which is what rediscretising div(D grad) on the doubled spacing gives for a smooth
 *   D (piecewise-constant interpolation alone makes the coarse operator twice too stiff there
 *   and the V-cycle then corrects too little). A face across which no light passes (D = 0 on
 *   either side) stays 0 on every level.
 * - Semicoarsening: an axis is coarsened only while its coupling 1/h^2 is within a factor of 2
 *   of the strongest axis's, so the CT's 0.63 x 0.63 x 5 mm voxels coarsen in x and y first
 *   (point smoothing then smooths what the coarse grids cannot represent).
 * - Smoothing is a Chebyshev polynomial of the diagonally scaled operator: Sweeps steps
 *   x += omega_k diag^-1 (b - A x), omega_k the inverse roots of the Chebyshev polynomial on
 *   [SpectrumTop / SpectrumRange, SpectrumTop] (diag^-1 A has its spectrum in (0, 2]: A is
 *   diagonally dominant), the same steps before and after the coarse correction. Every point
 *   of a step updates independently (one contiguous pass, which vectorises, where red-black
 *   Gauss-Seidel needs two strided ones), and the factors commute: the cycle is a symmetric
 *   positive definite operator, as CG requires.
 * - The coarsest grid (at most CoarsestPoints points) is solved exactly by dense Cholesky.
 * - The cycle: a W-cycle (the default; SetCycleIndex(2)): each coarse level but the coarsest
 *   is visited twice per visit of the level above, the second visit continuing from the
 *   first's correction, so the cycle stays symmetric positive definite. It makes up for what
 *   piecewise-constant interpolation loses on the coarse levels, where the V-cycle's
 *   (SetCycleIndex(1)) iterations grow with the grid on the anisotropic CT: there it halves
 *   them (ldAnchorBenchmark --host-cycles). The OpenCL cycle is the same.
 *
 * Points that no source reaches (walls of D = 0, regions enclosed by them, infinite Ka) have
 * diag = 0 on the finest level: the cycle gives them z = 0 and never interpolates into them,
 * so the solution stays exactly 0 there, as it does with Jacobi.
 *
 * The hierarchy is kept while the finest operator is unchanged: moving a seed within the same
 * reachable region re-solves without rebuilding it.
 */
#ifndef ldMultigrid_h
#define ldMultigrid_h

#include "LightDiffusionFiltersModule.h"
#include "ldProblem.h"

#include <cstdint>
#include <vector>

namespace ld
{

/// One grid of the hierarchy: a 7-point stencil and the work vectors of the cycle.
struct LIGHTDIFFUSIONFILTERS_EXPORT MultigridLevel
{
  int Dims[3] = { 1, 1, 1 };
  /// The spacing this level represents (the fine spacing times the coarsening so far).
  double Spacing[3] = { 1.0, 1.0, 1.0 };
  /// W[a][i]: the coefficient of the face between i and its +a neighbour (0 on the last plane).
  std::vector<double> W[3];
  /// The vacuum faces' terms of each point along each axis (kept only until coarsened).
  std::vector<double> Open[3];
  /// The absorption term of each point (kept only until coarsened).
  std::vector<double> Ka;
  /// diag(A); 0 where the point is held at 0.
  std::vector<double> Diag;
  /// Work vectors: right-hand side and correction (coarse levels), residual and the smoother's
  /// second iterate (all but the coarsest).
  std::vector<double> B, X, R, T;
  /// The coarsening from this level to the next: 2 along a coarsened axis, else 1.
  int Ratio[3] = { 1, 1, 1 };

  std::int64_t Size() const
  {
    return static_cast<std::int64_t>(this->Dims[0]) * this->Dims[1] * this->Dims[2];
  }
  /// diag = sum of the faces' coefficients + the vacuum terms + the absorption.
  void FormDiagonal();
  /// y = A x.
  void Apply(const double* x, double* y) const;
  /// r = b - A x.
  void Residual(const double* b, const double* x, double* r) const;
  /// One smoothing step y = x + omega diag^-1 (b - A x) (x = nullptr: from x = 0); y != x.
  void Smooth(const double* b, const double* x, double* y, double omega) const;
};

class LIGHTDIFFUSIONFILTERS_EXPORT Multigrid
{
public:
  /// The largest grid solved directly (small: the device solves it in one work-item).
  static constexpr std::int64_t CoarsestPoints = 64;

  /**
   * The steady operator of p on its own grid, in p's units (a backend whose operator is a
   * multiple of it preconditions alike: CG does not depend on the preconditioner's scale), with
   * every point that no source of p reaches held at 0. The same rules as the backends'
   * operators: harmonic face D, D h^-2 for a vacuum face, rows with no coupling and no
   * absorption, or infinite Ka, decoupled.
   */
  static MultigridLevel FineLevel(const Problem& p);

  /// Takes the finest level; rebuilds the coarse levels unless `fine` equals the current finest
  /// (then the hierarchy is kept). Returns whether it rebuilt.
  bool Prepare(MultigridLevel fine);
  /// The hierarchy of p's operator. Without building the finest level when p's medium is the one
  /// of the last call and its sources reach the same regions (a seed moved within the region
  /// it lit): the finest level depends on the sources only through which regions they reach.
  /// Returns whether it rebuilt.
  bool Prepare(const Problem& p);
  /// z = one cycle applied to r, from z = 0 (vectors of the finest level's size).
  void Precondition(const double* r, double* z);
  /// x = what one visit of level l - 1 takes from level l (0 < l) for the coarse right-hand side
  /// b: a cycle from x = 0, and under the W-cycle a second one continuing from it. The device
  /// cycle hands its small levels to this (OpenCLMultigrid::SetHostPoints). b and x have level
  /// l's size (the level's own B and X will do).
  void Visit(int l, const double* b, double* x);

  int GetNumberOfLevels() const { return static_cast<int>(this->Levels.size()); }
  const MultigridLevel& GetLevel(int l) const { return this->Levels[l]; }
  /// The upper end of the smoother's interval: diag^-1 A's spectrum lies in (0, 2].
  static constexpr double SpectrumTop = 2.0;
  /// The interval's width: the smoother damps the eigenvalues in [SpectrumTop / SpectrumRange,
  /// SpectrumTop], the coarse grids the rest.
  static constexpr double SpectrumRange = 4.0;

  Multigrid() { this->SetSweeps(2); }
  /// Smoothing steps (the Chebyshev polynomial's degree) before and after the coarse correction.
  void SetSweeps(int s);
  int GetSweeps() const { return this->Sweeps; }
  /// Visits of each coarse level (but the coarsest, solved exactly) per visit of the level
  /// above: 1 a V-cycle, 2 a W-cycle (the default).
  void SetCycleIndex(int c) { this->CycleIndex = c < 2 ? 1 : 2; }
  int GetCycleIndex() const { return this->CycleIndex; }
  /// The W-cycle visits a coarse level twice only while it has more than this many points, and
  /// goes on as a V-cycle below: a visit costs the device four or five kernel launches whatever
  /// the level's size, and the W-cycle's visits double per level. Off by default (0: a W-cycle
  /// on every level): a second visit repeats the whole cycle below it, x + B (b - A x), which
  /// is positive definite only while that V-cycle converges as a stationary iteration, and
  /// over a V-cycle of several levels it need not: hard:128 at 65536 takes more iterations than
  /// the V-cycle (ldAnchorBenchmark --host-cycles --twice-points 65536), and on the multigrid
  /// test's first slab at 72 x 64 x 60, 16384 takes hundreds.
  void SetTwicePoints(std::int64_t n) { this->TwicePoints = n < 0 ? 0 : n; }
  std::int64_t GetTwicePoints() const { return this->TwicePoints; }
  /// Whether a visit of level l visits level l + 1 twice (never the coarsest, solved exactly).
  bool VisitsTwice(int l) const
  {
    return this->CycleIndex > 1 && l + 2 < static_cast<int>(this->Levels.size()) &&
      this->Levels[l + 1].Size() > this->TwicePoints;
  }
  /// omega_k of the smoothing steps, in their order.
  const std::vector<double>& GetWeights() const { return this->Weights; }
  /// x = the coarsest level's exact solution for b (0 where it is held at 0).
  void SolveCoarsest(const double* b, double* x) const;
  /// The coarsest level's Cholesky factor (row-major, lower triangle; identity rows where the
  /// point is held at 0).
  const std::vector<double>& GetCoarsestFactor() const { return this->Factor; }

private:
  /// The next coarser level of `fine` (whose Ratio it sets).
  static void Coarsen(MultigridLevel& fine, MultigridLevel& coarse);
  /// A digest of the finest level's vacuum and absorption terms, which the coarse levels are
  /// built from but which are not kept (W and diag, which are, define its operator).
  static std::uint64_t Digest(const MultigridLevel& fine);
  /// Factorises the coarsest level's matrix (dense Cholesky; identity rows where diag = 0).
  void FactorCoarsest();
  /// One cycle on level l for b, from x = 0 when fromZero, else continuing from x.
  void Cycle(int l, const double* b, double* x, bool fromZero);
  /// The smoothing steps on x (from x = 0 when fromZero), through L.T; the last writes x.
  void Smooth(MultigridLevel& L, const double* b, double* x, bool fromZero) const;

  /// Whether p's medium is the one the hierarchy was built for and its sources reach the same
  /// regions.
  bool SameOperator(const Problem& p) const;
  /// Keeps what SameOperator compares: p's medium and the regions of the finest level.
  void RememberMedium(const Problem& p);

  std::vector<MultigridLevel> Levels;
  /// The medium the hierarchy was built for (Sources and InitialFluence left empty).
  Problem Medium;
  bool HasMedium = false;
  /// Region[q]: the index of the region that light reaches q in (the first source's 0, ...),
  /// -1 where q is held at 0.
  std::vector<int> Region;
  int Regions = 0;
  /// The coarsest level's Cholesky factor, row-major lower triangle.
  std::vector<double> Factor;
  std::uint64_t FineDigest = 0;
  int Sweeps = 2;
  int CycleIndex = 2;
  std::int64_t TwicePoints = 0;
  std::vector<double> Weights;
};

} // namespace ld

#endif
