// SPDX-License-Identifier: BSD-3-Clause
#include "vtkLightDiffusionInputs.h"

#include "ldCoarsening.h"
#include "ldProblem.h"
#include "ldSettings.h"

#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkLightDiffusionSeedSource.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkObject.h"
#include "vtkPointData.h"
#include "vtkPointSet.h"
#include "vtkPoints.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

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

vtkLightDiffusionInputs::vtkLightDiffusionInputs(vtkObject* filter, const ld::Settings& settings,
  vtkImageData* image, vtkDataArray* const arrays[4], vtkPointSet* seeds, const int whole[6],
  bool idle, vtkImageData* input)
  : Filter(filter)
  , Settings(settings)
  , Image(image)
  , Seeds(seeds)
  , Idle(idle)
  , Input(input)
{
  std::copy(arrays, arrays + 4, this->Arrays);
  std::copy(whole, whole + 6, this->Whole);
}

bool vtkLightDiffusionInputs::BuildProblem(ld::Problem& problem, ld::MediumBuilder::Choice& choice)
{
  std::vector<double> scalars;
  if (this->Settings.UsesInputArray(ld::Settings::InputScalars) && !this->ReadScalars(scalars))
  {
    return false;
  }
  // Seeds are placed on the whole grid (global indices), so that a ball that crosses pieces
  // has the same voxels and rate on every rank.
  const int corner[3] = { this->Whole[0], this->Whole[2], this->Whole[4] };
  const ld::SeedIndices seeds = ContinuousIndices(this->Image, this->Seeds, corner);
  if (!this->BuildMedium(problem, scalars, seeds, choice) || !this->PlaceSources(problem, seeds))
  {
    return false;
  }
  const std::string invalid = problem.Validate();
  if (!invalid.empty())
  {
    vtkErrorWithObjectMacro(this->Filter, "Invalid problem: " << invalid << ".");
    return false;
  }
  if (this->Settings.ResolutionFactor > 1)
  {
    problem = ld::Coarsening::Coarsen(problem, this->Settings.ResolutionFactor);
  }
  return true;
}

bool vtkLightDiffusionInputs::ReadScalars(std::vector<double>& scalars)
{
  vtkObject* filter = this->Filter;
  vtkImageData* image = this->Image;
  vtkDataArray* selected = this->Arrays[ld::Settings::InputScalars];
  // ParaView sends an empty array name until the input has been updated once.
  vtkDataArray* array = selected ? selected : image->GetPointData()->GetScalars();
  if (!array)
  {
    vtkErrorWithObjectMacro(filter,
      "No input scalar array: select a point array of the image as Scalars "
      "(the diffusion and absorption modes chosen map the scalars to the medium).");
    return false;
  }
  const char* name = array->GetName() ? array->GetName() : "(unnamed)";
  if (array->GetNumberOfComponents() != 1)
  {
    vtkErrorWithObjectMacro(filter,
      "The scalar array \""
        << name << "\" has " << array->GetNumberOfComponents()
        << " components; select a single-component array (or extract one component first).");
    return false;
  }
  if (array->GetNumberOfTuples() != image->GetNumberOfPoints())
  {
    vtkErrorWithObjectMacro(
      filter, "The scalar array \"" << name << "\" is not a point array of the image.");
    return false;
  }
  if (const vtkIdType bad = CopyToDouble(array, scalars))
  {
    vtkErrorWithObjectMacro(filter,
      "The scalar array \""
        << name << "\" holds " << bad
        << " NaN or infinite values; replace them before diffusing (for example with the "
           "Calculator).");
    return false;
  }
  return true;
}

bool vtkLightDiffusionInputs::BuildMedium(ld::Problem& problem, std::vector<double>& scalars,
  const ld::SeedIndices& seeds, ld::MediumBuilder::Choice& choice)
{
  // D or Ka given as point arrays (input array indices 1 and 2), read for their mode only.
  const ld::Settings& s = this->Settings;
  const vtkIdType numPoints = this->Image->GetNumberOfPoints();
  ld::PointField dArray, kaArray;
  if (s.DiffusionMode == ld::Settings::DiffusionArray)
  {
    dArray = ReadPointField(this->Arrays[ld::Settings::InputDiffusion], numPoints);
  }
  if (!s.AutomaticAbsorption && s.AbsorptionMode == ld::Settings::AbsorptionArray)
  {
    kaArray = ReadPointField(this->Arrays[ld::Settings::InputAbsorption], numPoints);
  }
  const std::string invalid =
    ld::MediumBuilder::Build(s, scalars.data(), seeds, dArray, kaArray, problem, choice);
  if (!invalid.empty())
  {
    vtkErrorWithObjectMacro(this->Filter, << invalid);
    return false;
  }
  // The scalars are not needed any more: their memory goes before the initial fluence's comes.
  scalars.clear();
  scalars.shrink_to_fit();
  if (s.UseInitialFluence)
  {
    ld::PointField initial =
      ReadPointField(this->Arrays[ld::Settings::InputInitialFluence], numPoints, false);
    const std::string bad = ld::MediumBuilder::TakeField(
      initial, ld::Settings::InputInitialFluence, "initial fluence", problem.InitialFluence);
    if (!bad.empty())
    {
      vtkErrorWithObjectMacro(this->Filter, << bad);
      return false;
    }
  }
  return true;
}

bool vtkLightDiffusionInputs::PlaceSources(ld::Problem& problem, const ld::SeedIndices& seeds)
{
  const ld::Settings& s = this->Settings;
  if (!(std::isfinite(s.SourceStrength) && s.SourceStrength > 0.0))
  {
    vtkErrorWithObjectMacro(
      this->Filter, "SourceStrength is " << ld::Settings::Number(s.SourceStrength) << "; it must be finite and > 0.");
    return false;
  }
  if (!(std::isfinite(s.SourceRadius) && s.SourceRadius >= 0.0))
  {
    vtkErrorWithObjectMacro(
      this->Filter, "SourceRadius is " << ld::Settings::Number(s.SourceRadius) << "; it must be finite and >= 0.");
    return false;
  }
  problem.EmissionKind = s.EmissionMode == ld::Settings::EmissionImpulse ? ld::Emission::Impulse
                                                                         : ld::Emission::Continuous;
  // This rank keeps the voxels of its own box.
  int extent[6], dims[3];
  this->Image->GetExtent(extent);
  ld::Box keep;
  for (int a = 0; a < 3; ++a)
  {
    dims[a] = this->Whole[2 * a + 1] - this->Whole[2 * a] + 1;
    keep.Lo[a] = extent[2 * a] - this->Whole[2 * a];
    keep.Hi[a] = this->Idle ? keep.Lo[a] : keep.Lo[a] + problem.Dims[a];
  }
  ld::Sources::Placement placed = ld::Sources::Place(
    seeds, dims, problem.Spacing, s.SourceRadius, s.SourceStrength, problem.VoxelVolume(), keep);
  problem.Sources = std::move(placed.Voxels);
  this->SeedsUsed = placed.Used;
  const std::int64_t numSeeds = static_cast<std::int64_t>(seeds.size());
  if (placed.Used > 0 && (placed.Outside > 0 || placed.Invalid > 0))
  {
    vtkWarningWithObjectMacro(this->Filter,
      << placed.Outside << " of " << numSeeds << " seed points lie outside the image bounds and "
      << placed.Invalid << " have non-finite coordinates; they are ignored.");
  }
  if (placed.Used == 0 && !(s.UseInitialFluence && numSeeds == 0))
  {
    double bounds[6];
    this->Input->GetBounds(bounds);
    vtkErrorWithObjectMacro(this->Filter,
      "None of the " << numSeeds << " seed points lies inside the image (bounds " << bounds[0]
                     << ".." << bounds[1] << ", " << bounds[2] << ".." << bounds[3] << ", "
                     << bounds[4] << ".." << bounds[5]
                     << "): place at least one seed inside the volume.");
    return false;
  }
  return true;
}

bool vtkLightDiffusionInputs::ReadOptionalScalars(
  vtkImageData* image, vtkDataArray* selected, std::vector<double>& scalars)
{
  vtkDataArray* array = selected ? selected : image->GetPointData()->GetScalars();
  if (!array || array->GetNumberOfComponents() != 1 ||
    array->GetNumberOfTuples() != image->GetNumberOfPoints())
  {
    return false;
  }
  CopyToDouble(array, scalars);
  return true;
}

ld::PointField vtkLightDiffusionInputs::ReadPointField(
  vtkDataArray* array, vtkIdType numPoints, bool scaled)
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
  std::vector<double> values;
  CopyToDouble(array, values);
  for (double v : values)
  {
    const bool valid = std::isfinite(v) && v >= 0.0;
    field.Invalid += valid ? 0 : 1;
    field.Largest = valid ? std::max(field.Largest, v) : field.Largest;
  }
  // A double array may hold values beyond float's range (D = 1e300, Ka = 1e-300): they are
  // divided by a power of two near the largest in double, before the float conversion.
  const bool inside = !scaled || field.Largest == 0.0 ||
    (field.Largest >= std::ldexp(1.0, -60) && field.Largest <= std::ldexp(1.0, 60));
  field.Scale = inside ? 1.0 : ld::Problem::PowerOfTwo(field.Largest);
  field.Values.resize(values.size());
  const double normal = std::numeric_limits<float>::min();
  for (std::size_t i = 0; i < values.size(); ++i)
  {
    const double v = values[i] / field.Scale;
    field.Values[i] = static_cast<float>(v);
    // A value float holds on its own but not next to the largest (a span beyond float's).
    if (values[i] >= normal && v < normal)
    {
      ++field.Lost;
      field.Smallest = field.Lost == 1 ? values[i] : std::min(field.Smallest, values[i]);
    }
  }
  return field;
}

ld::SeedIndices vtkLightDiffusionInputs::ContinuousIndices(
  vtkImageData* image, vtkPointSet* seeds, const int corner[3])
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

vtkSmartPointer<vtkPointSet> vtkLightDiffusionInputs::AtDataCentre(
  vtkImageData* image, const int whole[6], vtkPointSet* seeds)
{
  if (!seeds || !seeds->GetFieldData()->GetAbstractArray(
                  vtkLightDiffusionSeedSource::AtDataCentreName()))
  {
    return nullptr;
  }
  // The whole extent's centre, not this piece's: every rank places the same seeds.
  const double middle[3] = { 0.5 * (whole[0] + whole[1]), 0.5 * (whole[2] + whole[3]),
    0.5 * (whole[4] + whole[5]) };
  double centre[3];
  image->TransformContinuousIndexToPhysicalPoint(middle, centre);
  vtkSmartPointer<vtkPointSet> moved;
  moved.TakeReference(seeds->NewInstance());
  moved->ShallowCopy(seeds);
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  const vtkIdType count = seeds->GetNumberOfPoints();
  points->SetNumberOfPoints(count);
  for (vtkIdType s = 0; s < count; ++s)
  {
    double x[3];
    seeds->GetPoint(s, x);
    points->SetPoint(s, x[0] + centre[0], x[1] + centre[1], x[2] + centre[2]);
  }
  moved->SetPoints(points);
  moved->GetFieldData()->RemoveArray(vtkLightDiffusionSeedSource::AtDataCentreName());
  return moved;
}
