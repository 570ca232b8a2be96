// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkLightDiffusion
 * @brief   Injects light at seed points and diffuses it through an image volume.
 *
 * vtkLightDiffusion solves the diffusion approximation of the radiative transfer equation,
 *
 *   d(phi)/d(tau) = div(D grad phi) - Ka phi + q,      tau = c t,
 *
 * on the points of a vtkImageData (input port 0), with light sources at the points of any
 * vtkPointSet (input port 1), following Murray, Baril and Granier, "Volume Exploration with
 * Light Diffusion" (j.FIG 2018). The input scalars are mapped to the diffusion coefficient D
 * and the absorption Ka, so that light stays inside the structures it was injected into.
 * The printed Eq. 5 of the paper has a sign slip: with E = -D grad(phi) the operator is
 * D lap(phi) + <grad D, grad phi> = div(D grad phi), which is discretised here in conservative
 * form (harmonic-mean face coefficients, true spacing per axis).
 *
 * Output: the input image with the point arrays "Fluence" (phi, float) and, if
 * ComputeIrradiance is on, "Irradiance" (E = -D grad(phi), 3 floats), plus field data that
 * records the iterations run, time step, stability limit, last relative change, backend,
 * device, device memory and wall time.
 *
 * Units: lengths are those of the image spacing; D is a length, Ka an inverse length, tau a
 * length (c t). Each seed emits SourceStrength (energy per unit tau) spread evenly over the
 * voxels within SourceRadius of it (the nearest voxel when none is that close).
 *
 * Time stepping is explicit in diffusion and implicit in absorption (see ld::Solver); the
 * stable step limit is computed for the actual medium and spacing, and an explicit step over
 * it is refused.
 *
 * Backends: OpenCL (default; any OpenCL 1.2 device, PoCL on CPUs) and a plain C++ reference
 * in double precision, used when no OpenCL platform is installed (with a warning).
 *
 * The properties live in one ld::Settings value, so that a per-label run copies them in one
 * assignment and the VTK-free core reads them. Their accessors are therefore written out as
 * plain inline methods instead of vtkSetMacro/vtkGetMacro, which name a member of the class:
 * ParaView's client-server wrapper (and VTK's Python wrapper) parse this header, and plain
 * methods are wrapped whatever the wrapper knows of macros. They keep the macros' semantics:
 * virtual, Modified() only when the value changes (Assign), clamped where the macro clamped,
 * with the same MinValue/MaxValue, On/Off and char* string methods.
 */
#ifndef vtkLightDiffusion_h
#define vtkLightDiffusion_h

#include "LightDiffusionFiltersModule.h"
#include "vtkImageAlgorithm.h"

class vtkDataArray;
class vtkImageData;
class vtkPointSet;
namespace ld
{
struct SourceSummary;
}

#include "ldSettings.h" // the properties, held in one value

#include <memory>
#include <string>

class vtkMultiProcessController;

class LIGHTDIFFUSIONFILTERS_EXPORT vtkLightDiffusion : public vtkImageAlgorithm
{
public:
  static vtkLightDiffusion* New();
  vtkTypeMacro(vtkLightDiffusion, vtkImageAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum BackendType
  {
    BACKEND_OPENCL = 0,
    BACKEND_REFERENCE = 1
  };
  enum PrecisionType
  {
    PRECISION_SINGLE = 0,
    PRECISION_DOUBLE = 1,
    /// Fluence, D and Ka stored as IEEE half (2 bytes), arithmetic in single precision.
    PRECISION_HALF = 2
  };
  enum DiffusionModeType
  {
    DIFFUSION_CONSTANT = 0,
    DIFFUSION_GRADIENT = 1,
    DIFFUSION_TRANSFER_FUNCTION = 2,
    DIFFUSION_ARRAY = 3
  };
  enum AbsorptionModeType
  {
    ABSORPTION_ALBEDO = 0,
    ABSORPTION_CONSTANT = 1,
    ABSORPTION_TRANSFER_FUNCTION = 2,
    ABSORPTION_ARRAY = 3
  };
  enum EmissionModeType
  {
    EMISSION_CONTINUOUS = 0,
    EMISSION_IMPULSE = 1
  };
  enum TimeStepModeType
  {
    TIME_STEP_FRACTION = 0,
    TIME_STEP_EXPLICIT = 1
  };
  enum SolverType
  {
    SOLVER_TIME_STEPPING = 0,
    SOLVER_STEADY_STATE = 1
  };
  enum PreconditionerType
  {
    PRECONDITIONER_JACOBI = 0,
    PRECONDITIONER_MULTIGRID = 1
  };
  enum BoundaryType
  {
    BOUNDARY_VACUUM = 0,
    BOUNDARY_REFLECTIVE = 1
  };

  /// Seeds on input port 1 (any vtkPointSet; optional only with UseInitialFluence).
  void SetSourceConnection(vtkAlgorithmOutput* output);
  void SetSourceData(vtkDataObject* seeds);

  ///@{
  /// OpenCL (default) or the C++ reference backend.
  virtual void SetBackend(int v) { this->Assign(this->Settings.Backend, v); }
  virtual int GetBackend() { return this->Settings.Backend; }
  ///@}

  ///@{
  /// OpenCL device: empty picks the first GPU, else the first device; otherwise a
  /// case-insensitive substring of "platform / device". No match is an error that lists them.
  virtual void SetDevice(const char* v)
  {
    this->Assign(this->Settings.Device, std::string(v ? v : ""));
  }
  virtual const char* GetDevice() { return this->Settings.Device.c_str(); }
  ///@}

  ///@{
  /// OpenCL step kernel: empty (default) chooses by measurement at the first use of a device
  /// and problem class, and caches the choice (see ldStepTuning.h); otherwise "points",
  /// "split", "vector", "fused", "fused:STEPS" or "fused:STEPS:ROWS", or "faces" in those forms
  /// (fused with the D field's faces stored once). All give the same bits.
  /// Wins over the environment variable LD_STEP_KERNEL.
  virtual void SetStepKernel(const char* v)
  {
    this->Assign(this->Settings.StepKernel, std::string(v ? v : ""));
  }
  virtual const char* GetStepKernel() { return this->Settings.StepKernel.c_str(); }
  ///@}

  ///@{
  /// Device memory the OpenCL backend may use, in MiB (0, default: the device's own limits).
  /// A problem that does not fit falls back to the C++ reference backend, with a warning.
  virtual void SetDeviceMemoryLimit(double v) { this->Assign(this->Settings.DeviceMemoryLimit, v); }
  virtual double GetDeviceMemoryLimit() { return this->Settings.DeviceMemoryLimit; }
  ///@}

  ///@{
  /// Arithmetic and storage precision of the OpenCL backend (double needs cl_khr_fp64).
  /// PRECISION_HALF stores the per-point fields as half (2 bytes each; arithmetic in single):
  /// about 3 significant digits (relative rounding 4.9e-4 per step), values below 6e-8 of the
  /// brightest source flush to 0, and D (Ka) below 6e-8 of its maximum becomes 0. For time
  /// stepping only: the steady-state solver refuses it. The C++ reference backend has no half
  /// mode and computes in double, with a warning.
  virtual void SetPrecision(int v) { this->Assign(this->Settings.Precision, v); }
  virtual int GetPrecision() { return this->Settings.Precision; }
  ///@}

  ///@{
  /// How D is obtained: constant, edge-stopping function of the scalar gradient (default),
  /// transfer function of the scalar, or a point array (input array index 1).
  virtual void SetDiffusionMode(int v) { this->Assign(this->Settings.DiffusionMode, v); }
  virtual int GetDiffusionMode() { return this->Settings.DiffusionMode; }
  ///@}

  ///@{
  /// D0: the constant D, and the D of homogeneous regions in gradient mode (spacing units).
  virtual void SetDiffusionCoefficient(double v)
  {
    this->Assign(this->Settings.DiffusionCoefficient, v);
  }
  virtual double GetDiffusionCoefficient() { return this->Settings.DiffusionCoefficient; }
  ///@}

  ///@{
  /// kappa, in scalar units per spacing unit: D = D0 / (1 + (|grad s|/kappa)^2).
  virtual void SetGradientContrast(double v) { this->Assign(this->Settings.GradientContrast, v); }
  virtual double GetGradientContrast() { return this->Settings.GradientContrast; }
  ///@}

  ///@{
  /// Transfer function (scalar -> D), piecewise linear, clamped outside its points.
  void AddDiffusionPoint(double scalar, double d);
  void RemoveAllDiffusionPoints();
  int GetNumberOfDiffusionPoints() const;
  /// The same map as a flat list s0, D0, s1, D1, ... (ParaView's DiffusionTransferFunction
  /// property: it sets the count, then each value). An odd count is refused when the map is
  /// used, rather than its last value dropped.
  virtual void SetNumberOfDiffusionValues(int n);
  virtual void SetDiffusionValue(int index, double value);
  ///@}

  ///@{
  /// How Ka is obtained: from the scattering albedo (Ka = (1 - albedo)/(3 D)), constant
  /// (default), transfer function of the scalar, or a point array (input array index 2).
  /// The albedo mode makes low-D edges strong absorbers, which drains light out of narrow
  /// tubes; a small constant Ka lets it travel along them while edges only block it.
  virtual void SetAbsorptionMode(int v) { this->Assign(this->Settings.AbsorptionMode, v); }
  virtual int GetAbsorptionMode() { return this->Settings.AbsorptionMode; }
  ///@}

  ///@{
  /// Scattering albedo Ks/Kt in [0, 1]; 1 means no absorption.
  virtual void SetAlbedo(double v) { this->Assign(this->Settings.Albedo, v); }
  virtual double GetAlbedo() { return this->Settings.Albedo; }
  ///@}

  ///@{
  /// Constant Ka (inverse spacing units); default 3e-4, a diffusion length sqrt(D0/Ka) of ~58.
  virtual void SetAbsorptionCoefficient(double v)
  {
    this->Assign(this->Settings.AbsorptionCoefficient, v);
  }
  virtual double GetAbsorptionCoefficient() { return this->Settings.AbsorptionCoefficient; }
  ///@}

  ///@{
  /// Transfer function (scalar -> Ka).
  void AddAbsorptionPoint(double scalar, double ka);
  void RemoveAllAbsorptionPoints();
  int GetNumberOfAbsorptionPoints() const;
  /// The same map as a flat list s0, Ka0, s1, Ka1, ... (see SetNumberOfDiffusionValues).
  virtual void SetNumberOfAbsorptionValues(int n);
  virtual void SetAbsorptionValue(int index, double value);
  ///@}

  ///@{
  /// Emission radius around each seed, in world units (0: the nearest voxel only).
  virtual void SetSourceRadius(double v) { this->Assign(this->Settings.SourceRadius, v); }
  virtual double GetSourceRadius() { return this->Settings.SourceRadius; }
  ///@}

  ///@{
  /// Energy per unit tau emitted by each seed (continuous), or injected once (impulse).
  virtual void SetSourceStrength(double v) { this->Assign(this->Settings.SourceStrength, v); }
  virtual double GetSourceStrength() { return this->Settings.SourceStrength; }
  ///@}

  ///@{
  /// Continuous emission (steady injection, default) or an initial impulse.
  virtual void SetEmissionMode(int v) { this->Assign(this->Settings.EmissionMode, v); }
  virtual int GetEmissionMode() { return this->Settings.EmissionMode; }
  ///@}

  ///@{
  /// A fraction of the stability limit (default) or an explicit step.
  virtual void SetTimeStepMode(int v) { this->Assign(this->Settings.TimeStepMode, v); }
  virtual int GetTimeStepMode() { return this->Settings.TimeStepMode; }
  virtual void SetTimeStepFraction(double v) { this->Assign(this->Settings.TimeStepFraction, v); }
  virtual double GetTimeStepFraction() { return this->Settings.TimeStepFraction; }
  virtual void SetTimeStep(double v) { this->Assign(this->Settings.TimeStep, v); }
  virtual double GetTimeStep() { return this->Settings.TimeStep; }
  ///@}

  ///@{
  /// Time stepping (FTCS, default: the fluence at tau = NumberOfIterations * dt, which one can
  /// watch grow) or the steady state of the same discrete equation, solved directly by
  /// preconditioned conjugate gradients (see SetPreconditioner; much faster than stepping to
  /// convergence).
  /// In steady-state mode NumberOfIterations bounds the CG iterations (0: max(200, 20 x the
  /// largest dimension)) and ConvergenceTolerance is the true relative residual
  /// ||q - A phi||/||q|| of the output fluence (not the CG recurrence's), which is also what
  /// LastRelativeChange and the field data's LightDiffusionRelativeChange report. A tolerance
  /// below what the precision can reach (about 1e-6 in fp32) ends not converged, with a warning.
  virtual void SetSolver(int v) { this->Assign(this->Settings.Solver, v); }
  virtual int GetSolver() { return this->Settings.Solver; }
  ///@}

  ///@{
  /// The steady state's preconditioner: PRECONDITIONER_MULTIGRID (default: a V-cycle whose
  /// iteration count stays nearly flat with the grid; the hierarchy is kept while only the
  /// seeds move) or PRECONDITIONER_JACOBI (diag(A)). Distributed runs use Jacobi (multigrid is
  /// serial), with a warning. No effect on time stepping.
  virtual void SetPreconditioner(int v) { this->Assign(this->Settings.Preconditioner, v); }
  virtual int GetPreconditioner() { return this->Settings.Preconditioner; }
  ///@}

  ///@{
  /// Solve on a grid coarser by this factor along each axis (1, default: the input grid; 2 or
  /// 4: 8 or 64 times fewer points, and a time step 4 or 16 times longer), then interpolate
  /// Fluence and Irradiance back to the input grid trilinearly. Coarse D is the harmonic mean
  /// of each block (walls stay closed), Ka the mean. Trades accuracy for speed and memory.
  /// Iterations count coarse steps. A value outside [1, 8] is kept and refused by the next
  /// execution with the reason (a silent clamp would solve another problem than asked).
  virtual void SetResolutionFactor(int v) { this->Assign(this->Settings.ResolutionFactor, v); }
  virtual int GetResolutionFactorMinValue() { return 1; }
  virtual int GetResolutionFactorMaxValue() { return 8; }
  virtual int GetResolutionFactor() { return this->Settings.ResolutionFactor; }
  ///@}

  ///@{
  /// Vacuum (phi = 0 outside, default) or reflective (no flux through the image faces).
  virtual void SetBoundaryCondition(int v) { this->Assign(this->Settings.BoundaryCondition, v); }
  virtual int GetBoundaryCondition() { return this->Settings.BoundaryCondition; }
  ///@}

  ///@{
  /// Iterations to run; 0 (default) chooses max(100, (largest dimension / 2)^2), enough
  /// for light to spread over half the volume in a homogeneous medium.
  virtual void SetNumberOfIterations(int v) { this->Assign(this->Settings.NumberOfIterations, v); }
  virtual int GetNumberOfIterations() { return this->Settings.NumberOfIterations; }
  ///@}

  ///@{
  /// Stop early when ||phi' - phi|| / ||phi'|| of one step falls below this (0 disables),
  /// measured every ConvergenceCheckInterval iterations (which also paces progress events).
  virtual void SetConvergenceTolerance(double v)
  {
    this->Assign(this->Settings.ConvergenceTolerance, v);
  }
  virtual double GetConvergenceTolerance() { return this->Settings.ConvergenceTolerance; }
  virtual void SetConvergenceCheckInterval(int v)
  {
    this->Assign(this->Settings.ConvergenceCheckInterval, v);
  }
  virtual int GetConvergenceCheckInterval() { return this->Settings.ConvergenceCheckInterval; }
  ///@}

  ///@{
  /// Start from the fluence in input array index 3 (a point array of the image) instead of
  /// zero: resumes an earlier run from its Fluence output, or sets up a given initial state.
  /// The seeds are then optional.
  virtual void SetUseInitialFluence(bool v) { this->Assign(this->Settings.UseInitialFluence, v); }
  virtual bool GetUseInitialFluence() { return this->Settings.UseInitialFluence; }
  virtual void UseInitialFluenceOn() { this->SetUseInitialFluence(true); }
  virtual void UseInitialFluenceOff() { this->SetUseInitialFluence(false); }
  ///@}

  ///@{
  /// Iterations between the output time steps that the filter advertises (0, default: none).
  /// With a value n > 0 and time stepping, the filter reports time steps 0, n, 2n, ... up to
  /// NumberOfIterations (the time value is the iteration count; tau = time x the time step in
  /// the field data), so that ParaView's animation controls play the propagation. A request
  /// for a later time continues from the cached state; an earlier time is recomputed from 0.
  /// The convergence test is off in this mode, so every frame is the requested iteration.
  virtual void SetIterationsPerTimeStep(int v)
  {
    this->Assign(this->Settings.IterationsPerTimeStep, v);
  }
  virtual int GetIterationsPerTimeStep() { return this->Settings.IterationsPerTimeStep; }
  ///@}

  ///@{
  /// Fill output port 1 with a vtkTable of the convergence history, one row per
  /// ConvergenceCheckInterval iterations: Iteration, Tau, RelativeChange, TotalEnergy,
  /// InjectedEnergy, AbsorbedEnergy, OutflowEnergy (energies: sums times the voxel volume; the
  /// absorbed and outflow columns add the last step's rates times the interval, so they are
  /// exact with an interval of 1). Off (default) costs nothing.
  virtual void SetComputeHistory(bool v) { this->Assign(this->Settings.ComputeHistory, v); }
  virtual bool GetComputeHistory() { return this->Settings.ComputeHistory; }
  virtual void ComputeHistoryOn() { this->SetComputeHistory(true); }
  virtual void ComputeHistoryOff() { this->SetComputeHistory(false); }
  ///@}

  ///@{
  /// Region of interest (off by default: 0). With a threshold t in (0, 1], the output gets a
  /// "Region" point array (unsigned char 0/1): the points whose normalised fluence reaches t,
  /// and the field data LightDiffusionEdgeFlowFraction, ...OpenBoundaryFraction and
  /// ...RegionAdvice (what to change, property and direction; see ld::Region::Diagnose), with
  /// its evidence ...DarkFraction, ...RegionDiffusion, ...MediumFall and ...BackgroundFraction.
  /// Values outside [0, 1]
  /// are refused.
  virtual void SetRegionThreshold(double v) { this->Assign(this->Settings.RegionThreshold, v); }
  virtual double GetRegionThreshold() { return this->Settings.RegionThreshold; }
  ///@}

  ///@{
  /// How the region is drawn from the fluence: 0 linear (phi / max phi >= RegionThreshold),
  /// 1 logarithmic (1 + log10(phi / max phi) / RegionDecades >= RegionThreshold, clamped to
  /// [0, 1]), 2 local (default: grown from the seeds while ln phi falls by at most
  /// RegionDecay per voxel; RegionThreshold > 0 only turns the region on; the per-label runs of
  /// SeedLabelArray then use the logarithmic scale for DominantSeed).
  virtual void SetRegionScale(int v) { this->Assign(this->Settings.RegionScale, v); }
  virtual int GetRegionScale() { return this->Settings.RegionScale; }
  virtual void SetRegionDecades(double v) { this->Assign(this->Settings.RegionDecades, v); }
  virtual double GetRegionDecades() { return this->Settings.RegionDecades; }
  ///@}

  ///@{
  /// With RegionScale 2 (local): the most ln phi may fall per voxel (the smallest spacing)
  /// along a path from the seeds for the path to stay in the region (default 0.5; see
  /// ld::Region::Grow). Values that are not finite and > 0 are refused.
  virtual void SetRegionDecay(double v) { this->Assign(this->Settings.RegionDecay, v); }
  virtual double GetRegionDecay() { return this->Settings.RegionDecay; }
  ///@}

  ///@{
  /// With RegionScale 2 (local): how many times at most the light is relayed where the region
  /// ends in the dark (see ld::Region::Relay): its dark boundary becomes a source, the steady
  /// state of the same medium is solved again and the region grows on (0: none; at most
  /// ld::Settings::MaxRegionRelays). Only the Region output changes, never Fluence. Relays need
  /// a serial run at ResolutionFactor 1 (otherwise none is made).
  virtual void SetRegionRelays(int v) { this->Assign(this->Settings.RegionRelays, v); }
  virtual int GetRegionRelays() { return this->Settings.RegionRelays; }
  ///@}

  ///@{
  /// Choose kappa (Gradient mode) from the data around the seeds instead of GradientContrast
  /// (off by default; see ld::AutoContrast). The chosen value is in the field data
  /// LightDiffusionGradientContrast and in GetLastGradientContrast().
  virtual void SetAutomaticContrast(bool v) { this->Assign(this->Settings.AutomaticContrast, v); }
  virtual bool GetAutomaticContrast() { return this->Settings.AutomaticContrast; }
  virtual void AutomaticContrastOn() { this->SetAutomaticContrast(true); }
  virtual void AutomaticContrastOff() { this->SetAutomaticContrast(false); }
  ///@}

  ///@{
  /// Replace the absorption mode with a field chosen from the data around the seeds (off by
  /// default): AbsorptionCoefficient for values like the seeded structure, 10 D0 / h^2 (absorbed
  /// within a fraction of a voxel) past the value of its walls, linear in between.
  virtual void SetAutomaticAbsorption(bool v)
  {
    this->Assign(this->Settings.AutomaticAbsorption, v);
  }
  virtual bool GetAutomaticAbsorption() { return this->Settings.AutomaticAbsorption; }
  virtual void AutomaticAbsorptionOn() { this->SetAutomaticAbsorption(true); }
  virtual void AutomaticAbsorptionOff() { this->SetAutomaticAbsorption(false); }
  ///@}

  ///@{
  /// Radius (world units) of the neighbourhood of the seeds that the automatic choices read
  /// (0, default: max(12 hmin, 3 hmax) for the smallest and largest spacings).
  virtual void SetAutomaticRadius(double v) { this->Assign(this->Settings.AutomaticRadius, v); }
  virtual double GetAutomaticRadius() { return this->Settings.AutomaticRadius; }
  ///@}

  ///@{
  /// Name of an integer point array of the seeds (empty, default: none). When set, one
  /// diffusion runs per distinct label (labels must be >= 1) and the output holds
  /// "Fluence_<label>" per label, "Fluence" = their sum, and "DominantSeed" (int): the label
  /// whose normalised fluence is the highest at each point, 0 where none reaches
  /// RegionThreshold (or where no light arrives, when the threshold is off).
  virtual void SetSeedLabelArray(const char* v)
  {
    this->Assign(this->Settings.SeedLabelArray, std::string(v ? v : ""));
  }
  virtual const char* GetSeedLabelArray() { return this->Settings.SeedLabelArray.c_str(); }
  ///@}

  /// The kappa used by the last execution (the chosen one with AutomaticContrast).
  vtkGetMacro(LastGradientContrast, double);

  /// Times the solver was (re)started from tau = 0, and iterations it ran, since creation.
  vtkGetMacro(NumberOfSolverStarts, int);
  vtkGetMacro(TotalIterationsRun, vtkIdType);

  ///@{
  /// Compute the "Irradiance" array (on by default; in world axes, through the image's
  /// direction matrix); off saves its memory and time.
  virtual void SetComputeIrradiance(bool v) { this->Assign(this->Settings.ComputeIrradiance, v); }
  virtual bool GetComputeIrradiance() { return this->Settings.ComputeIrradiance; }
  virtual void ComputeIrradianceOn() { this->SetComputeIrradiance(true); }
  virtual void ComputeIrradianceOff() { this->SetComputeIrradiance(false); }
  ///@}

  ///@{
  /// Also output "Brightness" = 1 + log10(phi / max phi) / BrightnessDecades, clamped to [0, 1],
  /// as the active scalars (off by default here; on in ParaView's panel), so that a volume
  /// rendering with a linear transfer function shows that many decades of light. Fluence keeps
  /// its values. BrightnessDecades (default 4) must be finite and > 0.
  virtual void SetComputeBrightness(bool v) { this->Assign(this->Settings.ComputeBrightness, v); }
  virtual bool GetComputeBrightness() { return this->Settings.ComputeBrightness; }
  virtual void ComputeBrightnessOn() { this->SetComputeBrightness(true); }
  virtual void ComputeBrightnessOff() { this->SetComputeBrightness(false); }
  virtual void SetBrightnessDecades(double v) { this->Assign(this->Settings.BrightnessDecades, v); }
  virtual double GetBrightnessDecades() { return this->Settings.BrightnessDecades; }
  ///@}

  ///@{
  /// What the last execution did (also in the output's field data).
  vtkGetMacro(LastIterations, int);
  vtkGetMacro(LastTimeStep, double);
  vtkGetMacro(LastStabilityLimit, double);
  vtkGetMacro(LastRelativeChange, double);
  vtkGetMacro(LastWallTime, double);
  vtkGetMacro(LastStateBytes, vtkIdType);
  vtkGetMacro(LastPointUpdates, vtkIdType);
  const char* GetLastBackend() const { return this->LastBackend.c_str(); }
  const char* GetLastDevice() const { return this->LastDevice.c_str(); }
  /// The OpenCL step kernel of the last run and how it was chosen, e.g. "fused:3:32
  /// (measured)"; empty on the reference backend.
  const char* GetLastStepKernel() const { return this->LastStepKernel.c_str(); }
  ///@}

  ///@{
  /**
   * The controller of a distributed run (pvbatch or pvserver under mpirun); by default the
   * global controller. When it has several processes and the pipeline asks for several
   * pieces, each rank iterates its own piece and exchanges ghost layers with its neighbours,
   * and the result equals the serial one. Null (or a single process) runs serially.
   */
  virtual void SetController(vtkMultiProcessController*);
  vtkGetObjectMacro(Controller, vtkMultiProcessController);
  ///@}

  ///@{
  /**
   * Distributed runs only: ghost layers exchanged at a time (default 1). With k layers the
   * ranks exchange every k iterations: k times fewer messages, each about k times larger, for
   * some redundant work on the ghost layers.
   */
  virtual void SetGhostLayers(int v)
  {
    this->Assign(this->Settings.GhostLayers, v < 1 ? 1 : (v > 64 ? 64 : v));
  }
  virtual int GetGhostLayersMinValue() { return 1; }
  virtual int GetGhostLayersMaxValue() { return 64; }
  virtual int GetGhostLayers() { return this->Settings.GhostLayers; }
  ///@}

  ///@{
  /// Distributed runs: ranks used, and bytes of fluence this rank sent per iteration on average.
  vtkGetMacro(LastNumberOfRanks, int);
  vtkGetMacro(LastBytesSentPerIteration, double);
  ///@}

#if !defined(__VTK_WRAP__)
  ///@{
  /// Every property above in one value (C++ only). SetSettings always marks the filter
  /// modified: comparing would need a list of the members, which is what the struct avoids.
  const ld::Settings& GetSettings() const
  {
    return this->Settings;
  }
  void SetSettings(const ld::Settings& settings);
  ///@}
#endif

protected:
  vtkLightDiffusion();
  ~vtkLightDiffusion() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  int FillOutputPortInformation(int port, vtkInformation* info) override;
  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestUpdateExtent(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  // Every property above, in one value (see the class comment).
  ld::Settings Settings;
  vtkMultiProcessController* Controller = nullptr;

  // What the executions did (see the getters and the field data).
  int NumberOfSolverStarts = 0;
  vtkIdType TotalIterationsRun = 0;
  int LastNumberOfRanks = 1;
  double LastBytesSentPerIteration = 0.0;
  int LastIterations = 0;
  double LastTimeStep = 0.0;
  double LastStabilityLimit = 0.0;
  double LastRelativeChange = -1.0;
  double LastWallTime = 0.0;
  vtkIdType LastStateBytes = 0;
  vtkIdType LastPointUpdates = 0;
  std::string LastBackend;
  std::string LastDevice;
  std::string LastStepKernel;
  // What the automatic choice of the medium found (ld::AutoContrast).
  double LastGradientContrast = 0.0;
  double LastSeedValue = 0.0;
  double LastEdgeValue = 0.0;
  double LastWindow = 0.0;
  double LastNoiseGradient = 0.0;
  double LastEdgeGradient = 0.0;

private:
  // The stages of RequestData, in their order, on what one execution works on.
  struct Execution;
  int Execute(vtkInformationVector** inputVector, vtkInformationVector* outputVector);
  bool CheckInputTypes(vtkInformationVector** inputVector);
  void ClearOutputs(vtkInformationVector* outputVector);
  int RunPerLabel(vtkInformationVector** inputVector, vtkInformationVector* outputVector);
  bool FindInputs(Execution& run);
  bool GatherPieces(Execution& run);
  bool CheckGrid(Execution& run);
  void PlanRun(Execution& run);
  bool StartSolver(Execution& run);
  bool BuildProblem(Execution& run);
  bool ChooseTimeStep(Execution& run);
  ld::SourceSummary MeasureSources(Execution& run);
  bool RunSolver(Execution& run);
  void GatherTotals(Execution& run);
  bool WriteFields(Execution& run);
  void WriteRegion(Execution& run);
  void WriteFieldData(Execution& run);
  vtkDataArray* ArrayToProcess(Execution& run, int index);

  // What vtkSetMacro does, for a member of Settings: Modified() only on a change.
  template <typename T>
  void Assign(T& setting, const T& value)
  {
    if (setting != value)
    {
      setting = value;
      this->Modified();
    }
  }

  vtkLightDiffusion(const vtkLightDiffusion&) = delete;
  void operator=(const vtkLightDiffusion&) = delete;

  struct Internals;
  std::unique_ptr<Internals> Internal;
};

#endif
