// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::Sources
 * @brief   Seed points to source voxels, and the summaries the solvers and the history need.
 *
 * Place() turns seeds, given in continuous index coordinates of the whole grid, into the
 * problem's source voxels. A seed belongs to the grid when it lies within half a voxel of it;
 * it emits its strength spread evenly over the voxels within the source radius of it (world
 * units, so an anisotropic spacing gives an ellipsoid of voxels), or into the nearest voxel when
 * no voxel is that close. Seeds are placed on the whole grid and each rank keeps the voxels of
 * its own box, so that a ball crossing pieces has the same voxels and rates on every rank; the
 * rates of overlapping balls add up in seed order, so the sums are the same bits everywhere.
 *
 * Summary measures what the sources and the initial fluence inject and where: the solvers need
 * the bounding box (light spreads from it one point per step) and the maximum (their scale),
 * the history table the injected energy. Distributed, every rank measures its part and the
 * caller reduces the members over the ranks. VTK-free.
 */
#ifndef ldSources_h
#define ldSources_h

#include "LightDiffusionFiltersModule.h"
#include "ldPartition.h"
#include "ldProblem.h"

#include <array>
#include <cstdint>
#include <vector>

namespace ld
{

/// Seeds in continuous index coordinates (0 at the lower corner of the grid, along each axis);
/// a seed with a non-finite coordinate is invalid.
using SeedIndices = std::vector<std::array<double, 3>>;

class LIGHTDIFFUSIONFILTERS_EXPORT Sources
{
public:
  struct Placement
  {
    /// Sorted by Index (of the kept box, x fastest), one entry per voxel.
    std::vector<SourceVoxel> Voxels;
    std::int64_t Used = 0;    ///< seeds inside the grid
    std::int64_t Outside = 0; ///< seeds farther than half a voxel from it
    std::int64_t Invalid = 0; ///< seeds with a non-finite coordinate
  };

  /**
   * seeds: on the whole grid of `grid` points along each axis, with `spacing`. Each seed
   * emits `strength` per unit tau: its voxels get the rate strength / (count x voxelVolume).
   * Only the voxels inside `keep` (a box of the whole grid; empty: none) are returned, indexed
   * within it.
   */
  static Placement Place(const SeedIndices& seeds, const int grid[3], const double spacing[3],
    double radius, double strength, double voxelVolume, const Box& keep);

  /**
   * The indices [lo, hi] within `reach` (in voxels, >= 0, possibly huge or infinite) of the
   * continuous index `c` on an axis of `n` points, clamped to [0, n - 1] in double before any
   * conversion to int: a reach beyond 2^31 voxels covers the axis instead of wrapping. lo > hi
   * when none is that close.
   */
  static void Reach(double c, double reach, int n, int& lo, int& hi);
  /// The voxels of the whole grid within `radius` of point c (the ball of Place, unclipped by a
  /// box, in i, j, k order), or none.
  static std::vector<std::array<int, 3>> Ball(
    const double c[3], const int grid[3], const double spacing[3], double radius);
};

/// What a problem's sources and initial fluence inject (see ld::Sources).
struct LIGHTDIFFUSIONFILTERS_EXPORT SourceSummary
{
  /// Bounds of the voxels with a source or a non-zero initial fluence, in whole-grid indices,
  /// half-open ([Lo, Hi)); Lo > Hi when there are none.
  double Lo[3];
  double Hi[3];
  /// The largest source rate or initial fluence.
  double Maximum = 0.0;
  /// Sum of the source rates and of the initial fluence, times the voxel volume, over the
  /// points this rank owns.
  double Sums[2] = { 0.0, 0.0 };

  /**
   * Measures `problem`, which covers the box `local` of the whole grid, counting the energies
   * of the points in `owned` only (so that over the ranks every point counts once).
   */
  static SourceSummary Measure(const Problem& problem, const Box& local, const Box& owned);

  /// The bounds as a box (empty when there is nothing).
  Box Bounds() const;
  /// Energy injected per unit tau (continuous emission; 0 for an impulse).
  double InjectedRate(Emission emission) const;
  /// Energy present at tau = 0 (initial fluence, plus the sources of an impulse).
  double InjectedAtStart(Emission emission) const;
};

} // namespace ld

#endif
