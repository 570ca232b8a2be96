// SPDX-License-Identifier: BSD-3-Clause
#include "vtkLightDiffusionSeedSource.h"

#include "vtkFieldData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkIntArray.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPolyData.h"

vtkStandardNewMacro(vtkLightDiffusionSeedSource);

vtkLightDiffusionSeedSource::vtkLightDiffusionSeedSource()
{
  // One seed on the spot: a ball of random points makes the first result depend on where they
  // land (some in tissue, some in air).
  this->NumberOfPoints = 1;
  this->Radius = 0.0;
}

void vtkLightDiffusionSeedSource::SetCenter(double x, double y, double z)
{
  // ParaView pushes the panel's default (0, 0, 0) when it creates the proxy: that must not
  // count as a choice. Any other value (the widget, a script, the bounds domain) does.
  if (x != 0.0 || y != 0.0 || z != 0.0)
  {
    if (this->AtDataCentre)
    {
      this->AtDataCentre = false;
      this->Modified();
    }
  }
  this->Superclass::SetCenter(x, y, z);
}

int vtkLightDiffusionSeedSource::RequestData(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  if (!this->Superclass::RequestData(request, inputVector, outputVector))
  {
    return 0;
  }
  if (this->AtDataCentre)
  {
    vtkNew<vtkIntArray> mark;
    mark->SetName(AtDataCentreName());
    mark->InsertNextValue(1);
    vtkPolyData::GetData(outputVector)->GetFieldData()->AddArray(mark);
  }
  return 1;
}

void vtkLightDiffusionSeedSource::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "AtDataCentre: " << (this->AtDataCentre ? "on" : "off") << "\n";
}
