// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::Problem
 * @brief   VTK-free description of one light-diffusion problem on a regular grid.
 *
 * The grid holds Dims[0]*Dims[1]*Dims[2] points, x fastest. The unknown is the fluence phi at
 * the points; it obeys
 *
 *   d(phi)/d(tau) = div(D grad phi) - Ka phi + q        (tau = c t)
 *
 * discretised conservatively: the flux through the face between two neighbouring points uses
 * the harmonic mean of their D (FaceD), so a point with D = 0 is a closed wall.
 *
 * An axis with a single point is not discretised: a 1 x N x N image is a 2-D problem.
 * Vacuum boundaries put phi = 0 on the layer of points one spacing outside the grid (the face
 * to it uses the boundary point's own D); reflective boundaries carry no flux.
 */
#ifndef ldProblem_h
#define ldProblem_h

#include "LightDiffusionFiltersModule.h"

#include <cstdint>
#include <string>
#include <vector>

namespace ld
{

enum class Boundary : int
{
  Vacuum = 0,
  Reflective = 1
};

enum class Absorption : int
{
  /// Ka = KaConstant everywhere (0 gives no absorption term at all).
  Constant = 0,
  /// Ka = (1 - Albedo) * Kt with Kt = 1/(3 D): computed from D where it is needed, no buffer.
  FromAlbedo = 1,
  /// Ka from KaField, one value per point.
  Field = 2
};

enum class Emission : int
{
  /// Sources inject Rate (power per unit volume) at every step.
  Continuous = 0,
  /// Sources set the initial fluence to Rate (energy per unit volume); nothing is added later.
  Impulse = 1
};

struct SourceVoxel
{
  std::int64_t Index;
  double Rate;
};

class LIGHTDIFFUSIONFILTERS_EXPORT Problem
{
public:
  int Dims[3] = { 1, 1, 1 };
  double Spacing[3] = { 1.0, 1.0, 1.0 };
  Boundary BoundaryKind = Boundary::Vacuum;

  /// D is DConstant unless DField holds one value per point; then D = DField * DFieldScale,
  /// so that a field beyond float's range (D0 = 1e39, say) is held as float values of order 1
  /// times a double scale (ld::MediumBuilder uses a power of two: exact, the same bits).
  double DConstant = 1.0;
  std::vector<float> DField;
  double DFieldScale = 1.0;

  Absorption AbsorptionKind = Absorption::Constant;
  double KaConstant = 0.0;
  double Albedo = 1.0;
  /// Ka = KaField * KaFieldScale (as DFieldScale).
  std::vector<float> KaField;
  double KaFieldScale = 1.0;

  Emission EmissionKind = Emission::Continuous;
  /// Sorted by Index, one entry per voxel.
  std::vector<SourceVoxel> Sources;

  /// Fluence at tau = 0, one value per point (empty: zero). Resumes a run, or sets up a mode.
  std::vector<float> InitialFluence;

  std::int64_t NumberOfPoints() const
  {
    return static_cast<std::int64_t>(this->Dims[0]) * this->Dims[1] * this->Dims[2];
  }
  bool HasDField() const { return !this->DField.empty(); }
  double D(std::int64_t i) const
  {
    return this->HasDField() ? static_cast<double>(this->DField[i]) * this->DFieldScale
                            : this->DConstant;
  }
  /// Absorption at point i (+inf for FromAlbedo where D = 0 and Albedo < 1).
  double Ka(std::int64_t i) const;
  /// True when the scene has any absorption term at all.
  bool HasAbsorption() const;
  /// Volume of one voxel: the product of the spacing over the discretised axes.
  double VoxelVolume() const;
  /// 1/h^2 of an axis, or 0 for an axis with a single point.
  double InverseSpacingSquared(int axis) const;

  /// Empty when the problem is consistent, otherwise a message for the user.
  std::string Validate() const;

  /**
   * Largest stable time step, in double precision: 1 / max_i sum_faces D_face / h^2.
   * Absorption is treated implicitly (see ld::Solver) and does not enter. Under this limit
   * every coefficient of the explicit update is non-negative, so the scheme obeys a discrete
   * maximum principle: no negative fluence, no growth without a source. For a homogeneous
   * medium it equals the von Neumann limit h^2/(2 D d). Returns +inf when nothing can diffuse.
   */
  double StabilityLimit() const;
  /// The same over the points of the box [lo, hi) only (one rank's owned points).
  double StabilityLimit(const int lo[3], const int hi[3]) const;

  /// Coefficient of the face between two points: harmonic mean, 0 when either side is 0;
  /// written so that it cannot overflow and is exactly symmetric in a and b.
  /// The power of two nearest to x (> 0, finite), else 1: the scales by which the backends
  /// make their numbers O(1) (exact in binary floating point, so ordinary results keep their
  /// bits).
  static double PowerOfTwo(double x);

  static double FaceD(double a, double b)
  {
    const double s = a + b, lo = a < b ? a : b, hi = a < b ? b : a;
    return s > 0.0 ? 2.0 * lo * (hi / s) : 0.0;
  }
};

} // namespace ld

#endif
