// SPDX-License-Identifier: BSD-3-Clause
#include "vtkLightDiffusionPieces.h"

#include "ldPartition.h"
#include "vtkLightDiffusionHalo.h"

#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkImageData.h"
#include "vtkMultiProcessController.h"
#include "vtkNew.h"
#include "vtkObject.h"
#include "vtkPointData.h"
#include "vtkPointSet.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"

#include <algorithm>
#include <vector>

vtkImageData* vtkLightDiffusionPieces::GetImage() const
{
  return this->Image;
}

vtkPointSet* vtkLightDiffusionPieces::GetSeeds() const
{
  return this->Seeds;
}

bool vtkLightDiffusionPieces::Split(vtkObject* filter, vtkMultiProcessController* controller,
  vtkLightDiffusionHalo* halo, vtkImageData* input, const int whole[6], int ghostLayers,
  bool& replicated)
{
  const int ranks = controller->GetNumberOfProcesses();
  const int rank = controller->GetLocalProcessId();
  int mine[6];
  input->GetExtent(mine);
  if (input->GetNumberOfPoints() == 0)
  {
    mine[0] = mine[2] = mine[4] = 0;
    mine[1] = mine[3] = mine[5] = -1;
  }
  std::vector<int> extents(6 * static_cast<std::size_t>(ranks));
  controller->AllGather(mine, extents.data(), 6);
  const ld::Partition::Layout layout =
    halo->GetEditablePartition().Compute(extents, whole, rank, ghostLayers);
  if (layout == ld::Partition::Layout::Invalid)
  {
    vtkErrorWithObjectMacro(filter,
      "Cannot split the work over " << ranks << " ranks: " << halo->GetPartition().GetError()
                                    << ".");
    return false;
  }
  replicated = layout == ld::Partition::Layout::Replicated;
  return true;
}

bool vtkLightDiffusionPieces::Gather(vtkObject* filter, vtkMultiProcessController* controller,
  vtkLightDiffusionHalo* halo, vtkImageData* input, const int whole[6],
  vtkDataArray* const arrays[4], const bool used[4], vtkPointSet* seeds)
{
  const ld::Partition& part = halo->GetPartition();
  const ld::Box& box = part.GetLocal(part.GetRank());
  this->Idle = box.IsEmpty();
  int localExtent[6];
  for (int a = 0; a < 3; ++a)
  {
    localExtent[2 * a] = whole[2 * a] + box.Lo[a];
    localExtent[2 * a + 1] = whole[2 * a] + box.Hi[a] - 1;
  }
  this->Image = vtkSmartPointer<vtkImageData>::New();
  int standIn[6] = { 0, 0, 0, 0, 0, 0 }; // one point, for a rank that owns none
  this->Image->SetExtent(this->Idle ? standIn : localExtent);
  this->Image->SetOrigin(input->GetOrigin());
  this->Image->SetSpacing(input->GetSpacing());
  this->Image->SetDirectionMatrix(input->GetDirectionMatrix());
  std::fill(this->Arrays, this->Arrays + 4, nullptr);
  for (int index = 0; index < 4; ++index)
  {
    if (used[index] && !this->ExchangeArray(filter, halo, input, arrays[index], index))
    {
      return false;
    }
  }
  this->GatherSeeds(controller, part.GetNumberOfRanks(), seeds);
  return true;
}

bool vtkLightDiffusionPieces::ExchangeArray(vtkObject* filter, vtkLightDiffusionHalo* halo,
  vtkImageData* input, vtkDataArray* array, int index)
{
  const vtkIdType piecePoints = input->GetNumberOfPoints();
  const bool usable = piecePoints == 0 ||
    (array && array->GetNumberOfComponents() == 1 && array->GetNumberOfTuples() == piecePoints);
  if (!halo->AllTrue(usable))
  {
    if (!usable)
    {
      vtkErrorWithObjectMacro(filter,
        "Input array " << index
                       << (array ? " is not a single-component point array" : " is missing")
                       << " on the piece of rank " << halo->GetPartition().GetRank()
                       << ": select a single-component point array of the image.");
    }
    else
    {
      vtkErrorWithObjectMacro(filter, "Another rank has no usable input array " << index << ".");
    }
    return false;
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
  field->SetNumberOfTuples(this->Image->GetNumberOfPoints());
  if (!this->Idle)
  {
    std::copy(exchanged.begin(), exchanged.end(), field->GetPointer(0));
  }
  else
  {
    field->FillValue(0.0);
  }
  this->Image->GetPointData()->AddArray(field);
  this->Arrays[index] = field;
  return true;
}

void vtkLightDiffusionPieces::GatherSeeds(
  vtkMultiProcessController* controller, int ranks, vtkPointSet* seeds)
{
  // The seed input is either the same on all ranks (asked for as one piece) or split among
  // them: the same lengths and values everywhere mean the first, taken once.
  std::vector<double> xyz;
  const vtkIdType count = seeds ? seeds->GetNumberOfPoints() : 0;
  for (vtkIdType i = 0; i < count; ++i)
  {
    double x[3];
    seeds->GetPoint(i, x);
    xyz.insert(xyz.end(), x, x + 3);
  }
  const vtkIdType sent = 3 * count;
  std::vector<vtkIdType> lengths(static_cast<std::size_t>(ranks));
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
      std::equal(
        every.begin() + offsets[r], every.begin() + offsets[r] + lengths[r], every.begin());
  }
  const vtkIdType total = same ? lengths[0] : offsets.back() + lengths.back();
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(total / 3);
  for (vtkIdType i = 0; i < total / 3; ++i)
  {
    points->SetPoint(i, &every[3 * i]);
  }
  this->Seeds = vtkSmartPointer<vtkPolyData>::New();
  this->Seeds->SetPoints(points);
}
