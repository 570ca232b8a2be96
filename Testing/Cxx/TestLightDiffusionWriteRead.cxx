// SPDX-License-Identifier: BSD-3-Clause
// The filter's output survives a .vti write/read round trip in the mode that Debian 12's VTK
// can read back (binary, zlib; the default appended mode is not readable there), and the
// appended mode is what the project never uses.
#include "vtkLightDiffusion.h"

#include "ldTestUtilities.h"

#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkXMLImageDataReader.h"
#include "vtkXMLImageDataWriter.h"

#include <cstring>

int TestLightDiffusionWriteRead(int, char*[])
{
  int failures = 0;
  vtkNew<vtkXMLImageDataReader> phantom;
  phantom->SetFileName(LD_SOURCE_DIR "/Data/airway-phantom.vti");
  vtkNew<vtkPoints> p;
  p->InsertNextPoint(25.2, 25.2, 90.0);
  vtkNew<vtkPolyData> seeds;
  seeds->SetPoints(p);
  vtkNew<vtkLightDiffusion> light;
  light->SetInputConnection(phantom->GetOutputPort());
  light->SetSourceData(seeds);
  light->SetNumberOfIterations(200);
  vtkNew<vtkXMLImageDataWriter> writer;
  writer->SetInputConnection(light->GetOutputPort());
  writer->SetDataModeToBinary();
  writer->SetCompressorTypeToZLib();
  const std::string file = std::string(LD_BINARY_DIR) + "/roundtrip.vti";
  writer->SetFileName(file.c_str());
  ldtest::Check(writer->Write() == 1, "wrote " + file, failures);
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(file.c_str());
  reader->Update();
  for (const char* name : { "Fluence", "Irradiance", "CT" })
  {
    vtkDataArray* a = light->GetOutput()->GetPointData()->GetArray(name);
    vtkDataArray* b = reader->GetOutput()->GetPointData()->GetArray(name);
    const bool same = a && b && a->GetNumberOfValues() == b->GetNumberOfValues() &&
      a->GetDataType() == b->GetDataType() &&
      std::memcmp(a->GetVoidPointer(0), b->GetVoidPointer(0),
        a->GetNumberOfValues() * a->GetDataTypeSize()) == 0;
    ldtest::Check(same, std::string(name) + " read back bit for bit", failures);
  }
  ldtest::Check(reader->GetOutput()->GetFieldData()->GetAbstractArray("LightDiffusionDevice") != nullptr,
    "field data read back", failures);
  return failures == 0 ? 0 : 1;
}
