// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkLightDiffusionLabels
 * @brief   vtkLightDiffusion's runs per seed label (SeedLabelArray), and their output.
 *
 * For each distinct label of the seeds' label array, an inner vtkLightDiffusion with the outer
 * filter's settings (and no history, region or labels of its own) diffuses the light of that
 * label's seeds; ld::Labels assembles the runs into the outer output: "Fluence_<label>",
 * "Fluence" (their sum), "Irradiance", "DominantSeed", "Region" with a threshold, the inner
 * runs' field data and the per-label lists. The inner filter is kept across executions, so
 * that its OpenCL context and compiled kernels are reused. Errors are reported on the outer
 * filter.
 */
#ifndef vtkLightDiffusionLabels_h
#define vtkLightDiffusionLabels_h

#include "ldLabels.h"

#include "vtkSmartPointer.h"

class vtkDataArray;
class vtkImageData;
class vtkInformationVector;
class vtkLightDiffusion;
class vtkPointSet;

class vtkLightDiffusionLabels
{
public:
  vtkLightDiffusionLabels();
  ~vtkLightDiffusionLabels();

  /**
   * Runs `outer`'s settings once per label on its inputs and writes its outputs. Returns false
   * after reporting on `outer`.
   */
  bool Execute(vtkLightDiffusion* outer, vtkInformationVector** inputVector,
    vtkInformationVector* outputVector);
  /// The inner filter of the last runs (what they did: its Last* values).
  vtkLightDiffusion* GetInner() const;
  /// Seconds the last Execute took.
  double GetWallTime() const { return this->WallTime; }

private:
  struct Runs;
  vtkDataArray* FindLabels(vtkLightDiffusion* outer, vtkPointSet* seeds);
  void PrepareInner(vtkLightDiffusion* outer, vtkImageData* input);
  bool RunLabel(vtkLightDiffusion* outer, long long label, const std::vector<std::int64_t>& ids,
    vtkPointSet* seeds, Runs& runs);
  void WriteOutput(vtkLightDiffusion* outer, vtkImageData* input, vtkImageData* output, Runs& runs);

  vtkSmartPointer<vtkLightDiffusion> Inner;
  double WallTime = 0.0;
};

#endif
