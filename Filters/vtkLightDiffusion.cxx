// SPDX-License-Identifier: BSD-3-Clause
#include "vtkLightDiffusion.h"

#include "ldAutoContrast.h"
#include "ldCoarsening.h"
#include "ldMedium.h"
#include "ldMediumBuilder.h"
#include "ldOpenCLSolver.h"
#include "ldProblem.h"
#include "ldReferenceSolver.h"
#include "ldSources.h"
#include "ldTransferFunction.h"
#include "vtkLightDiffusionHalo.h"

#include "vtkCellData.h"
#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkIdTypeArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkIntArray.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkPointSet.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkStringArray.h"
#include "vtkTable.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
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
    Same(vtkLightDiffusion::ABSORPTION_TRANSFER_FUNCTION, ld::Settings::AbsorptionTransferFunction) &&
    Same(vtkLightDiffusion::ABSORPTION_ARRAY, ld::Settings::AbsorptionArray) &&
    Same(vtkLightDiffusion::EMISSION_IMPULSE, ld::Settings::EmissionImpulse) &&
    Same(vtkLightDiffusion::TIME_STEP_EXPLICIT, ld::Settings::TimeStepModeExplicit) &&
    Same(vtkLightDiffusion::SOLVER_STEADY_STATE, ld::Settings::SolverSteadyState) &&
    Same(vtkLightDiffusion::BOUNDARY_REFLECTIVE, ld::Settings::BoundaryReflective),
  "vtkLightDiffusion's enumerations must match ld::Settings'");

struct vtkLightDiffusion::Internals
{
  // Kept across executions: the OpenCL context, compiled programs and buffers are reused
  // while the grid does not change.
  std::unique_ptr<ld::OpenCLSolver> OpenCL;
  std::unique_ptr<ld::ReferenceSolver> Reference;

  // The state a later request may continue from (time stepping): the solver that holds it,
  // and what it was computed from. ParaView re-executes upstream filters on every time change,
  // so the key uses the arrays' MTimes, not the input object's.
  ld::Solver* Active = nullptr;
  std::vector<vtkMTimeType> Key;
  vtkIdType SeedsUsed = 0;
  double InjectedRate = 0.0;   // energy per unit tau (continuous)
  double InjectedAtStart = 0.0; // energy at tau = 0 (impulse and initial fluence)
  double Absorbed = 0.0, Outflow = 0.0;
  int Factor = 1;        // resolution factor of the cached state
  int SolvedDims[3] = { 1, 1, 1 };
  vtkSmartPointer<vtkTable> History;
  double BytesExchanged = 0.0;  // by all ranks in the last execution
  double ExchangeSeconds = 0.0; // the slowest rank's time in exchanges
  // Distributed runs: the partition and the exchange, rebuilt when the pieces change.
  std::unique_ptr<vtkLightDiffusionHalo> Halo;
};

namespace
{
bool IsFiniteNonNegative(double v)
{
  return std::isfinite(v) && v >= 0.0;
}

template <typename T>
void AddFieldValue(vtkFieldData* fd, const char* name, T value)
{
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  a->InsertNextValue(static_cast<double>(value));
  fd->AddArray(a);
}

void AddFieldString(vtkFieldData* fd, const char* name, const std::string& value)
{
  vtkNew<vtkStringArray> a;
  a->SetName(name);
  a->InsertNextValue(value);
  fd->AddArray(a);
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

void vtkLightDiffusion::AddDiffusionPoint(double scalar, double d)
{
  this->Settings.DiffusionTF.AddPoint(scalar, d);
  this->Modified();
}

void vtkLightDiffusion::RemoveAllDiffusionPoints()
{
  if (this->Settings.DiffusionTF.GetNumberOfPoints() > 0)
  {
    this->Settings.DiffusionTF.Clear();
    this->Modified();
  }
}

int vtkLightDiffusion::GetNumberOfDiffusionPoints() const
{
  return static_cast<int>(this->Settings.DiffusionTF.GetNumberOfPoints());
}

void vtkLightDiffusion::AddAbsorptionPoint(double scalar, double ka)
{
  this->Settings.AbsorptionTF.AddPoint(scalar, ka);
  this->Modified();
}

void vtkLightDiffusion::RemoveAllAbsorptionPoints()
{
  if (this->Settings.AbsorptionTF.GetNumberOfPoints() > 0)
  {
    this->Settings.AbsorptionTF.Clear();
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
  this->Modified();
}

int vtkLightDiffusion::FillInputPortInformation(int port, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), port == 0 ? "vtkImageData" : "vtkPointSet");
  if (port == 1)
  {
    // Required unless an initial fluence is given; RequestData says which is missing.
    info->Set(vtkAlgorithm::INPUT_IS_OPTIONAL(), 1);
  }
  return 1;
}

int vtkLightDiffusion::FillOutputPortInformation(int port, vtkInformation* info)
{
  info->Set(vtkDataObject::DATA_TYPE_NAME(), port == 0 ? "vtkImageData" : "vtkTable");
  return 1;
}

namespace
{
int AutomaticIterations(const int dims[3])
{
  const double half = 0.5 * std::max({ dims[0], dims[1], dims[2] });
  return static_cast<int>(std::min(1e8, std::max(100.0, std::ceil(half * half))));
}
}

int vtkLightDiffusion::RequestInformation(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  if (!this->Superclass::RequestInformation(request, inputVector, outputVector))
  {
    return 0;
  }
  // The history table is not an image: the executive copied the extent to it.
  outputVector->GetInformationObject(1)->Remove(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT());
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  outInfo->Remove(vtkStreamingDemandDrivenPipeline::TIME_STEPS());
  outInfo->Remove(vtkStreamingDemandDrivenPipeline::TIME_RANGE());
  if (this->Settings.IterationsPerTimeStep > 0 && this->Settings.Solver == SOLVER_TIME_STEPPING)
  {
    int whole[6];
    inputVector[0]->GetInformationObject(0)->Get(
      vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
    const int dims[3] = { whole[1] - whole[0] + 1, whole[3] - whole[2] + 1, whole[5] - whole[4] + 1 };
    const int last = this->Settings.NumberOfIterations > 0 ? this->Settings.NumberOfIterations : AutomaticIterations(dims);
    std::vector<double> steps;
    for (long long it = 0; it < last; it += this->Settings.IterationsPerTimeStep)
    {
      steps.push_back(static_cast<double>(it));
    }
    steps.push_back(static_cast<double>(last));
    outInfo->Set(vtkStreamingDemandDrivenPipeline::TIME_STEPS(), steps.data(),
      static_cast<int>(steps.size()));
    const double range[2] = { 0.0, static_cast<double>(last) };
    outInfo->Set(vtkStreamingDemandDrivenPipeline::TIME_RANGE(), range, 2);
  }
  return 1;
}

namespace
{
// Several ranks, each asked for its own piece: the distributed mode.
bool IsDistributed(vtkMultiProcessController* controller, vtkInformation* outInfo)
{
  return controller && controller->GetNumberOfProcesses() > 1 && outInfo &&
    outInfo->Has(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES()) &&
    outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES()) > 1;
}
}

int vtkLightDiffusion::RequestUpdateExtent(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  // The stencil couples every point to its neighbours, so a serial run needs the whole grid;
  // a distributed one its own piece, the rest coming from the neighbours' ghost exchanges.
  // All seeds are needed wherever they are.
  vtkInformation* imageInfo = inputVector[0]->GetInformationObject(0);
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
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
  }
  return 1;
}

namespace
{
// Copies a single-component point array to doubles; returns the count of non-finite values.
vtkIdType CopyToDouble(vtkDataArray* array, std::vector<double>& out)
{
  const vtkIdType n = array->GetNumberOfTuples();
  out.resize(static_cast<std::size_t>(n));
  vtkIdType bad = 0;
  for (vtkIdType i = 0; i < n; ++i)
  {
    out[i] = array->GetComponent(i, 0);
    bad += std::isfinite(out[i]) ? 0 : 1;
  }
  return bad;
}
}

namespace
{
// The seeds in continuous index coordinates of `image`'s grid, from its lower corner `corner`;
// NaN for a seed with a non-finite coordinate, which the core counts as invalid.
ld::SeedIndices ContinuousIndices(vtkImageData* image, vtkPointSet* seeds, const int corner[3])
{
  const vtkIdType count = seeds ? seeds->GetNumberOfPoints() : 0;
  ld::SeedIndices indices(static_cast<std::size_t>(count));
  for (vtkIdType s = 0; s < count; ++s)
  {
    double x[3], ijk[3];
    seeds->GetPoint(s, x);
    if (!(std::isfinite(x[0]) && std::isfinite(x[1]) && std::isfinite(x[2])))
    {
      indices[s].fill(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    image->TransformPhysicalPointToContinuousIndex(x, ijk);
    for (int a = 0; a < 3; ++a)
    {
      indices[s][a] = ijk[a] - corner[a];
    }
  }
  return indices;
}
}

namespace
{
// A single-component point array as floats, with the count of negative or non-finite values,
// for the core to judge (ld::MediumBuilder).
ld::PointField ReadPointField(vtkDataArray* array, vtkIdType numPoints)
{
  ld::PointField field;
  field.Selected = array != nullptr;
  if (!array)
  {
    return field;
  }
  field.Name = array->GetName() ? array->GetName() : "(unnamed)";
  field.Usable = array->GetNumberOfComponents() == 1 && array->GetNumberOfTuples() == numPoints;
  if (!field.Usable)
  {
    return field;
  }
  field.Values.resize(static_cast<std::size_t>(numPoints));
  for (vtkIdType i = 0; i < numPoints; ++i)
  {
    const double v = array->GetComponent(i, 0);
    field.Invalid += IsFiniteNonNegative(v) ? 0 : 1;
    field.Values[i] = static_cast<float>(v);
  }
  return field;
}
}

int vtkLightDiffusion::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  // Regions and seed labels (vtkLightDiffusionRegions.cxx): with a seed label array, one inner
  // run per label, assembled there; the solve below is then that of each inner run.
  if (!this->CheckRegionSettings())
  {
    return 0;
  }
  if (!this->Settings.SeedLabelArray.empty())
  {
    if (IsDistributed(this->Controller, outputVector->GetInformationObject(0)))
    {
      vtkErrorMacro("SeedLabelArray is not supported on several ranks yet (each label's inner "
                    "run would see only this rank's piece): run serially.");
      return 0;
    }
    return this->RequestDataPerLabel(inputVector, outputVector);
  }
  const auto start = std::chrono::steady_clock::now();
  vtkImageData* input = vtkImageData::GetData(inputVector[0]);
  vtkPointSet* seeds = vtkPointSet::GetData(inputVector[1]);
  vtkImageData* output = vtkImageData::GetData(outputVector);
  this->LastIterations = 0;
  this->LastRelativeChange = -1.0;
  if (!input || !output)
  {
    vtkErrorMacro("The input on port 0 must be a vtkImageData.");
    return 0;
  }
  if (!seeds && !this->Settings.UseInitialFluence)
  {
    vtkErrorMacro("No seed points: connect a vtkPointSet (for example a Point Cloud) to port 1.");
    return 0;
  }

  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  this->LastNumberOfRanks = 1;
  this->LastBytesSentPerIteration = 0.0;

  // Before the seeds may be replaced by their gathered copy.
  const vtkMTimeType seedsTime = seeds ? seeds->GetMTime() : 0;
  // The input arrays the scene reads (indices of SetInputArrayToProcess): scalars, D, Ka,
  // initial fluence.
  const bool uses[4] = { this->Settings.DiffusionMode == DIFFUSION_GRADIENT ||
      this->Settings.DiffusionMode == DIFFUSION_TRANSFER_FUNCTION || this->Settings.AutomaticAbsorption ||
      this->Settings.AbsorptionMode == ABSORPTION_TRANSFER_FUNCTION,
    this->Settings.DiffusionMode == DIFFUSION_ARRAY, this->Settings.AbsorptionMode == ABSORPTION_ARRAY,
    this->Settings.UseInitialFluence };

  // --- Pieces (several ranks) -------------------------------------------------------------
  // Distributed, this rank builds its problem on its local box (its owned points and the
  // ghost layers around them), from arrays exchanged with the owners, and sees every seed.
  int whole[6];
  input->GetExtent(whole);
  vtkLightDiffusionHalo* halo = nullptr;
  vtkSmartPointer<vtkImageData> localImage;
  vtkSmartPointer<vtkPolyData> allSeeds;
  vtkDataArray* localArrays[4] = { nullptr, nullptr, nullptr, nullptr };
  bool idle = false; // a rank that owns no points still takes part in every collective
  if (IsDistributed(this->Controller, outInfo))
  {
    vtkMultiProcessController* controller = this->Controller;
    const int ranks = controller->GetNumberOfProcesses();
    const int rank = controller->GetLocalProcessId();
    inputVector[0]->GetInformationObject(0)->Get(
      vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
    int mine[6];
    input->GetExtent(mine);
    if (input->GetNumberOfPoints() == 0)
    {
      mine[0] = mine[2] = mine[4] = 0;
      mine[1] = mine[3] = mine[5] = -1;
    }
    std::vector<int> extents(6 * static_cast<std::size_t>(ranks));
    controller->AllGather(mine, extents.data(), 6);
    if (!this->Internal->Halo)
    {
      this->Internal->Halo.reset(new vtkLightDiffusionHalo(controller));
    }
    halo = this->Internal->Halo.get();
    const ld::Partition::Layout layout =
      halo->GetEditablePartition().Compute(extents, whole, rank, this->Settings.GhostLayers);
    if (layout == ld::Partition::Layout::Invalid)
    {
      vtkErrorMacro("Cannot split the work over " << ranks << " ranks: "
                                                  << halo->GetPartition().GetError() << ".");
      return 0;
    }
    if (layout == ld::Partition::Layout::Replicated)
    {
      // Every rank holds the whole image: each solves it alone.
      halo = nullptr;
      input->GetExtent(whole);
    }
  }
  if (halo)
  {
    if (this->Settings.ResolutionFactor > 1 || this->Settings.RegionThreshold > 0.0 || this->Settings.AutomaticContrast ||
      this->Settings.AutomaticAbsorption)
    {
      vtkErrorMacro("On several ranks, ResolutionFactor must be 1 and RegionThreshold, "
                    "AutomaticContrast and AutomaticAbsorption off (coarse grids, regions and the "
                    "automatic medium are computed on one process): change them, or run serially.");
      return 0;
    }
    if (this->Settings.Precision == PRECISION_HALF && this->Settings.Backend == BACKEND_OPENCL)
    {
      // Half storage scales D and Ka by their maxima, which would be each rank's own.
      vtkErrorMacro("Precision = Half is not supported on several ranks yet: use Single.");
      return 0;
    }
    vtkMultiProcessController* controller = this->Controller;
    const ld::Partition& part = halo->GetPartition();
    const int rank = part.GetRank();
    this->LastNumberOfRanks = part.GetNumberOfRanks();
    const ld::Box& box = part.GetLocal(rank);
    idle = box.IsEmpty();
    int localExtent[6];
    for (int a = 0; a < 3; ++a)
    {
      localExtent[2 * a] = whole[2 * a] + box.Lo[a];
      localExtent[2 * a + 1] = whole[2 * a] + box.Hi[a] - 1;
    }
    localImage = vtkSmartPointer<vtkImageData>::New();
    int standIn[6] = { 0, 0, 0, 0, 0, 0 }; // one point, for a rank that owns none
    localImage->SetExtent(idle ? standIn : localExtent);
    localImage->SetOrigin(input->GetOrigin());
    localImage->SetSpacing(input->GetSpacing());
    localImage->SetDirectionMatrix(input->GetDirectionMatrix());

    // The arrays the medium and the initial fluence are built from, over the local box.
    const vtkIdType piecePoints = input->GetNumberOfPoints();
    for (int index = 0; index < 4; ++index)
    {
      if (!uses[index])
      {
        continue;
      }
      vtkDataArray* array = this->GetInputArrayToProcess(index, inputVector);
      if (!array && index == 0)
      {
        array = input->GetPointData()->GetScalars();
      }
      const bool usable = piecePoints == 0 ||
        (array && array->GetNumberOfComponents() == 1 && array->GetNumberOfTuples() == piecePoints);
      if (!halo->AllTrue(usable))
      {
        if (!usable)
        {
          vtkErrorMacro("Input array " << index << (array ? " is not a single-component point array" : " is missing")
                                       << " on the piece of rank " << rank
                                       << ": select a single-component point array of the image.");
        }
        else
        {
          vtkErrorMacro("Another rank has no usable input array " << index << ".");
        }
        return 0;
      }
      std::vector<double> values(static_cast<std::size_t>(piecePoints));
      for (vtkIdType i = 0; i < piecePoints; ++i)
      {
        values[i] = array->GetComponent(i, 0);
      }
      std::vector<double> exchanged;
      halo->ExchangeField(values.data(), 1, exchanged);
      vtkNew<vtkDoubleArray> field;
      field->SetName(array && array->GetName() ? array->GetName() : "LightDiffusionInput");
      field->SetNumberOfTuples(localImage->GetNumberOfPoints());
      if (!idle)
      {
        std::copy(exchanged.begin(), exchanged.end(), field->GetPointer(0));
      }
      else
      {
        field->FillValue(0.0);
      }
      localImage->GetPointData()->AddArray(field);
      localArrays[index] = field;
    }

    // Every rank sees every seed: the seed input is either the same on all ranks (asked
    // for as one piece) or split among them, and then concatenated.
    std::vector<double> xyz;
    const vtkIdType count = seeds ? seeds->GetNumberOfPoints() : 0;
    for (vtkIdType i = 0; i < count; ++i)
    {
      double x[3];
      seeds->GetPoint(i, x);
      xyz.insert(xyz.end(), x, x + 3);
    }
    const vtkIdType sent = 3 * count;
    std::vector<vtkIdType> lengths(static_cast<std::size_t>(part.GetNumberOfRanks()));
    controller->AllGather(&sent, lengths.data(), 1);
    std::vector<vtkIdType> offsets(lengths.size(), 0);
    for (std::size_t r = 1; r < lengths.size(); ++r)
    {
      offsets[r] = offsets[r - 1] + lengths[r - 1];
    }
    std::vector<double> every(static_cast<std::size_t>(offsets.back() + lengths.back()) + 1);
    controller->AllGatherV(xyz.data(), every.data(), sent, lengths.data(), offsets.data());
    bool same = true;
    for (std::size_t r = 1; r < lengths.size() && same; ++r)
    {
      same = lengths[r] == lengths[0] &&
        std::equal(every.begin() + offsets[r], every.begin() + offsets[r] + lengths[r], every.begin());
    }
    const vtkIdType total = same ? lengths[0] : offsets.back() + lengths.back();
    vtkNew<vtkPoints> points;
    points->SetDataTypeToDouble();
    points->SetNumberOfPoints(total / 3);
    for (vtkIdType i = 0; i < total / 3; ++i)
    {
      points->SetPoint(i, &every[3 * i]);
    }
    allSeeds = vtkSmartPointer<vtkPolyData>::New();
    allSeeds->SetPoints(points);
    if (seeds)
    {
      seeds = allSeeds;
    }
  }
  vtkImageData* image = localImage ? localImage.Get() : input;
  // Distributed, a step that failed on one rank fails on all, so that none waits in a
  // collective for it; the failed rank gave its own error, the others say why they stop.
  auto agree = [&](bool ok, const char* what) {
    if (halo && !halo->AllTrue(ok))
    {
      if (ok)
      {
        vtkErrorMacro("Another rank could not " << what << " (see its error).");
      }
      return false;
    }
    return ok;
  };
  // The C++ backend, when OpenCL is missing, too small, or not used on another rank.
  auto useReference = [&]() {
    if (!this->Internal->Reference)
    {
      this->Internal->Reference.reset(new ld::ReferenceSolver);
    }
    return this->Internal->Reference.get();
  };
  auto arrayToProcess = [&](int index) -> vtkDataArray* {
    return localImage ? localArrays[index] : this->GetInputArrayToProcess(index, inputVector);
  };

  int extent[6];
  image->GetExtent(extent);
  ld::Problem problem;
  for (int a = 0; a < 3; ++a)
  {
    problem.Dims[a] = extent[2 * a + 1] - extent[2 * a] + 1;
  }
  if (!halo &&
    (problem.Dims[0] < 1 || problem.Dims[1] < 1 || problem.Dims[2] < 1 ||
      input->GetNumberOfPoints() == 0))
  {
    vtkErrorMacro("The input image is empty: there are no points to diffuse light through.");
    return 0;
  }
  image->GetSpacing(problem.Spacing);
  for (int a = 0; a < 3; ++a)
  {
    if (!(std::isfinite(problem.Spacing[a]) && problem.Spacing[a] > 0.0))
    {
      vtkErrorMacro("The input spacing along axis " << a << " is " << problem.Spacing[a]
                                                    << "; it must be finite and positive.");
      return 0;
    }
  }
  const vtkIdType numPoints = image->GetNumberOfPoints();
  // The grid the iteration counts refer to: the whole one, the same on every rank.
  const int dims[3] = { whole[1] - whole[0] + 1, whole[3] - whole[2] + 1, whole[5] - whole[4] + 1 };
  problem.BoundaryKind =
    this->Settings.BoundaryCondition == BOUNDARY_REFLECTIVE ? ld::Boundary::Reflective : ld::Boundary::Vacuum;

  if (this->Settings.NumberOfIterations < 0)
  {
    vtkErrorMacro("NumberOfIterations is " << this->Settings.NumberOfIterations
                                           << "; it must be >= 0 (0 chooses automatically).");
    return 0;
  }
  if (!IsFiniteNonNegative(this->Settings.ConvergenceTolerance) || this->Settings.ConvergenceCheckInterval < 1 ||
    this->Settings.IterationsPerTimeStep < 0)
  {
    vtkErrorMacro("ConvergenceTolerance must be finite and >= 0, ConvergenceCheckInterval >= 1 "
                  "and IterationsPerTimeStep >= 0.");
    return 0;
  }
  const int iterations =
    this->Settings.NumberOfIterations > 0 ? this->Settings.NumberOfIterations : AutomaticIterations(dims);
  // With time steps, the request says how far to go.
  const bool timed = this->Settings.IterationsPerTimeStep > 0 && this->Settings.Solver == SOLVER_TIME_STEPPING;
  int target = iterations;
  if (timed && outInfo->Has(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP()))
  {
    const double t = outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP());
    target = static_cast<int>(std::min<double>(iterations, std::max(0.0, std::floor(t + 0.5))));
  }

  // What the cached state was computed from: if nothing changed and the request is at or after
  // it, the solver continues instead of starting again from tau = 0.
  std::vector<vtkMTimeType> key = { this->GetMTime(), seedsTime };
  for (int index = 0; index < 4; ++index)
  {
    vtkDataArray* a = uses[index] ? this->GetInputArrayToProcess(index, inputVector) : nullptr;
    key.push_back(a ? a->GetMTime() : 0);
    key.push_back(a ? static_cast<vtkMTimeType>(reinterpret_cast<std::uintptr_t>(a)) : 0);
  }
  if (vtkDataArray* active = input->GetPointData()->GetScalars())
  {
    key.push_back(active->GetMTime());
  }
  for (int a = 0; a < 6; ++a)
  {
    key.push_back(static_cast<vtkMTimeType>(extent[a]));
  }
  for (int a = 0; a < 3; ++a)
  {
    double h[2] = { problem.Spacing[a], input->GetOrigin()[a] };
    vtkMTimeType bits[2];
    std::memcpy(bits, h, sizeof bits);
    key.push_back(bits[0]);
    key.push_back(bits[1]);
  }
  ld::Solver* solver = this->Internal->Active;
  bool resume = this->Settings.Solver == SOLVER_TIME_STEPPING && solver && this->Internal->Key == key &&
    target >= solver->GetIterationsDone();
  if (halo)
  {
    // All ranks continue, or all start again: their states must stay in step.
    resume = halo->AllTrue(resume);
  }
  double limit = this->LastStabilityLimit, dt = this->LastTimeStep;
  vtkIdType seedsUsed = this->Internal->SeedsUsed;

  if (!resume)
  {
  this->Internal->Active = nullptr;
  // Builds this rank's problem; distributed, the ranks then agree that all of them succeeded.
  auto build = [&]() -> bool {
  // --- The medium -------------------------------------------------------------------------
  std::vector<double> scalars;
  if (uses[0])
  {
    vtkDataArray* array = arrayToProcess(0);
    if (!array)
    {
      // ParaView sends an empty array name until the input has been updated once.
      array = image->GetPointData()->GetScalars();
    }
    if (!array)
    {
      vtkErrorMacro("No input scalar array: select a point array of the image as Scalars "
                    "(the diffusion and absorption modes chosen map the scalars to the medium).");
      return 0;
    }
    const char* name = array->GetName() ? array->GetName() : "(unnamed)";
    if (array->GetNumberOfComponents() != 1)
    {
      vtkErrorMacro("The scalar array \"" << name << "\" has " << array->GetNumberOfComponents()
                                          << " components; select a single-component array "
                                             "(or extract one component first).");
      return 0;
    }
    if (array->GetNumberOfTuples() != numPoints)
    {
      vtkErrorMacro("The scalar array \"" << name << "\" is not a point array of the image.");
      return 0;
    }
    if (const vtkIdType bad = CopyToDouble(array, scalars))
    {
      vtkErrorMacro("The scalar array \"" << name << "\" holds " << bad
                                          << " NaN or infinite values; replace them before "
                                             "diffusing (for example with the Calculator).");
      return 0;
    }
  }

  // D or Ka given as point arrays (input array indices 1 and 2), read for their mode only.
  const ld::Settings& settings = this->Settings;
  ld::PointField dArray, kaArray;
  if (settings.DiffusionMode == DIFFUSION_ARRAY)
  {
    dArray = ReadPointField(arrayToProcess(ld::Settings::InputDiffusion), numPoints);
  }
  if (!settings.AutomaticAbsorption && settings.AbsorptionMode == ABSORPTION_ARRAY)
  {
    kaArray = ReadPointField(arrayToProcess(ld::Settings::InputAbsorption), numPoints);
  }
  const int corner[3] = { whole[0], whole[2], whole[4] };
  ld::MediumBuilder::Choice choice;
  choice.GradientContrast = this->LastGradientContrast;
  choice.Estimate.SeedValue = this->LastSeedValue;
  choice.Estimate.EdgeValue = this->LastEdgeValue;
  choice.Estimate.NoiseGradient = this->LastNoiseGradient;
  choice.Estimate.EdgeGradient = this->LastEdgeGradient;
  const std::string invalidMedium = ld::MediumBuilder::Build(settings, scalars.data(),
    ContinuousIndices(image, seeds, corner), dArray, kaArray, problem, choice);
  this->LastGradientContrast = choice.GradientContrast;
  this->LastSeedValue = choice.Estimate.SeedValue;
  this->LastEdgeValue = choice.Estimate.EdgeValue;
  this->LastNoiseGradient = choice.Estimate.NoiseGradient;
  this->LastEdgeGradient = choice.Estimate.EdgeGradient;
  if (!invalidMedium.empty())
  {
    vtkErrorMacro(<< invalidMedium);
    return 0;
  }
  scalars.clear();
  scalars.shrink_to_fit();
  if (settings.UseInitialFluence)
  {
    ld::PointField initial =
      ReadPointField(arrayToProcess(ld::Settings::InputInitialFluence), numPoints);
    const std::string invalid = ld::MediumBuilder::TakeField(
      initial, ld::Settings::InputInitialFluence, "initial fluence", problem.InitialFluence);
    if (!invalid.empty())
    {
      vtkErrorMacro(<< invalid);
      return 0;
    }
  }

  // --- Sources ----------------------------------------------------------------------------
  if (!(std::isfinite(this->Settings.SourceStrength) && this->Settings.SourceStrength > 0.0))
  {
    vtkErrorMacro("SourceStrength is " << this->Settings.SourceStrength << "; it must be finite and > 0.");
    return 0;
  }
  if (!IsFiniteNonNegative(this->Settings.SourceRadius))
  {
    vtkErrorMacro("SourceRadius is " << this->Settings.SourceRadius << "; it must be finite and >= 0.");
    return 0;
  }
  problem.EmissionKind =
    this->Settings.EmissionMode == EMISSION_IMPULSE ? ld::Emission::Impulse : ld::Emission::Continuous;
  const vtkIdType numSeeds = seeds ? seeds->GetNumberOfPoints() : 0;
  vtkIdType seedsOutside = 0, seedsInvalid = 0;
  {
    // Seeds are placed on the whole grid (global indices), so that a ball that crosses
    // pieces has the same voxels and rate on every rank; this rank keeps those in its box.
    const int corner[3] = { whole[0], whole[2], whole[4] };
    ld::Box keep;
    for (int a = 0; a < 3; ++a)
    {
      keep.Lo[a] = extent[2 * a] - whole[2 * a];
      keep.Hi[a] = idle ? keep.Lo[a] : keep.Lo[a] + problem.Dims[a];
    }
    ld::Sources::Placement placed = ld::Sources::Place(ContinuousIndices(image, seeds, corner),
      dims, problem.Spacing, this->Settings.SourceRadius, this->Settings.SourceStrength,
      problem.VoxelVolume(), keep);
    problem.Sources = std::move(placed.Voxels);
    seedsUsed = placed.Used;
    seedsOutside = placed.Outside;
    seedsInvalid = placed.Invalid;
  }
  if (seedsUsed > 0 && (seedsOutside > 0 || seedsInvalid > 0))
  {
    vtkWarningMacro(<< seedsOutside << " of " << numSeeds
                    << " seed points lie outside the image bounds and " << seedsInvalid
                    << " have non-finite coordinates; they are ignored.");
  }
  if (seedsUsed == 0 && !(this->Settings.UseInitialFluence && numSeeds == 0))
  {
    double bounds[6];
    input->GetBounds(bounds);
    vtkErrorMacro("None of the " << numSeeds << " seed points lies inside the image (bounds "
                                 << bounds[0] << ".." << bounds[1] << ", " << bounds[2] << ".."
                                 << bounds[3] << ", " << bounds[4] << ".." << bounds[5]
                                 << "): place at least one seed inside the volume.");
    return 0;
  }

  const std::string invalid = problem.Validate();
  if (!invalid.empty())
  {
    vtkErrorMacro("Invalid problem: " << invalid << ".");
    return 0;
  }
  this->Internal->Factor = this->Settings.ResolutionFactor;
  if (this->Settings.ResolutionFactor > 1)
  {
    problem = ld::Coarsening::Coarsen(problem, this->Settings.ResolutionFactor);
  }
  std::copy(problem.Dims, problem.Dims + 3, this->Internal->SolvedDims);
  return true;
  };
  if (!agree(build(), "set up its piece of the problem"))
  {
    return 0;
  }
  if (idle)
  {
    // Owns no points: a one-point stand-in with nothing to diffuse keeps it in the collectives.
    ld::Problem stand;
    stand.Spacing[0] = problem.Spacing[0];
    stand.Spacing[1] = problem.Spacing[1];
    stand.Spacing[2] = problem.Spacing[2];
    stand.DConstant = 0.0;
    stand.EmissionKind = problem.EmissionKind;
    problem = stand;
  }

  // --- Time step --------------------------------------------------------------------------
  if (halo)
  {
    // The stable step is the smallest over the owned points of all ranks, as in one piece.
    const ld::Partition& part = halo->GetPartition();
    const ld::Box& box = part.GetLocal(part.GetRank());
    const ld::Box& owned = part.GetOwned(part.GetRank());
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = idle ? 0 : owned.Lo[a] - box.Lo[a];
      hi[a] = idle ? 0 : owned.Hi[a] - box.Lo[a];
    }
    limit = halo->MinAll(idle ? std::numeric_limits<double>::infinity()
                              : problem.StabilityLimit(lo, hi));
  }
  else
  {
    limit = problem.StabilityLimit();
  }
  this->LastStabilityLimit = limit;
  dt = 0.0;
  if (this->Settings.TimeStepMode == TIME_STEP_EXPLICIT)
  {
    if (!(std::isfinite(this->Settings.TimeStep) && this->Settings.TimeStep > 0.0))
    {
      vtkErrorMacro("TimeStep is " << this->Settings.TimeStep << "; it must be finite and > 0.");
      return 0;
    }
    if (this->Settings.TimeStep > limit)
    {
      std::ostringstream msg;
      msg << std::setprecision(17) << "The time step " << this->Settings.TimeStep
          << " exceeds the stability limit " << limit
          << " of this medium and spacing; FTCS would be unstable. Use a step <= " << limit
          << " or the fraction-of-limit mode.";
      vtkErrorMacro(<< msg.str());
      return 0;
    }
    dt = this->Settings.TimeStep;
  }
  else
  {
    if (!(this->Settings.TimeStepFraction > 0.0 && this->Settings.TimeStepFraction <= 1.0))
    {
      vtkErrorMacro("TimeStepFraction is " << this->Settings.TimeStepFraction
                                           << "; it must lie in (0, 1].");
      return 0;
    }
    if (!std::isfinite(limit))
    {
      vtkErrorMacro("D is zero everywhere, so nothing can diffuse and there is no stability "
                    "limit to take a fraction of; raise D or give an explicit time step.");
      return 0;
    }
    dt = this->Settings.TimeStepFraction * limit;
  }
  this->LastTimeStep = dt;

  // --- Backend ----------------------------------------------------------------------------
  solver = nullptr;
  if (this->Settings.Backend == BACKEND_OPENCL)
  {
    std::vector<ld::OpenCLDeviceInfo> devices;
    std::string why;
    if (!ld::OpenCLContext::ListDevices(devices, why))
    {
      vtkWarningMacro("OpenCL is not available (" << why
                                                  << "); using the C++ reference backend.");
    }
    else
    {
      if (!this->Internal->OpenCL)
      {
        this->Internal->OpenCL.reset(new ld::OpenCLSolver);
      }
      const auto precision = this->Settings.Precision == PRECISION_DOUBLE
        ? ld::OpenCLSolver::Precision::Double
        : this->Settings.Precision == PRECISION_HALF ? ld::OpenCLSolver::Precision::Half
                                            : ld::OpenCLSolver::Precision::Single;
      const bool configured = this->Internal->OpenCL->Configure(this->Settings.Device, precision);
      if (!configured)
      {
        vtkErrorMacro("OpenCL: " << this->Internal->OpenCL->GetError());
      }
      if (!agree(configured, "set up its OpenCL device"))
      {
        return 0;
      }
      if (!(std::isfinite(this->Settings.DeviceMemoryLimit) && this->Settings.DeviceMemoryLimit >= 0.0))
      {
        vtkErrorMacro("DeviceMemoryLimit is " << this->Settings.DeviceMemoryLimit << "; it must be >= 0 (MiB).");
        return 0;
      }
      this->Internal->OpenCL->SetMemoryLimit(
        static_cast<std::uint64_t>(this->Settings.DeviceMemoryLimit * 1024.0 * 1024.0));
      solver = this->Internal->OpenCL.get();
    }
  }
  else if (this->Settings.Backend != BACKEND_REFERENCE)
  {
    vtkErrorMacro("Unknown Backend " << this->Settings.Backend << ".");
    return 0;
  }
  if (!solver)
  {
    solver = useReference();
  }
  if (this->Settings.Precision == PRECISION_HALF && solver == this->Internal->Reference.get())
  {
    // The reference backend is the test oracle and stays double only; computing more
    // accurately than asked for is a safe fallback, but the memory saving is not there.
    vtkWarningMacro("Precision is Half (storage), which only the OpenCL backend has; the C++ "
                    "reference backend computes in double precision (8 bytes per field and voxel).");
  }
  this->LastBackend = solver->GetBackendName();
  this->LastDevice = solver->GetDeviceName();

  // Energy bookkeeping for the history table, in the caller's units.
  // Distributed: each point counts on its owner only, and the solvers get the global extent
  // of the sources and the global scale.
  ld::Box local, owned;
  if (halo)
  {
    const ld::Partition& part = halo->GetPartition();
    local = part.GetLocal(part.GetRank());
    owned = part.GetOwned(part.GetRank());
  }
  else
  {
    std::copy(problem.Dims, problem.Dims + 3, owned.Hi);
  }
  ld::SourceSummary summary = ld::SourceSummary::Measure(problem, local, owned);
  if (halo)
  {
    halo->SumAll(summary.Sums, 2);
    for (int a = 0; a < 3; ++a)
    {
      summary.Lo[a] = halo->MinAll(summary.Lo[a]);
      summary.Hi[a] = halo->MaxAll(summary.Hi[a]);
    }
    summary.Maximum = halo->MaxAll(summary.Maximum);
  }
  const ld::Box sourceBox = summary.Bounds();
  const double maximum = summary.Maximum;
  this->Internal->InjectedRate = summary.InjectedRate(problem.EmissionKind);
  this->Internal->InjectedAtStart = summary.InjectedAtStart(problem.EmissionKind);
  solver->SetDistribution(halo, sourceBox, maximum);
  // Distributed, a copy in case another rank has to fall back to the C++ backend (below).
  ld::Problem spare;
  if (halo && solver == this->Internal->OpenCL.get())
  {
    spare = problem;
  }
  if (solver == this->Internal->OpenCL.get())
  {
    const std::uint64_t need = this->Internal->OpenCL->RequiredBytes(problem);
    if (!solver->SetProblem(problem, dt))
    {
      // Too large for the device (or its allocation failed): the C++ backend holds it in host
      // memory instead, single-threaded and slower, but correct.
      vtkWarningMacro("OpenCL cannot hold this problem (" << solver->GetError() << "; " << need
                                                         << " bytes); using the C++ reference backend instead.");
      solver = useReference();
      solver->SetDistribution(halo, sourceBox, maximum);
      this->LastBackend = solver->GetBackendName();
      this->LastDevice = solver->GetDeviceName();
    }
    else
    {
      problem = ld::Problem(); // the solver holds its own copy
    }
  }
  bool ready = solver == this->Internal->OpenCL.get() || solver->SetProblem(std::move(problem), dt);
  if (!ready)
  {
    vtkErrorMacro(<< this->LastBackend << ": " << solver->GetError());
  }
  if (halo)
  {
    // The backends differ in when they test convergence: all ranks must run the same one,
    // so if one fell back to the C++ backend (no OpenCL there, or too little device memory),
    // all do.
    if (!agree(ready, "set up its solver"))
    {
      return 0;
    }
    const bool opencl = solver == this->Internal->OpenCL.get();
    if (!halo->AllTrue(opencl) && opencl)
    {
      vtkWarningMacro("Another rank runs the C++ reference backend: this one does too, so that "
                      "all ranks iterate alike.");
      solver = useReference();
      solver->SetDistribution(halo, sourceBox, maximum);
      this->LastBackend = solver->GetBackendName();
      this->LastDevice = solver->GetDeviceName();
      ready = solver->SetProblem(std::move(spare), dt);
      if (!ready)
      {
        vtkErrorMacro(<< this->LastBackend << ": " << solver->GetError());
      }
    }
  }
  if (!agree(ready, "set up its solver"))
  {
    return 0;
  }
  this->LastStateBytes = solver->GetStateBytes();
  this->Internal->Active = solver;
  this->Internal->Key = key;
  this->Internal->SeedsUsed = seedsUsed;
  this->Internal->Absorbed = this->Internal->Outflow = 0.0;
  this->Internal->History = vtkSmartPointer<vtkTable>::New();
  for (const char* column : { "Iteration", "Tau", "RelativeChange", "TotalEnergy",
         "InjectedEnergy", "AbsorbedEnergy", "OutflowEnergy" })
  {
    vtkNew<vtkDoubleArray> c;
    c->SetName(column);
    this->Internal->History->AddColumn(c);
  }
  ++this->NumberOfSolverStarts;
  } // !resume

  auto progress = [this](int done, int total) {
    this->UpdateProgress(static_cast<double>(done) / total);
    return this->CheckAbort();
  };
  this->UpdateProgress(0.0);
  ld::RunResult result;
  int iterationsThisCall = 0;
  if (halo)
  {
    halo->ResetCounters();
  }
  if (this->Settings.Solver == SOLVER_STEADY_STATE)
  {
    ld::SteadyOptions options;
    const int largest = std::max({ dims[0], dims[1], dims[2] });
    options.MaxIterations =
      this->Settings.NumberOfIterations > 0 ? this->Settings.NumberOfIterations : std::max(200, 20 * largest);
    options.Tolerance = this->Settings.ConvergenceTolerance > 0.0 ? this->Settings.ConvergenceTolerance : 1e-6;
    options.CheckInterval = this->Settings.ConvergenceCheckInterval;
    const int total = options.MaxIterations;
    options.Progress = [&progress, total](int done) { return progress(done, total); };
    ld::SteadyResult steady;
    this->Internal->Active = nullptr; // a steady state is not continued in time
    if (!solver->SolveSteady(options, steady))
    {
      vtkErrorMacro(<< this->LastBackend << ": " << solver->GetError());
      return 0;
    }
    this->TotalIterationsRun += steady.Iterations;
    if (!steady.Converged && !steady.Aborted)
    {
      vtkWarningMacro("The steady-state solve stopped after " << steady.Iterations
                                                               << " iterations at a relative residual of "
                                                               << steady.RelativeResidual
                                                               << ", above the tolerance " << options.Tolerance
                                                               << "; raise NumberOfIterations.");
    }
    result.Iterations = steady.Iterations;
    result.RelativeChange = steady.RelativeResidual;
    result.Converged = steady.Converged;
    result.Aborted = steady.Aborted;
    result.PointUpdates = static_cast<std::int64_t>(steady.Iterations) *
      this->Internal->SolvedDims[0] * this->Internal->SolvedDims[1] * this->Internal->SolvedDims[2];
  }
  else if (this->Settings.Solver == SOLVER_TIME_STEPPING)
  {
    ld::RunOptions options;
    const int remaining = target - solver->GetIterationsDone();
    options.Iterations = remaining;
    // Every frame must be the iteration it names: no early stop with time steps.
    options.Tolerance = timed ? 0.0 : this->Settings.ConvergenceTolerance;
    options.CheckInterval = this->Settings.ConvergenceCheckInterval;
    options.Progress = [&progress, remaining](int done) {
      return progress(done, std::max(1, remaining));
    };
    bool energyOk = true;
    if (this->Settings.ComputeHistory)
    {
      const double voxel = solver->GetProblem().VoxelVolume();
      options.Record = [this, solver, dt, voxel, &energyOk](int done, double change, int chunk) {
        ld::EnergySums e;
        energyOk = energyOk && solver->GetEnergy(e);
        Internals& in = *this->Internal;
        in.Absorbed += chunk * dt * e.AbsorptionRate * voxel;
        in.Outflow += chunk * dt * e.OutflowRate * voxel;
        const double tau = done * dt;
        const double row[7] = { static_cast<double>(done), tau, change, e.Total * voxel,
          in.InjectedAtStart + in.InjectedRate * tau, in.Absorbed, in.Outflow };
        for (int c = 0; c < 7; ++c)
        {
          vtkDoubleArray::SafeDownCast(in.History->GetColumn(c))->InsertNextValue(row[c]);
        }
      };
    }
    if (!solver->Advance(options, result) || !energyOk)
    {
      vtkErrorMacro(<< this->LastBackend << ": " << solver->GetError());
      this->Internal->Active = nullptr;
      return 0;
    }
    this->TotalIterationsRun += result.Iterations;
    iterationsThisCall = result.Iterations;
    result.Iterations = solver->GetIterationsDone();
  }
  else
  {
    vtkErrorMacro("Unknown Solver " << this->Settings.Solver << ".");
    return 0;
  }
  this->LastIterations = result.Iterations;
  this->LastRelativeChange = result.RelativeChange;
  this->LastPointUpdates = result.PointUpdates;
  this->LastStateBytes = solver->GetStateBytes();
  double wallTime = 0.0;
  if (halo)
  {
    // Summaries over all ranks: the work and memory of all of them, the slowest one's time.
    this->LastBytesSentPerIteration =
      static_cast<double>(halo->GetStateBytesSent()) / std::max(1, iterationsThisCall);
    double totals[3] = { static_cast<double>(result.PointUpdates),
      static_cast<double>(this->LastStateBytes), static_cast<double>(halo->GetStateBytesSent()) };
    halo->SumAll(totals, 3);
    this->Internal->ExchangeSeconds = halo->MaxAll(halo->GetExchangeSeconds());
    result.PointUpdates = static_cast<std::int64_t>(totals[0]);
    this->LastStateBytes = static_cast<vtkIdType>(totals[1]);
    this->Internal->BytesExchanged = totals[2];
    wallTime = halo->MaxAll(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }

  // --- Output -----------------------------------------------------------------------------
  output->CopyStructure(input);
  output->GetPointData()->PassData(input->GetPointData());
  output->GetCellData()->PassData(input->GetCellData());
  output->GetFieldData()->PassData(input->GetFieldData());

  const vtkIdType outPoints = input->GetNumberOfPoints();
  vtkNew<vtkFloatArray> fluence;
  fluence->SetName("Fluence");
  fluence->SetNumberOfTuples(outPoints);
  // Reads a solver field, interpolated back to the input grid when solved on a coarser one,
  // or cut from the local box to this rank's piece when distributed.
  const int factor = this->Internal->Factor;
  const int* solved = this->Internal->SolvedDims;
  const vtkIdType solvedPoints = static_cast<vtkIdType>(solved[0]) * solved[1] * solved[2];
  auto readField = [&](float* out, int components) {
    if (halo)
    {
      if (outPoints == 0)
      {
        return true;
      }
      std::vector<float> all(static_cast<std::size_t>(solvedPoints) * components);
      if (!(components == 1 ? solver->GetFluence(all.data()) : solver->GetIrradiance(all.data())))
      {
        return false;
      }
      const ld::Partition& part = halo->GetPartition();
      const ld::Box& box = part.GetLocal(part.GetRank());
      const ld::Box& piece = part.GetPiece(part.GetRank());
      const std::int64_t nx = box.Hi[0] - box.Lo[0], ny = box.Hi[1] - box.Lo[1];
      const std::int64_t width = (piece.Hi[0] - piece.Lo[0]) * static_cast<std::int64_t>(components);
      for (int k = piece.Lo[2]; k < piece.Hi[2]; ++k)
      {
        for (int j = piece.Lo[1]; j < piece.Hi[1]; ++j)
        {
          const std::int64_t from =
            (((k - box.Lo[2]) * ny + (j - box.Lo[1])) * nx + (piece.Lo[0] - box.Lo[0])) * components;
          out = std::copy(all.begin() + from, all.begin() + from + width, out);
        }
      }
      return true;
    }
    if (factor <= 1)
    {
      return components == 1 ? solver->GetFluence(out) : solver->GetIrradiance(out);
    }
    std::vector<float> coarse(static_cast<std::size_t>(solvedPoints) * components);
    if (!(components == 1 ? solver->GetFluence(coarse.data()) : solver->GetIrradiance(coarse.data())))
    {
      return false;
    }
    ld::Coarsening::Interpolate(coarse.data(), solved, factor, components, dims, out);
    return true;
  };
  if (!readField(fluence->GetPointer(0), 1))
  {
    vtkErrorMacro(<< this->LastBackend << ": " << solver->GetError());
    return 0;
  }
  vtkIdType nonFinite = 0;
  for (vtkIdType i = 0; i < outPoints; ++i)
  {
    nonFinite += std::isfinite(fluence->GetValue(i)) ? 0 : 1;
  }
  if (nonFinite)
  {
    vtkErrorMacro(<< nonFinite << " fluence values do not fit in single precision (over "
                  << std::numeric_limits<float>::max()
                  << "); lower SourceStrength or the number of iterations.");
    output->Initialize();
    return 0;
  }
  output->GetPointData()->AddArray(fluence);
  output->GetPointData()->SetActiveScalars("Fluence");

  if (this->Settings.ComputeIrradiance)
  {
    vtkNew<vtkFloatArray> irradiance;
    irradiance->SetName("Irradiance");
    irradiance->SetNumberOfComponents(3);
    irradiance->SetNumberOfTuples(outPoints);
    if (!readField(irradiance->GetPointer(0), 3))
    {
      vtkErrorMacro(<< this->LastBackend << ": " << solver->GetError());
      output->Initialize();
      return 0;
    }
    output->GetPointData()->AddArray(irradiance);
    output->GetPointData()->SetActiveVectors("Irradiance");
  }
  // Region of interest and its diagnostics (RegionThreshold > 0 only).
  if (!this->AddRegionOutput(input, output, inputVector))
  {
    output->Initialize();
    return 0;
  }

  if (timed)
  {
    output->GetInformation()->Set(vtkDataObject::DATA_TIME_STEP(), static_cast<double>(result.Iterations));
  }
  vtkTable* history = vtkTable::GetData(outputVector, 1);
  if (history)
  {
    // Distributed, the rows are global already: one rank holds them, or views would merge
    // a copy from every rank.
    const bool holder = !halo || halo->GetPartition().GetRank() == 0;
    if (this->Settings.ComputeHistory && this->Internal->History && holder)
    {
      history->ShallowCopy(this->Internal->History);
    }
    else
    {
      history->Initialize();
    }
  }
  this->LastWallTime = halo ? wallTime
                            : std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  vtkFieldData* fd = output->GetFieldData();
  if (halo)
  {
    AddFieldValue(fd, "LightDiffusionRanks", this->LastNumberOfRanks);
    AddFieldValue(fd, "LightDiffusionGhostLayers", this->Settings.GhostLayers);
    AddFieldValue(fd, "LightDiffusionBytesExchanged", this->Internal->BytesExchanged);
    AddFieldValue(fd, "LightDiffusionExchangeTime", this->Internal->ExchangeSeconds);
  }
  AddFieldValue(fd, "LightDiffusionIterations", result.Iterations);
  AddFieldValue(fd, "LightDiffusionTimeStep", dt);
  AddFieldValue(fd, "LightDiffusionTau",
    this->Settings.Solver == SOLVER_TIME_STEPPING ? result.Iterations * dt : std::numeric_limits<double>::infinity());
  AddFieldValue(fd, "LightDiffusionStabilityLimit", limit);
  AddFieldValue(fd, "LightDiffusionRelativeChange", result.RelativeChange);
  AddFieldValue(fd, "LightDiffusionConverged", result.Converged ? 1 : 0);
  AddFieldValue(fd, "LightDiffusionAborted", result.Aborted ? 1 : 0);
  AddFieldValue(fd, "LightDiffusionPointUpdates", result.PointUpdates);
  AddFieldValue(fd, "LightDiffusionStateBytes", this->LastStateBytes);
  AddFieldValue(fd, "LightDiffusionSeedsUsed", seedsUsed);
  AddFieldValue(fd, "LightDiffusionResolutionFactor", this->Internal->Factor);
  AddFieldValue(fd, "LightDiffusionWallTime", this->LastWallTime);
  AddFieldString(fd, "LightDiffusionBackend", this->LastBackend);
  AddFieldString(fd, "LightDiffusionDevice", this->LastDevice);
  AddFieldString(fd, "LightDiffusionSolver",
    this->Settings.Solver == SOLVER_STEADY_STATE ? "steady state (conjugate gradients)" : "time stepping (FTCS)");
  this->UpdateProgress(1.0);
  return 1;
}

void vtkLightDiffusion::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Backend: " << this->Settings.Backend << "\n";
  os << indent << "Device: \"" << this->Settings.Device << "\"\n";
  os << indent << "Precision: " << this->Settings.Precision
     << (this->Settings.Precision == PRECISION_SINGLE ? " (single)"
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
  os << indent << "ResolutionFactor: " << this->Settings.ResolutionFactor << "\n";
  os << indent << "NumberOfIterations: " << this->Settings.NumberOfIterations << "\n";
  os << indent << "ConvergenceTolerance: " << this->Settings.ConvergenceTolerance << "\n";
  os << indent << "ConvergenceCheckInterval: " << this->Settings.ConvergenceCheckInterval << "\n";
  os << indent << "ComputeIrradiance: " << this->Settings.ComputeIrradiance << "\n";
  os << indent << "UseInitialFluence: " << this->Settings.UseInitialFluence << "\n";
  os << indent << "Controller: " << this->Controller << "\n";
  os << indent << "GhostLayers: " << this->Settings.GhostLayers << "\n";
  os << indent << "LastNumberOfRanks: " << this->LastNumberOfRanks << "\n";
  os << indent << "RegionThreshold: " << this->Settings.RegionThreshold << "\n";
  os << indent << "RegionScale: " << this->Settings.RegionScale << "\n";
  os << indent << "RegionDecades: " << this->Settings.RegionDecades << "\n";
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
}
