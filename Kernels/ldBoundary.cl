// SPDX-License-Identifier: BSD-3-Clause
// The boundary condition at the grid's faces. Every kernel takes its boundary terms from here,
// so that a new condition is a change to this file (and to the host, see below) only.
//
// All kernels treat a side whose neighbour would lie outside the grid (a missing side) alike:
// the neighbour is replaced by the point itself, so the difference across that side, hence its
// flux, is exactly 0, and the condition enters as a wall term W D phi per missing side, with
// the point's D and phi. W = ld_wall(c) for an axis whose coefficient in the kernel is c:
//   dt/h^2  the time steps (ld_step, ld_step_vector, ld_step_fused): subtracted from the increment
//   1/h^2   the steady operator (ld_apply, ld_apply_vector): added to its diagonal;
//           the energy outflow (ld_energy_rows): the rate through the faces
//   1/h     the irradiance (ld_irradiance): the face flux, -W D phi at a low face, +W D phi at a
//           high one
// The interface:
//   LD_WALLS                 1 if a missing side has a wall term; 0 compiles the terms out
//   ld_wall(c)               W, linear in c (the same condition serves all three scalings)
//   ld_walls2(lo, hi, c)     W summed over the two sides of one axis (lo, hi: that side is missing)
//   ld_wall_sum(...)         W summed over a point's missing sides (ld_step)
//   ld_wall_xy(...)          the same per lane of a chunk, for x and y (the vector kernels)
// The sums fix the order in which the walls are added (x low, x high, then (y low + y high),
// then (z low + z high)): every step kernel adds them in this order, which keeps their results
// bit-identical to each other.
//
// The conditions:
//   vacuum (LD_VACUUM=1)      phi = 0 one spacing outside the grid: the missing neighbour's
//                             difference would be -phi, so W = c
//   reflective (LD_VACUUM=0)  no flux through the faces: no wall term
//
// Adding one, for example a partially reflecting (Robin) face, phi = r phi one spacing outside
// (0 <= r <= 1; r = 0 is vacuum, r = 1 reflective), so W = (1 - r) c:
//   1. here, a branch after vacuum's (LD_ROBIN_R: r, a build option):
//        #elif LD_ROBIN
//        #define LD_WALLS 1
//        #define ld_wall(c) ((real)(1 - LD_ROBIN_R) * (c))
//   2. on the host, the build options that select it (next to -DLD_VACUUM in the OpenCL
//      solver's program options), and the same wall term in the C++ reference solver, which
//      the Backends test compares every kernel against.
// A condition whose W also depends on D (an extrapolated boundary at 2 A D, say) does not fit
// W D phi with W from c alone: the kernels' products (sum W) D phi would have to change too.
// Vacuum's W must stay exactly c (no multiplication by 1): its results are bit for bit those
// of the reference and of earlier builds.

#if LD_VACUUM
#define LD_WALLS 1
#define ld_wall(c) (c)
#else
#define LD_WALLS 0
#define ld_wall(c) ((real)0)
#endif

// W over the low and high side of one axis; lo, hi: that side is missing.
inline real ld_walls2(const bool lo, const bool hi, const real c)
{
  return (lo ? ld_wall(c) : (real)0) + (hi ? ld_wall(c) : (real)0);
}

// W over the missing sides of one point (xlo .. zhi: that side is missing), in the order of
// ld_wall_xy followed by the z pair, so that ld_step gives ld_step_vector's bits.
inline real ld_wall_sum(const bool xlo, const bool xhi, const bool ylo, const bool yhi,
  const bool zlo, const bool zhi, const real cx, const real cy, const real cz)
{
  real w = xlo ? (real)0 + ld_wall(cx) : (real)0;
  w = xhi ? w + ld_wall(cx) : w;
  w += ld_walls2(ylo, yhi, cy);
  return w + ld_walls2(zlo, zhi, cz);
}

// W over the x and y sides of each lane of a chunk: in x only lane 0 (at the grid's x = 0)
// and the last lane (at x = nx - 1) can miss a side, in y all lanes alike.
inline realv ld_wall_xy(bool xlo, bool xhi, bool ylo, bool yhi, real cx, real cy)
{
  realv w = (realv)0;
  if (xlo || xhi)
  {
    const intv lane = (intv)(LD_LANES);
    w = select(w, w + ld_wall(cx), (lane == 0) & (intv)(xlo ? -1 : 0));
    w = select(w, w + ld_wall(cx), (lane == LD_VW - 1) & (intv)(xhi ? -1 : 0));
  }
  return w + ld_walls2(ylo, yhi, cy);
}
