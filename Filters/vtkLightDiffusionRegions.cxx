// SPDX-License-Identifier: BSD-3-Clause
// vtkLightDiffusion, continued: regions of interest, the automatic medium and one run per seed
// label. Kept apart from vtkLightDiffusion.cxx so that the solve path there stays as it is;
// the VTK-free logic is in ld::Region and ld::AutoContrast.
#include "vtkLightDiffusion.h"

#include "ldAutoContrast.h"
#include "ldMedium.h"
#include "ldRegion.h"

#include "vtkCellData.h"
#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkExecutive.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkIntArray.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPointSet.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkSmartPointer.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkStringArray.h"
#include "vtkTable.h"
#include "vtkUnsignedCharArray.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace
{
void SetFieldValue(vtkFieldData* fd, const char* name, double value)
{
  fd->RemoveArray(name);
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  a->InsertNextValue(value);
  fd->AddArray(a);
}

void SetFieldString(vtkFieldData* fd, const char* name, const std::string& value)
{
  fd->RemoveArray(name);
  vtkNew<vtkStringArray> a;
  a->SetName(name);
  a->InsertNextValue(value);
  fd->AddArray(a);
}

bool IsIntegerType(int type)
{
  switch (type)
  {
    case VTK_CHAR:
    case VTK_SIGNED_CHAR:
    case VTK_UNSIGNED_CHAR:
    case VTK_SHORT:
    case VTK_UNSIGNED_SHORT:
    case VTK_INT:
    case VTK_UNSIGNED_INT:
    case VTK_LONG:
    case VTK_UNSIGNED_LONG:
    case VTK_LONG_LONG:
    case VTK_UNSIGNED_LONG_LONG:
    case VTK_ID_TYPE:
      return true;
    default:
      return false;
  }
}

// The image's scalars for the medium: input array 0, else the active point scalars.
vtkDataArray* MediumScalars(vtkImageData* input, vtkDataArray* selected)
{
  vtkDataArray* array = selected ? selected : input->GetPointData()->GetScalars();
  if (!array || array->GetNumberOfComponents() != 1 ||
    array->GetNumberOfTuples() != input->GetNumberOfPoints())
  {
    return nullptr;
  }
  return array;
}
}

void vtkLightDiffusion::InnerDeleter::operator()(vtkLightDiffusion* inner) const
{
  inner->Delete();
}

bool vtkLightDiffusion::CheckRegionSettings()
{
  const std::string invalid = this->Settings.CheckRegion();
  if (!invalid.empty())
  {
    vtkErrorMacro(<< invalid);
    return false;
  }
  return true;
}

bool vtkLightDiffusion::AddRegionOutput(
  vtkImageData* input, vtkImageData* output, vtkInformationVector** inputVector)
{
  vtkFieldData* fd = output->GetFieldData();
  if (this->Settings.DiffusionMode == DIFFUSION_GRADIENT)
  {
    SetFieldValue(fd, "LightDiffusionGradientContrast", this->LastGradientContrast);
  }
  if ((this->Settings.AutomaticContrast && this->Settings.DiffusionMode == DIFFUSION_GRADIENT) ||
    this->Settings.AutomaticAbsorption)
  {
    SetFieldValue(fd, "LightDiffusionSeedValue", this->LastSeedValue);
    SetFieldValue(fd, "LightDiffusionEdgeValue", this->LastEdgeValue);
    SetFieldValue(fd, "LightDiffusionNoiseGradient", this->LastNoiseGradient);
    SetFieldValue(fd, "LightDiffusionEdgeGradient", this->LastEdgeGradient);
  }
  if (!(this->Settings.RegionThreshold > 0.0))
  {
    return true;
  }
  vtkFloatArray* fluence = vtkFloatArray::SafeDownCast(output->GetPointData()->GetArray("Fluence"));
  if (!fluence)
  {
    vtkErrorMacro("No Fluence to take a region from.");
    return false;
  }
  const vtkIdType n = fluence->GetNumberOfTuples();
  std::vector<float> normalized;
  ld::Region::Normalize(fluence->GetPointer(0), n,
    this->Settings.RegionScale == 0 ? ld::Region::Scale::Linear : ld::Region::Scale::Logarithmic,
    this->Settings.RegionDecades, normalized);
  std::vector<unsigned char> mask;
  ld::Region::Threshold(normalized, this->Settings.RegionThreshold, mask);
  vtkNew<vtkUnsignedCharArray> region;
  region->SetName("Region");
  region->SetNumberOfTuples(n);
  vtkIdType inside = 0;
  for (vtkIdType i = 0; i < n; ++i)
  {
    region->SetValue(i, mask[i]);
    inside += mask[i];
  }
  output->GetPointData()->AddArray(region);
  SetFieldValue(fd, "LightDiffusionRegionPoints", static_cast<double>(inside));

  // Diagnostics: the D of the solve (edge stopping with the kappa used), and the edge points:
  // those whose gradient reaches the wall level measured around the seeds.
  std::vector<float> d;
  std::vector<unsigned char> edges, like;
  vtkDataArray* array = MediumScalars(input, this->GetInputArrayToProcess(0, inputVector));
  int dims[3];
  input->GetDimensions(dims);
  if (array && (this->Settings.DiffusionMode == DIFFUSION_GRADIENT || this->Settings.DiffusionMode == DIFFUSION_CONSTANT))
  {
    std::vector<double> s(static_cast<std::size_t>(n));
    for (vtkIdType i = 0; i < n; ++i)
    {
      s[i] = array->GetComponent(i, 0);
    }
    if (this->Settings.DiffusionMode == DIFFUSION_GRADIENT)
    {
      ld::Medium::EdgeStopping(s.data(), dims, input->GetSpacing(), this->Settings.DiffusionCoefficient,
        this->LastGradientContrast, d);
    }
    vtkPointSet* seeds = vtkPointSet::GetData(inputVector[1]);
    std::vector<std::array<double, 3>> ijk;
    int extent[6];
    input->GetExtent(extent);
    for (vtkIdType p = 0; seeds && p < seeds->GetNumberOfPoints(); ++p)
    {
      double x[3], c[3];
      seeds->GetPoint(p, x);
      input->TransformPhysicalPointToContinuousIndex(x, c);
      ijk.push_back({ c[0] - extent[0], c[1] - extent[2], c[2] - extent[4] });
    }
    ld::AutoContrast::Estimate est;
    if (ld::AutoContrast::Choose(
          s.data(), dims, input->GetSpacing(), ijk, this->Settings.AutomaticRadius, this->Settings.SourceRadius, est))
    {
      // D = 1/(1 + (g/wall)^2) <= 1/2 exactly where g >= wall.
      std::vector<float> unit;
      ld::Medium::EdgeStopping(s.data(), dims, input->GetSpacing(), 1.0, est.WallGradient, unit);
      edges.resize(unit.size());
      for (std::size_t i = 0; i < unit.size(); ++i)
      {
        edges[i] = unit[i] <= 0.5f ? 1 : 0;
      }
      SetFieldValue(fd, "LightDiffusionWallGradient", est.WallGradient);
      // Like the structure: within the inner window of the automatic absorption.
      const double w = std::abs(est.EdgeValue - est.SeedValue);
      like.resize(s.size());
      for (std::size_t i = 0; i < s.size(); ++i)
      {
        like[i] = std::abs(s[i] - est.SeedValue) <= w ? 1 : 0;
      }
    }
  }
  if (this->Settings.DiffusionMode == DIFFUSION_GRADIENT || this->Settings.DiffusionMode == DIFFUSION_CONSTANT)
  {
    const ld::Region::Diagnostics diag = ld::Region::Diagnose(fluence->GetPointer(0), d,
      this->Settings.DiffusionCoefficient, edges, like, dims, input->GetSpacing(), mask);
    SetFieldValue(fd, "LightDiffusionEdgeFlowFraction", diag.EdgeFlowFraction);
    SetFieldValue(fd, "LightDiffusionOpenBoundaryFraction", diag.OpenBoundaryFraction);
    SetFieldString(fd, "LightDiffusionRegionAdvice", diag.Advice);
  }
  return true;
}

int vtkLightDiffusion::RequestDataPerLabel(
  vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  const auto start = std::chrono::steady_clock::now();
  vtkImageData* input = vtkImageData::GetData(inputVector[0]);
  vtkPointSet* seeds = vtkPointSet::GetData(inputVector[1]);
  vtkImageData* output = vtkImageData::GetData(outputVector);
  if (!input || !output)
  {
    vtkErrorMacro("The input on port 0 must be a vtkImageData.");
    return 0;
  }
  if (!seeds)
  {
    vtkErrorMacro("SeedLabelArray is \"" << this->Settings.SeedLabelArray
                                         << "\" but no seed points are connected to port 1.");
    return 0;
  }
  vtkDataArray* labels = seeds->GetPointData()->GetArray(this->Settings.SeedLabelArray.c_str());
  if (!labels)
  {
    std::ostringstream names;
    for (int a = 0; a < seeds->GetPointData()->GetNumberOfArrays(); ++a)
    {
      const char* name = seeds->GetPointData()->GetArrayName(a);
      names << (a ? ", " : "") << '"' << (name ? name : "(unnamed)") << '"';
    }
    vtkErrorMacro("The seeds have no point array \"" << this->Settings.SeedLabelArray
                                                     << "\" (their point arrays: "
                                                     << (names.str().empty() ? "none" : names.str())
                                                     << ").");
    return 0;
  }
  if (!IsIntegerType(labels->GetDataType()) || labels->GetNumberOfComponents() != 1)
  {
    vtkErrorMacro("The seed label array \"" << this->Settings.SeedLabelArray << "\" is of type "
                                            << labels->GetDataTypeAsString() << " with "
                                            << labels->GetNumberOfComponents()
                                            << " components; it must be a single-component integer array.");
    return 0;
  }
  std::map<long long, std::vector<vtkIdType>> byLabel;
  for (vtkIdType s = 0; s < seeds->GetNumberOfPoints(); ++s)
  {
    const long long label = static_cast<long long>(labels->GetComponent(s, 0));
    if (label < 1 || label > VTK_INT_MAX)
    {
      vtkErrorMacro("Seed " << s << " has label " << label
                            << "; seed labels must be integers >= 1 (0 means no seed in DominantSeed).");
      return 0;
    }
    byLabel[label].push_back(s);
  }
  if (byLabel.empty())
  {
    vtkErrorMacro("No seed points: the seed label array is empty.");
    return 0;
  }

  if (!this->LabelRunner)
  {
    this->LabelRunner.reset(vtkLightDiffusion::New());
  }
  vtkLightDiffusion* inner = this->LabelRunner.get();
  // The inner runs solve one label each: no history, no seed labels, and the region of all the
  // labels is assembled here.
  ld::Settings settings = this->Settings;
  settings.ComputeHistory = false;
  settings.RegionThreshold = 0.0;
  settings.SeedLabelArray.clear();
  inner->SetSettings(settings);
  for (int index = 0; index < ld::Settings::NumberOfInputArrays; ++index)
  {
    if (vtkInformation* info = this->GetInputArrayInformation(index))
    {
      inner->SetInputArrayToProcess(index, info);
    }
  }
  vtkNew<vtkImageData> image;
  image->ShallowCopy(input);
  inner->SetInputData(0, image);
  struct Release // drop the inner filter's references to this request's data on every return
  {
    vtkLightDiffusion* Inner;
    ~Release()
    {
      this->Inner->SetInputData(0, nullptr);
      this->Inner->SetInputData(1, nullptr);
    }
  } release{ inner };
  const vtkIdType n = input->GetNumberOfPoints();
  std::vector<double> sum(static_cast<std::size_t>(n), 0.0), irradiance;
  if (this->Settings.ComputeIrradiance)
  {
    irradiance.assign(static_cast<std::size_t>(3 * n), 0.0);
  }
  std::vector<float> best(static_cast<std::size_t>(n), 0.0f);
  vtkNew<vtkIntArray> dominant;
  dominant->SetName("DominantSeed");
  dominant->SetNumberOfTuples(n);
  dominant->FillValue(0);
  std::vector<vtkSmartPointer<vtkFloatArray>> perLabel;
  vtkNew<vtkIntArray> labelList;
  labelList->SetName("LightDiffusionLabels");
  vtkNew<vtkDoubleArray> labelTimes, labelKappas;
  labelTimes->SetName("LightDiffusionLabelWallTimes");
  labelKappas->SetName("LightDiffusionLabelGradientContrasts");
  vtkSmartPointer<vtkFieldData> innerFields;
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  const bool timed = this->Settings.IterationsPerTimeStep > 0 && this->Settings.Solver == SOLVER_TIME_STEPPING &&
    outInfo->Has(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP());
  const float threshold = static_cast<float>(this->Settings.RegionThreshold);
  int done = 0;
  for (const auto& entry : byLabel)
  {
    vtkNew<vtkPolyData> subset;
    vtkNew<vtkPoints> points;
    points->SetDataTypeToDouble();
    for (vtkIdType s : entry.second)
    {
      points->InsertNextPoint(seeds->GetPoint(s));
    }
    subset->SetPoints(points);
    inner->SetInputData(1, subset);
    int ok;
    if (timed)
    {
      ok = inner->UpdateTimeStep(outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP()));
    }
    else
    {
      ok = inner->GetExecutive()->Update();
    }
    vtkImageData* result = inner->GetOutput();
    vtkFloatArray* fluence =
      result ? vtkFloatArray::SafeDownCast(result->GetPointData()->GetArray("Fluence")) : nullptr;
    if (!ok || !fluence || fluence->GetNumberOfTuples() != n)
    {
      vtkErrorMacro("The run for seed label " << entry.first << " (" << entry.second.size()
                                              << " seeds) failed; see the error above.");
      return 0;
    }
    vtkNew<vtkFloatArray> copy;
    copy->DeepCopy(fluence);
    const std::string name = "Fluence_" + std::to_string(entry.first);
    copy->SetName(name.c_str());
    perLabel.push_back(copy.Get());
    const float* phi = copy->GetPointer(0);
    for (vtkIdType i = 0; i < n; ++i)
    {
      sum[i] += phi[i];
    }
    if (this->Settings.ComputeIrradiance)
    {
      vtkFloatArray* e = vtkFloatArray::SafeDownCast(result->GetPointData()->GetArray("Irradiance"));
      for (vtkIdType i = 0; e && i < 3 * n; ++i)
      {
        irradiance[i] += e->GetPointer(0)[i];
      }
    }
    std::vector<float> normalized;
    ld::Region::Normalize(phi, n,
      this->Settings.RegionScale == 0 ? ld::Region::Scale::Linear : ld::Region::Scale::Logarithmic,
      this->Settings.RegionDecades, normalized);
    for (vtkIdType i = 0; i < n; ++i)
    {
      const float v = normalized[i];
      if (v > 0.0f && v >= threshold && v > best[i])
      {
        best[i] = v;
        dominant->SetValue(i, static_cast<int>(entry.first));
      }
    }
    labelList->InsertNextValue(static_cast<int>(entry.first));
    vtkDataArray* wall = result->GetFieldData()->GetArray("LightDiffusionWallTime");
    labelTimes->InsertNextValue(wall ? wall->GetComponent(0, 0) : 0.0);
    labelKappas->InsertNextValue(inner->GetLastGradientContrast());
    innerFields = result->GetFieldData();
    this->UpdateProgress(static_cast<double>(++done) / byLabel.size());
  }

  output->CopyStructure(input);
  output->GetPointData()->PassData(input->GetPointData());
  output->GetCellData()->PassData(input->GetCellData());
  output->GetFieldData()->PassData(input->GetFieldData());
  for (auto& a : perLabel)
  {
    output->GetPointData()->AddArray(a);
  }
  vtkNew<vtkFloatArray> total;
  total->SetName("Fluence");
  total->SetNumberOfTuples(n);
  for (vtkIdType i = 0; i < n; ++i)
  {
    total->SetValue(i, static_cast<float>(sum[i]));
  }
  output->GetPointData()->AddArray(total);
  output->GetPointData()->SetActiveScalars("Fluence");
  if (this->Settings.ComputeIrradiance)
  {
    vtkNew<vtkFloatArray> e;
    e->SetName("Irradiance");
    e->SetNumberOfComponents(3);
    e->SetNumberOfTuples(n);
    for (vtkIdType i = 0; i < 3 * n; ++i)
    {
      e->GetPointer(0)[i] = static_cast<float>(irradiance[i]);
    }
    output->GetPointData()->AddArray(e);
    output->GetPointData()->SetActiveVectors("Irradiance");
  }
  output->GetPointData()->AddArray(dominant);
  if (this->Settings.RegionThreshold > 0.0)
  {
    vtkNew<vtkUnsignedCharArray> region;
    region->SetName("Region");
    region->SetNumberOfTuples(n);
    vtkIdType inside = 0;
    for (vtkIdType i = 0; i < n; ++i)
    {
      const unsigned char r = dominant->GetValue(i) > 0 ? 1 : 0;
      region->SetValue(i, r);
      inside += r;
    }
    output->GetPointData()->AddArray(region);
    SetFieldValue(output->GetFieldData(), "LightDiffusionRegionPoints", static_cast<double>(inside));
  }
  vtkFieldData* fd = output->GetFieldData();
  for (int a = 0; innerFields && a < innerFields->GetNumberOfArrays(); ++a)
  {
    vtkAbstractArray* array = innerFields->GetAbstractArray(a);
    const char* name = array->GetName();
    if (name && std::string(name).rfind("LightDiffusion", 0) == 0 && !fd->GetAbstractArray(name))
    {
      vtkSmartPointer<vtkAbstractArray> copy = vtk::TakeSmartPointer(array->NewInstance());
      copy->DeepCopy(array);
      fd->AddArray(copy);
    }
  }
  fd->AddArray(labelList);
  fd->AddArray(labelTimes);
  fd->AddArray(labelKappas);
  this->LastIterations = inner->GetLastIterations();
  this->LastTimeStep = inner->GetLastTimeStep();
  this->LastStabilityLimit = inner->GetLastStabilityLimit();
  this->LastRelativeChange = inner->GetLastRelativeChange();
  this->LastStateBytes = inner->GetLastStateBytes();
  this->LastPointUpdates = inner->GetLastPointUpdates();
  this->LastBackend = inner->GetLastBackend();
  this->LastDevice = inner->GetLastDevice();
  this->LastGradientContrast = inner->GetLastGradientContrast();
  this->LastWallTime =
    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  SetFieldValue(fd, "LightDiffusionWallTime", this->LastWallTime);
  if (timed)
  {
    output->GetInformation()->Set(vtkDataObject::DATA_TIME_STEP(),
      outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP()));
  }
  if (vtkTable* history = vtkTable::GetData(outputVector, 1))
  {
    history->Initialize();
  }
  return 1;
}
