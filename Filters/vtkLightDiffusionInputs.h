// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkLightDiffusionInputs
 * @brief   The inputs of one vtkLightDiffusion execution, read into an ld::Problem.
 *
 * The core builds the problem from plain values (ld::MediumBuilder, ld::Sources): the scalars
 * as doubles, the D, Ka and initial-fluence arrays as floats with a count of invalid values, the
 * seeds as continuous voxel indices of the whole grid. This class converts the VTK arrays and
 * point sets, of any type, hands them to the core, and reports on the filter what is wrong, in
 * the order the filter always checked: the scalars, the medium, the initial fluence, the
 * sources, then the problem as a whole.
 */
#ifndef vtkLightDiffusionInputs_h
#define vtkLightDiffusionInputs_h

#include "ldMediumBuilder.h"
#include "ldSources.h"

#include "vtkSmartPointer.h"
#include "vtkType.h"

#include <vector>

namespace ld
{
class Problem;
class Settings;
}
class vtkDataArray;
class vtkImageData;
class vtkObject;
class vtkPointSet;

class vtkLightDiffusionInputs
{
public:
  /**
   * `image`: the grid the problem is built on (the input, or a rank's local box); `arrays`: the
   * input arrays over it by index (ld::Settings::InputArray; null where none is selected);
   * `seeds`: every seed (null: none connected); `whole`: the whole extent, on which the seeds
   * are placed; `idle`: this rank owns no point (it keeps no source voxel); `input`: the
   * filter's input, whose bounds a message names when no seed lies inside.
   */
  vtkLightDiffusionInputs(vtkObject* filter, const ld::Settings& settings, vtkImageData* image,
    vtkDataArray* const arrays[4], vtkPointSet* seeds, const int whole[6], bool idle,
    vtkImageData* input);

  /**
   * Fills the medium, the initial fluence and the sources of `problem`, whose grid (Dims,
   * Spacing, BoundaryKind) is set, and validates it. `choice` holds the previous automatic
   * choice and receives this one, as far as the build got. Returns false after reporting.
   */
  bool BuildProblem(ld::Problem& problem, ld::MediumBuilder::Choice& choice);
  /// The seeds inside the grid, after BuildProblem.
  vtkIdType GetSeedsUsed() const { return this->SeedsUsed; }

  /// A D, Ka or initial-fluence array (null: none selected) with `numPoints` expected values;
  /// `scaled`: as float values times a power of two (see ld::PointField), else as they are.
  static ld::PointField ReadPointField(
    vtkDataArray* array, vtkIdType numPoints, bool scaled = true);
  /// The selected scalars, or else the active ones, as doubles when they are a
  /// single-component point array of `image`; false otherwise (nothing reported).
  static bool ReadOptionalScalars(
    vtkImageData* image, vtkDataArray* selected, std::vector<double>& scalars);
  /**
   * The seeds in continuous index coordinates of `image`'s grid, counted from its lower corner
   * `corner` (in index units); NaN for a seed with a non-finite coordinate, which the core
   * counts as invalid. No seeds (null) give none.
   */
  /**
   * Seeds given relative to the centre of the data (vtkLightDiffusionSeedSource, whose field
   * data then holds its AtDataCentreName() array), moved by the world position of the centre
   * of `whole` on `image`'s origin, spacing and direction; null for any other seeds, which are
   * used as they are.
   */
  static vtkSmartPointer<vtkPointSet> AtDataCentre(
    vtkImageData* image, const int whole[6], vtkPointSet* seeds);
  static ld::SeedIndices ContinuousIndices(
    vtkImageData* image, vtkPointSet* seeds, const int corner[3]);

private:
  bool ReadScalars(std::vector<double>& scalars);
  bool BuildMedium(ld::Problem& problem, std::vector<double>& scalars, const ld::SeedIndices& seeds,
    ld::MediumBuilder::Choice& choice);
  bool PlaceSources(ld::Problem& problem, const ld::SeedIndices& seeds);

  vtkObject* Filter;
  const ld::Settings& Settings;
  vtkImageData* Image;
  vtkDataArray* Arrays[4];
  vtkPointSet* Seeds;
  int Whole[6];
  bool Idle;
  vtkImageData* Input;
  vtkIdType SeedsUsed = 0;
};

#endif
