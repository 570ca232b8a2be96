// SPDX-License-Identifier: BSD-3-Clause
// Problems shared by the C++ tests and the verification programs: VTK-free, so that ldGpuCheck
// (which links only the core) can use them too.
#ifndef ldTestProblems_h
#define ldTestProblems_h

#include "ldProblem.h"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace ldtest
{

/// ||a - b||_2 / ||b||_2 in double (||a - b||_2 where b is 0), for any two indexable arrays.
template <typename A, typename B>
double RelativeL2(const A& a, const B& b)
{
  double d = 0.0, n = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    const double x = static_cast<double>(a[i]) - static_cast<double>(b[i]);
    d += x * x;
    n += static_cast<double>(b[i]) * static_cast<double>(b[i]);
  }
  return n > 0.0 ? std::sqrt(d / n) : std::sqrt(d);
}

/// Sets the grid of `p`: nx x ny x nz points with spacing hx x hy x hz.
inline void SetGrid(ld::Problem& p, int nx, int ny, int nz, double hx, double hy, double hz)
{
  p.Dims[0] = nx;
  p.Dims[1] = ny;
  p.Dims[2] = nz;
  p.Spacing[0] = hx;
  p.Spacing[1] = hy;
  p.Spacing[2] = hz;
}

/// The backend comparisons' medium: 37 x 30 x 23 points at 0.7 x 1.0 x 1.6, with (dfield) a
/// smoothly varying D, a slab 1000x less diffusive and a closed wall (D = 0) with a hole; a
/// varying, constant or no absorption; three sources of different rates, one on the grid's
/// corner. Every kernel specialisation and boundary kind meets something it must get right.
inline ld::Problem BackendProblem(
  bool dfield, ld::Absorption absorption, ld::Boundary boundary, ld::Emission emission)
{
  ld::Problem p;
  SetGrid(p, 37, 30, 23, 0.7, 1.0, 1.6);
  p.BoundaryKind = boundary;
  p.EmissionKind = emission;
  const std::int64_t n = p.NumberOfPoints();
  p.DConstant = 0.8;
  p.AbsorptionKind = absorption;
  p.KaConstant = absorption == ld::Absorption::Constant ? 0.015 : 0.0;
  p.Albedo = 0.97;
  if (dfield)
  {
    p.DField.resize(static_cast<std::size_t>(n));
  }
  if (absorption == ld::Absorption::Field)
  {
    p.KaField.resize(static_cast<std::size_t>(n));
  }
  for (int k = 0; k < p.Dims[2]; ++k)
  {
    for (int j = 0; j < p.Dims[1]; ++j)
    {
      for (int i = 0; i < p.Dims[0]; ++i)
      {
        const std::size_t q =
          static_cast<std::size_t>(i + p.Dims[0] * (j + static_cast<std::int64_t>(p.Dims[1]) * k));
        if (dfield)
        {
          double d = 0.5 + 0.4 * std::sin(0.3 * i) * std::cos(0.2 * j + 0.1 * k);
          d *= (i >= 20 && i <= 22) ? 1e-3 : 1.0;
          d = (k == 15 && !(i > 8 && i < 12 && j > 8 && j < 12)) ? 0.0 : d;
          p.DField[q] = static_cast<float>(d);
        }
        if (absorption == ld::Absorption::Field)
        {
          p.KaField[q] = static_cast<float>(0.02 + 0.01 * std::cos(0.25 * (i + j + k)));
        }
      }
    }
  }
  const std::int64_t sy = p.Dims[0], sz = sy * p.Dims[1];
  p.Sources.push_back({ 0, 0.5 });
  p.Sources.push_back({ 10 + 12 * sy + 8 * sz, 2.0 });
  p.Sources.push_back({ 11 + 12 * sy + 8 * sz, 1.0 });
  return p;
}

/// Plain preconditioned CG in double, from x = 0 to ||b - A x|| <= tolerance ||b||:
/// apply(p, q) sets q = A p and precondition(r, z) sets z = M^-1 r (vectors of b's size).
/// Returns the iterations, or -1 when maxIterations pass without reaching the tolerance.
template <typename Apply, typename Precondition>
int PreconditionedCG(Apply apply, Precondition precondition, const std::vector<double>& b,
  double tolerance, int maxIterations, std::vector<double>& x)
{
  const std::size_t n = b.size();
  std::vector<double> r(b), z(n), p(n), q(n);
  x.assign(n, 0.0);
  auto dot = [n](const std::vector<double>& u, const std::vector<double>& v) {
    double s = 0.0;
    for (std::size_t i = 0; i < n; ++i)
      s += u[i] * v[i];
    return s;
  };
  const double bb = dot(b, b);
  precondition(r, z);
  p = z;
  double rz = dot(r, z);
  for (int it = 1; it <= maxIterations; ++it)
  {
    apply(p, q);
    const double alpha = rz / dot(p, q);
    for (std::size_t i = 0; i < n; ++i)
    {
      x[i] += alpha * p[i];
      r[i] -= alpha * q[i];
    }
    if (dot(r, r) <= tolerance * tolerance * bb)
      return it;
    precondition(r, z);
    const double next = dot(r, z), beta = next / rz;
    rz = next;
    for (std::size_t i = 0; i < n; ++i)
      p[i] = z[i] + beta * p[i];
  }
  return -1;
}

} // namespace ldtest

#endif
