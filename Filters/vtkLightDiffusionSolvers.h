// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkLightDiffusionSolvers
 * @brief   The solvers a vtkLightDiffusion keeps across executions, and the state it may
 *          continue from.
 *
 * An OpenCL solver keeps its context, compiled programs and buffers while the grid does not
 * change, so the filter holds one for its lifetime. The C++ reference solver serves when no
 * OpenCL platform is installed, when OpenCL cannot hold the problem (device memory), or when
 * another rank of a distributed run uses it: the backends differ in when they test convergence,
 * so all ranks must run the same one.
 *
 * The state of a time-stepping run stays in its solver: the key of what it was computed from
 * (the filter's and the inputs' MTimes, the grid) lets a later request for a later time
 * continue from it instead of starting again from tau = 0.
 *
 * Errors and warnings are reported on the filter; distributed, each decision is agreed over the
 * ranks (vtkLightDiffusionHalo::Agree), so that no rank is left waiting in a collective.
 */
#ifndef vtkLightDiffusionSolvers_h
#define vtkLightDiffusionSolvers_h

#include "ldHistory.h"
#include "ldPartition.h"

#include "vtkType.h"

#include <memory>
#include <string>
#include <vector>

namespace ld
{
class OpenCLSolver;
class Problem;
class ReferenceSolver;
struct RunResult;
class Settings;
class Solver;
}
class vtkAlgorithm;
class vtkDataArray;
class vtkImageData;
class vtkLightDiffusionHalo;
class vtkObject;

class vtkLightDiffusionSolvers
{
public:
  vtkLightDiffusionSolvers();
  ~vtkLightDiffusionSolvers();

  /**
   * Picks the backend of `settings`: OpenCL when a platform is installed, configured for the
   * device and precision asked for, else the C++ reference (with a warning). Returns false
   * after reporting on `filter`.
   */
  bool Choose(vtkObject* filter, const ld::Settings& settings, vtkLightDiffusionHalo* halo);

  /**
   * Gives the chosen solver `problem` (moved from) and the time step, distributed as
   * ld::Solver::SetDistribution says (`sources`, `maximum`). OpenCL falls back to the C++
   * backend when it cannot hold the problem, and distributed, every rank falls back when one
   * did. Returns false after reporting, on every rank when distributed.
   */
  bool SetUp(vtkObject* filter, ld::Problem& problem, double dt, vtkLightDiffusionHalo* halo,
    const ld::Box& sources, double maximum);

  /// The solver Choose and SetUp picked.
  ld::Solver* GetSolver() const { return this->Current; }

  /**
   * The solver of region relays (ld::Region::Relay): of the backend the run's solver is, the
   * OpenCL one on its device and precision (half storage computes in single: the steady
   * solver refuses half), else the C++ reference; an instance of its own, so that the run's
   * state stays to be continued, kept across executions, so that relays on an unchanged
   * medium keep its multigrid hierarchy. Falls back to the C++ reference when the OpenCL one
   * cannot be configured. Null before SetUp.
   */
  ld::Solver* GetRelaySolver(const ld::Settings& settings);
  /// The relative residual relays solve to: the run's own when it solved the steady state,
  /// else 1e-6.
  static double RelayTolerance(const ld::Settings& settings);
  /// The OpenCL solver's step kernel and how it was chosen ("fused:3:32 (measured)"); empty
  /// when the solver is not the OpenCL one.
  std::string DescribeStepKernel() const;

  /**
   * Solves `solver`'s problem for the steady state, within the settings' bound on the
   * iterations for a grid of `dims` points (the whole grid) and their tolerance; the state is
   * then not continued in time. Progress and abort go through `filter`. Returns false after
   * reporting on `filter`.
   */
  bool RunSteadyState(vtkAlgorithm* filter, ld::Solver* solver, const ld::Settings& settings,
    const int dims[3], ld::RunResult& result);

  /**
   * Advances `solver` by time steps up to iteration `target`, without an early stop when
   * `timed` (every frame must be the iteration it names), recording the history when the
   * settings ask for it. `result.Iterations` is then the iterations done since tau = 0 and
   * `ran` those of this call. Returns false after reporting on `filter`.
   */
  bool RunTimeStepping(vtkAlgorithm* filter, ld::Solver* solver, const ld::Settings& settings,
    int target, bool timed, ld::RunResult& result, int& ran);

  /**
   * What a state is computed from, to compare with the key of the cached one: the filter's
   * MTime, the seeds' (before a distributed run gathers them), the used input arrays' (by
   * index; null where unused) and their identity, the active scalars' MTime, the extent, the
   * spacing, the origin and the direction matrix. Not the input's MTime: ParaView re-executes upstream filters on
   * every time change.
   */
  static std::vector<vtkMTimeType> KeyOf(vtkMTimeType filter, vtkMTimeType seeds,
    vtkDataArray* const arrays[4], vtkImageData* input, const int extent[6],
    const double spacing[3]);

  /// The solver that holds a state a later request may continue from (null: none), and the
  /// key of what that state was computed from.
  ld::Solver* Active = nullptr;
  std::vector<vtkMTimeType> Key;
  /// What the cached state was built with: seeds used, resolution factor, solved grid.
  vtkIdType SeedsUsed = 0;
  int Factor = 1;
  int SolvedDims[3] = { 1, 1, 1 };
  /// The convergence history of the cached state.
  ld::History History;

private:
  ld::Solver* UseReference(vtkLightDiffusionHalo* halo, const ld::Box& sources, double maximum);

  std::unique_ptr<ld::OpenCLSolver> OpenCL;
  std::unique_ptr<ld::ReferenceSolver> Reference;
  ld::Solver* Current = nullptr;
  // The relays' solvers, and the device and precision the OpenCL one was configured for
  // (configuring again drops its multigrid hierarchy).
  std::unique_ptr<ld::OpenCLSolver> RelayOpenCL;
  std::unique_ptr<ld::ReferenceSolver> RelayReference;
  std::string RelayDevice;
  int RelayPrecision = -1;
};

#endif
