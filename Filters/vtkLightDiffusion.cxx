// SPDX-License-Identifier: BSD-3-Clause
// The filter is pipeline glue: RequestData runs named stages on one Execution, in the order a
// reader can follow (inputs, pieces, grid, plan, problem, time step, solver, run, outputs), and
// each stage hands its work on. What needs no VTK is in the ld:: core, where the unit tests reach
// it (ldSettings, ldMediumBuilder, ldSources, ldRegion, ldLabels, ldSolution, ldHistory); what
// converts between VTK and the core is in helper classes (vtkLightDiffusionInputs, ...Pieces for
// distributed runs, ...Solvers, ...Output, ...Labels for the runs per seed label).
#include "vtkLightDiffusion.h"

#include "ldMediumBuilder.h"
#include "ldProblem.h"
#include "ldRegion.h"
#include "ldSolution.h"
#include "ldSolver.h"
#include "ldSources.h"
#include "vtkLightDiffusionHalo.h"
#include "vtkLightDiffusionInputs.h"
#include "vtkLightDiffusionLabels.h"
#include "vtkLightDiffusionOutput.h"
#include "vtkLightDiffusionPieces.h"
#include "vtkLightDiffusionSolvers.h"

#include "vtkCommunicator.h"
#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMatrix3x3.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkPointSet.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkTable.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

vtkStandardNewMacro(vtkLightDiffusion);

// The public enumerations are those of the settings the core reads.
namespace
{
template <typename A, typename B>
constexpr bool Same(A a, B b)
{
  return static_cast<int>(a) == static_cast<int>(b);
}
}
static_assert(Same(vtkLightDiffusion::BACKEND_REFERENCE, ld::Settings::BackendReference) &&
    Same(vtkLightDiffusion::PRECISION_DOUBLE, ld::Settings::PrecisionDouble) &&
    Same(vtkLightDiffusion::PRECISION_HALF, ld::Settings::PrecisionHalf) &&
    Same(vtkLightDiffusion::DIFFUSION_CONSTANT, ld::Settings::DiffusionConstant) &&
    Same(vtkLightDiffusion::DIFFUSION_GRADIENT, ld::Settings::DiffusionGradient) &&
    Same(vtkLightDiffusion::DIFFUSION_TRANSFER_FUNCTION, ld::Settings::DiffusionTransferFunction) &&
    Same(vtkLightDiffusion::DIFFUSION_ARRAY, ld::Settings::DiffusionArray) &&
    Same(vtkLightDiffusion::ABSORPTION_ALBEDO, ld::Settings::AbsorptionAlbedo) &&
    Same(vtkLightDiffusion::ABSORPTION_CONSTANT, ld::Settings::AbsorptionConstant) &&
    Same(
      vtkLightDiffusion::ABSORPTION_TRANSFER_FUNCTION, ld::Settings::AbsorptionTransferFunction) &&
    Same(vtkLightDiffusion::ABSORPTION_ARRAY, ld::Settings::AbsorptionArray) &&
    Same(vtkLightDiffusion::EMISSION_IMPULSE, ld::Settings::EmissionImpulse) &&
    Same(vtkLightDiffusion::TIME_STEP_EXPLICIT, ld::Settings::TimeStepModeExplicit) &&
    Same(vtkLightDiffusion::SOLVER_STEADY_STATE, ld::Settings::SolverSteadyState) &&
    Same(vtkLightDiffusion::PRECONDITIONER_MULTIGRID, ld::Settings::PreconditionerMultigrid) &&
    Same(vtkLightDiffusion::BOUNDARY_REFLECTIVE, ld::Settings::BoundaryReflective),
  "vtkLightDiffusion's enumerations must match ld::Settings'");

struct vtkLightDiffusion::Internals
{
  // The solvers and the state a later request may continue from.
  vtkLightDiffusionSolvers Solvers;
  // Distributed runs: the partition and the exchange, rebuilt when the pieces change.
  std::unique_ptr<vtkLightDiffusionHalo> Halo;
  // The runs per seed label, with an inner filter (and so a solver state) per label, kept so
  // that frames continue and OpenCL contexts and compiled kernels are reused.
  vtkLightDiffusionLabels Labels;
  // The transfer functions as flat lists (scalar, value, ...), as ParaView sets them.
  std::vector<double> DiffusionValues;
  std::vector<double> AbsorptionValues;
  double BytesExchanged = 0.0;  // by all ranks in the last execution
  double ExchangeSeconds = 0.0; // the slowest rank's time in exchanges
};

// What one execution of RequestData works on, handed from stage to stage.
struct vtkLightDiffusion::Execution
{
  Execution(vtkInformationVector** inputVector, vtkInformationVector* outputVector)
    : InputVector(inputVector)
    , OutputVector(outputVector)
  {
  }

  vtkInformationVector** InputVector;
  vtkInformationVector* OutputVector;
  std::chrono::steady_clock::time_point Start = std::chrono::steady_clock::now();
  vtkImageData* Input = nullptr;
  vtkImageData* Output = nullptr;
  vtkInformation* OutInfo = nullptr;
  // The seeds: those of port 1, or every rank's when distributed; their MTime is taken before.
  vtkPointSet* Seeds = nullptr;
  vtkMTimeType SeedsTime = 0;
  vtkSmartPointer<vtkPointSet> CentredSeeds; // seeds moved to the data's centre, if asked for

  // The whole grid, which iteration counts refer to, and the grid this rank solves on: the
  // input's, or distributed its local box (its owned points and the ghost layers around them).
  int Whole[6];
  int Dims[3];
  vtkImageData* Image = nullptr;
  int Extent[6];
  // Distributed only (null when serial or when every rank holds the whole grid).
  vtkLightDiffusionHalo* Halo = nullptr;
  std::unique_ptr<vtkLightDiffusionPieces> Pieces;
  bool Idle = false; // a rank that owns no points still takes part in every collective

  ld::Problem Problem;
  // The iteration the request asks for, and whether the cached state continues to it.
  bool Timed = false;
  int Target = 0;
  std::vector<vtkMTimeType> Key;
  bool Resume = false;
  ld::Solver* Solver = nullptr;
  double Limit = 0.0;
  double Dt = 0.0;
  vtkIdType SeedsUsed = 0;
  ld::RunResult Result;
  int IterationsThisCall = 0;
  double WallTime = 0.0;
};

namespace
{
// Several ranks, each asked for its own piece: the distributed mode.
bool IsDistributed(vtkMultiProcessController* controller, vtkInformation* outInfo)
{
  return controller && controller->GetNumberOfProcesses() > 1 && outInfo &&
    outInfo->Has(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES()) &&
    outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES()) > 1;
}

void ExtentDims(const int extent[6], int dims[3])
{
  for (int a = 0; a < 3; ++a)
  {
    dims[a] = extent[2 * a + 1] - extent[2 * a] + 1;
  }
}
}
vtkLightDiffusion::vtkLightDiffusion()
  : Internal(new Internals)
{
  this->SetNumberOfInputPorts(2);
  this->SetNumberOfOutputPorts(2);
  this->SetInputArrayToProcess(
    0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, vtkDataSetAttributes::SCALARS);
  this->SetController(vtkMultiProcessController::GetGlobalController());
}

vtkLightDiffusion::~vtkLightDiffusion()
{
  this->SetController(nullptr);
}

vtkCxxSetObjectMacro(vtkLightDiffusion, Controller, vtkMultiProcessController);

void vtkLightDiffusion::SetSourceConnection(vtkAlgorithmOutput* output)
{
  this->SetInputConnection(1, output);
}

void vtkLightDiffusion::SetSourceData(vtkDataObject* seeds)
{
  this->SetInputData(1, seeds);
}

namespace
{
// Rebuilds a map from a flat list of (scalar, value) pairs; returns the count if it is odd.
int FromValues(const std::vector<double>& values, ld::TransferFunction& tf)
{
  tf.Clear();
  for (std::size_t i = 0; i + 1 < values.size(); i += 2)
  {
    tf.AddPoint(values[i], values[i + 1]);
  }
  return values.size() % 2 ? static_cast<int>(values.size()) : 0;
}
}

void vtkLightDiffusion::AddDiffusionPoint(double scalar, double d)
{
  std::vector<double>& values = this->Internal->DiffusionValues;
  if (values.size() % 2)
  {
    values.pop_back(); // a dangling scalar from the flat list: a point replaces it
  }
  values.push_back(scalar);
  values.push_back(d);
  this->Settings.DiffusionTFOddValues = FromValues(values, this->Settings.DiffusionTF);
  this->Modified();
}

void vtkLightDiffusion::RemoveAllDiffusionPoints()
{
  if (!this->Internal->DiffusionValues.empty() || this->Settings.DiffusionTF.GetNumberOfPoints())
  {
    this->Internal->DiffusionValues.clear();
    this->Settings.DiffusionTF.Clear();
    this->Settings.DiffusionTFOddValues = 0;
    this->Modified();
  }
}

namespace
{
// The panel's flat (scalar, value) lists: true when the list changed.
bool ResizeValues(std::vector<double>& values, int n)
{
  if (n < 0 || static_cast<std::size_t>(n) == values.size())
  {
    return false;
  }
  values.resize(static_cast<std::size_t>(n), 0.0);
  return true;
}

bool SetListValue(std::vector<double>& values, int index, double value)
{
  if (index < 0)
  {
    return false;
  }
  if (static_cast<std::size_t>(index) >= values.size())
  {
    values.resize(static_cast<std::size_t>(index) + 1, 0.0);
  }
  else if (values[index] == value || (std::isnan(values[index]) && std::isnan(value)))
  {
    return false;
  }
  values[index] = value;
  return true;
}
}

void vtkLightDiffusion::SetNumberOfDiffusionValues(int n)
{
  if (ResizeValues(this->Internal->DiffusionValues, n))
  {
    this->Settings.DiffusionTFOddValues = FromValues(this->Internal->DiffusionValues, this->Settings.DiffusionTF);
    this->Modified();
  }
}

void vtkLightDiffusion::SetDiffusionValue(int index, double value)
{
  if (SetListValue(this->Internal->DiffusionValues, index, value))
  {
    this->Settings.DiffusionTFOddValues = FromValues(this->Internal->DiffusionValues, this->Settings.DiffusionTF);
    this->Modified();
  }
}

void vtkLightDiffusion::SetNumberOfAbsorptionValues(int n)
{
  if (ResizeValues(this->Internal->AbsorptionValues, n))
  {
    this->Settings.AbsorptionTFOddValues = FromValues(this->Internal->AbsorptionValues, this->Settings.AbsorptionTF);
    this->Modified();
  }
}

void vtkLightDiffusion::SetAbsorptionValue(int index, double value)
{
  if (SetListValue(this->Internal->AbsorptionValues, index, value))
  {
    this->Settings.AbsorptionTFOddValues = FromValues(this->Internal->AbsorptionValues, this->Settings.AbsorptionTF);
    this->Modified();
  }
}

int vtkLightDiffusion::GetNumberOfDiffusionPoints() const
{
  return static_cast<int>(this->Settings.DiffusionTF.GetNumberOfPoints());
}

void vtkLightDiffusion::AddAbsorptionPoint(double scalar, double ka)
{
  std::vector<double>& values = this->Internal->AbsorptionValues;
  if (values.size() % 2)
  {
    values.pop_back();
  }
  values.push_back(scalar);
  values.push_back(ka);
  this->Settings.AbsorptionTFOddValues = FromValues(values, this->Settings.AbsorptionTF);
  this->Modified();
}

void vtkLightDiffusion::RemoveAllAbsorptionPoints()
{
  if (!this->Internal->AbsorptionValues.empty() ||
    this->Settings.AbsorptionTF.GetNumberOfPoints())
  {
    this->Internal->AbsorptionValues.clear();
    this->Settings.AbsorptionTF.Clear();
    this->Settings.AbsorptionTFOddValues = 0;
    this->Modified();
  }
}

int vtkLightDiffusion::GetNumberOfAbsorptionPoints() const
{
  return static_cast<int>(this->Settings.AbsorptionTF.GetNumberOfPoints());
}

void vtkLightDiffusion::SetSettings(const ld::Settings& settings)
{
  this->Settings = settings;
  // The flat lists follow the maps (with no dangling value: the settings hold complete pairs).
  auto flat = [](const ld::TransferFunction& tf, std::vector<double>& values) {
    values.clear();
    for (const auto& point : tf.GetPoints())
    {
      values.push_back(point.first);
      values.push_back(point.second);
    }
  };
  flat(settings.DiffusionTF, this->Internal->DiffusionValues);
  flat(settings.AbsorptionTF, this->Internal->AbsorptionValues);
  this->Modified();
}

int vtkLightDiffusion::FillInputPortInformation(int port, vtkInformation* info)
{
  // The executive refuses an input of another type before the filter runs, and leaves the
  // previous output in place. So the ports accept wider types and the filter refuses those it
  // cannot use itself (CheckInputTypes), clearing its outputs. Port 0 still names vtkImageData
  // first and no composite type, so that a composite pipeline iterates over image blocks.
  if (port == 0)
  {
    info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkImageData");
    info->Append(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkDataSet");
    // Likewise a missing image: the executive would refuse it and keep the old output, so
    // the filter refuses it (CheckInputTypes) and clears its outputs.
    info->Set(vtkAlgorithm::INPUT_IS_OPTIONAL(), 1);
  }
  else
  {
    info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkDataObject");
    // Required unless an initial fluence is given; RequestData says which is missing.
    info->Set(vtkAlgorithm::INPUT_IS_OPTIONAL(), 1);
  }
  return 1;
}

bool vtkLightDiffusion::CheckInputTypes(vtkInformationVector** inputVector)
{
  vtkDataObject* image = vtkDataObject::GetData(inputVector[0]);
  if (!vtkImageData::SafeDownCast(image))
  {
    vtkErrorMacro("The input on port 0 is "
      << (image ? image->GetClassName() : "missing (nothing is connected)")
      << "; it must be a vtkImageData (a uniform grid).");
    return false;
  }
  vtkDataObject* seeds = vtkDataObject::GetData(inputVector[1]);
  if (seeds && !vtkPointSet::SafeDownCast(seeds))
  {
    vtkErrorMacro("The seeds on port 1 are a "
      << seeds->GetClassName()
      << "; they must be a vtkPointSet (for example a Point Cloud, a vtkPolyData or a "
         "vtkUnstructuredGrid).");
    return false;
  }
  return true;
}

void vtkLightDiffusion::ClearOutputs(vtkInformationVector* outputVector)
{
  // Initialize, not PrepareForNewData: vtkImageData keeps its active scalars through the
  // latter, which would leave the previous Fluence on a refused request.
  if (vtkDataObject* image = vtkDataObject::GetData(outputVector, 0))
  {
    image->Initialize();
  }
  if (vtkDataObject* history = vtkDataObject::GetData(outputVector, 1))
  {
    history->Initialize();
  }
}

int vtkLightDiffusion::FillOutputPortInformation(int port, vtkInformation* info)
{
  info->Set(vtkDataObject::DATA_TYPE_NAME(), port == 0 ? "vtkImageData" : "vtkTable");
  return 1;
}

int vtkLightDiffusion::RequestInformation(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  if (!this->CheckInputTypes(inputVector) ||
    !this->Superclass::RequestInformation(request, inputVector, outputVector))
  {
    this->ClearOutputs(outputVector);
    return 0;
  }
  // The history table is not an image: the executive copied the extent to it.
  outputVector->GetInformationObject(1)->Remove(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT());
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  outInfo->Remove(vtkStreamingDemandDrivenPipeline::TIME_STEPS());
  outInfo->Remove(vtkStreamingDemandDrivenPipeline::TIME_RANGE());
  if (this->Settings.IsTimed())
  {
    int whole[6], dims[3];
    inputVector[0]->GetInformationObject(0)->Get(
      vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
    ExtentDims(whole, dims);
    const std::string refused = this->Settings.CheckTimeSteps(dims);
    if (!refused.empty())
    {
      vtkErrorMacro(<< refused);
      this->ClearOutputs(outputVector);
      return 0;
    }
    const std::vector<double> steps = this->Settings.TimeSteps(dims);
    outInfo->Set(
      vtkStreamingDemandDrivenPipeline::TIME_STEPS(), steps.data(), static_cast<int>(steps.size()));
    const double range[2] = { 0.0, steps.back() };
    outInfo->Set(vtkStreamingDemandDrivenPipeline::TIME_RANGE(), range, 2);
  }
  return 1;
}

int vtkLightDiffusion::RequestUpdateExtent(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  // The stencil couples every point to its neighbours, so a serial run needs the whole grid;
  // a distributed one its own piece, the rest coming from the neighbours' ghost exchanges.
  // All seeds are needed wherever they are.
  vtkInformation* imageInfo = inputVector[0]->GetInformationObject(0);
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  if (!imageInfo || !imageInfo->Has(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT()))
  {
    // Not an image (refused in RequestData): nothing to ask for.
    return 1;
  }
  int whole[6];
  imageInfo->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
  if (IsDistributed(this->Controller, outInfo) &&
    outInfo->Has(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT()))
  {
    int piece[6];
    outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(), piece);
    imageInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(), piece, 6);
    imageInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_GHOST_LEVELS(), 0);
  }
  else
  {
    imageInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(), whole, 6);
  }
  if (vtkInformation* seedInfo = inputVector[1]->GetInformationObject(0))
  {
    seedInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_PIECE_NUMBER(), 0);
    seedInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES(), 1);
    seedInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_GHOST_LEVELS(), 0);
    // The executive copied the image's update extent here: seeds that honour extents (a
    // vtkStructuredGrid) would be asked for a box outside their own. They are wanted whole.
    if (seedInfo->Has(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT()))
    {
      seedInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(),
        seedInfo->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT()), 6);
    }
    else
    {
      seedInfo->Remove(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT());
    }
  }
  return 1;
}

int vtkLightDiffusion::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  // A refusal, on any path, leaves empty outputs rather than a previous result.
  if (!this->Execute(inputVector, outputVector))
  {
    this->ClearOutputs(outputVector);
    return 0;
  }
  return 1;
}

int vtkLightDiffusion::Execute(vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  // The information pass checked the input types, but a later request can reach RequestData
  // without it (the executive marks the information up to date even when it failed).
  if (!this->CheckInputTypes(inputVector))
  {
    return 0;
  }
  // The choices and the region settings come first: the per-label runs use them too.
  std::string invalid = this->Settings.CheckChoices();
  if (invalid.empty())
  {
    invalid = this->Settings.CheckRegion();
  }
  if (!invalid.empty())
  {
    vtkErrorMacro(<< invalid);
    return 0;
  }
  if (!this->Settings.SeedLabelArray.empty())
  {
    return this->RunPerLabel(inputVector, outputVector);
  }
  Execution run(inputVector, outputVector);
  if (!this->FindInputs(run) || !this->GatherPieces(run) || !this->CheckGrid(run))
  {
    return 0;
  }
  this->PlanRun(run);
  if (!run.Resume && !this->StartSolver(run))
  {
    return 0;
  }
  if (!this->RunSolver(run))
  {
    return 0;
  }
  if (!this->WriteFields(run))
  {
    return 0;
  }
  this->WriteRegion(run);
  this->WriteFieldData(run);
  this->UpdateProgress(1.0);
  return 1;
}

int vtkLightDiffusion::RunPerLabel(
  vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  if (IsDistributed(this->Controller, outputVector->GetInformationObject(0)))
  {
    vtkErrorMacro("SeedLabelArray is not supported on several ranks yet (each label's inner "
                  "run would see only this rank's piece): run serially.");
    return 0;
  }
  // The inner runs solve one label each: no history, no seed labels, and the region of all the
  // labels is assembled by the outer run; a local region is grown from each label's own seeds,
  // so that one the inner run draws.
  ld::Settings settings = this->GetSettings();
  settings.ComputeHistory = false;
  if (settings.RegionScale != static_cast<int>(ld::Region::Scale::Local))
  {
    settings.RegionThreshold = 0.0;
  }
  settings.ComputeBrightness = false; // of the sum, by the outer run
  settings.SeedLabelArray.clear();
  auto configure = [this, &settings](vtkSmartPointer<vtkAlgorithm>& algorithm) {
    vtkLightDiffusion* inner = vtkLightDiffusion::SafeDownCast(algorithm);
    if (!inner)
    {
      algorithm = vtkSmartPointer<vtkLightDiffusion>::New();
      inner = vtkLightDiffusion::SafeDownCast(algorithm);
    }
    inner->SetSettings(settings);
    for (int index = 0; index < ld::Settings::NumberOfInputArrays; ++index)
    {
      if (vtkInformation* info = this->GetInputArrayInformation(index))
      {
        inner->SetInputArrayToProcess(index, info);
      }
    }
  };
  vtkLightDiffusionLabels& labels = this->Internal->Labels;
  if (!labels.Execute(this, configure, this->GetSettings(), inputVector, outputVector))
  {
    return 0;
  }
  vtkLightDiffusion* inner = vtkLightDiffusion::SafeDownCast(labels.GetLastRun());
  if (!inner)
  {
    return 1; // cannot happen: a run has at least one label
  }
  // What the runs did is what the last one did, and the time all of them took.
  this->LastIterations = inner->GetLastIterations();
  this->LastTimeStep = inner->GetLastTimeStep();
  this->LastStabilityLimit = inner->GetLastStabilityLimit();
  this->LastRelativeChange = inner->GetLastRelativeChange();
  this->LastStateBytes = inner->GetLastStateBytes();
  this->LastPointUpdates = inner->GetLastPointUpdates();
  this->LastBackend = inner->GetLastBackend();
  this->LastDevice = inner->GetLastDevice();
  this->LastStepKernel = inner->GetLastStepKernel();
  this->LastGradientContrast = inner->GetLastGradientContrast();
  this->LastWallTime = labels.GetWallTime();
  return 1;
}

bool vtkLightDiffusion::FindInputs(Execution& run)
{
  run.Input = vtkImageData::GetData(run.InputVector[0]);
  run.Seeds = vtkPointSet::GetData(run.InputVector[1]);
  run.Output = vtkImageData::GetData(run.OutputVector);
  this->LastIterations = 0;
  this->LastRelativeChange = -1.0;
  if (!run.Input || !run.Output)
  {
    vtkErrorMacro("The input on port 0 must be a vtkImageData.");
    return false;
  }
  if (!run.Seeds && !this->Settings.UseInitialFluence)
  {
    vtkErrorMacro("No seed points: connect a vtkPointSet (for example a Point Cloud) to port 1.");
    return false;
  }
  run.OutInfo = run.OutputVector->GetInformationObject(0);
  this->LastNumberOfRanks = 1;
  this->LastBytesSentPerIteration = 0.0;
  // Before the seeds may be replaced by their gathered copy.
  run.SeedsTime = run.Seeds ? run.Seeds->GetMTime() : 0;
  int whole[6];
  run.InputVector[0]->GetInformationObject(0)->Get(
    vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
  run.CentredSeeds = vtkLightDiffusionInputs::AtDataCentre(run.Input, whole, run.Seeds);
  if (run.CentredSeeds)
  {
    run.Seeds = run.CentredSeeds;
  }
  return true;
}

bool vtkLightDiffusion::GatherPieces(Execution& run)
{
  run.Input->GetExtent(run.Whole);
  if (IsDistributed(this->Controller, run.OutInfo))
  {
    run.InputVector[0]->GetInformationObject(0)->Get(
      vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), run.Whole);
    if (!this->Internal->Halo)
    {
      this->Internal->Halo.reset(new vtkLightDiffusionHalo(this->Controller));
    }
    bool replicated = false;
    if (!vtkLightDiffusionPieces::Split(this, this->Controller, this->Internal->Halo.get(),
          run.Input, run.Whole, this->Settings.GhostLayers, replicated))
    {
      return false;
    }
    if (replicated)
    {
      // Every rank holds the whole image: each solves it alone.
      run.Input->GetExtent(run.Whole);
    }
    else
    {
      run.Halo = this->Internal->Halo.get();
    }
  }
  if (run.Halo)
  {
    const ld::Settings& s = this->Settings;
    const std::string refused = s.CheckDistributed();
    if (!refused.empty())
    {
      vtkErrorMacro(<< refused);
      return false;
    }
    this->LastNumberOfRanks = run.Halo->GetPartition().GetNumberOfRanks();
    // Distributed, this rank builds its problem on its local box, from arrays exchanged with
    // the owners, and sees every seed.
    bool used[ld::Settings::NumberOfInputArrays];
    vtkDataArray* arrays[ld::Settings::NumberOfInputArrays] = { nullptr, nullptr, nullptr,
      nullptr };
    for (int index = 0; index < ld::Settings::NumberOfInputArrays; ++index)
    {
      used[index] = s.UsesInputArray(index);
      arrays[index] = used[index] ? this->GetInputArrayToProcess(index, run.InputVector) : nullptr;
    }
    if (used[0] && !arrays[0])
    {
      arrays[0] = run.Input->GetPointData()->GetScalars();
    }
    run.Pieces.reset(new vtkLightDiffusionPieces);
    if (!run.Pieces->Gather(
          this, this->Controller, run.Halo, run.Input, run.Whole, arrays, used, run.Seeds))
    {
      return false;
    }
    run.Idle = run.Pieces->IsIdle();
    if (run.Seeds)
    {
      run.Seeds = run.Pieces->GetSeeds();
    }
  }
  run.Image = run.Pieces ? run.Pieces->GetImage() : run.Input;
  run.Image->GetExtent(run.Extent);
  ExtentDims(run.Whole, run.Dims);
  return true;
}

bool vtkLightDiffusion::CheckGrid(Execution& run)
{
  ld::Problem& problem = run.Problem;
  ExtentDims(run.Extent, problem.Dims);
  if (!run.Halo &&
    (problem.Dims[0] < 1 || problem.Dims[1] < 1 || problem.Dims[2] < 1 ||
      run.Input->GetNumberOfPoints() == 0))
  {
    vtkErrorMacro("The input image is empty: there are no points to diffuse light through.");
    return false;
  }
  run.Image->GetSpacing(problem.Spacing);
  for (int a = 0; a < 3; ++a)
  {
    if (!(std::isfinite(problem.Spacing[a]) && problem.Spacing[a] > 0.0))
    {
      vtkErrorMacro("The input spacing along axis "
        << a << " is " << ld::Settings::Number(problem.Spacing[a])
        << "; it must be finite and positive.");
      return false;
    }
  }
  // Seeds are placed through the origin and the direction: a non-finite one would put every
  // seed "outside the image", blaming the seeds for the image's geometry.
  const double* origin = run.Input->GetOrigin();
  const double* direction = run.Input->GetDirectionMatrix()->GetData();
  for (int a = 0; a < 9; ++a)
  {
    if (a < 3 && !std::isfinite(origin[a]))
    {
      vtkErrorMacro("The input origin along axis "
        << a << " is " << origin[a]
        << "; it must be finite: fix the image's origin (for example with Change Information).");
      return false;
    }
    if (!std::isfinite(direction[a]))
    {
      vtkErrorMacro("The input direction matrix holds " << direction[a]
                                                        << "; all its entries must be finite.");
      return false;
    }
  }
  problem.BoundaryKind = this->Settings.BoundaryCondition == BOUNDARY_REFLECTIVE
    ? ld::Boundary::Reflective
    : ld::Boundary::Vacuum;
  std::string invalid = this->Settings.CheckIterations();
  if (invalid.empty())
  {
    // Also here: a request can reach RequestData after a refused information pass.
    invalid = this->Settings.CheckTimeSteps(run.Dims);
  }
  if (!invalid.empty())
  {
    vtkErrorMacro(<< invalid);
    return false;
  }
  return true;
}

void vtkLightDiffusion::PlanRun(Execution& run)
{
  // With time steps, the request says how far to go.
  const int iterations = this->Settings.Iterations(run.Dims);
  run.Timed = this->Settings.IsTimed();
  run.Target = iterations;
  if (run.Timed && run.OutInfo->Has(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP()))
  {
    const double t = run.OutInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP());
    run.Target = static_cast<int>(std::min<double>(iterations, std::max(0.0, std::floor(t + 0.5))));
  }
  // If nothing changed since the cached state and the request is at or after it, the solver
  // continues instead of starting again from tau = 0.
  vtkDataArray* arrays[ld::Settings::NumberOfInputArrays];
  for (int index = 0; index < ld::Settings::NumberOfInputArrays; ++index)
  {
    arrays[index] = this->Settings.UsesInputArray(index)
      ? this->GetInputArrayToProcess(index, run.InputVector)
      : nullptr;
  }
  run.Key = vtkLightDiffusionSolvers::KeyOf(
    this->GetMTime(), run.SeedsTime, arrays, run.Input, run.Extent, run.Problem.Spacing);
  const vtkLightDiffusionSolvers& solvers = this->Internal->Solvers;
  run.Solver = solvers.Active;
  run.Resume = this->Settings.Solver == SOLVER_TIME_STEPPING && run.Solver &&
    solvers.Key == run.Key && run.Target >= run.Solver->GetIterationsDone();
  if (run.Halo)
  {
    // All ranks continue, or all start again: their states must stay in step.
    run.Resume = run.Halo->AllTrue(run.Resume);
  }
  run.Limit = this->LastStabilityLimit;
  run.Dt = this->LastTimeStep;
  run.SeedsUsed = solvers.SeedsUsed;
}

vtkDataArray* vtkLightDiffusion::ArrayToProcess(Execution& run, int index)
{
  return run.Pieces ? run.Pieces->GetArray(index)
                    : this->GetInputArrayToProcess(index, run.InputVector);
}

bool vtkLightDiffusion::StartSolver(Execution& run)
{
  vtkLightDiffusionSolvers& solvers = this->Internal->Solvers;
  solvers.Active = nullptr;
  if (!vtkLightDiffusionHalo::Agree(
        run.Halo, this, this->BuildProblem(run), "set up its piece of the problem"))
  {
    return false;
  }
  if (run.Idle)
  {
    // Owns no points: a one-point stand-in with nothing to diffuse keeps it in the collectives.
    ld::Problem stand;
    std::copy(run.Problem.Spacing, run.Problem.Spacing + 3, stand.Spacing);
    stand.DConstant = 0.0;
    stand.EmissionKind = run.Problem.EmissionKind;
    run.Problem = stand;
  }
  if (!this->ChooseTimeStep(run))
  {
    return false;
  }
  if (!solvers.Choose(this, this->Settings, run.Halo))
  {
    return false;
  }
  this->LastBackend = solvers.GetSolver()->GetBackendName();
  this->LastDevice = solvers.GetSolver()->GetDeviceName();
  const ld::SourceSummary sources = this->MeasureSources(run);
  const ld::Emission emission = run.Problem.EmissionKind;
  // The step sets the unit the backends hold the state and the operator in (ld::Solver). The
  // steady state does not depend on a time step, so neither may its scaling: it takes the
  // stability limit's, which makes the operator's coefficients O(1) (an explicit TimeStep of
  // 1e-300 would flush them to zero in float).
  const bool steady = this->Settings.Solver == SOLVER_STEADY_STATE;
  const double unitStep = steady && std::isfinite(run.Limit) ? run.Limit : run.Dt;
  const bool ready =
    solvers.SetUp(this, run.Problem, unitStep, run.Halo, sources.Bounds(), sources.Maximum);
  run.Solver = solvers.GetSolver();
  this->LastBackend = run.Solver->GetBackendName();
  this->LastDevice = run.Solver->GetDeviceName();
  this->LastStepKernel = solvers.DescribeStepKernel();
  if (!ready)
  {
    return false;
  }
  this->LastStateBytes = run.Solver->GetStateBytes();
  solvers.Active = run.Solver;
  solvers.Key = run.Key;
  solvers.SeedsUsed = run.SeedsUsed;
  // Energy bookkeeping for the history table, in the caller's units.
  solvers.History.Reset(sources.InjectedRate(emission), sources.InjectedAtStart(emission));
  ++this->NumberOfSolverStarts;
  return true;
}

bool vtkLightDiffusion::BuildProblem(Execution& run)
{
  vtkDataArray* arrays[ld::Settings::NumberOfInputArrays];
  for (int index = 0; index < ld::Settings::NumberOfInputArrays; ++index)
  {
    arrays[index] =
      this->Settings.UsesInputArray(index) ? this->ArrayToProcess(run, index) : nullptr;
  }
  vtkLightDiffusionInputs inputs(
    this, this->Settings, run.Image, arrays, run.Seeds, run.Whole, run.Idle, run.Input);
  ld::MediumBuilder::Choice choice;
  choice.GradientContrast = this->LastGradientContrast;
  choice.Estimate.SeedValue = this->LastSeedValue;
  choice.Estimate.EdgeValue = this->LastEdgeValue;
  choice.Estimate.Window = this->LastWindow;
  choice.Estimate.NoiseGradient = this->LastNoiseGradient;
  choice.Estimate.EdgeGradient = this->LastEdgeGradient;
  const bool built = inputs.BuildProblem(run.Problem, choice);
  this->LastGradientContrast = choice.GradientContrast;
  this->LastSeedValue = choice.Estimate.SeedValue;
  this->LastEdgeValue = choice.Estimate.EdgeValue;
  this->LastWindow = choice.Estimate.Window;
  this->LastNoiseGradient = choice.Estimate.NoiseGradient;
  this->LastEdgeGradient = choice.Estimate.EdgeGradient;
  run.SeedsUsed = inputs.GetSeedsUsed();
  if (built)
  {
    vtkLightDiffusionSolvers& solvers = this->Internal->Solvers;
    solvers.Factor = this->Settings.ResolutionFactor;
    std::copy(run.Problem.Dims, run.Problem.Dims + 3, solvers.SolvedDims);
  }
  return built;
}

bool vtkLightDiffusion::ChooseTimeStep(Execution& run)
{
  if (run.Halo)
  {
    // The stable step is the smallest over the owned points of all ranks, as in one piece.
    const ld::Partition& part = run.Halo->GetPartition();
    const ld::Box& box = part.GetLocal(part.GetRank());
    const ld::Box& owned = part.GetOwned(part.GetRank());
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = run.Idle ? 0 : owned.Lo[a] - box.Lo[a];
      hi[a] = run.Idle ? 0 : owned.Hi[a] - box.Lo[a];
    }
    run.Limit = run.Halo->MinAll(
      run.Idle ? std::numeric_limits<double>::infinity() : run.Problem.StabilityLimit(lo, hi));
  }
  else
  {
    run.Limit = run.Problem.StabilityLimit();
  }
  this->LastStabilityLimit = run.Limit;
  run.Dt = 0.0;
  const std::string invalid = this->Settings.ChooseTimeStep(run.Limit, run.Dt);
  if (!invalid.empty())
  {
    vtkErrorMacro(<< invalid);
    return false;
  }
  this->LastTimeStep = run.Dt;
  return true;
}

ld::SourceSummary vtkLightDiffusion::MeasureSources(Execution& run)
{
  // Distributed: each point counts on its owner only, and the solvers get the global extent of
  // the sources and the global scale.
  ld::Box local, owned;
  if (run.Halo)
  {
    const ld::Partition& part = run.Halo->GetPartition();
    local = part.GetLocal(part.GetRank());
    owned = part.GetOwned(part.GetRank());
  }
  else
  {
    std::copy(run.Problem.Dims, run.Problem.Dims + 3, owned.Hi);
  }
  ld::SourceSummary summary = ld::SourceSummary::Measure(run.Problem, local, owned);
  if (run.Halo)
  {
    run.Halo->SumAll(summary.Sums, 2);
    for (int a = 0; a < 3; ++a)
    {
      summary.Lo[a] = run.Halo->MinAll(summary.Lo[a]);
      summary.Hi[a] = run.Halo->MaxAll(summary.Hi[a]);
    }
    summary.Maximum = run.Halo->MaxAll(summary.Maximum);
  }
  return summary;
}

bool vtkLightDiffusion::RunSolver(Execution& run)
{
  this->UpdateProgress(0.0);
  if (run.Halo)
  {
    run.Halo->ResetCounters();
  }
  vtkLightDiffusionSolvers& solvers = this->Internal->Solvers;
  ld::RunResult& result = run.Result;
  if (this->Settings.Solver == SOLVER_STEADY_STATE)
  {
    if (!solvers.RunSteadyState(this, run.Solver, this->Settings, run.Dims, result))
    {
      return false;
    }
    this->TotalIterationsRun += result.Iterations;
  }
  else if (this->Settings.Solver == SOLVER_TIME_STEPPING)
  {
    if (!solvers.RunTimeStepping(
          this, run.Solver, this->Settings, run.Target, run.Timed, result, run.IterationsThisCall))
    {
      return false;
    }
    this->TotalIterationsRun += run.IterationsThisCall;
  }
  else
  {
    vtkErrorMacro("Unknown Solver " << this->Settings.Solver << ".");
    return false;
  }
  this->LastIterations = result.Iterations;
  this->LastRelativeChange = result.RelativeChange;
  this->LastPointUpdates = result.PointUpdates;
  this->LastStateBytes = run.Solver->GetStateBytes();
  if (run.Halo)
  {
    this->GatherTotals(run);
  }
  return true;
}

void vtkLightDiffusion::GatherTotals(Execution& run)
{
  // Summaries over all ranks: the work and memory of all of them, the slowest one's time.
  vtkLightDiffusionHalo* halo = run.Halo;
  this->LastBytesSentPerIteration =
    static_cast<double>(halo->GetStateBytesSent()) / std::max(1, run.IterationsThisCall);
  double totals[3] = { static_cast<double>(run.Result.PointUpdates),
    static_cast<double>(this->LastStateBytes), static_cast<double>(halo->GetStateBytesSent()) };
  halo->SumAll(totals, 3);
  this->Internal->ExchangeSeconds = halo->MaxAll(halo->GetExchangeSeconds());
  run.Result.PointUpdates = static_cast<std::int64_t>(totals[0]);
  this->LastStateBytes = static_cast<vtkIdType>(totals[1]);
  this->Internal->BytesExchanged = totals[2];
  run.WallTime = halo->MaxAll(
    std::chrono::duration<double>(std::chrono::steady_clock::now() - run.Start).count());
}

bool vtkLightDiffusion::WriteFields(Execution& run)
{
  // Interpolated back to the input grid when solved on a coarser one, or cut from the local box
  // to this rank's piece when distributed.
  const vtkLightDiffusionSolvers& solvers = this->Internal->Solvers;
  ld::Solution::Layout layout;
  layout.Part = run.Halo ? &run.Halo->GetPartition() : nullptr;
  layout.Factor = solvers.Factor;
  std::copy(solvers.SolvedDims, solvers.SolvedDims + 3, layout.Solved);
  std::copy(run.Dims, run.Dims + 3, layout.Dims);
  const bool written = vtkLightDiffusionOutput::WriteSolution(
    this, *run.Solver, layout, this->Settings.ComputeIrradiance, run.Input, run.Output);
  if (!this->Settings.ComputeBrightness)
  {
    return written;
  }
  vtkFloatArray* fluence = written
    ? vtkFloatArray::SafeDownCast(run.Output->GetPointData()->GetArray("Fluence"))
    : nullptr;
  double peak = fluence && fluence->GetNumberOfTuples() ? fluence->GetRange(0)[1] : 0.0;
  if (run.Halo)
  {
    // Every rank scales by the global peak, as a serial run would; a rank whose output failed
    // still takes part, so that none waits for it.
    double global = peak;
    this->Controller->AllReduce(&peak, &global, 1, vtkCommunicator::MAX_OP);
    peak = global;
  }
  if (fluence)
  {
    vtkLightDiffusionOutput::WriteBrightness(
      fluence, peak, this->Settings.BrightnessDecades, run.Output);
  }
  return written;
}

void vtkLightDiffusion::WriteRegion(Execution& run)
{
  const ld::Settings& s = this->Settings;
  vtkFieldData* fd = run.Output->GetFieldData();
  if (s.DiffusionMode == DIFFUSION_GRADIENT)
  {
    vtkLightDiffusionOutput::SetValue(
      fd, "LightDiffusionGradientContrast", this->LastGradientContrast);
  }
  if (s.UsesAutomaticMedium())
  {
    vtkLightDiffusionOutput::SetValue(fd, "LightDiffusionSeedValue", this->LastSeedValue);
    vtkLightDiffusionOutput::SetValue(fd, "LightDiffusionEdgeValue", this->LastEdgeValue);
    vtkLightDiffusionOutput::SetValue(fd, "LightDiffusionNoiseGradient", this->LastNoiseGradient);
    vtkLightDiffusionOutput::SetValue(fd, "LightDiffusionEdgeGradient", this->LastEdgeGradient);
  }
  if (!(s.RegionThreshold > 0.0))
  {
    return;
  }
  // The diagnostics recompute D from the scalars in the modes where it is a function of them.
  std::vector<double> scalars;
  const bool diagnosed =
    s.DiffusionMode == DIFFUSION_GRADIENT || s.DiffusionMode == DIFFUSION_CONSTANT;
  const bool haveScalars = diagnosed &&
    vtkLightDiffusionInputs::ReadOptionalScalars(run.Input,
      this->GetInputArrayToProcess(ld::Settings::InputScalars, run.InputVector), scalars);
  int dims[3], extent[6];
  run.Input->GetDimensions(dims);
  run.Input->GetExtent(extent);
  const int corner[3] = { extent[0], extent[2], extent[4] };
  vtkFloatArray* fluence =
    vtkFloatArray::SafeDownCast(run.Output->GetPointData()->GetArray("Fluence"));
  // Relays re-solve the medium the solver holds, when it is the output's grid and whole, on
  // the run's backend (a host double solve of a CT takes seconds per relay).
  vtkLightDiffusionSolvers& solvers = this->Internal->Solvers;
  const ld::Solver* solver = solvers.GetSolver();
  ld::Region::RelayMedium relay;
  if (solver && !solver->IsDistributed() && solvers.Factor == 1 &&
    s.RegionScale == static_cast<int>(ld::Region::Scale::Local) && s.RegionRelays > 0)
  {
    relay.Medium = &solver->GetProblem();
    relay.Backend = solvers.GetRelaySolver(s);
    relay.Tolerance = vtkLightDiffusionSolvers::RelayTolerance(s);
  }
  const ld::Region::Analysis analysis = ld::Region::Analyze(fluence->GetPointer(0), dims,
    run.Input->GetSpacing(), haveScalars ? scalars.data() : nullptr,
    vtkLightDiffusionInputs::ContinuousIndices(run.Input, run.Seeds, corner), s,
    this->LastGradientContrast, relay);
  if (s.RegionScale == static_cast<int>(ld::Region::Scale::Local) && s.RegionRelays > 0)
  {
    vtkLightDiffusionOutput::SetValue(fd, "LightDiffusionRegionRelays", analysis.Relays.Relays);
  }
  if (!analysis.Relays.Error.empty())
  {
    vtkWarningMacro(<< "A region relay failed (the region stops before it): "
                    << analysis.Relays.Error);
  }
  vtkLightDiffusionOutput::WriteRegion(analysis, run.Output);
}

void vtkLightDiffusion::WriteFieldData(Execution& run)
{
  const ld::RunResult& result = run.Result;
  if (run.Timed)
  {
    run.Output->GetInformation()->Set(
      vtkDataObject::DATA_TIME_STEP(), static_cast<double>(result.Iterations));
  }
  if (vtkTable* history = vtkTable::GetData(run.OutputVector, 1))
  {
    // Distributed, the rows are global already: one rank holds them, or views would merge a
    // copy from every rank.
    const bool holder = !run.Halo || run.Halo->GetPartition().GetRank() == 0;
    history->Initialize();
    if (this->Settings.ComputeHistory && holder)
    {
      vtkLightDiffusionOutput::WriteHistory(this->Internal->Solvers.History, history);
    }
  }
  this->LastWallTime = run.Halo
    ? run.WallTime
    : std::chrono::duration<double>(std::chrono::steady_clock::now() - run.Start).count();
  vtkFieldData* fd = run.Output->GetFieldData();
  auto value = [fd](const char* name, double v) { vtkLightDiffusionOutput::AddValue(fd, name, v); };
  auto text = [fd](const char* name, const std::string& v) {
    vtkLightDiffusionOutput::AddString(fd, name, v);
  };
  if (run.Halo)
  {
    value("LightDiffusionRanks", this->LastNumberOfRanks);
    value("LightDiffusionGhostLayers", this->Settings.GhostLayers);
    value("LightDiffusionBytesExchanged", this->Internal->BytesExchanged);
    value("LightDiffusionExchangeTime", this->Internal->ExchangeSeconds);
  }
  const bool steady = this->Settings.Solver == SOLVER_STEADY_STATE;
  value("LightDiffusionIterations", result.Iterations);
  // What this execution ran: less than the above where it continued a cached state.
  value("LightDiffusionIterationsRun", steady ? result.Iterations : run.IterationsThisCall);
  value("LightDiffusionTimeStep", run.Dt);
  value("LightDiffusionTau",
    this->Settings.Solver == SOLVER_TIME_STEPPING ? result.Iterations * run.Dt
                                                  : std::numeric_limits<double>::infinity());
  value("LightDiffusionStabilityLimit", run.Limit);
  value("LightDiffusionRelativeChange", result.RelativeChange);
  value("LightDiffusionConverged", result.Converged ? 1 : 0);
  value("LightDiffusionAborted", result.Aborted ? 1 : 0);
  value("LightDiffusionPointUpdates", static_cast<double>(result.PointUpdates));
  value("LightDiffusionStateBytes", static_cast<double>(this->LastStateBytes));
  value("LightDiffusionSeedsUsed", static_cast<double>(run.SeedsUsed));
  value("LightDiffusionResolutionFactor", this->Internal->Solvers.Factor);
  value("LightDiffusionWallTime", this->LastWallTime);
  text("LightDiffusionBackend", this->LastBackend);
  text("LightDiffusionDevice", this->LastDevice);
  if (!this->LastStepKernel.empty())
  {
    text("LightDiffusionStepKernel", this->LastStepKernel);
  }
  text(
    "LightDiffusionSolver", steady ? "steady state (conjugate gradients)" : "time stepping (FTCS)");
}

void vtkLightDiffusion::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Backend: " << this->Settings.Backend << "\n";
  os << indent << "Device: \"" << this->Settings.Device << "\"\n";
  os << indent << "StepKernel: \"" << this->Settings.StepKernel << "\"\n";
  os << indent << "Precision: " << this->Settings.Precision
     << (this->Settings.Precision == PRECISION_SINGLE      ? " (single)"
            : this->Settings.Precision == PRECISION_DOUBLE ? " (double)"
            : this->Settings.Precision == PRECISION_HALF   ? " (half storage)"
                                                           : " (unknown)")
     << "\n";
  os << indent << "DiffusionMode: " << this->Settings.DiffusionMode << "\n";
  os << indent << "DiffusionCoefficient: " << this->Settings.DiffusionCoefficient << "\n";
  os << indent << "GradientContrast: " << this->Settings.GradientContrast << "\n";
  os << indent << "DiffusionPoints: " << this->GetNumberOfDiffusionPoints() << "\n";
  os << indent << "AbsorptionMode: " << this->Settings.AbsorptionMode << "\n";
  os << indent << "Albedo: " << this->Settings.Albedo << "\n";
  os << indent << "AbsorptionCoefficient: " << this->Settings.AbsorptionCoefficient << "\n";
  os << indent << "AbsorptionPoints: " << this->GetNumberOfAbsorptionPoints() << "\n";
  os << indent << "SourceRadius: " << this->Settings.SourceRadius << "\n";
  os << indent << "SourceStrength: " << this->Settings.SourceStrength << "\n";
  os << indent << "EmissionMode: " << this->Settings.EmissionMode << "\n";
  os << indent << "TimeStepMode: " << this->Settings.TimeStepMode << "\n";
  os << indent << "TimeStepFraction: " << this->Settings.TimeStepFraction << "\n";
  os << indent << "TimeStep: " << this->Settings.TimeStep << "\n";
  os << indent << "BoundaryCondition: " << this->Settings.BoundaryCondition << "\n";
  os << indent << "Solver: " << this->Settings.Solver << "\n";
  os << indent << "Preconditioner: " << this->Settings.Preconditioner << "\n";
  os << indent << "ResolutionFactor: " << this->Settings.ResolutionFactor << "\n";
  os << indent << "NumberOfIterations: " << this->Settings.NumberOfIterations << "\n";
  os << indent << "ConvergenceTolerance: " << this->Settings.ConvergenceTolerance << "\n";
  os << indent << "ConvergenceCheckInterval: " << this->Settings.ConvergenceCheckInterval << "\n";
  os << indent << "ComputeIrradiance: " << this->Settings.ComputeIrradiance << "\n";
  os << indent << "ComputeBrightness: " << this->Settings.ComputeBrightness << "\n";
  os << indent << "BrightnessDecades: " << this->Settings.BrightnessDecades << "\n";
  os << indent << "UseInitialFluence: " << this->Settings.UseInitialFluence << "\n";
  os << indent << "Controller: " << this->Controller << "\n";
  os << indent << "GhostLayers: " << this->Settings.GhostLayers << "\n";
  os << indent << "LastNumberOfRanks: " << this->LastNumberOfRanks << "\n";
  os << indent << "RegionThreshold: " << this->Settings.RegionThreshold << "\n";
  os << indent << "RegionScale: " << this->Settings.RegionScale << "\n";
  os << indent << "RegionDecades: " << this->Settings.RegionDecades << "\n";
  os << indent << "RegionDecay: " << this->Settings.RegionDecay << "\n";
  os << indent << "RegionRelays: " << this->Settings.RegionRelays << "\n";
  os << indent << "AutomaticContrast: " << this->Settings.AutomaticContrast << "\n";
  os << indent << "AutomaticAbsorption: " << this->Settings.AutomaticAbsorption << "\n";
  os << indent << "AutomaticRadius: " << this->Settings.AutomaticRadius << "\n";
  os << indent << "SeedLabelArray: \"" << this->Settings.SeedLabelArray << "\"\n";
  os << indent << "LastGradientContrast: " << this->LastGradientContrast << "\n";
  os << indent << "LastIterations: " << this->LastIterations << "\n";
  os << indent << "LastTimeStep: " << this->LastTimeStep << "\n";
  os << indent << "LastStabilityLimit: " << this->LastStabilityLimit << "\n";
  os << indent << "LastBackend: " << this->LastBackend << "\n";
  os << indent << "LastDevice: " << this->LastDevice << "\n";
  os << indent << "LastStepKernel: " << this->LastStepKernel << "\n";
}
