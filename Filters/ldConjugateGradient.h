// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::ConjugateGradient
 * @brief   The steady-state solver of every backend: preconditioned conjugate gradients
 *          on A phi = q (see Solver::SolveSteady), over a backend's primitives.
 *
 * The algorithm, its stopping rules, progress and abort, and what distributed runs add (sums
 * over the ranks, the direction's ghost points, one abort decision for all ranks) live here
 * once; a backend (ConjugateGradientBackend) holds the vectors and computes with its own
 * arithmetic: where its scalars live, in which precision and in which order it sums stay its
 * own, and so do its results, bit for bit.
 */
#ifndef ldConjugateGradient_h
#define ldConjugateGradient_h

#include "LightDiffusionFiltersModule.h"
#include "ldSolver.h"

#include <functional>

namespace ld
{

/**
 * The vectors and scalars of one backend's conjugate gradients: the solution x (the backend's
 * state), the residual r, the direction p, q = A p, the preconditioner M with z = M^-1 r
 * (Jacobi: M = diag(A), fused into the products and the direction's update; multigrid: z is
 * a vector of its own, formed by Precondition), and numbered scalar slots that dot products
 * fill and the updates read (a device backend keeps them on the device: no read-back per
 * iteration).
 */
class LIGHTDIFFUSIONFILTERS_EXPORT ConjugateGradientBackend
{
public:
  /// The scalar slots: p.q; r.z after even and after odd iterations (beta needs the last two,
  /// the initial r.z counts as iteration 0); r.r.
  enum Slot : int
  {
    PQ = 1,
    RZEven = 2,
    RZOdd = 3,
    RR = 4
  };
  /// What Dot sums: p.q (one value), or r.z and r.r (two).
  enum class Product
  {
    PQ,
    Residual
  };
  /// When the algorithm reads r.r: every iteration (reads cost nothing), or only at its checks,
  /// every CheckInterval iterations and at the last (each read waits for the device).
  enum class ResidualReads
  {
    EveryIteration,
    AtChecks
  };

  virtual ~ConjugateGradientBackend();

  virtual ResidualReads GetResidualReads() const = 0;
  /// The preconditioner of the next Prepare; false with the solver's error set where the
  /// backend has none of this kind.
  virtual bool SetPreconditioner(Preconditioner kind) = 0;
  /// Allocates the vectors; x = 0, r = b (the source rates) and the preconditioner (a multigrid
  /// hierarchy is kept while the operator is unchanged).
  virtual bool Prepare() = 0;
  /// q = A p.
  virtual bool Apply() = 0;
  /// The product over all points into slot0 (r.z) and slot1 (r.r; unused for p.q). The default
  /// stores what DotOwned returns.
  virtual bool Dot(Product what, int slot0, int slot1);
  /// The same sums over the points this rank owns (all when serial), returned instead of
  /// stored: distributed, the caller adds them over the ranks and stores them with WriteSlot.
  virtual bool DotOwned(Product what, double sums[2]) = 0;
  /// z = M^-1 r where the preconditioner is not fused into Dot (Jacobi is: the default does
  /// nothing). Called whenever r has changed, before its product.
  virtual bool Precondition() { return true; }
  /// x += alpha p and r -= alpha q, with alpha = s[rz] / s[PQ] (0 unless s[PQ] > 0).
  virtual bool UpdateSolution(int rz) = 0;
  /// p = z + beta p, with beta = s[rzNew] / s[rzOld] (0 unless s[rzOld] > 0); first: p = z.
  virtual bool UpdateDirection(int rzOld, int rzNew, bool first) = 0;
  virtual bool ReadSlot(int slot, double& value) = 0;
  virtual bool WriteSlot(int slot, double value) = 0;
  /// While on, the solver's ReadStateBox and WriteStateBox address p instead of the state, so
  /// that the solver's ghost exchange refreshes p.
  virtual void AddressDirection(bool on) = 0;
  /// x = max(x, 0): the exact solution is non-negative (A is an M-matrix), CG leaves rounding
  /// noise. Before the true residual is measured, so that it is the output's.
  virtual bool ClampSolution() = 0;
  /// The true residual r = b - A x in place of the recurrence's (distributed, the caller has
  /// refreshed x's ghost points first); the algorithm then measures r.r with Dot.
  virtual bool Residual() = 0;
  /// x = max(x, 0) again (a no-op after ClampSolution); the other vectors are not needed any more.
  virtual bool Finish() = 0;
};

class LIGHTDIFFUSIONFILTERS_EXPORT ConjugateGradient
{
public:
  /// Distributed (dist not null): `refreshDirection` refreshes p's ghost points from their
  /// owners (through AddressDirection and the solver's exchange), `refreshSolution` x's.
  ConjugateGradient(ConjugateGradientBackend& backend, Distribution* dist,
    std::function<bool()> refreshDirection, std::function<bool()> refreshSolution);

  /// Restarts from the current x at most this many times when the recurrence's residual says
  /// converged but the true one does not (rounding has separated them).
  static constexpr int MaxRestarts = 3;

  /// Solves from x = 0 into the backend's state. False on a backend failure (the backend's
  /// solver has the error); not converging within MaxIterations is not a failure.
  ///
  /// The stopping rule is the recurrence's residual, but what decides and what is reported is
  /// the true one, ||b - A x|| / ||b|| of the (clamped) solution, measured once whenever the
  /// recurrence says converged and at the end. Above the tolerance, CG restarts from x (r = b -
  /// A x, p = z), at most MaxRestarts times; when a restart does not halve it, the arithmetic's
  /// rounding floor is reached: Converged stays false and result.Warning says so.
  bool Run(const SteadyOptions& options, SteadyResult& result);

private:
  using Backend = ConjugateGradientBackend;
  /// Backend::Dot, added over the ranks when distributed.
  bool Dot(Backend::Product what, int slot0, int slot1);
  /// One iteration (k from 1): the direction's product, the updates, the new direction.
  bool Iterate(int k);
  /// x = max(x, 0), then r = b - A x and its r.z (into the slot of iteration k's parity) and r.r;
  /// `relative` = ||r|| / bnorm.
  bool TrueResidual(int k, double bnorm, double& relative);

  Backend& B;
  Distribution* Dist;
  std::function<bool()> RefreshDirection;
  std::function<bool()> RefreshSolution;
};

} // namespace ld

#endif
