// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::Region
 * @brief   A region of interest from the fluence: normalise, threshold, compare, diagnose.
 *
 * The region is either grown from the seeds across faces where ln phi falls by at most
 * RegionDecay per voxel (Local, see Grow), or the set of points whose normalised fluence
 * reaches a threshold t in (0, 1]: linear, phi / max(phi); logarithmic,
 * 1 + log10(phi / max(phi)) / decades, clamped to [0, 1] (t = 0.5 with 4 decades keeps points
 * within 2 decades of the maximum).
 *
 * Diagnose() tells which way to turn the contrast: with the D field of the solve it measures
 * the light that crosses "edge" faces (faces with an edge point at either end: a point whose
 * scalar gradient is that of the walls near the seeds, see ld::AutoContrast; or, without
 * that, whose D is at most D0/2), as a fraction of all the light flowing across faces, and the
 * fraction of the region's boundary faces that open onto more of the seeded structure (the
 * outside point is no edge point and its value is like the structure's). Light that
 * overflows sends much of its flow through edges; light that stops short leaves a boundary
 * open onto the structure it should have filled. Advice: "overflow" above an edge-flow
 * fraction of 0.5, else "stops short" above an open-boundary fraction of 0.04, else "ok": the
 * thresholds that separate the overflowing runs from the short ones on the phantoms with
 * ground truth of Testing/Regions.
 *
 * Analyze() is the filter's region output: the mask from the settings, and the diagnostics with
 * the D of the run and the edges the automatic contrast sees around the seeds. VTK-free.
 */
#ifndef ldRegion_h
#define ldRegion_h

#include "LightDiffusionFiltersModule.h"
#include "ldSources.h" // SeedIndices

#include <cstdint>
#include <string>
#include <vector>

namespace ld
{

class Settings;

class LIGHTDIFFUSIONFILTERS_EXPORT Region
{
public:
  enum class Scale : int
  {
    Linear = 0,
    Logarithmic = 1,
    Local = 2
  };

  /// out[i] = normalised phi[i] in [0, 1] (all 0 when max(phi) <= 0).
  static void Normalize(
    const float* phi, std::int64_t n, Scale scale, double decades, std::vector<float>& out);

  /// region[i] = normalized[i] >= threshold (and > 0).
  static void Threshold(
    const std::vector<float>& normalized, double threshold, std::vector<unsigned char>& region);

  /**
   * The local criterion: the points reached from the seeds' nearest grid points by steps to a
   * face neighbour across which ln phi falls by at most `decay` per voxel, a voxel being the
   * smallest spacing (a step of h along an axis may fall by decay h / hmin); phi must be > 0
   * at both ends. Inside a structure where light diffuses freely ln phi falls slowly (by the
   * reciprocal of the diffusion length sqrt(D/Ka) per unit length and by the spreading of the
   * source near it), through an edge-stopping wall or into absorbing surroundings it falls
   * steeply; the test is scale-free (phi's magnitude never enters), so the region can follow a
   * structure along which the fluence falls by many decades. Seeds outside the grid are
   * skipped.
   */
  static void Grow(const float* phi, const int dims[3], const double spacing[3],
    const SeedIndices& seeds, double decay, std::vector<unsigned char>& region);

  /**
   * Adds to region the face neighbours of its points whose scalar lies within `wall` of
   * `seedValue`: the voxels on the structure's side of its walls' partial-volume value (the
   * convention that a voxel at least half inside belongs to the structure), which the
   * absorption window, drawn tighter around the structure's own values, may leave dark.
   */
  static void AddRim(const double* scalars, const int dims[3], double seedValue, double wall,
    std::vector<unsigned char>& region);

  struct Overlap
  {
    double Dice = 0.0; ///< 2 |P and T| / (|P| + |T|) (1 when both are empty)
    double Leak = 0.0; ///< |P \ T| / |P| (0 when P is empty)
    std::int64_t Predicted = 0, Truth = 0, Common = 0;
  };
  /// Compares a predicted mask with a ground truth (non-zero = inside).
  static Overlap Compare(
    const unsigned char* predicted, const unsigned char* truth, std::int64_t n);

  struct Diagnostics
  {
    double EdgeFlowFraction = 0.0;     ///< light flow through edge faces / all face flow
    double OpenBoundaryFraction = 0.0; ///< region boundary faces opening onto the structure
    std::int64_t BoundaryFaces = 0;
    std::string Advice;
  };
  /**
   * phi: fluence; d: D per point (empty: constant d0); edge: 1 at edge points (empty: the
   * points where D <= d0/2; no edges when d is empty too); like: 1 where the value is like the
   * seeded structure's (empty: everywhere); region: the thresholded mask (may be empty: then
   * only the flow fraction).
   */
  static Diagnostics Diagnose(const float* phi, const std::vector<float>& d, double d0,
    const std::vector<unsigned char>& edge, const std::vector<unsigned char>& like,
    const int dims[3], const double spacing[3], const std::vector<unsigned char>& region);

  /// The region of one run and what it says about the contrast.
  struct Analysis
  {
    /// 1 at the points of the region (RegionThreshold of the normalised fluence).
    std::vector<unsigned char> Mask;
    std::int64_t Inside = 0;
    /// The wall gradient the automatic contrast measured around the seeds, when it could.
    bool HasWallGradient = false;
    double WallGradient = 0.0;
    /// The diagnostics, for the diffusion modes whose D they can recompute (constant and
    /// gradient).
    bool HasDiagnostics = false;
    Diagnostics Diagnosis;
  };
  /**
   * The region of the fluence `phi` (over `dims` points) by the settings' threshold and scale,
   * and its diagnostics: D by edge stopping with the `kappa` the run used; the edge points,
   * whose gradient reaches the walls' (ld::AutoContrast on `scalars` around `seeds`, in
   * continuous indices); the points like the structure, within the automatic absorption's inner
   * window. scalars: null when there is no single-component scalar array (then no edges).
   */
  static Analysis Analyze(const float* phi, const int dims[3], const double spacing[3],
    const double* scalars, const SeedIndices& seeds, const Settings& settings, double kappa);
};

} // namespace ld

#endif
