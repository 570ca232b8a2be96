// SPDX-License-Identifier: BSD-3-Clause
// The README's CT recipe and a volume rendering of the fluence, shared by the example viewer and
// the regression-image tests, so that the pictures the tests check are made the way the example
// makes them.
#ifndef LightDiffusionCTRecipe_h
#define LightDiffusionCTRecipe_h

#include "vtkLightDiffusion.h"

#include <vtkAbstractVolumeMapper.h>
#include <vtkColorTransferFunction.h>
#include <vtkNew.h>
#include <vtkPiecewiseFunction.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>

namespace ldexample
{

/// The README's "CT airways" recipe: edge stopping at 25 HU/mm, air that barely absorbs and
/// tissue that absorbs within millimetres (so light that crosses a wall does not spread), each
/// seed emitting into the voxels within 3 mm.
inline void ApplyCTRecipe(vtkLightDiffusion* light)
{
  light->SetSourceRadius(3.0);
  light->SetGradientContrast(25.0);
  light->SetAbsorptionMode(vtkLightDiffusion::ABSORPTION_TRANSFER_FUNCTION);
  light->AddAbsorptionPoint(-1100, 1e-4);
  light->AddAbsorptionPoint(-600, 1e-4);
  light->AddAbsorptionPoint(-300, 0.3);
  light->AddAbsorptionPoint(3000, 0.3);
}

/// A renderer holding one volume of `mapper`'s scalars, with these transfer functions and
/// linear interpolation.
inline vtkSmartPointer<vtkRenderer> VolumeRenderer(
  vtkAbstractVolumeMapper* mapper, vtkColorTransferFunction* color, vtkPiecewiseFunction* opacity)
{
  vtkNew<vtkVolumeProperty> property;
  property->SetColor(color);
  property->SetScalarOpacity(opacity);
  property->SetInterpolationTypeToLinear();
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(property);
  auto renderer = vtkSmartPointer<vtkRenderer>::New();
  renderer->AddVolume(volume);
  return renderer;
}

} // namespace ldexample

#endif
