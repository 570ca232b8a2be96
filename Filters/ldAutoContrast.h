// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::AutoContrast
 * @brief   Chooses the edge-stopping contrast kappa (and an absorption window) from the data
 *          around the seeds.
 *
 * The paper's stated weakness is tuning (its Fig. 2c/2d): a kappa too large lets light cross
 * the walls and flood the neighbours, one too small holds it back inside the structure it
 * should fill. This class reads the scalar field in a ball around the seeds, where it sees
 * both the inside of the seeded structure and its walls:
 *
 * - gNoise = the median of |grad s| over the ball: most of the ball is homogeneous (inside the
 *   structure or around it), so this is the gradient of the noise;
 * - gEdge = the median of |grad s| over the voxels above the 90th percentile: the walls;
 * - kappa = gNoise / 3. The ratio of D inside (noise gradients) to D at the walls is about
 *   (gEdge / gNoise)^2 for any kappa well below gNoise, so a kappa near the noise already
 *   closes the walls as far as they can be closed; a smaller one only shortens the diffusion
 *   length sqrt(D/Ka) inside the structure (the light stops short), a larger one opens the
 *   walls (it overflows). Measured on the phantoms of Testing/Regions.
 * - the walls: the voxels above sqrt(gNoise gEdge), the geometric mean of the two populations.
 *
 * It also estimates the seeded structure's value (the median of s within SeedRadius of the
 * seeds) and the value at its walls (the median of s over the wall voxels), from which
 * Absorption() builds an absorption field that is low for values like the seeded structure and
 * high past its walls: light that leaks through a wall is then absorbed within about a voxel.
 * VTK-free; the caller converts seeds to continuous voxel indices.
 */
#ifndef ldAutoContrast_h
#define ldAutoContrast_h

#include "LightDiffusionFiltersModule.h"

#include <array>
#include <cstdint>
#include <vector>

namespace ld
{

class LIGHTDIFFUSIONFILTERS_EXPORT AutoContrast
{
public:
  struct Estimate
  {
    double Kappa = 0.0;         ///< chosen gradient contrast (scalar units per length)
    double NoiseGradient = 0.0; ///< median |grad s| around the seeds
    double EdgeGradient = 0.0;  ///< median |grad s| of the top decile around the seeds
    double WallGradient = 0.0;  ///< sqrt(NoiseGradient EdgeGradient): voxels above are walls
    double SeedValue = 0.0;     ///< median s within SeedRadius of the seeds
    /// The walls' value: the median s over the wall voxels (|grad s| >= WallGradient), or
    /// SplitValue where that lands on the seed's own class (see GuardEdge).
    double EdgeValue = 0.0;
    /// Otsu's threshold of the 3x3x3 medians in the ball: the value between the seed's class
    /// and the other one.
    double SplitValue = 0.0;
    bool EdgeFromSplit = false; ///< EdgeValue is SplitValue (the walls' median collapsed)
    double SeedSpread = 0.0;    ///< robust spread of the 3x3x3 medians within SeedRadius
    /// The absorption window's half-width: Window() where SeparateClass() finds a class of
    /// values between it and the walls, else |EdgeValue - SeedValue|.
    double Window = 0.0;
    std::int64_t Samples = 0;   ///< voxels read
  };

  /**
   * seeds: continuous voxel indices (0-based along each axis). radius: the neighbourhood, in
   * world units (<= 0: AutomaticRadius(spacing)). seedRadius: the ball giving the
   * structure's value (world units; at least the nearest voxels). Returns false (and leaves
   * est untouched) when no seed lies in the grid or the ball is homogeneous (no gradient).
   */
  static bool Choose(const double* scalars, const int dims[3], const double spacing[3],
    const std::vector<std::array<double, 3>>& seeds, double radius, double seedRadius,
    Estimate& est);

  /**
   * The neighbourhood's radius (world units) when none is given: max(12 hmin, 3 hmax), a ball 12
   * voxels of the finest spacing across, that still reaches 3 voxels along the coarsest axis. On
   * isotropic or mildly anisotropic grids (hmax <= 4 hmin) that is 12 hmin; on thick slices
   * (0.6 x 0.6 x 5 mm: 15 mm) 12 hmin alone would reach about one slice either side, too few
   * to see a wall across the slices.
   */
  static double AutomaticRadius(const double spacing[3]);

  /**
   * Otsu's two-class threshold of `values` (reordered): the split of the sorted values that
   * maximises the between-class variance n0 n1 (mean1 - mean0)^2, exact (no histogram: the
   * ball holds a few thousand values), returned as the midpoint of the two values either side
   * of it. The lowest value when all are equal or there are fewer than two.
   */
  static double Otsu(std::vector<double>& values);

  /**
   * The walls' value from the walls' median `edge` and Otsu's split `split` of the ball:
   * `edge`, unless it lies less than half as far from the seed's value as the split (on
   * either side), i.e. well within the seed's own class. There the
   * wall voxels are mostly the structure's own (a structure whose noise or texture makes most
   * of the ball's steep gradients, or whose walls are a minority of the ball), and a window
   * from that value would exclude the structure next to the seed: the split, the value
   * between the seed's class and the other, replaces it.
   */
  static double GuardEdge(double seedValue, double edge, double split);

  /// The absorption window's half-width: min(|edgeValue - seedValue|, 20 spread), the walls'
  /// partial-volume value unless the structure's own values are much tighter than that.
  static double Window(double seedValue, double edgeValue, double spread);

  /**
   * Whether the values between the narrow window (seedValue +- narrow) and the walls' value,
   * on the walls' side, form a class of their own: a homogeneous material (the lungs at
   * -850 HU beside airways at -1000) rather than the partial-volume voxels of the structure's
   * walls and thin parts. Read through 3x3x3 medians on the lattice of every second point:
   * true when the points of that band whose 6 lattice neighbours are all in it too (the
   * band's interior: a wall's partial-volume shell, one or two voxels thick, has none)
   * outnumber the lattice points within the narrow window (the structure's own class).
   * Choose() narrows the window only then.
   */
  static bool SeparateClass(
    const double* scalars, const int dims[3], double seedValue, double edgeValue, double narrow);

  /**
   * Ka per point: kaInside where |s - SeedValue| <= w, kaOutside where |s - SeedValue| >= 1.5 w
   * (w = Window, at most the distance to the walls' partial-volume value), linear in
   * between: the structure up to the middle of its walls keeps its light. The value is read
   * through a 3x3x3 median, so that noise does not punch absorbing holes into it.
   */
  static void Absorption(const double* scalars, const int dims[3], const Estimate& est,
    double kaInside, double kaOutside, std::vector<float>& ka);
};

} // namespace ld

#endif
