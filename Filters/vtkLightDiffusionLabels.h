// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkLightDiffusionLabels
 * @brief   vtkLightDiffusion's runs per seed label (SeedLabelArray), and their output.
 *
 * For each distinct label of the seeds' label array, an inner filter (a vtkLightDiffusion that
 * the outer one configured with its settings, and no history, region or labels of its own)
 * diffuses the light of that label's seeds; ld::Labels assembles the runs into the outer
 * output: "Fluence_<label>", "Fluence" (their sum), "Irradiance", "DominantSeed", "Region"
 * with a threshold, the inner runs' field data and the per-label lists. Errors are reported
 * on the outer filter.
 *
 * It sees both filters as plain vtkAlgorithms (inputs, update, output) and the settings as
 * ld::Settings, so that it does not depend on vtkLightDiffusion, which depends on it.
 */
#ifndef vtkLightDiffusionLabels_h
#define vtkLightDiffusionLabels_h

#include "ldLabels.h"

#include "vtkSmartPointer.h"

class vtkAlgorithm;
class vtkDataArray;
class vtkImageData;
class vtkInformationVector;
class vtkPointSet;

class vtkLightDiffusionLabels
{
public:
  /**
   * Runs `inner` (configured with `settings`, the outer filter's) once per label of `outer`'s
   * inputs and writes `outer`'s outputs. Returns false after reporting on `outer`.
   */
  bool Execute(vtkAlgorithm* outer, vtkAlgorithm* inner, const ld::Settings& settings,
    vtkInformationVector** inputVector, vtkInformationVector* outputVector);
  /// Seconds the last Execute took.
  double GetWallTime() const { return this->WallTime; }

private:
  struct Runs;
  vtkDataArray* FindLabels(vtkAlgorithm* outer, const ld::Settings& settings, vtkPointSet* seeds);
  bool RunLabel(vtkAlgorithm* outer, long long label, const std::vector<std::int64_t>& ids,
    vtkPointSet* seeds, Runs& runs);
  void WriteOutput(vtkImageData* input, vtkImageData* output, Runs& runs);

  double WallTime = 0.0;
};

#endif
