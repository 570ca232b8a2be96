// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkLightDiffusionSeedSource
 * @brief   The Light Diffusion panel's Point Cloud: seeds that start at the centre of the data.
 *
 * A vtkPointSource (Center, NumberOfPoints, Radius) whose points follow the centre of the image
 * that vtkLightDiffusion diffuses into, until Center is set to anything other than its initial
 * (0, 0, 0). ParaView sets the seed widget's Center from the data's bounds when it knows them
 * (the GUI, after Apply), but a pvpython script that creates the filter before its reader has
 * updated leaves (0, 0, 0), which lies outside most volumes. While it follows the data, the
 * output holds the points around (0, 0, 0) and the one-tuple field array
 * "LightDiffusionSeedsAtDataCentre": vtkLightDiffusion then moves them by the world position of
 * its whole extent's centre, which only it knows (the seed source has no input, so it reads no
 * data on any rank). Used alone, the points are those of a vtkPointSource around (0, 0, 0).
 */
#ifndef vtkLightDiffusionSeedSource_h
#define vtkLightDiffusionSeedSource_h

#include "LightDiffusionFiltersModule.h"
#include "vtkPointSource.h"

class LIGHTDIFFUSIONFILTERS_EXPORT vtkLightDiffusionSeedSource : public vtkPointSource
{
public:
  static vtkLightDiffusionSeedSource* New();
  vtkTypeMacro(vtkLightDiffusionSeedSource, vtkPointSource);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// The field array that marks seeds given relative to the centre of the data.
  static const char* AtDataCentreName() { return "LightDiffusionSeedsAtDataCentre"; }

  /// A Center other than (0, 0, 0) places the seeds there from now on.
  void SetCenter(double x, double y, double z) override;
  void SetCenter(const double c[3]) override { this->SetCenter(c[0], c[1], c[2]); }

  /// Whether the seeds still follow the centre of the data (Center never moved).
  vtkGetMacro(AtDataCentre, bool);

protected:
  vtkLightDiffusionSeedSource();
  ~vtkLightDiffusionSeedSource() override = default;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

private:
  bool AtDataCentre = true;

  vtkLightDiffusionSeedSource(const vtkLightDiffusionSeedSource&) = delete;
  void operator=(const vtkLightDiffusionSeedSource&) = delete;
};

#endif
