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
 * Each label keeps its own inner filter, and so its own solver state: with time steps, a
 * request for a later frame continues every label from its cached state, exactly as a single
 * run does (its key: the medium, that label's seeds, the settings), and an earlier frame or
 * any change restarts it. The price is one solver (state, medium and, on OpenCL, a context)
 * per label between executions; labels that are gone are dropped at the next execution.
 * The inner filters stay connected to one image and one seed set per label, which are only
 * replaced when their content changes, so that their cache keys stay valid.
 *
 * It sees both filters as plain vtkAlgorithms (inputs, update, output) and the settings as
 * ld::Settings, so that it does not depend on vtkLightDiffusion, which depends on it.
 */
#ifndef vtkLightDiffusionLabels_h
#define vtkLightDiffusionLabels_h

#include "ldLabels.h"

#include "vtkSmartPointer.h"
#include "vtkType.h"

#include <functional>
#include <map>
#include <vector>

class vtkAlgorithm;
class vtkDataArray;
class vtkImageData;
class vtkInformationVector;
class vtkPointSet;
class vtkPolyData;

class vtkLightDiffusionLabels
{
public:
  /// Creates the inner filter if it is null, and configures it with the outer filter's
  /// settings (for one label: no history, labels or region of its own).
  using Configure = std::function<void(vtkSmartPointer<vtkAlgorithm>&)>;

  /**
   * Runs each label of `outer`'s inputs on its inner filter (configured by `configure` when
   * it is new or `outer` changed since) and writes `outer`'s outputs with `settings`, the outer
   * filter's. Returns false after reporting on `outer`.
   */
  bool Execute(vtkAlgorithm* outer, const Configure& configure, const ld::Settings& settings,
    vtkInformationVector** inputVector, vtkInformationVector* outputVector);
  /// Seconds the last Execute took.
  double GetWallTime() const { return this->WallTime; }
  /// The inner filter of the last label run (null before any).
  vtkAlgorithm* GetLastRun() const { return this->LastRun; }

private:
  struct Runs;
  // One label's inner filter and the seeds it is connected to (their coordinates, x y z).
  struct Entry
  {
    vtkSmartPointer<vtkAlgorithm> Inner;
    vtkSmartPointer<vtkPolyData> Seeds;
    std::vector<double> Points;
  };
  vtkDataArray* FindLabels(vtkAlgorithm* outer, const ld::Settings& settings, vtkPointSet* seeds);
  bool RunLabel(vtkAlgorithm* outer, long long label, const std::vector<std::int64_t>& ids,
    vtkPointSet* seeds, Runs& runs);
  void Prepare(const ld::Labels::Groups& groups, vtkAlgorithm* outer, const Configure& configure);
  void WriteOutput(vtkImageData* input, vtkImageData* output, Runs& runs);

  double WallTime = 0.0;
  std::map<long long, Entry> Entries;
  // The outer filter's MTime when the inner filters were last configured (0: never).
  vtkMTimeType ConfiguredAt = 0;
  // The input as the inner filters see it: one object for their lifetime, refilled per request.
  vtkSmartPointer<vtkImageData> Image;
  vtkAlgorithm* LastRun = nullptr;
};

#endif
