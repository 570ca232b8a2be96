// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::Solution
 * @brief   A solver's fluence or irradiance on the grid of the output.
 *
 * The solver's grid is not always the output's: a distributed rank solves on its local box
 * (its owned points and ghost layers) and outputs its own piece, and a run with a resolution
 * factor solves on a coarser grid and outputs the input grid, trilinearly interpolated
 * (ld::Coarsening). VTK-free.
 */
#ifndef ldSolution_h
#define ldSolution_h

#include "LightDiffusionFiltersModule.h"

#include <cstdint>

namespace ld
{

class Partition;
class Solver;

class LIGHTDIFFUSIONFILTERS_EXPORT Solution
{
public:
  /// How the solver's grid lies on the output's.
  struct Layout
  {
    /// The partition of a distributed run (null when serial): the output is this rank's piece,
    /// the solver's grid its local box.
    const Partition* Part = nullptr;
    /// The resolution factor of a serial run, the solver's grid and the output's.
    int Factor = 1;
    int Solved[3] = { 1, 1, 1 };
    int Dims[3] = { 1, 1, 1 };
  };

  /// Writes the fluence (components 1) or the irradiance (3) into `out`, x fastest. False when
  /// the solver fails.
  static bool Read(Solver& solver, int components, const Layout& layout, float* out);

  /**
   * The fluence on a log scale for display: out = 1 + log10(phi / peak) / decades, clamped to
   * [0, 1] (0 where phi = 0, or everywhere when peak <= 0). ParaView's default linear transfer
   * function then shows `decades` decades of light instead of only its hottest voxels; the
   * result does not change when the sources are scaled.
   */
  static void LogNormalise(
    const float* phi, std::int64_t n, double peak, double decades, float* out);

private:
  static bool ReadAll(Solver& solver, int components, float* out);
};

} // namespace ld

#endif
