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

namespace ld
{

class Partition;
class Solver;

class LIGHTDIFFUSIONFILTERS_EXPORT Solution
{
public:
  /**
   * Writes the fluence (components 1) or the irradiance (3) into `out`, x fastest.
   * part: the partition of a distributed run (null when serial); `out` then covers this rank's
   * piece, the solver's grid its local box. factor: the resolution factor of a serial run;
   * `solved` is the solver's grid and `dims` the output's. False when the solver fails.
   */
  static bool Read(Solver& solver, int components, const Partition* part, int factor,
    const int solved[3], const int dims[3], float* out);

private:
  static bool ReadAll(Solver& solver, int components, float* out);
};

} // namespace ld

#endif
