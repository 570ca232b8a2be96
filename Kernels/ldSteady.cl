// SPDX-License-Identifier: BSD-3-Clause
// The steady state, Jacobi-preconditioned conjugate gradients on A phi = q: the operator
// (ld_apply, ld_apply_vector) and the updates (ld_cg_xr, ld_cg_p, ld_cg_residual, ld_clamp); the dot products
// are in ldReduce.cl.
//
// (A x)_i = sum_faces D_f (x_i - x_nb)/h^2 + (sum of W over the missing sides) D_i x_i + Ka_i x_i
// (W: ldBoundary.cl); c* = 1/h^2 here (0 for a single-point axis).
// kalb3 = (1 - albedo)/3, so that Ka = kalb3 / D in the albedo mode. Rows that nothing can reach
// (no coupling and no absorption, or infinite Ka where D = 0) have invdiag = 0 and stay 0.

// Either y = A x (diagonal == 0) or invdiag = 1 / diag(A) (diagonal == 1; x and y unused).
__kernel void ld_apply(__global const real* restrict phi, __global real* restrict y,
  __global const store* restrict dfield, __global const store* restrict kafield, const real d0,
  const real ka0, const real kalb3, const real cx, const real cy, const real cz, const int nx,
  const int ny, const int nz, __global real* restrict invdiag, const int diagonal)
{
  // No contraction into FMAs, here and in ld_apply_vector: then both give the same bits,
  // whichever the compiler would fuse in its scalar and its vector code.
#pragma OPENCL FP_CONTRACT OFF
  const int i = get_global_id(0), j = get_global_id(1), k = get_global_id(2);
  if (i >= nx || j >= ny || k >= nz)
  {
    return;
  }
  const long sy = nx, sz = (long)nx * ny;
  const long p = i + j * sy + k * sz;
  const real dc = LD_D(p);
  const real pc = diagonal ? (real)0 : phi[p];
  real acc = (real)0, dsum = (real)0;
  // LD_FLUX reads phi: with diagonal set phi may be any buffer, its values are unused below.
#define LD_SIDE(inside, q, c)                                                                     \
  if (inside)                                                                                    \
  {                                                                                              \
    const real f = (c) * ld_face(dc, LD_D(q));                                                   \
    dsum += f;                                                                                   \
    if (!diagonal)                                                                               \
      acc += f * phi[q];                                                                         \
  }                                                                                              \
  else if (LD_WALLS)                                                                             \
  {                                                                                              \
    dsum += ld_wall(c) * dc;                                                                     \
  }
  if (nx > 1)
  {
    LD_SIDE(i > 0, p - 1, cx)
    LD_SIDE(i < nx - 1, p + 1, cx)
  }
  if (ny > 1)
  {
    LD_SIDE(j > 0, p - sy, cy)
    LD_SIDE(j < ny - 1, p + sy, cy)
  }
  if (nz > 1)
  {
    LD_SIDE(k > 0, p - sz, cz)
    LD_SIDE(k < nz - 1, p + sz, cz)
  }
#undef LD_SIDE
  const real ka = ld_absorption(dc, p, kafield, ka0, kalb3);
  const int decoupled = isinf(ka) || dsum + ka == (real)0;
  if (diagonal)
  {
    invdiag[p] = decoupled ? (real)0 : (real)1 / (dsum + ka);
  }
  else
  {
    y[p] = decoupled ? (real)0 : (dsum + ka) * pc - acc;
  }
}

// ld_face per lane (fmin/fmax, the factor 2 inside), so that ld_apply_vector keeps ld_apply's bits.
inline realv ld_face_v(realv a, realv b)
{
  const realv s = a + b, lo = fmin(a, b), hi = fmax(a, b);
  return select((realv)0, (real)2 * lo * (hi / s), s > (realv)0);
}
// y = A x for conjugate gradients with ld_step_vector's layout: a work-item takes LD_VW points of
// a row and marches them up kseg planes, carrying the z face of the plane below;
// the x+ faces are the x- faces shifted one lane. ld_apply's expressions in its order (x-, x+,
// y-, y+, z-, z+; a missing side adds its wall term W D to the diagonal, in x by a per-lane
// select), so the bits are ld_apply's. Needs nx >= LD_VW; the diagonal stays with ld_apply
// (once per solve).
__kernel void ld_apply_vector(__global const real* restrict phi, __global real* restrict y,
  __global const store* restrict dfield, __global const store* restrict kafield, const real d0,
  const real ka0, const real kalb3, const real cx, const real cy, const real cz, const int nx,
  const int ny, const int nz, const int kseg)
{
#pragma OPENCL FP_CONTRACT OFF
  const int c = get_global_id(0), j = get_global_id(1), s = get_global_id(2);
  const int k0 = s * kseg;
  if (c * LD_VW >= nx || j >= ny || k0 >= nz)
  {
    return;
  }
  const int i0 = min(c * LD_VW, nx - LD_VW), kend = min(k0 + kseg, nz);
  const long sy = nx, sz = (long)nx * ny;
  const bool xlo = i0 == 0, xhi = i0 + LD_VW == nx;
  const intv lane = (intv)(LD_LANES);
  // Per lane: is the x- (x+) neighbour inside the grid?
  const intv inm = xlo ? lane != (intv)0 : (intv)(-1);
  const intv inp = xhi ? lane != (intv)(LD_VW - 1) : (intv)(-1);
  const realv none = (realv)0;
  int k = k0;
  long p = i0 + j * sy + k * sz;
  realv dc = LD_DV(p);
  realv fzm = none;
  if (nz > 1 && k > 0)
  {
    fzm = cz * ld_face_v(dc, LD_DV(p - sz));
  }
  for (; k < kend; ++k, p += sz)
  {
    const realv pc = LD_VLOAD(phi, p);
    realv dsum = none, acc = none;
    // x: the neighbours inside the row (a lane at the grid's x face reads itself, unused).
    const realv dm = xlo ? LD_SHIFTR(dc.s0, dc) : LD_DV(p - 1);
    const realv xm = xlo ? LD_SHIFTR(pc.s0, pc) : LD_VLOAD(phi, p - 1);
    const realv xp = xhi ? LD_SHIFTL(pc, LD_LAST(pc)) : LD_VLOAD(phi, p + 1);
    const realv fxm = cx * ld_face_v(dc, dm);
#if LD_D_FIELD
    const real dnext = xhi ? LD_LAST(dc) : LD_LD(dfield, p + LD_VW);
#else
    const real dnext = d0;
#endif
    const realv fxp = LD_SHIFTL(fxm, cx * ld_face(LD_LAST(dc), dnext));
    const realv wallx = LD_WALLS ? ld_wall(cx) * dc : none;
    dsum += select(wallx, fxm, inm);
    acc += select(none, fxm * xm, inm);
    dsum += select(wallx, fxp, inp);
    acc += select(none, fxp * xp, inp);
    if (ny > 1)
    {
      if (j > 0)
      {
        const realv f = cy * ld_face_v(dc, LD_DV(p - sy));
        dsum += f;
        acc += f * LD_VLOAD(phi, p - sy);
      }
      else if (LD_WALLS)
      {
        dsum += ld_wall(cy) * dc;
      }
      if (j < ny - 1)
      {
        const realv f = cy * ld_face_v(dc, LD_DV(p + sy));
        dsum += f;
        acc += f * LD_VLOAD(phi, p + sy);
      }
      else if (LD_WALLS)
      {
        dsum += ld_wall(cy) * dc;
      }
    }
    realv dp = dc, fzp = none;
    if (nz > 1)
    {
      if (k > 0)
      {
        dsum += fzm;
        acc += fzm * LD_VLOAD(phi, p - sz);
      }
      else if (LD_WALLS)
      {
        dsum += ld_wall(cz) * dc;
      }
      if (k < nz - 1)
      {
        dp = LD_DV(p + sz);
        fzp = cz * ld_face_v(dc, dp);
        dsum += fzp;
        acc += fzp * LD_VLOAD(phi, p + sz);
      }
      else if (LD_WALLS)
      {
        dsum += ld_wall(cz) * dc;
      }
    }
#if LD_KA_MODE == 1
    const realv ka = (realv)ka0;
#elif LD_KA_MODE == 2
    const realv ka = select((realv)INFINITY, kalb3 / dc, dc > (realv)0);
#elif LD_KA_MODE == 3
    const realv ka = LD_SVLOAD(kafield, p) * ka0; // ld_absorption's field mode
#else
    const realv ka = none;
#endif
    const realv t = dsum + ka;
    const intv decoupled = isinf(ka) | (t == none);
    LD_VSTORE(y, p, select(t * pc - acc, none, decoupled));
    dc = dp;
    fzm = fzp;
  }
}

// x += alpha p, r -= alpha q with alpha = s[rz] / s[1] (0 on breakdown).
__kernel void ld_cg_xr(__global real* restrict x, __global real* restrict r,
  __global const real* restrict p, __global const real* restrict q, __global const real* restrict s,
  const int rz, const long n)
{
  const long i = get_global_id(0);
  if (i >= n)
  {
    return;
  }
  const real pq = s[1];
  const real alpha = pq > (real)0 ? s[rz] / pq : (real)0;
  x[i] += alpha * p[i];
  r[i] -= alpha * q[i];
}

// p = invdiag r + beta p with beta = s[rzNew] / s[rzOld] (first: beta = 0); scaled = 0: p = r +
// beta p (r is then z = M^-1 r, formed apart, and invdiag is not read).
__kernel void ld_cg_p(__global real* restrict p, __global const real* restrict r,
  __global const real* restrict invdiag, __global const real* restrict s, const int rzOld,
  const int rzNew, const int first, const int scaled, const long n)
{
  const long i = get_global_id(0);
  if (i >= n)
  {
    return;
  }
  const real old = s[rzOld];
  const real beta = first || !(old > (real)0) ? (real)0 : s[rzNew] / old;
  const real z = scaled ? invdiag[i] * r[i] : r[i];
  p[i] = z + (first ? (real)0 : beta * p[i]);
}

// The true residual: r = b - A x, with r = b and q = A x on entry.
__kernel void ld_cg_residual(__global real* restrict r, __global const real* restrict q, const long n)
{
  const long i = get_global_id(0);
  if (i < n)
  {
    r[i] -= q[i];
  }
}

// x = max(x, 0): the exact solution is non-negative (A is an M-matrix); CG leaves rounding noise.
__kernel void ld_clamp(__global real* restrict x, const long n)
{
  const long i = get_global_id(0);
  if (i < n)
  {
    x[i] = fmax(x[i], (real)0);
  }
}
