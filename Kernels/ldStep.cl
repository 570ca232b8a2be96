// SPDX-License-Identifier: BSD-3-Clause
// The explicit (FTCS) time step, one step per launch, and the continuous sources added after it.
//
// Step kernels: ld_step_vector (explicit vectors marching up z, the whole box in one launch:
// the default on CPUs), ld_step (one work-item per point, any box), ld_step_interior (the same
// for points whose six neighbours exist, without boundary tests; the host runs it on the
// interior of the box and ld_step on the slabs at the grid's faces: "split", the default on
// GPUs). All give the same bits at every point.

// One FTCS step over the box [o, o + b) of an n[0] x n[1] x n[2] grid: out = step(phi).
// c* = dt/h^2 per axis (0 for an axis with one point). A missing neighbour (outside the grid)
// is the point itself, so its difference and flux are exactly 0, and the wall term of each
// missing side (ldBoundary.cl) is subtracted once, after the fluxes. These are, expression
// for expression, the arithmetic of ld_step_interior and ld_step_vector, so every step kernel
// gives the same bits at every point: which kernel runs where (the split's slabs, a
// box too narrow for the vector kernel, a rank's piece) never changes the result.
__kernel void ld_step(__global const store* restrict phi, __global store* restrict out,
  __global const store* restrict dfield, __global const store* restrict kafield, const real d0,
  const real kinv, const real kalb, const real dt, const real cx, const real cy, const real cz,
  const int nx, const int ny, const int nz, const int ox, const int oy, const int oz,
  const int bx, const int by, const int bz)
{
  const int li = get_global_id(0), lj = get_global_id(1), lk = get_global_id(2);
  if (li >= bx || lj >= by || lk >= bz)
  {
    return;
  }
  const int i = li + ox, j = lj + oy, k = lk + oz;
  const long sy = nx, sz = (long)nx * ny;
  const long p = i + j * sy + k * sz;
  const real pc = LD_LD(phi, p);
  const real dc = LD_D(p);
  const bool xl = i > 0, xr = i < nx - 1, yl = j > 0, yr = j < ny - 1, zl = k > 0, zr = k < nz - 1;
  const real xm = xl ? LD_LD(phi, p - 1) : pc, xp = xr ? LD_LD(phi, p + 1) : pc;
  const real ym = yl ? LD_LD(phi, p - sy) : pc, yp = yr ? LD_LD(phi, p + sy) : pc;
  const real zm = zl ? LD_LD(phi, p - sz) : pc, zp = zr ? LD_LD(phi, p + sz) : pc;
#if LD_D_FIELD
  const real fxm = ld_face_half(dc, xl ? LD_LD(dfield, p - 1) : dc);
  const real fxp = ld_face_half(dc, xr ? LD_LD(dfield, p + 1) : dc);
  const real fym = ld_face_half(dc, yl ? LD_LD(dfield, p - sy) : dc);
  const real fyp = ld_face_half(dc, yr ? LD_LD(dfield, p + sy) : dc);
  const real fzm = ld_face_half(dc, zl ? LD_LD(dfield, p - sz) : dc);
  const real fzp = ld_face_half(dc, zr ? LD_LD(dfield, p + sz) : dc);
#else
  const real fxm = d0, fxp = d0, fym = d0, fyp = d0, fzm = d0, fzp = d0;
#endif
  real acc = LD_TWO(cx) * (fxm * (xm - pc) + fxp * (xp - pc));
  acc += LD_TWO(cy) * (fym * (ym - pc) + fyp * (yp - pc));
  acc += LD_TWO(cz) * (fzm * (zm - pc) + fzp * (zp - pc));
#if LD_WALLS
  if (!xl || !xr || !yl || !yr || !zl || !zr)
  {
    acc -= ld_wall_sum(!xl, !xr, !yl, !yr, !zl, !zr, cx, cy, cz) * dc * pc;
  }
#endif
  real v = pc + acc;
  LD_ABSORB(v, dc, LD_LD(kafield, p));
  // Under the limit v >= 0 exactly; rounding may leave -1 ulp, which must not show.
  LD_ST(out, p, fmax(v, (real)0));
}

// The same step for points whose six neighbours all lie inside the grid (the host launches it
// on the interior of the box, and ld_step on the boundary slabs): no per-side selects or masks,
// which are most of the point kernel's instructions once PoCL vectorises it. Bit for bit the
// result of ld_step (same expressions, with no missing neighbour).
__kernel void ld_step_interior(__global const store* restrict phi, __global store* restrict out,
  __global const store* restrict dfield, __global const store* restrict kafield, const real d0,
  const real kinv, const real kalb, const real dt, const real cx, const real cy, const real cz,
  const int nx, const int ny, const int nz, const int ox, const int oy, const int oz,
  const int bx, const int by, const int bz)
{
  const int li = get_global_id(0), lj = get_global_id(1), lk = get_global_id(2);
  if (li >= bx || lj >= by || lk >= bz)
  {
    return;
  }
  const int i = li + ox, j = lj + oy, k = lk + oz;
  const long sy = nx, sz = (long)nx * ny;
  const long p = i + j * sy + k * sz;
  const real pc = LD_LD(phi, p);
  const real dc = LD_D(p);
  real acc = (real)0;
  // An axis with one point has no neighbours (the same for every work-item: no divergence).
  if (nx > 1)
  {
    acc += LD_TWO(cx) * (LD_FLUX_IN(dc, p - 1, pc) + LD_FLUX_IN(dc, p + 1, pc));
  }
  if (ny > 1)
  {
    acc += LD_TWO(cy) * (LD_FLUX_IN(dc, p - sy, pc) + LD_FLUX_IN(dc, p + sy, pc));
  }
  if (nz > 1)
  {
    acc += LD_TWO(cz) * (LD_FLUX_IN(dc, p - sz, pc) + LD_FLUX_IN(dc, p + sz, pc));
  }
  real v = pc + acc;
  LD_ABSORB(v, dc, LD_LD(kafield, p));
  LD_ST(out, p, fmax(v, (real)0));
}

// ---- Chunk helpers, shared by ld_step_vector and ld_step_fused -------------------------------
// The new value of a chunk before absorption, from its neighbours' fluence and its faces, in
// ld_step's order of operations; `walls`: some side is missing (then the wall terms, wallxy from
// ld_wall_xy and wallz from ld_walls2, are subtracted).
// Every vector step evaluates it through this one function, so that they agree bit for bit.
inline realv ld_update_v(realv pc, realv dc, realv xm, realv xp, realv fxm, realv fxp, realv ym,
  realv yp, realv fym, realv fyp, realv pm, realv pp, realv fzm, realv fzp, real cx, real cy,
  real cz, realv wallxy, real wallz, bool walls)
{
  realv acc = LD_TWO(cx) * (fxm * (xm - pc) + fxp * (xp - pc));
  acc += LD_TWO(cy) * (fym * (ym - pc) + fyp * (yp - pc));
  acc += LD_TWO(cz) * (fzm * (pm - pc) + fzp * (pp - pc));
#if LD_WALLS
  if (walls)
  {
    acc -= (wallxy + wallz) * dc * pc;
  }
#endif
  return pc + acc;
}

// The x neighbours of the chunk at phi[p] (global) and its x faces, with LOAD(buffer, index)
// for the vector loads (ld_step_vector; the fused kernel takes its x faces from its ring).
// Inside the grid they are loads one point to either side, and the x- faces shifted one lane
// are the x+ faces (with one scalar face for the last lane, between dc's last lane and the next
// point: one scalar load, a software conversion in half); a lane at the grid's x face sees
// itself there (difference 0), and loads stay in the row. The face that multiplies that zero difference
// only has to be finite: at x = nx - 1 it is D there, which saves a division.
#if LD_D_FIELD
#define LD_X_FACES_INNER(LOAD, fxm, fxp)                                                           \
  fxm = ld_face_half_v(dc, LOAD(dfield, p - 1));                                                   \
  fxp = LD_SHIFTL(fxm, ld_face_half(LD_LAST(dc), LD_LD(dfield, p + LD_VW)))
#define LD_X_FACES_EDGE(LOAD, fxm, fxp)                                                            \
  fxm = ld_face_half_v(dc, xlo ? LD_SHIFTR(dc.s0, dc) : LOAD(dfield, p - 1));                      \
  fxp = LD_SHIFTL(fxm, xhi ? LD_LAST(dc) : ld_face_half(LD_LAST(dc), LD_LD(dfield, p + LD_VW)))
#else
#define LD_X_FACES_INNER(LOAD, fxm, fxp) fxm = fxp = (realv)d0
#define LD_X_FACES_EDGE(LOAD, fxm, fxp) fxm = fxp = (realv)d0
#endif
#define LD_X_NEIGHBOURS(LOAD, xm, xp, fxm, fxp)                                                    \
  if (!xlo && !xhi)                                                                                \
  {                                                                                                \
    xm = LOAD(phi, p - 1);                                                                         \
    xp = LOAD(phi, p + 1);                                                                         \
    LD_X_FACES_INNER(LOAD, fxm, fxp);                                                              \
  }                                                                                                \
  else                                                                                             \
  {                                                                                                \
    xm = xlo ? LD_SHIFTR(pc.s0, pc) : LOAD(phi, p - 1);                                            \
    xp = xhi ? LD_SHIFTL(pc, LD_LAST(pc)) : LOAD(phi, p + 1);                                      \
    LD_X_FACES_EDGE(LOAD, fxm, fxp);                                                               \
  }

// The step with explicit vectors, for CPUs (the default there): one work-item takes LD_VW
// consecutive points of an x-row and marches them up a segment of kseg z-planes, so the
// fluence, D and z face of the plane below stay in registers (one of the six faces and two
// of the seven fluence loads per point are saved), and PoCL does not have to vectorise across
// work-items. The x- faces of a chunk, shifted by one lane, are its x+ faces (one more face
// saved). It covers the whole box, grid faces included, in one launch: a missing neighbour
// is replaced by the point itself (its difference, hence its flux, is exactly 0) and the
// wall terms (ldBoundary.cl) are subtracted; which sides are missing is the same for all
// lanes in y and z and known per lane in x, so there are no masked loads. For a chunk with
// all six neighbours the expressions are ld_step_interior's, so the result is bit for bit
// the same there. Needs bx >= LD_VW: the last chunk of a row is shifted back to end at the
// box's end and recomputes (and writes the same values to) a few points of its neighbour.
__kernel void ld_step_vector(__global const store* restrict phi, __global store* restrict out,
  __global const store* restrict dfield, __global const store* restrict kafield, const real d0,
  const real kinv, const real kalb, const real dt, const real cx, const real cy, const real cz,
  const int nx, const int ny, const int nz, const int ox, const int oy, const int oz,
  const int bx, const int by, const int bz, const int kseg)
{
  const int c = get_global_id(0), lj = get_global_id(1), s = get_global_id(2);
  const int k0 = s * kseg;
  if (c * LD_VW >= bx || lj >= by || k0 >= bz)
  {
    return;
  }
  const int i0 = min(c * LD_VW, bx - LD_VW) + ox, j = lj + oy;
  const int kend = min(k0 + kseg, bz) + oz;
  const long sy = nx, sz = (long)nx * ny;
  // Missing neighbours: x per lane (first and last chunk of the grid only), y and z for all.
  const bool xlo = i0 == 0, xhi = i0 + LD_VW == nx, ylo = j == 0, yhi = j == ny - 1;
  const realv wallxy = ld_wall_xy(xlo, xhi, ylo, yhi, cx, cy);
  int k = k0 + oz;
  long p = i0 + j * sy + k * sz;
  realv pc = LD_SVLOAD(phi, p);
  realv dc = LD_DV(p);
  realv pm = pc, fzm = dc;
  if (k > 0)
  {
    pm = LD_SVLOAD(phi, p - sz);
    fzm = LD_FACEV(dc, LD_DV(p - sz));
  }
  for (; k < kend; ++k, p += sz)
  {
    realv pp = pc, dp = dc, fzp = dc;
    if (k < nz - 1)
    {
      pp = LD_SVLOAD(phi, p + sz);
      dp = LD_DV(p + sz);
      fzp = LD_FACEV(dc, dp);
    }
    realv xm, xp, fxm, fxp;
    LD_X_NEIGHBOURS(LD_SVLOAD, xm, xp, fxm, fxp)
    const realv ym = ylo ? pc : LD_SVLOAD(phi, p - sy), yp = yhi ? pc : LD_SVLOAD(phi, p + sy);
    const realv fym = ylo ? dc : LD_FACEV(dc, LD_DV(p - sy));
    const realv fyp = yhi ? dc : LD_FACEV(dc, LD_DV(p + sy));
    const real wallz = ld_walls2(k == 0, k == nz - 1, cz);
    realv v = ld_update_v(pc, dc, xm, xp, fxm, fxp, ym, yp, fym, fyp, pm, pp, fzm, fzp, cx, cy,
      cz, wallxy, wallz, xlo || xhi || ylo || yhi || wallz != (real)0);
    LD_ABSORB(v, dc, LD_SVLOAD(kafield, p));
    LD_SVSTORE(out, p, fmax(v, (realv)0));
    pm = pc;
    pc = pp;
    dc = dp;
    fzm = fzp;
  }
}

// Continuous sources: out[idx[s]] += inc[s] (inc = dt q / (1 + dt Ka), merged per voxel on the
// host).
__kernel void ld_add_sources(__global store* restrict out, __global const long* restrict idx,
  __global const real* restrict inc, const int count)
{
  const int s = get_global_id(0);
  if (s < count)
  {
    const long p = idx[s];
    LD_ST(out, p, LD_LD(out, p) + inc[s]);
  }
}
