// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkLightDiffusionOutput
 * @brief   What vtkLightDiffusion computed, written into its outputs.
 *
 * The core returns plain values (ld::Region::Analysis, ld::History rows); this class turns them
 * into the arrays of the output image, its field data and the history table of output port 1,
 * under the names the documentation and the tests use. Field data values are one-tuple
 * arrays named "LightDiffusion...": numbers as doubles, text as strings.
 */
#ifndef vtkLightDiffusionOutput_h
#define vtkLightDiffusionOutput_h

#include "ldRegion.h"
#include "ldSolution.h"

#include <string>

namespace ld
{
class History;
class Solver;
}
class vtkFieldData;
class vtkFloatArray;
class vtkImageData;
class vtkObject;
class vtkTable;

class vtkLightDiffusionOutput
{
public:
  /// Appends a field data value (a name may then appear twice: callers add each once).
  static void AddValue(vtkFieldData* fd, const char* name, double value);
  static void AddString(vtkFieldData* fd, const char* name, const std::string& value);
  /// Adds a field data value in place of any of the same name (passed from the input, or set
  /// by an inner run).
  static void SetValue(vtkFieldData* fd, const char* name, double value);
  static void SetString(vtkFieldData* fd, const char* name, const std::string& value);

  /**
   * Makes `output` a copy of `input` (structure, point, cell and field data) with the solver's
   * "Fluence" (the active scalars) and, when `irradiance`, "Irradiance" (the active vectors),
   * read onto the output grid as `layout` says, Irradiance in world axes (rotated by the
   * input's direction matrix). A fluence that overflowed single precision is refused. Returns
   * false after reporting on `filter`.
   */
  /// Rotates 3-component vectors given along the index axes of `image` into world axes
  /// (E_world = R E_index, R its direction matrix); nothing for the identity.
  static void RotateToWorld(vtkImageData* image, vtkFloatArray* vectors);

  static bool WriteSolution(vtkObject* filter, ld::Solver& solver,
    const ld::Solution::Layout& layout, bool irradiance, vtkImageData* input, vtkImageData* output);

  /// The "Brightness" point array (see ld::Solution::LogNormalise), made the active scalars.
  static void WriteBrightness(
    vtkFloatArray* fluence, double peak, double decades, vtkImageData* output);

  /// The "Region" point array (unsigned char 0/1) and the region's field data.
  static void WriteRegion(const ld::Region::Analysis& analysis, vtkImageData* output);

  /// The history rows as the columns of `table` (Iteration, Tau, ...).
  static void WriteHistory(const ld::History& history, vtkTable* table);
};

#endif
