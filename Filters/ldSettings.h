// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::Settings
 * @brief   Every user property of vtkLightDiffusion, in one VTK-free value.
 *
 * The filter keeps its properties here rather than in members of its own for two reasons: a
 * per-label run takes its parent's settings in one assignment, so that a new property cannot be
 * forgotten in a copy list; and what the settings mean (the iteration counts, the time step,
 * which input arrays a run reads, which values are refused and with which message) is decided
 * by code that a unit test reaches without a pipeline.
 *
 * The enumerations have the values of vtkLightDiffusion's (the filter checks them with
 * static_assert), and the defaults are the filter's documented ones.
 */
#ifndef ldSettings_h
#define ldSettings_h

#include "LightDiffusionFiltersModule.h"
#include "ldTransferFunction.h"

#include <string>
#include <vector>

namespace ld
{

class LIGHTDIFFUSIONFILTERS_EXPORT Settings
{
public:
  enum BackendKind
  {
    BackendOpenCL = 0,
    BackendReference = 1
  };
  enum PrecisionKind
  {
    PrecisionSingle = 0,
    PrecisionDouble = 1,
    PrecisionHalf = 2
  };
  enum DiffusionKind
  {
    DiffusionConstant = 0,
    DiffusionGradient = 1,
    DiffusionTransferFunction = 2,
    DiffusionArray = 3
  };
  enum AbsorptionKind
  {
    AbsorptionAlbedo = 0,
    AbsorptionConstant = 1,
    AbsorptionTransferFunction = 2,
    AbsorptionArray = 3
  };
  enum EmissionKind
  {
    EmissionContinuous = 0,
    EmissionImpulse = 1
  };
  enum TimeStepKind
  {
    TimeStepModeFraction = 0,
    TimeStepModeExplicit = 1
  };
  enum SolverKind
  {
    SolverTimeStepping = 0,
    SolverSteadyState = 1
  };
  enum PreconditionerKind
  {
    PreconditionerJacobi = 0,
    PreconditionerMultigrid = 1
  };
  enum BoundaryKind
  {
    BoundaryVacuum = 0,
    BoundaryReflective = 1
  };
  /// The filter's input array indices (SetInputArrayToProcess).
  enum InputArray
  {
    InputScalars = 0,
    InputDiffusion = 1,
    InputAbsorption = 2,
    InputInitialFluence = 3,
    NumberOfInputArrays = 4
  };

  int Backend = BackendOpenCL;
  std::string Device;
  /// The OpenCL step kernel (ld::StepChoice's text form); empty: chosen by measurement.
  std::string StepKernel;
  double DeviceMemoryLimit = 0.0;
  int Precision = PrecisionSingle;
  int DiffusionMode = DiffusionGradient;
  double DiffusionCoefficient = 1.0;
  double GradientContrast = 25.0;
  TransferFunction DiffusionTF;
  // The values given as a flat list (scalar, value, ...) when their count is odd, else 0: the
  // maps then hold the complete pairs, and CheckChoices refuses a used map with a dangling value.
  int DiffusionTFOddValues = 0;
  int AbsorptionTFOddValues = 0;
  int AbsorptionMode = AbsorptionConstant;
  double Albedo = 0.995;
  double AbsorptionCoefficient = 3e-4;
  TransferFunction AbsorptionTF;
  double SourceRadius = 0.0;
  double SourceStrength = 1.0;
  int EmissionMode = EmissionContinuous;
  int TimeStepMode = TimeStepModeFraction;
  double TimeStepFraction = 0.9;
  double TimeStep = 0.0;
  int BoundaryCondition = BoundaryVacuum;
  int Solver = SolverTimeStepping;
  int Preconditioner = PreconditionerMultigrid;
  int ResolutionFactor = 1;
  int NumberOfIterations = 0;
  double ConvergenceTolerance = 1e-5;
  int ConvergenceCheckInterval = 20;
  bool ComputeIrradiance = true;
  bool UseInitialFluence = false;
  int IterationsPerTimeStep = 0;
  bool ComputeHistory = false;
  double RegionThreshold = 0.0;
  int RegionScale = 2;
  double RegionDecades = 4.0;
  double RegionDecay = 0.5;
  int RegionRelays = 0;
  bool AutomaticContrast = false;
  bool AutomaticAbsorption = false;
  double AutomaticRadius = 0.0;
  std::string SeedLabelArray;
  int GhostLayers = 1;
  // The "Brightness" display array, over this many decades below the peak.
  bool ComputeBrightness = false;
  double BrightnessDecades = 4.0;

  /// Whether a run reads input array `index` (an InputArray): a distributed run exchanges
  /// exactly these, and the solver cache is keyed on them.
  bool UsesInputArray(int index) const;
  /// Kappa (gradient mode) or the absorption is chosen from the data around the seeds.
  bool UsesAutomaticMedium() const;
  /// The filter advertises time steps (IterationsPerTimeStep with time stepping).
  bool IsTimed() const;

  /// `v` with as many digits as it takes to read back the same double (17 at most), so that a
  /// message about 1.0000001 does not say 1: for the values that range messages print.
  static std::string Number(double v);

  /**
   * The first refused choice (an enumeration outside its values: Backend, Precision,
   * DiffusionMode, AbsorptionMode, EmissionMode, TimeStepMode, Solver, BoundaryCondition) or
   * value (DeviceMemoryLimit NaN or negative, on every backend; Albedo outside [0, 1] where it
   * is used), as a message for the user; empty when all are valid.
   */
  std::string CheckChoices() const;
  /// DeviceMemoryLimit (MiB) in bytes for the OpenCL backend: 0 (the device's own limits) for
  /// 0, +inf or more than 2^64 bytes; at least 1 byte for any other positive value.
  unsigned long long DeviceMemoryBytes() const;

  /// The first refused region or automatic-medium setting, as a message for the user; empty
  /// when all are valid. Checked before the per-label runs, which share them.
  std::string CheckRegion() const;
  /// The same for the iteration count and the convergence settings.
  std::string CheckIterations() const;
  /**
   * The same for a run split over several ranks: coarse grids, regions and the automatic medium
   * are computed on one process, and half storage scales D and Ka by their maxima, which would
   * be each rank's own.
   */
  std::string CheckDistributed() const;

  /// The iterations a run goes to on a grid of `dims` points: NumberOfIterations, or with 0
  /// max(100, (largest dimension / 2)^2), enough for light to cross half a homogeneous volume.
  int Iterations(const int dims[3]) const;
  /// The bound on conjugate-gradient iterations (NumberOfIterations, or with 0
  /// max(200, 20 x the largest dimension)) and the relative residual a steady solve stops at.
  int SteadyIterations(const int dims[3]) const;
  double SteadyTolerance() const;
  /// The most time steps the filter advertises: every pipeline information pass copies the
  /// list (2e7 steps took a minute and 3 GB per pass; 2^31 exhausted memory).
  static constexpr long long MaximumTimeSteps = 100000;
  /// The most relays a local region may take (RegionRelays; each is a steady solve).
  static constexpr int MaxRegionRelays = 16;
  /// The number of time steps a run on `dims` advertises (0 if untimed), in 64 bits.
  long long NumberOfTimeSteps(const int dims[3]) const;
  /// Refuses more than MaximumTimeSteps time steps, saying what to change; empty when valid.
  std::string CheckTimeSteps(const int dims[3]) const;
  /// The times the filter advertises: 0, n, 2n, ... and the last iteration (empty if untimed,
  /// or if CheckTimeSteps refuses them).
  std::vector<double> TimeSteps(const int dims[3]) const;

  /**
   * The time step of a run from the stability limit of its medium: TimeStep, refused over the
   * limit (FTCS would be unstable), or TimeStepFraction of the limit. Returns an empty string
   * and sets dt, or the message for the user.
   */
  std::string ChooseTimeStep(double limit, double& dt) const;
};

} // namespace ld

#endif
