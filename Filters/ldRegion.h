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
 * Diagnose() reads from the solution where the region ends and where the light goes (the
 * share of the light flow through wall faces, the kind of the region's boundary faces) and
 * says what to change, property and direction; see Diagnose.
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

class Problem;
class Settings;
class Solver;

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
  /// With `spreading`, a step from p to q may fall by ln(r_q / r_p) more where that is > 0,
  /// r being the distance to the nearest seed (at least the smallest spacing): the fall of a
  /// point source's 1/r spreading, which near a seed smaller than the structure's
  /// cross-section exceeds any decay (ln 2 from one voxel to two) and would stop the region
  /// before the light has spread to the structure's width.
  static void Grow(const float* phi, const int dims[3], const double spacing[3],
    const SeedIndices& seeds, double decay, std::vector<unsigned char>& region,
    bool spreading = false);

  /// Grow from the points `start` (flat indices; those with phi <= 0 are skipped), adding to
  /// `region` (sized to the grid, kept): the same criterion as Grow, with the spreading
  /// allowance of the seeds `centres` (continuous indices; null: none).
  static void GrowFrom(const float* phi, const int dims[3], const double spacing[3],
    const std::vector<std::int64_t>& start, double decay, std::vector<unsigned char>& region,
    const SeedIndices* centres = nullptr);

  /// A relay re-injects light where the region ends in the dark, below this fraction of the
  /// peak of the solve that lit it: there the fluence is at the solve's resolution (float, and
  /// a relative residual of 1e-4 to 1e-6), so the local fall tells nothing.
  static constexpr double RelayLevel = 1e-5;
  /// A relay whose additions are over this share background is refused and ends the relays.
  static constexpr double RelayLeakLimit = 0.1;

  struct RelayReport
  {
    int Relays = 0;          ///< relays whose growth was kept
    bool Leaked = false;     ///< the last relay was refused by the leak guard
    std::int64_t Added = 0;  ///< points the kept relays added
    std::string Error;       ///< the relay solve failed (the region is then the one before it)
  };
  /**
   * Relay seeding for a region that ends where the light is too dim to judge: up to
   * `maxRelays` times, the region's boundary points whose outside neighbour is dark in the
   * solve that lit them (below RelayLevel x its peak; the first solve is `phi`) and a way on
   * (`onward`, 1 where the structure may go on: like it and no wall; empty: everywhere) become a
   * distributed unit source, the steady state of the same medium is solved for it by `solver`
   * (any backend; it keeps its multigrid hierarchy from relay to relay, the medium being the
   * same) to the relative residual `tolerance`, and the region grows from those points by the
   * same local criterion with their spreading allowance (each is a one-voxel source, and a
   * thin branch's frontier is a few of them, not a surface). It stops when no boundary
   * point is dark and a way on, when a relay adds nothing, or when a relay's additions are
   * over RelayLeakLimit background (`background` non-empty; that relay is undone). A dark
   * point beyond a wall or unlike the structure is where the structure ended, not where its
   * light did: re-injecting there let the spreading allowance, large next to each one-voxel
   * source, step across the wall into similar tissue. It assumes that
   * where the structure goes on, the light re-injected inside it goes on along it too (the
   * walls stop the relayed light as they stopped the first), and the medium: D, Ka and the
   * boundary of `medium`, whose sources are replaced.
   */
  static RelayReport Relay(const Problem& medium, Solver& solver, double tolerance,
    const float* phi, int maxRelays, double decay, const std::vector<unsigned char>& background,
    std::vector<unsigned char>& region, const std::vector<unsigned char>& onward);

  /// What relays need: the medium (the grid of the fluence), the solver that re-solves it and
  /// its tolerance. A null Medium or Backend: no relays.
  struct RelayMedium
  {
    const Problem* Medium = nullptr;
    Solver* Backend = nullptr;
    double Tolerance = 1e-6;
  };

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

  /// What Diagnose reads besides the fluence and the region (none of it is the truth).
  struct Evidence
  {
    std::vector<float> D; ///< D per point (empty: constant D0)
    double D0 = 1.0;
    /// 1 at wall points (empty: where D <= D0/2; no walls when D is empty too).
    std::vector<unsigned char> Edge;
    /// 1 where the value is like the seeded structure's (empty: everywhere).
    std::vector<unsigned char> Like;
    /// 1 where the value is background: fully absorbing (empty: nowhere).
    std::vector<unsigned char> Background;
    Scale RegionScale = Scale::Local;
    double Decay = 0.5;      ///< RegionDecay (Local)
    double Absorption = 0.0; ///< Ka inside the structure
    bool DoublePrecision = false;
  };

  struct Diagnostics
  {
    double EdgeFlowFraction = 0.0;     ///< light flow through edge faces / all face flow
    double OpenBoundaryFraction = 0.0; ///< region boundary faces opening onto the structure
    double DarkFraction = 0.0;  ///< open faces whose outer fluence is below DarkLevel x peak
    double RegionDiffusion = 1.0; ///< geometric mean of D / D0 over the region's non-wall points
    double MediumFall = 0.0; ///< hmin sqrt(Ka / D) with that D: ln phi's fall per voxel
    double BackgroundFraction = 0.0; ///< region points in the background
    /// region boundary faces whose outside point is unlike the structure (outside the inner
    /// window): the region ends where the structure does
    double UnlikeBoundaryFraction = 0.0;
    double VolumeFraction = 0.0;     ///< region points / all points
    std::int64_t BoundaryFaces = 0;
    /// What to change, each "raise P", "lower P" or "use Precision Double".
    std::vector<std::string> Actions;
    std::string Advice;
  };
  /// Fluence below this fraction of its peak is at single precision's resolution.
  static constexpr double DarkLevel = 1e-7;
  /**
   * The region's diagnosis from the solution alone. Its boundary faces are walled (a wall
   * point at either end), open (the outside point is like the structure: the region ends
   * inside it) or neither. Causes, each naming a change:
   * - over half the light flow crosses walls (unless the region is sealed: no boundary face
   *   open (under 0.5 %), no point of it background (under 0.1 %), and over half its boundary
   *   faces point unlike the structure beyond it: the light crossed, the region did not), or
   *   over 4 % of
   *   the boundary is open while D
   *   stays above 0.8 D0 through the region (the contrast is blind to the walls too): the
   *   light crosses the walls, lower GradientContrast;
   * - over 10 % of the region is background, or it covers over half the volume: lower
   *   RegionDecay (Local) or raise RegionThreshold;
   * - over 4 % open and most open faces dark (fluence below DarkLevel x peak): lower
   *   AbsorptionCoefficient and use Precision Double;
   * - D below 3 % of D0 through the region: the contrast takes the structure's noise for
   *   walls, raise GradientContrast;
   * - (Local) the medium's own decay hmin sqrt(Ka/D) reaches 0.7 RegionDecay: lower
   *   AbsorptionCoefficient;
   * - (neither of these two while over 95 % of the boundary faces values unlike the
   *   structure's: the region does not end inside it, so they did no harm)
   * - over 4 % open, or (Local) RegionDecay under 5 times that decay, and none of the above:
   *   raise RegionDecay (or lower RegionThreshold).
   * The verdict is "overflow" (the first two), "stops short" (the others), both, or "ok";
   * Advice is "verdict: reasons - changes". The thresholds separate the runs of
   * Testing/Regions/advice_sweep.py (the tuning phantoms).
   */
  static Diagnostics Diagnose(const float* phi, const int dims[3], const double spacing[3],
    const std::vector<unsigned char>& region, const Evidence& e);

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
    RelayReport Relays;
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
  /// The same, relaying (Settings::RegionRelays, Local scale) on `relay`'s medium, whose grid
  /// must be phi's.
  static Analysis Analyze(const float* phi, const int dims[3], const double spacing[3],
    const double* scalars, const SeedIndices& seeds, const Settings& settings, double kappa,
    const RelayMedium& relay);
};

} // namespace ld

#endif
