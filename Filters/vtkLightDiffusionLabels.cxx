// SPDX-License-Identifier: BSD-3-Clause
#include "vtkLightDiffusionLabels.h"

#include "ldSettings.h"
#include "vtkLightDiffusionOutput.h"

#include "vtkAlgorithm.h"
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
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkTable.h"
#include "vtkUnsignedCharArray.h"

#include <chrono>
#include <iterator>
#include <utility>
#include <sstream>
#include <string>

namespace
{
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

void SetFieldValue(vtkFieldData* fd, const char* name, double value)
{
  fd->RemoveArray(name);
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  a->InsertNextValue(value);
  fd->AddArray(a);
}

// Drops the image's references to a request's arrays on every return (the inner filters stay
// connected to the image object: a new one would count as a change and restart them).
struct ReleaseInputs
{
  vtkImageData* Image;
  ~ReleaseInputs() { this->Image->Initialize(); }
};
}

// What the runs of one execution gather for the output.
struct vtkLightDiffusionLabels::Runs
{
  Runs(vtkIdType points, const ld::Settings& settings)
    : Settings(settings)
    , Points(points)
    , Assembly(points, settings.ComputeIrradiance, settings)
  {
    this->LabelList->SetName("LightDiffusionLabels");
    this->LabelTimes->SetName("LightDiffusionLabelWallTimes");
    this->LabelKappas->SetName("LightDiffusionLabelGradientContrasts");
    this->LabelIterations->SetName("LightDiffusionLabelIterationsRun");
  }

  const ld::Settings& Settings;
  vtkIdType Points;
  ld::Labels Assembly;
  bool Timed = false;
  double Time = 0.0;
  std::vector<vtkSmartPointer<vtkFloatArray>> PerLabel;
  vtkNew<vtkIntArray> LabelList;
  vtkNew<vtkDoubleArray> LabelTimes;
  vtkNew<vtkDoubleArray> LabelKappas;
  vtkNew<vtkDoubleArray> LabelIterations; // this execution's, per label (0: unchanged)
  double IterationsRun = 0.0;
  // The field data of the last inner run, copied to the output under names not yet there.
  vtkSmartPointer<vtkFieldData> InnerFields;
};

bool vtkLightDiffusionLabels::Execute(vtkAlgorithm* outer, const Configure& configure,
  const ld::Settings& settings, vtkInformationVector** inputVector,
  vtkInformationVector* outputVector)
{
  const auto start = std::chrono::steady_clock::now();
  vtkImageData* input = vtkImageData::GetData(inputVector[0]);
  vtkPointSet* seeds = vtkPointSet::GetData(inputVector[1]);
  vtkImageData* output = vtkImageData::GetData(outputVector);
  if (!input || !output)
  {
    vtkErrorWithObjectMacro(outer, "The input on port 0 must be a vtkImageData.");
    return false;
  }
  vtkDataArray* labels = this->FindLabels(outer, settings, seeds);
  if (!labels)
  {
    return false;
  }
  std::vector<long long> values(static_cast<std::size_t>(seeds->GetNumberOfPoints()));
  for (vtkIdType s = 0; s < seeds->GetNumberOfPoints(); ++s)
  {
    values[s] = static_cast<long long>(labels->GetComponent(s, 0));
  }
  ld::Labels::Groups groups;
  const std::string invalid = ld::Labels::Group(values, groups);
  if (!invalid.empty())
  {
    vtkErrorWithObjectMacro(outer, << invalid);
    return false;
  }

  this->Prepare(groups, outer, configure);
  this->Image->ShallowCopy(input);
  ReleaseInputs release{ this->Image };
  Runs runs(input->GetNumberOfPoints(), settings);
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  runs.Timed = settings.IsTimed() &&
    outInfo->Has(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP());
  runs.Time = runs.Timed ? outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP()) : 0.0;
  int done = 0;
  for (const auto& group : groups)
  {
    if (!this->RunLabel(outer, group.first, group.second, seeds, runs))
    {
      return false;
    }
    outer->UpdateProgress(static_cast<double>(++done) / groups.size());
  }
  this->ConfiguredAt = outer->GetMTime();
  this->WriteOutput(input, output, runs);
  this->WallTime = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  SetFieldValue(output->GetFieldData(), "LightDiffusionWallTime", this->WallTime);
  if (runs.Timed)
  {
    output->GetInformation()->Set(vtkDataObject::DATA_TIME_STEP(), runs.Time);
  }
  if (vtkTable* history = vtkTable::GetData(outputVector, 1))
  {
    history->Initialize();
  }
  return true;
}

void vtkLightDiffusionLabels::Prepare(
  const ld::Labels::Groups& groups, vtkAlgorithm* outer, const Configure& configure)
{
  if (!this->Image)
  {
    this->Image = vtkSmartPointer<vtkImageData>::New();
  }
  // A failed execution may leave some inner filters configured and others not: configure all
  // at the next one.
  const bool changed = outer->GetMTime() != this->ConfiguredAt;
  this->ConfiguredAt = 0;
  this->LastRun = nullptr;
  for (auto e = this->Entries.begin(); e != this->Entries.end();)
  {
    e = groups.count(e->first) ? std::next(e) : this->Entries.erase(e);
  }
  for (const auto& group : groups)
  {
    Entry& entry = this->Entries[group.first];
    if (!entry.Inner || changed)
    {
      configure(entry.Inner);
    }
    entry.Inner->SetInputDataObject(0, this->Image);
  }
}

vtkDataArray* vtkLightDiffusionLabels::FindLabels(
  vtkAlgorithm* outer, const ld::Settings& settings, vtkPointSet* seeds)
{
  const char* name = settings.SeedLabelArray.c_str();
  if (!seeds)
  {
    vtkErrorWithObjectMacro(
      outer, "SeedLabelArray is \"" << name << "\" but no seed points are connected to port 1.");
    return nullptr;
  }
  vtkDataArray* labels = seeds->GetPointData()->GetArray(name);
  if (!labels)
  {
    std::ostringstream names;
    for (int a = 0; a < seeds->GetPointData()->GetNumberOfArrays(); ++a)
    {
      const char* arrayName = seeds->GetPointData()->GetArrayName(a);
      names << (a ? ", " : "") << '"' << (arrayName ? arrayName : "(unnamed)") << '"';
    }
    vtkErrorWithObjectMacro(outer,
      "The seeds have no point array \"" << name << "\" (their point arrays: "
                                         << (names.str().empty() ? "none" : names.str()) << ").");
    return nullptr;
  }
  if (!IsIntegerType(labels->GetDataType()) || labels->GetNumberOfComponents() != 1)
  {
    vtkErrorWithObjectMacro(outer,
      "The seed label array \"" << name << "\" is of type " << labels->GetDataTypeAsString()
                                << " with " << labels->GetNumberOfComponents()
                                << " components; it must be a single-component integer array.");
    return nullptr;
  }
  return labels;
}

bool vtkLightDiffusionLabels::RunLabel(vtkAlgorithm* outer, long long label,
  const std::vector<std::int64_t>& ids, vtkPointSet* seeds, Runs& runs)
{
  Entry& entry = this->Entries[label];
  vtkAlgorithm* inner = entry.Inner;
  std::vector<double> coordinates;
  for (std::int64_t s : ids)
  {
    const double* x = seeds->GetPoint(s);
    coordinates.insert(coordinates.end(), x, x + 3);
  }
  // The same seeds keep the same object, so that the inner run's cache may continue.
  if (!entry.Seeds || coordinates != entry.Points)
  {
    vtkNew<vtkPoints> points;
    points->SetDataTypeToDouble();
    for (std::size_t s = 0; s < coordinates.size(); s += 3)
    {
      points->InsertNextPoint(&coordinates[s]);
    }
    entry.Seeds = vtkSmartPointer<vtkPolyData>::New();
    entry.Seeds->SetPoints(points);
    entry.Points = std::move(coordinates);
  }
  inner->SetInputDataObject(1, entry.Seeds);
  this->LastRun = inner;
  const int ok = runs.Timed ? inner->UpdateTimeStep(runs.Time) : inner->GetExecutive()->Update();
  vtkImageData* result = vtkImageData::SafeDownCast(inner->GetOutputDataObject(0));
  vtkFloatArray* fluence =
    result ? vtkFloatArray::SafeDownCast(result->GetPointData()->GetArray("Fluence")) : nullptr;
  if (!ok || !fluence || fluence->GetNumberOfTuples() != runs.Points)
  {
    vtkErrorWithObjectMacro(outer,
      "The run for seed label " << label << " (" << ids.size()
                                << " seeds) failed; see the error above.");
    return false;
  }
  vtkNew<vtkFloatArray> copy;
  copy->DeepCopy(fluence);
  const std::string name = "Fluence_" + std::to_string(label);
  copy->SetName(name.c_str());
  runs.PerLabel.push_back(copy.Get());
  vtkFloatArray* irradiance = runs.Settings.ComputeIrradiance
    ? vtkFloatArray::SafeDownCast(result->GetPointData()->GetArray("Irradiance"))
    : nullptr;
  vtkUnsignedCharArray* region =
    vtkUnsignedCharArray::SafeDownCast(result->GetPointData()->GetArray("Region"));
  runs.Assembly.Add(label, copy->GetPointer(0), irradiance ? irradiance->GetPointer(0) : nullptr,
    region && region->GetNumberOfTuples() == runs.Points ? region->GetPointer(0) : nullptr);
  runs.LabelList->InsertNextValue(static_cast<int>(label));
  vtkDataArray* wall = result->GetFieldData()->GetArray("LightDiffusionWallTime");
  runs.LabelTimes->InsertNextValue(wall ? wall->GetComponent(0, 0) : 0.0);
  // The kappa the run used (the chosen one with AutomaticContrast); the field is written in
  // Gradient mode, and kappa is the setting's in the others.
  vtkDataArray* kappa = result->GetFieldData()->GetArray("LightDiffusionGradientContrast");
  runs.LabelKappas->InsertNextValue(
    kappa ? kappa->GetComponent(0, 0) : runs.Settings.GradientContrast);
  vtkDataArray* ran = result->GetFieldData()->GetArray("LightDiffusionIterationsRun");
  runs.LabelIterations->InsertNextValue(ran ? ran->GetComponent(0, 0) : 0.0);
  runs.IterationsRun += ran ? ran->GetComponent(0, 0) : 0.0;
  runs.InnerFields = result->GetFieldData();
  return true;
}

void vtkLightDiffusionLabels::WriteOutput(vtkImageData* input, vtkImageData* output, Runs& runs)
{
  const ld::Settings& settings = runs.Settings;
  const vtkIdType n = runs.Points;
  output->CopyStructure(input);
  output->GetPointData()->PassData(input->GetPointData());
  output->GetCellData()->PassData(input->GetCellData());
  output->GetFieldData()->PassData(input->GetFieldData());
  vtkPointData* pd = output->GetPointData();
  for (auto& a : runs.PerLabel)
  {
    pd->AddArray(a);
  }
  vtkNew<vtkFloatArray> total;
  total->SetName("Fluence");
  total->SetNumberOfTuples(n);
  runs.Assembly.GetFluence(total->GetPointer(0));
  pd->AddArray(total);
  pd->SetActiveScalars("Fluence");
  if (settings.ComputeBrightness)
  {
    vtkLightDiffusionOutput::WriteBrightness(
      total, n ? total->GetRange(0)[1] : 0.0, settings.BrightnessDecades, output);
  }
  if (settings.ComputeIrradiance)
  {
    vtkNew<vtkFloatArray> e;
    e->SetName("Irradiance");
    e->SetNumberOfComponents(3);
    e->SetNumberOfTuples(n);
    runs.Assembly.GetIrradiance(e->GetPointer(0));
    pd->AddArray(e);
    pd->SetActiveVectors("Irradiance");
  }
  vtkNew<vtkIntArray> dominant;
  dominant->SetName("DominantSeed");
  dominant->SetNumberOfTuples(n);
  std::copy(runs.Assembly.GetDominant().begin(), runs.Assembly.GetDominant().end(),
    dominant->GetPointer(0));
  pd->AddArray(dominant);
  vtkFieldData* fd = output->GetFieldData();
  if (settings.RegionThreshold > 0.0)
  {
    vtkNew<vtkUnsignedCharArray> region;
    region->SetName("Region");
    region->SetNumberOfTuples(n);
    const std::int64_t inside = runs.Assembly.GetRegion(region->GetPointer(0));
    pd->AddArray(region);
    SetFieldValue(fd, "LightDiffusionRegionPoints", static_cast<double>(inside));
  }
  SetFieldValue(fd, "LightDiffusionIterationsRun", runs.IterationsRun); // all labels'
  vtkFieldData* inner = runs.InnerFields;
  for (int a = 0; inner && a < inner->GetNumberOfArrays(); ++a)
  {
    vtkAbstractArray* array = inner->GetAbstractArray(a);
    const char* name = array->GetName();
    if (name && std::string(name).rfind("LightDiffusion", 0) == 0 && !fd->GetAbstractArray(name))
    {
      vtkSmartPointer<vtkAbstractArray> copy = vtk::TakeSmartPointer(array->NewInstance());
      copy->DeepCopy(array);
      fd->AddArray(copy);
    }
  }
  fd->AddArray(runs.LabelList);
  fd->AddArray(runs.LabelTimes);
  fd->AddArray(runs.LabelKappas);
  fd->AddArray(runs.LabelIterations);
}
