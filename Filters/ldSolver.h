// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::Solver
 * @brief   Explicit (FTCS) time stepping of an ld::Problem; backends derive from it.
 *
 * One step, for every point i:
 *
 *   phi'_i = (phi_i + dt * sum_faces D_f (phi_nb - phi_i) / h^2) / (1 + dt Ka_i) + dt q_i / (1 + dt Ka_i)
 *
 * Diffusion is explicit; absorption is linearly implicit, so a stiff absorber (Ka dt >> 1,
 * e.g. albedo 0 where D is small) neither limits the step nor drives the fluence negative,
 * and the steady state is still that of -div(D grad phi) + Ka phi = q. The discrete energy
 * balance per step is sum(phi') - sum(phi) = dt (sum q - sum Ka phi') - outflow.
 *
 * The equation is linear in the sources and the initial fluence, so the backends solve with
 * both scaled to a unit maximum, and continuous sources further in units of the time step
 * (a power of two near dt), so that each step adds O(1); the backends hold D and Ka divided
 * by powers of two near their maxima and form every coefficient in double as a product of
 * O(1) factors (dt D / h^2, dt Ka). The results are scaled back in double precision; a
 * fluence or irradiance that does not fit float is refused with the reason, never returned
 * as inf or flushed to zero.
 *
 * Light moves at most one point per step, so the backends only update the box that the
 * sources and the initial fluence can have reached (the active box); everything outside it is
 * exactly zero, which is also what a dense update would produce there.
 */
#ifndef ldSolver_h
#define ldSolver_h

#include "LightDiffusionFiltersModule.h"
#include "ldPartition.h"
#include "ldProblem.h"

#include <cstdint>
#include <functional>
#include <string>

namespace ld
{

struct RunOptions
{
  /// Iterations to run in this call (the solver continues from its current state).
  int Iterations = 0;
  /// Stop once the relative change ||phi' - phi|| / ||phi'|| of one step falls below this (0: never).
  double Tolerance = 0.0;
  /// How often (in iterations) the change is measured and progress reported.
  int CheckInterval = 20;
  /// Called with the number of iterations done in this call; returning true aborts.
  std::function<bool(int)> Progress;
  /// If set, called after each check with (iterations done since SetProblem, relative change
  /// of the last step, iterations since the previous check); the change is then measured even
  /// without a tolerance.
  std::function<void(int, double, int)> Record;
};

/// What preconditions the steady state's conjugate gradients (see ld::ConjugateGradient).
enum class Preconditioner : int
{
  /// z = r / diag(A): cheap per iteration, the iteration count grows with the grid's length.
  Jacobi = 0,
  /// z = one multigrid V-cycle (ld::Multigrid): the iteration count stays nearly flat with the
  /// grid; serial only.
  Multigrid = 1
};

struct SteadyOptions
{
  Preconditioner Preconditioning = Preconditioner::Multigrid;
  /// Conjugate-gradient iterations at most.
  int MaxIterations = 1000;
  /// Stop when the true relative residual ||q - A phi|| / ||q|| of the solution is below this
  /// (the CG recurrence's residual decides when to measure it; see ld::ConjugateGradient::Run).
  double Tolerance = 1e-6;
  /// How often (in iterations) the residual is read and progress reported.
  int CheckInterval = 10;
  /// Called with the iterations done; returning true aborts.
  std::function<bool(int)> Progress;
};

struct SteadyResult
{
  int Iterations = 0;
  /// The true relative residual ||q - A phi|| / ||q|| of the solution returned (clamped to
  /// phi >= 0), computed from phi in the backend's arithmetic; not the CG recurrence's.
  double RelativeResidual = -1.0;
  bool Converged = false;
  bool Aborted = false;
  /// Set when the tolerance is out of the arithmetic's reach (the true residual stopped
  /// decreasing over restarts): what happened and what to change (double precision or a looser
  /// tolerance). Empty otherwise.
  std::string Warning;
};

/// Energy of the current state and the rates of the last step, in the caller's units
/// (multiply by the voxel volume for energies): sum phi, sum Ka phi (absorption per unit tau,
/// with phi at the new level, as the implicit absorption uses it), and the outflow per unit tau
/// through vacuum faces, sum D phi / h^2 over boundary faces with phi before the step.
struct EnergySums
{
  double Total = 0.0;
  double AbsorptionRate = 0.0;
  double OutflowRate = 0.0;
};

struct RunResult
{
  int Iterations = 0;
  /// Relative change of the last measured step, or -1 when none was measured.
  double RelativeChange = -1.0;
  bool Converged = false;
  bool Aborted = false;
  /// Point updates actually computed (the active boxes), for cost accounting.
  std::int64_t PointUpdates = 0;
};

class ConjugateGradientBackend;
class Distribution;
class Solver;

/// Reports `done` iterations to `progress` (if set) and returns whether to stop. Distributed,
/// every rank gets the same answer, true when any rank's callback asked to stop: the ranks
/// must stop at the same iteration, or their exchanges would wait forever.
LIGHTDIFFUSIONFILTERS_EXPORT bool ReportProgress(
  const std::function<bool(int)>& progress, int done, Distribution* dist);

/**
 * What a solver needs from outside when the grid is split over ranks (see ld::Partition):
 * global sums and the refresh of its ghost points. The solver then works on its local box,
 * measures only the points it owns, and exchanges every GetGhostLayers() steps.
 */
class LIGHTDIFFUSIONFILTERS_EXPORT Distribution
{
public:
  virtual ~Distribution();
  virtual const Partition& GetPartition() const = 0;
  /// Sums `count` values over all ranks, in place; every rank must call it.
  virtual void SumAll(double* values, int count) = 0;
  /// Refreshes the ghost points of the solver's current state from their owners: those within
  /// GhostLayers of the owned box, or all of them. `active` (global indices) bounds the points
  /// that may be non-zero: nothing outside it is sent.
  virtual bool Exchange(Solver& solver, const Box& active, bool all) = 0;
};

class LIGHTDIFFUSIONFILTERS_EXPORT Solver
{
public:
  virtual ~Solver();

  /// "C++ reference" or "OpenCL".
  virtual const char* GetBackendName() const = 0;
  virtual std::string GetDeviceName() const = 0;
  /// Bytes of memory held for the state and the medium (device memory for OpenCL).
  virtual std::int64_t GetStateBytes() const = 0;

  /**
   * Makes the next SetProblem calls solve one rank's part of a distributed problem: the
   * problem given is then the local box of the partition, `sources` (global indices, empty
   * if none) bounds the sources and the non-zero initial fluence of all ranks, and
   * `globalMaximum` is the largest source rate or initial fluence over all ranks (the
   * scaling, which must be the same everywhere for the results to be). Null: serial.
   * Steady-state solves are refused while distributed.
   */
  void SetDistribution(Distribution* distribution, const Box& sources, double globalMaximum);

  /// The state (scaled as the backend holds it) over a box [lo, hi) of the grid, x fastest.
  virtual bool ReadStateBox(const int lo[3], const int hi[3], double* out) = 0;
  virtual bool WriteStateBox(const int lo[3], const int hi[3], const double* in) = 0;

  /**
   * Takes a validated problem and a time step, and resets the state to tau = 0.
   * Returns false (see GetError()) when the backend cannot hold or compile it. The step also
   * sets the unit of the state and of the steady operator (GetTimeUnit): for SolveSteady pass
   * the stability limit (vtkLightDiffusion does), so that the steady state does not depend on
   * a time step it never takes.
   */
  bool SetProblem(Problem problem, double timeStep);

  /// Advances the state. Returns false on a backend failure (see GetError()).
  bool Advance(const RunOptions& options, RunResult& result);

  /**
   * Solves for the steady state of the same discrete equation, A phi = q with
   * (A phi)_i = sum_faces D_f (phi_i - phi_nb)/h^2 + Ka_i phi_i, by conjugate gradients with a
   * Jacobi or a multigrid preconditioner (options.Preconditioning; A is symmetric positive
   * definite when light can leave through a vacuum face or be absorbed). Needs continuous
   * sources; replaces the current state. Points that nothing reaches (D = 0 with no absorption,
   * or infinite Ka) stay 0. Multigrid is refused while distributed.
   */
  bool SolveSteady(const SteadyOptions& options, SteadyResult& result);

  /// Energy sums of the current state (see EnergySums).
  bool GetEnergy(EnergySums& sums);

  /// Whether SetDistribution made this solver one rank's part of a distributed problem.
  bool IsDistributed() const { return this->Dist != nullptr; }

  /// Iterations done since SetProblem.
  int GetIterationsDone() const { return this->IterationsDone; }

  /// Fluence at every point, in the caller's units (scaled back in double precision).
  bool GetFluence(float* out);
  /// The same in double precision (what a double-precision backend holds, unrounded).
  bool GetFluence(double* out);
  /// Irradiance E = -D grad(phi) at every point, 3 components, averaged from the two faces.
  bool GetIrradiance(float* out);

  const std::string& GetError() const { return this->Error; }

protected:
  Solver() = default;

  /// Backend set-up with sources and initial fluence already scaled (all in [0, 1]).
  virtual bool Initialize() = 0;
  /// Runs n steps. Each step k (from IterationsDone + 1 on) updates ActiveBox(k).
  virtual bool Iterate(int n) = 0;
  /// Sums over the last step: sum (phi' - phi)^2 and sum phi'^2.
  virtual bool MeasureLastStep(double& change2, double& norm2) = 0;
  /// Energy sums of the scaled state over the active box of the last step.
  virtual bool MeasureEnergy(EnergySums& sums) = 0;
  /// The backend's conjugate-gradient primitives for the current problem (SolveSteady runs
  /// ld::ConjugateGradient over them), or null with Error set where the backend cannot solve
  /// for a steady state.
  virtual ConjugateGradientBackend* GetSteadyBackend() = 0;
  /// Writes scale * phi at every point.
  virtual bool ReadFluence(float* out, double scale) = 0;
  virtual bool ReadFluence(double* out, double scale) = 0;
  /// Writes scale * E at every point (3 components).
  virtual bool ReadIrradiance(float* out, double scale) = 0;
  /// Whether the state flushes values far below its largest to zero by design (half storage,
  /// documented): an all-zero field is then refused as below its resolution, not as an
  /// underflow of float's range.
  virtual bool FlushesSmallValues() const { return false; }

  /// Box [lo, hi) of points that may be non-zero after step number `step` (1-based).
  void ActiveBox(int step, int lo[3], int hi[3]) const;
  std::int64_t ActiveBoxSize(int step) const;
  /// The active box after `step` restricted to the points this rank owns (all when serial):
  /// what measurements sum over, so that every point counts once over the ranks.
  void MeasuredBox(int step, int lo[3], int hi[3]) const;
  /// The points this rank owns, in local indices (all when serial).
  void OwnedBox(int lo[3], int hi[3]) const;
  /// Null when serial.
  Distribution* GetDistribution() const { return this->Dist; }
  /// Refreshes the ghost points of the state that ReadStateBox and WriteStateBox address: the
  /// GhostLayers next to the owned box, or all; within the active box, or everywhere.
  bool ExchangeGhosts(bool all, bool everywhere = false);

public:
  /// The problem being solved, with sources and initial fluence scaled to a unit maximum.
  const Problem& GetProblem() const { return this->Scaled; }
  /// The time step of the current problem.
  double GetTimeStep() const { return this->TimeStep; }
  /// The power of two nearest the time step (1 if none): the unit in which the backends scale
  /// the steady operator, so that its coefficients dt D / h^2 and dt Ka are O(1).
  double GetTimeUnit() const { return this->TimeUnit; }
  /// The backend's state times this is the fluence: the largest source rate (or initial
  /// fluence), times, for continuous sources without an initial fluence, the time unit and
  /// the power of two nearest the largest increment dt q / (1 + dt Ka) relative to dt q_max
  /// (serial runs).
  double GetStateScale() const { return this->Scale; }

protected:
  /// dt q_i / (1 + dt Ka_i) per source voxel, aligned with GetProblem().Sources.
  const std::vector<double>& GetSourceIncrements() const { return this->SourceIncrements; }

  std::string Error;
  int IterationsDone = 0;
  /// Whether MeasureLastStep follows the next Iterate call, so that the state before its last
  /// step must exist: a backend that fuses steps (two per pass) leaves that step unfused.
  bool PreviousStateNeeded = true;

private:

  Problem Scaled;
  Distribution* Dist = nullptr;
  Box GlobalSources;
  double GlobalMaximum = 0.0;
  bool HasSources = false;
  /// Some source can inject light (finite Ka there) or an initial fluence is given; and light
  /// has been injected (an impulse or initial fluence from the start, continuous sources after
  /// a step or a steady solve): the exact fluence is then positive somewhere.
  bool CanLight = false;
  bool Lit = false;
  double TimeStep = 0.0;
  double TimeUnit = 1.0;
  double Scale = 1.0;
  /// Bounding box (inclusive) of the sources and the non-zero initial fluence; empty: hi < 0.
  int SourceBox[6] = { 0, 0, 0, 0, 0, 0 };
  std::vector<double> SourceIncrements;
};

} // namespace ld

#endif
