// SPDX-License-Identifier: BSD-3-Clause
// Light-diffusion kernels (OpenCL C 1.2). Embedded into the library at build time.
//
// The host specialises the program per scene with build options, so a kernel only reads the
// buffers and evaluates the terms that the scene has:
//   LD_DOUBLE      real is double (needs cl_khr_fp64), else float
//   LD_HALF        fields (fluence, D, Ka) are stored as half and computed in float: vload_half
//                  and vstore_half are core OpenCL 1.2, so no cl_khr_fp16 is needed. The host
//                  stores D / max D and Ka / max Ka (both in [0, 1]) and folds the maxima into
//                  the scalar arguments (see OpenCLSolver::SetCommonKernels)
//   LD_D_FIELD     D varies per point (buffer), else the argument d0
//   LD_KA_MODE     0: no absorption; 1: constant (argument kinv = 1/(1+dt Ka));
//                  2: from the albedo, Ka = (1-albedo)/(3 D), computed from D (argument kalb = dt (1-albedo)/3);
//                  3: per-point buffer
//   LD_VACUUM      phi = 0 one spacing outside the grid, else reflective (no flux)
// Indices are 64-bit so that grids over 2^31 points work.
//
// Step kernels: ld_step_vector (explicit vectors marching up z, the whole box in one launch:
// the default on CPUs), ld_step (one work-item per point, any box), ld_step_interior (the same
// for points whose six neighbours exist, without boundary tests; the host runs it on the
// interior of the box and ld_step on the slabs at the grid's faces: "split", the default on
// GPUs). All give the same bits at every point.

#if LD_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
typedef double real;
#else
typedef float real;
#endif

// `store` is the element type of the per-point buffers; LD_LD / LD_ST read and write them as real.
#if LD_HALF
typedef half store;
#define LD_LD(b, i) vload_half((i), (b))
// Round to nearest: unbiased, and monotone, so a value between two stored ones stays between them.
#define LD_ST(b, i, v) vstore_half_rte((v), (i), (b))
#else
typedef real store;
#define LD_LD(b, i) ((b)[i])
#define LD_ST(b, i, v) ((b)[i] = (v))
#endif

// Harmonic mean, written as 2 min (max/(a+b)): no overflow for large D, and exactly symmetric
// in a and b, so the flux leaving one point is bit for bit the flux entering its neighbour.
// LD_MIN/LD_MAX (used by ld_face_half) are comparisons, not fmin/fmax: D is never NaN, and
// fmin/fmax's NaN rules cost a compare and a blend each per vector on PoCL; for a == b both
// orders agree. Measured (RESULTS.md): 10 % faster in ld_step_interior. ld_face (fmin/fmax)
// stays for the irradiance and steady-state kernels; the step kernels use ld_face_half.
#define LD_MIN(a, b) ((a) < (b) ? (a) : (b))
#define LD_MAX(a, b) ((a) < (b) ? (b) : (a))
inline real ld_face(real a, real b)
{
  const real s = a + b, lo = fmin(a, b), hi = fmax(a, b);
  return s > (real)0 ? (real)2 * lo * (hi / s) : (real)0;
}

#if LD_D_FIELD
#define LD_D(p) LD_LD(dfield, p)
#define LD_FLUX(dc, p, pc) (ld_face(dc, LD_LD(dfield, p)) * (LD_LD(phi, p) - pc))
#else
#define LD_D(p) d0
#define LD_FLUX(dc, p, pc) (d0 * (LD_LD(phi, p) - pc))
#endif

// The linearly implicit absorption of the new value v at a point with D dc; ka (an expression
// for the point's Ka) is evaluated in the Ka-field mode only.
#if LD_KA_MODE == 1
#define LD_ABSORB(v, dc, ka) (v) *= kinv
#elif LD_KA_MODE == 2
// 1/(1 + dt Ka) with Ka = (1-albedo)/(3D), written so that D = 0 gives 0, not 0/0.
#define LD_ABSORB(v, dc, ka) (v) *= (dc) / ((dc) + kalb)
#elif LD_KA_MODE == 3
#define LD_ABSORB(v, dc, ka) (v) /= (real)1 + dt * (ka)
#else
#define LD_ABSORB(v, dc, ka)
#endif

// Half the harmonic mean of a and b: lo (hi / (a + b)). The factor 2 of every face is taken
// out once per axis (exact); fmax(s, FLT_MIN) is s whenever s > 0 (denormals are zero) and
// makes 0/0 a 0; symmetric in a and b, so both points of a face compute the same bits.
inline real ld_face_half(real a, real b)
{
  const real s = a + b, lo = LD_MIN(a, b), hi = LD_MAX(a, b);
  return lo * (hi / fmax(s, (real)FLT_MIN));
}
#if LD_D_FIELD
#define LD_FLUX_IN(dc, p, pc) (ld_face_half(dc, LD_LD(dfield, p)) * (LD_LD(phi, p) - pc))
#define LD_TWO(c) ((c) + (c))
#else
#define LD_FLUX_IN(dc, p, pc) LD_FLUX(dc, p, pc)
#define LD_TWO(c) (c)
#endif

// One FTCS step over the box [o, o + b) of an n[0] x n[1] x n[2] grid: out = step(phi).
// c* = dt/h^2 per axis (0 for an axis with one point). A missing neighbour (outside the grid)
// is the point itself, so its difference and flux are exactly 0, and in vacuum the wall term
// c D phi of each missing side is subtracted once, after the fluxes. These are, expression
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
#if LD_VACUUM
  if (!xl || !xr || !yl || !yr || !zl || !zr)
  {
    // The sum in ld_step_vector's order: x sides, then (y low + y high), then (z low + z high).
    real w = xl ? (real)0 : (real)0 + cx;
    w = xr ? w : w + cx;
    w += (yl ? (real)0 : cy) + (yr ? (real)0 : cy);
    acc -= (w + ((zl ? (real)0 : cz) + (zr ? (real)0 : cz))) * dc * pc;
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

// The step with explicit vectors, for CPUs (the default there): one work-item takes LD_VW
// consecutive points of an x-row and marches them up a segment of kseg z-planes, so the
// fluence, D and z face of the plane below stay in registers (one of the six faces and two
// of the seven fluence loads per point are saved), and PoCL does not have to vectorise across
// work-items. The x- faces of a chunk, shifted by one lane, are its x+ faces (one more face
// saved). It covers the whole box, grid faces included, in one launch: a missing neighbour
// is replaced by the point itself (its difference, hence its flux, is exactly 0) and, in
// vacuum, the wall term c D phi is subtracted; which sides are missing is the same for all
// lanes in y and z and known per lane in x, so there are no masked loads. For a chunk with
// all six neighbours the expressions are ld_step_interior's, so the result is bit for bit
// the same there. Needs bx >= LD_VW: the last chunk of a row is shifted back to end at the
// box's end and recomputes (and writes the same values to) a few points of its neighbour.
#ifndef LD_VW
#define LD_VW 16
#endif
#define LD_VCAT2(a, b) a##b
#define LD_VCAT(a, b) LD_VCAT2(a, b)
#if LD_DOUBLE
#define realv LD_VCAT(double, LD_VW)
#define intv LD_VCAT(long, LD_VW)
#else
#define realv LD_VCAT(float, LD_VW)
#define intv LD_VCAT(int, LD_VW)
#endif
#define LD_VLOAD(b, i) LD_VCAT(vload, LD_VW)(0, (b) + (i))
#define LD_VSTORE(b, i, v) LD_VCAT(vstore, LD_VW)((v), 0, (b) + (i))
// The same for the per-point (`store`) buffers. In half storage a chunk converts as a whole
// (one instruction each way on F16C CPUs), as LD_LD / LD_ST do per point, so the vector steps
// compute ld_step's bits in half as in single precision. The spec asks vload_halfn and
// vstore_halfn for 2-byte alignment only, but PoCL 3.1 loads and stores 8 halves at a time
// with 16-byte alignment assumed (its kernel library: `load <8 x half>, align 16`), and a
// chunk at a neighbour's offset is never so aligned: the fused kernel faulted on a vmovdqa at
// nx = 37. So the bits move through an aligned private copy with 2-byte-aligned loads and
// stores (the copy folds away: the conversion reads and writes memory directly).
#if LD_HALF
#define ushortv LD_VCAT(ushort, LD_VW)
typedef ushortv __attribute__((aligned(2))) ushortv_u;
inline realv ld_vload_half(__global const half* restrict a)
{
  __private ushortv bits = *(__global const ushortv_u*)a;
  return LD_VCAT(vload_half, LD_VW)(0, (__private const half*)&bits);
}
inline void ld_vstore_half(const realv v, __global half* restrict a)
{
  __private ushortv bits;
  LD_VCAT(LD_VCAT(vstore_half, LD_VW), _rte)(v, 0, (__private half*)&bits);
  *(__global ushortv_u*)a = bits;
}
// v rounded to half (to nearest even) and back: the value a half store and load would give.
inline realv ld_round_half_v(const realv v)
{
  __private ushortv bits;
  LD_VCAT(LD_VCAT(vstore_half, LD_VW), _rte)(v, 0, (__private half*)&bits);
  return LD_VCAT(vload_half, LD_VW)(0, (__private const half*)&bits);
}
inline real ld_round_half(const real v)
{
  __private ushort bits;
  vstore_half_rte(v, 0, (__private half*)&bits);
  return vload_half(0, (__private const half*)&bits);
}
#define LD_SVLOAD(b, i) ld_vload_half((b) + (i))
#define LD_SVSTORE(b, i, v) ld_vstore_half((v), (b) + (i))
#else
#define LD_SVLOAD(b, i) LD_VLOAD(b, i)
#define LD_SVSTORE(b, i, v) LD_VSTORE(b, i, v)
#endif
// Unaligned vector loads and stores as single instructions: PoCL splits vstore16 into pieces.
// The fused kernel uses these (its inner loops lost a third of their instructions); in
// ld_step_vector they were 13 % slower at 128^3 (RESULTS.md), so it keeps vloadn/vstoren.
typedef realv __attribute__((aligned(sizeof(real)))) realv_u;
#define LD_GL(a) (*(__global const realv_u*)(a))
#define LD_LL(a) (*(__local const realv_u*)(a))
#define LD_GS(a, v) (*(__global realv_u*)(a) = (v))
#define LD_LS(a, v) (*(__local realv_u*)(a) = (v))
#define LD_GLI(b, i) LD_GL((b) + (i))
// LD_SHIFTL(v, x) = (v[1], ..., v[W-1], x); LD_SHIFTR(x, v) = (x, v[0], ..., v[W-2]): one
// permute each on AVX-512 through clang's builtin (PoCL and most OpenCL compilers), else shuffle2.
#if LD_VW == 16
#define LD_IDX_L 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16
#define LD_IDX_R 16, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14
#define LD_LANES 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15
#define LD_LAST(v) (v).sf
#else
#define LD_IDX_L 1, 2, 3, 4, 5, 6, 7, 8
#define LD_IDX_R 8, 0, 1, 2, 3, 4, 5, 6
#define LD_LANES 0, 1, 2, 3, 4, 5, 6, 7
#define LD_LAST(v) (v).s7
#endif
// LD_PORTABLE_SHUFFLE forces the OpenCL shuffle2 path (tested on PoCL against the builtin).
#if defined(__clang__) && !defined(LD_PORTABLE_SHUFFLE)
#define LD_SHIFTL(v, x) __builtin_shufflevector((v), (realv)(x), LD_IDX_L)
#define LD_SHIFTR(x, v) __builtin_shufflevector((v), (realv)(x), LD_IDX_R)
#else
#define LD_SHIFTL(v, x) shuffle2((v), (realv)(x), (LD_VCAT(uint, LD_VW))(LD_IDX_L))
#define LD_SHIFTR(x, v) shuffle2((v), (realv)(x), (LD_VCAT(uint, LD_VW))(LD_IDX_R))
#endif
inline realv ld_face_half_v(realv a, realv b)
{
  const realv s = a + b, lo = a < b ? a : b, hi = a < b ? b : a;
  return lo * (hi / fmax(s, (realv)FLT_MIN));
}
#if LD_D_FIELD
#define LD_DV(i) LD_SVLOAD(dfield, i)
#define LD_FACEV(dc, d) ld_face_half_v(dc, d)
#else
#define LD_DV(i) ((realv)d0)
#define LD_FACEV(dc, d) ((realv)d0)
#endif
// The sum of c over the missing sides of each lane of a chunk (its vacuum walls): in x only
// lane 0 (at the grid's x = 0) and the last lane (at x = nx - 1), in y all lanes alike.
inline realv ld_wall_xy(bool xlo, bool xhi, bool ylo, bool yhi, real cx, real cy)
{
  realv w = (realv)0;
  if (xlo || xhi)
  {
    const intv lane = (intv)(LD_LANES);
    w = select(w, w + cx, (lane == 0) & (intv)(xlo ? -1 : 0));
    w = select(w, w + cx, (lane == LD_VW - 1) & (intv)(xhi ? -1 : 0));
  }
  return w + ((ylo ? cy : (real)0) + (yhi ? cy : (real)0));
}
// The new value of a chunk before absorption, from its neighbours' fluence and its faces, in
// ld_step's order of operations; `walls`: some side is missing (vacuum subtracts the wall term).
// Every vector step evaluates it through this one function, so that they agree bit for bit.
inline realv ld_update_v(realv pc, realv dc, realv xm, realv xp, realv fxm, realv fxp, realv ym,
  realv yp, realv fym, realv fyp, realv pm, realv pp, realv fzm, realv fzp, real cx, real cy,
  real cz, realv wallxy, real wallz, bool walls)
{
  realv acc = LD_TWO(cx) * (fxm * (xm - pc) + fxp * (xp - pc));
  acc += LD_TWO(cy) * (fym * (ym - pc) + fyp * (yp - pc));
  acc += LD_TWO(cz) * (fzm * (pm - pc) + fzp * (pp - pc));
#if LD_VACUUM
  if (walls)
  {
    acc -= (wallxy + wallz) * dc * pc;
  }
#endif
  return pc + acc;
}
// The x neighbours of the chunk at phi[p] (global) and its x faces, with LOAD(buffer, index)
// for the vector loads (ld_step_vector and the fused kernel load differently). Inside the grid
// they are loads one point to either side, and the x- faces shifted one lane are the x+ faces
// (with one scalar face for the last lane, between dc's last lane and the next point: one
// scalar load, a software conversion in half); a lane at the grid's x face sees itself there
// (difference 0), and loads stay in the row. The face that multiplies that zero difference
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
    const real wallz = (k == 0 ? cz : (real)0) + (k == nz - 1 ? cz : (real)0);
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

// K steps per pass through the cache (temporal blocking), for CPUs, over the whole grid:
// out = step^K(phi), with the continuous sources added after each step (as ld_add_sources does
// after a single step, so no launch of it follows). One work-item (a work-group of one) takes a
// tile of `rows` rows and `planes` planes of the output and sweeps it up z, K planes deep: when
// step 1 computes plane k, step s computes plane k - s + 1. Step s covers the tile grown by
// K - s rows and planes on every side (what step s + 1 reads), into a ring of three planes in
// local memory (step K writes out). So phi and D stream from memory once for K steps, and the
// first step's faces (the divisions) are stored in the ring and read again by the later steps:
// D does not change between them. Each step is ld_step_vector's arithmetic (ld_update_v, the
// same faces), so K steps here give the same bits as K launches of it (in half storage too:
// the ring keeps each step's values rounded to half, see LD_RING).
//
// The ring, in planes of the grown tile ((rows + 2 (K - 1) + 1) x nx values; the extra row is
// the y- face of the row above): the fluence of steps 1 .. K - 1 (3 planes each) and, with a D
// field, the first step's x- faces and y- faces (K planes each) and z- faces (K + 1 planes). A
// missing neighbour (outside the grid) is the point itself, read through a zero offset, so that
// the inner loops have no branches; its face is then face(D, D), finite, and multiplies a zero
// difference, as in ld_step_vector. Sources: the continuous sources sorted by index,
// planestart[k] the first one in plane k. Needs nx >= LD_VW.

// The first step reads the plane above (ozp) first: where the sweep meets it, its rows come
// from the L3 or DRAM, and the hardware prefetcher, which stays within 4 KiB pages, let the
// loads stall (perf annotate at 256^3: 15 % of the kernel's samples on those two loads). A
// software prefetch 4 rows ahead of them (one cache line per 16-point chunk) hides that
// (RESULTS.md). On PoCL the OpenCL prefetch() built-in does nothing, and clang's builtin
// wants a private pointer: the address goes through an integer (one flat address space on
// a CPU). Prefetches never fault, so the rows past the grid's end need no test.
#if LD_CPU_PREFETCH
#define LD_PREFETCH(a) __builtin_prefetch((const void*)(uintptr_t)(a), 0, 3)
#else
#define LD_PREFETCH(a)
#endif
// Global vectors of the per-point buffers (LD_FGL, LD_FGLI, LD_FGS) and the values that the
// ring keeps between steps (LD_RING: a chunk, LD_RING1: one value). In single and double the
// loads and stores are single unaligned instructions (LD_GL, LD_GS) and the ring holds the
// values as computed. In half storage the loads and stores convert (ld_vload_half,
// ld_vstore_half), and the ring holds each step's values rounded to half, as
// ld_step_vector would store and reload them, so that K fused steps keep K launches' bits.
#if LD_HALF
#define LD_FGL(a) ld_vload_half(a)
#define LD_FGS(a, v) ld_vstore_half((v), (a))
#define LD_RING(v) ld_round_half_v(v)
#define LD_RING1(v) ld_round_half(v)
#else
#define LD_FGL(a) LD_GL(a)
#define LD_FGS(a, v) LD_GS(a, v)
#define LD_RING(v) (v)
#define LD_RING1(v) (v)
#endif
#define LD_FGLI(b, i) LD_FGL((b) + (i))
// The absorption and the clamp of a new value v at point p (Ka field read in that mode only).
inline realv ld_finish_v(realv v, const realv dc, __global const store* restrict kafield,
  const long p, const real kinv, const real kalb, const real dt)
{
  LD_ABSORB(v, dc, LD_FGL(kafield + p));
  return fmax(v, (realv)0);
}
// The fused chunk functions' common end: the new value from the names both define.
#define LD_CHUNK_VALUE                                                                             \
  ld_finish_v(ld_update_v(pc, dc, xm, xp, fxm, fxp, ym, yp, fym, fyp, pm, pp, fzm, fzp, cx, cy,   \
                cz, wallxy, wallz, walls),                                                         \
    dc, kafield, p, kinv, kalb, dt)

// The first step on the chunk at point p of phi (offsets to its y and z neighbours: 0 where
// missing). Stores its faces in the ring: FX (x-), FY + nx (the y- face of the row above) and
// FZp (the z- face of the plane above); reads FY and FZm (its own y- and z- faces).
inline realv ld_first_chunk(__global const store* restrict phi, __global const store* restrict dfield,
  __global const store* restrict kafield, const long p, const long oym, const long oyp,
  const long ozm, const long ozp, __local real* restrict FX, __local real* restrict FY,
  __local real* restrict FZm, __local real* restrict FZp, const int nx, const real d0,
  const real kinv, const real kalb, const real dt, const real cx, const real cy, const real cz,
  const realv wallxy, const real wallz, const bool walls, const bool xlo, const bool xhi)
{
  __global const store* c = phi + p;
  LD_PREFETCH(c + ozp + 4 * nx);
  const realv pc = LD_FGL(c);
  const realv pm = LD_FGL(c + ozm), pp = LD_FGL(c + ozp), ym = LD_FGL(c + oym), yp = LD_FGL(c + oyp);
#if LD_D_FIELD
  __global const store* d = dfield + p;
  LD_PREFETCH(d + ozp + 4 * nx);
  const realv dc = LD_FGL(d);
#else
  const realv dc = (realv)d0;
#endif
  realv xm, xp, fxm, fxp;
  LD_X_NEIGHBOURS(LD_FGLI, xm, xp, fxm, fxp)
#if LD_D_FIELD
  const realv fym = LD_LL(FY), fzm = LD_LL(FZm);
  const realv fyp = ld_face_half_v(dc, LD_FGL(d + oyp)), fzp = ld_face_half_v(dc, LD_FGL(d + ozp));
  LD_LS(FX, fxm);
  LD_LS(FY + nx, fyp);
  LD_LS(FZp, fzp);
#else
  const realv fym = dc, fyp = dc, fzm = dc, fzp = dc;
#endif
  return LD_CHUNK_VALUE;
}

// A later step on the chunk at c in the ring (point p of the grid), from the previous step's
// fluence (zm, zp: the planes below and above; oym, oyp: offsets to the rows, 0 where missing)
// and the first step's faces.
inline realv ld_next_chunk(__local const real* restrict c, __local const real* restrict zm,
  __local const real* restrict zp, const int oym, const int oyp, __local const real* restrict FX,
  __local const real* restrict FY, __local const real* restrict FZm,
  __local const real* restrict FZp, const int nx, __global const store* restrict dfield,
  __global const store* restrict kafield, const long p, const real d0, const real kinv,
  const real kalb, const real dt, const real cx, const real cy, const real cz, const realv wallxy,
  const real wallz, const bool walls, const bool xlo, const bool xhi)
{
  const realv pc = LD_LL(c);
  const realv pm = LD_LL(zm), pp = LD_LL(zp), ym = LD_LL(c + oym), yp = LD_LL(c + oyp);
  const realv xm = xlo ? LD_SHIFTR(pc.s0, pc) : LD_LL(c - 1);
  const realv xp = xhi ? LD_SHIFTL(pc, LD_LAST(pc)) : LD_LL(c + 1);
#if LD_D_FIELD
  const realv dc = LD_FGL(dfield + p);
  const realv fxm = LD_LL(FX);
  const realv fxp = xhi ? LD_SHIFTL(fxm, LD_LAST(fxm)) : LD_LL(FX + 1);
  const realv fym = LD_LL(FY), fyp = LD_LL(FY + nx), fzm = LD_LL(FZm), fzp = LD_LL(FZp);
#else
  const realv dc = (realv)d0, fxm = dc, fxp = dc, fym = dc, fyp = dc, fzm = dc, fzp = dc;
#endif
  return LD_CHUNK_VALUE;
}

// The rows [j0, j1) of plane m for step 2 .. K: the chunks inside the grid in x (no branches),
// then the two at its x faces (one chunk: both). STORE stores v (chunk at ring offset l, point p).
#define LD_NEXT_CHUNK(i0, wxy, ws, xlo, xhi, STORE)                                                \
  {                                                                                                \
    const int l = lr + (i0);                                                                       \
    const long p = pr + (i0);                                                                      \
    const realv v = ld_next_chunk(Pc + l, Pm + l, Pp + l, oym, oyp, FX + l, FY + l, FZm + l,       \
      FZp + l, nx, dfield, kafield, p, d0, kinv, kalb, dt, cx, cy, cz, wxy, wallz, ws, xlo, xhi);  \
    STORE;                                                                                         \
  }
#define LD_NEXT_ROWS(STORE)                                                                        \
  for (int j = j0; j < j1; ++j)                                                                    \
  {                                                                                                \
    const bool ylo = j == 0, yhi = j == ny - 1;                                                    \
    const int oym = ylo ? 0 : -nx, oyp = yhi ? 0 : nx, lr = (j - r0) * nx;                         \
    const long pr = j * sy + m * sz;                                                               \
    const realv wall = ld_wall_xy(false, false, ylo, yhi, cx, cy);                                 \
    const bool walls = ylo || yhi || wallz != (real)0;                                             \
    for (int c = 1; c < chunks - 1; ++c)                                                           \
    {                                                                                              \
      LD_NEXT_CHUNK(c * LD_VW, wall, walls, false, false, STORE)                                   \
    }                                                                                              \
    if (one)                                                                                       \
    {                                                                                              \
      LD_NEXT_CHUNK(0, ld_wall_xy(true, true, ylo, yhi, cx, cy), true, true, true, STORE)          \
    }                                                                                              \
    else                                                                                           \
    {                                                                                              \
      LD_NEXT_CHUNK(0, ld_wall_xy(true, false, ylo, yhi, cx, cy), true, true, false, STORE)        \
      LD_NEXT_CHUNK(last, ld_wall_xy(false, true, ylo, yhi, cx, cy), true, false, true, STORE)     \
    }                                                                                              \
  }

__kernel void ld_step_fused(__global const store* restrict phi, __global store* restrict out,
  __global const store* restrict dfield, __global const store* restrict kafield, const real d0,
  const real kinv, const real kalb, const real dt, const real cx, const real cy, const real cz,
  const int nx, const int ny, const int nz, const int rows, const int planes, const int ytiles,
  __global const long* restrict srcidx, __global const real* restrict srcinc,
  __global const int* restrict planestart, const int sources, __local real* restrict ring,
  const int K)
{
  const int t = get_global_id(0);
  const int ja = (t % ytiles) * rows, ka = (t / ytiles) * planes;
  if (ja >= ny || ka >= nz)
  {
    return;
  }
  const int jb = min(ja + rows, ny), kb = min(ka + planes, nz), g = K - 1;
  // r0: the first row of step 1 (the ring's row 0).
  const int r0 = max(ja - g, 0);
  const long sy = nx, sz = (long)nx * ny;
  const int chunks = (nx + LD_VW - 1) / LD_VW, last = nx - LD_VW;
  const int slot = (rows + 2 * g + 1) * nx;
  const bool one = chunks == 1;
  __local real* faces = ring + 3 * g * slot;
  // kk: the plane of step 1; then K - 1 more rounds for the later steps' last planes.
  const int kend = min(kb + g, nz) + g;
  for (int kk = max(ka - g, 0); kk < kend; ++kk)
  {
    for (int st = 1; st <= K; ++st)
    {
      // Step st on plane m, over the tile grown by h = K - st rows and planes.
      const int m = kk - st + 1, h = K - st;
      const int m0 = max(ka - h, 0);
      if (m < m0 || m >= min(kb + h, nz))
      {
        continue;
      }
      const int j0 = max(ja - h, 0), j1 = min(jb + h, ny);
      __local real* FX = faces + (m % K) * slot;
      __local real* FY = faces + (K + m % K) * slot;
      __local real* FZm = faces + (2 * K + m % (K + 1)) * slot;
      __local real* FZp = faces + (2 * K + (m + 1) % (K + 1)) * slot;
      __local real* P = ring + (3 * (st - 1) + m % 3) * slot; // the output ring (st < K)
      const bool zlo = m == 0, zhi = m == nz - 1;
      const real wallz = (zlo ? cz : (real)0) + (zhi ? cz : (real)0);
      if (st == 1)
      {
        const long ozm = zlo ? 0 : -sz, ozp = zhi ? 0 : sz;
#if LD_D_FIELD
        // The faces that no earlier row or plane of the sweep computed: the y- faces of its
        // first row and, on its first plane, the z- faces.
        const bool first = m == m0; // the sweep's first plane
        for (int j = j0; j < (first ? j1 : j0 + 1); ++j)
        {
          const long oym = j == 0 ? 0 : -sy;
          for (int c = 0; c < chunks; ++c)
          {
            const int i0 = min(c * LD_VW, last), l = (j - r0) * nx + i0;
            const long p = i0 + j * sy + m * sz;
            const realv dc = LD_FGL(dfield + p);
            if (j == j0)
            {
              LD_LS(FY + l, ld_face_half_v(dc, LD_FGL(dfield + p + oym)));
            }
            if (first)
            {
              LD_LS(FZm + l, ld_face_half_v(dc, LD_FGL(dfield + p + ozm)));
            }
          }
        }
#endif
        for (int j = j0; j < j1; ++j)
        {
          const bool ylo = j == 0, yhi = j == ny - 1;
          const long oym = ylo ? 0 : -sy, oyp = yhi ? 0 : sy, pr = j * sy + m * sz;
          const int lr = (j - r0) * nx;
          const realv wall = ld_wall_xy(false, false, ylo, yhi, cx, cy);
          const bool walls = ylo || yhi || wallz != (real)0;
          for (int c = 1; c < chunks - 1; ++c)
          {
            const int l = lr + c * LD_VW;
            LD_LS(P + l, LD_RING(ld_first_chunk(phi, dfield, kafield, pr + c * LD_VW, oym, oyp, ozm, ozp,
                           FX + l, FY + l, FZm + l, FZp + l, nx, d0, kinv, kalb, dt, cx, cy, cz,
                           wall, wallz, walls, false, false)));
          }
          // The edge chunks with constant flags (one chunk: both), so that each compiles to
          // its own straight code instead of both sides' code and selects.
          if (one)
          {
            LD_LS(P + lr, LD_RING(ld_first_chunk(phi, dfield, kafield, pr, oym, oyp, ozm, ozp, FX + lr,
                            FY + lr, FZm + lr, FZp + lr, nx, d0, kinv, kalb, dt, cx, cy, cz,
                            ld_wall_xy(true, true, ylo, yhi, cx, cy), wallz, true, true, true)));
          }
          else
          {
            LD_LS(P + lr, LD_RING(ld_first_chunk(phi, dfield, kafield, pr, oym, oyp, ozm, ozp, FX + lr,
                            FY + lr, FZm + lr, FZp + lr, nx, d0, kinv, kalb, dt, cx, cy, cz,
                            ld_wall_xy(true, false, ylo, yhi, cx, cy), wallz, true, true, false)));
            const int l = lr + last;
            LD_LS(P + l, LD_RING(ld_first_chunk(phi, dfield, kafield, pr + last, oym, oyp, ozm, ozp,
                           FX + l, FY + l, FZm + l, FZp + l, nx, d0, kinv, kalb, dt, cx, cy, cz,
                           ld_wall_xy(false, true, ylo, yhi, cx, cy), wallz, true, false, true)));
          }
        }
      }
      else
      {
        __local const real* in = ring + 3 * (st - 2) * slot;
        __local const real* Pc = in + (m % 3) * slot;
        __local const real* Pm = zlo ? Pc : in + ((m + 2) % 3) * slot;
        __local const real* Pp = zhi ? Pc : in + ((m + 1) % 3) * slot;
        if (st < K)
        {
          LD_NEXT_ROWS(LD_LS(P + l, LD_RING(v)))
        }
        else
        {
          LD_NEXT_ROWS(LD_FGS(out + p, v))
        }
      }
      if (sources)
      {
        // ld_add_sources after this step, for the sources in the rows it computed.
        for (int s = planestart[m]; s < planestart[m + 1]; ++s)
        {
          const long q = srcidx[s];
          const int j = (int)((q - m * sz) / nx);
          if (j >= j0 && j < j1)
          {
            if (st < K)
            {
              const int l = (j - r0) * nx + (int)(q - m * sz - (long)j * nx);
              P[l] = LD_RING1(P[l] + srcinc[s]);
            }
            else
            {
              LD_ST(out, q, LD_LD(out, q) + srcinc[s]);
            }
          }
        }
      }
    }
  }
}

// Continuous sources: out[idx[s]] += inc[s] (inc = dt q / (1 + dt Ka), merged per voxel on the host).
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

// Row sums over the box, one work-item per (j, k) row: sum (b - a)^2 and sum b^2.
__kernel void ld_change_rows(__global const store* restrict a, __global const store* restrict b,
  __global real* restrict partial, const int nx, const int ny, const int ox, const int oy,
  const int oz, const int bx, const int by, const int bz)
{
  const int lj = get_global_id(0), lk = get_global_id(1);
  if (lj >= by || lk >= bz)
  {
    return;
  }
  const long row = (long)ox + (long)(lj + oy) * nx + (long)(lk + oz) * nx * ny;
  real c2 = (real)0, n2 = (real)0;
  for (int i = 0; i < bx; ++i)
  {
    const real vb = LD_LD(b, row + i);
    const real d = vb - LD_LD(a, row + i);
    c2 += d * d;
    n2 += vb * vb;
  }
  const long r = lj + (long)lk * by;
  partial[2 * r] = c2;
  partial[2 * r + 1] = n2;
}

// E = -D grad(phi) at every point, the mean of the two face fluxes per axis; ih* = 1/h (0: skip).
__kernel void ld_irradiance(__global const store* restrict phi, __global const store* restrict dfield,
  __global float* restrict e, const real d0, const real ihx, const real ihy, const real ihz,
  const int nx, const int ny, const int nz)
{
  const int i = get_global_id(0), j = get_global_id(1), k = get_global_id(2);
  if (i >= nx || j >= ny || k >= nz)
  {
    return;
  }
  const long sy = nx, sz = (long)nx * ny;
  const long p = i + j * sy + k * sz;
  const real pc = LD_LD(phi, p);
  const real dc = LD_D(p);
  const int idx[3] = { i, j, k };
  const int n[3] = { nx, ny, nz };
  const long stride[3] = { 1, sy, sz };
  const real ih[3] = { ihx, ihy, ihz };
  for (int a = 0; a < 3; ++a)
  {
    real lower = (real)0, upper = (real)0;
    if (n[a] > 1)
    {
      if (idx[a] > 0)
      {
        const long m = p - stride[a];
#if LD_D_FIELD
        lower = -ld_face(dc, LD_LD(dfield, m)) * (pc - LD_LD(phi, m)) * ih[a];
#else
        lower = -d0 * (pc - LD_LD(phi, m)) * ih[a];
#endif
      }
#if LD_VACUUM
      else
      {
        lower = -dc * pc * ih[a];
      }
#endif
      if (idx[a] < n[a] - 1)
      {
        const long m = p + stride[a];
#if LD_D_FIELD
        upper = -ld_face(dc, LD_LD(dfield, m)) * (LD_LD(phi, m) - pc) * ih[a];
#else
        upper = -d0 * (LD_LD(phi, m) - pc) * ih[a];
#endif
      }
#if LD_VACUUM
      else
      {
        upper = dc * pc * ih[a];
      }
#endif
    }
    e[3 * p + a] = (float)((real)0.5 * (lower + upper));
  }
}

// ---- Steady state: Jacobi-preconditioned conjugate gradients on A phi = q ---------------------
// (A x)_i = sum_faces D_f (x_i - x_nb)/h^2 + Ka_i x_i; c* = 1/h^2 here (0 for a single-point axis).
// kalb3 = (1 - albedo)/3, so that Ka = kalb3 / D in the albedo mode. Rows that nothing can reach
// (no coupling and no absorption, or infinite Ka where D = 0) have invdiag = 0 and stay 0.

// With LD_HALF the Ka field holds Ka / max Ka and ka0 is max Ka.
inline real ld_absorption(const real dc, const long p, __global const store* restrict kafield,
  const real ka0, const real kalb3)
{
#if LD_KA_MODE == 1
  return ka0;
#elif LD_KA_MODE == 2
  return dc > (real)0 ? kalb3 / dc : (real)INFINITY;
#elif LD_KA_MODE == 3 && LD_HALF
  return LD_LD(kafield, p) * ka0;
#elif LD_KA_MODE == 3
  return kafield[p];
#else
  return (real)0;
#endif
}

// Either y = A x (diagonal == 0) or invdiag = 1 / diag(A) (diagonal == 1; x and y unused).
__kernel void ld_apply(__global const real* restrict phi, __global real* restrict y,
  __global const store* restrict dfield, __global const store* restrict kafield,
  __global real* restrict invdiag, const real d0, const real ka0, const real kalb3, const real cx,
  const real cy, const real cz, const int nx, const int ny, const int nz, const int diagonal)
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
  else if (LD_VACUUM)                                                                            \
  {                                                                                              \
    dsum += (c) * dc;                                                                            \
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

inline realv ld_face_v(realv a, realv b)
{
  const realv s = a + b, lo = fmin(a, b), hi = fmax(a, b);
  return select((realv)0, (real)2 * lo * (hi / s), s > (realv)0);
}
// y = A x for conjugate gradients with ld_step_vector's layout: a work-item takes 16 points of
// a row (8 in fp64) and marches them up kseg planes, carrying the z face of the plane below;
// the x+ faces are the x- faces shifted one lane. ld_apply's expressions in its order (x-, x+,
// y-, y+, z-, z+; a missing side adds nothing, or c D in vacuum, here by a per-lane select), so
// the bits are ld_apply's. Needs nx >= LD_VW; the diagonal stays with ld_apply (once per solve).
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
    const realv wallx = LD_VACUUM ? cx * dc : none;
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
      else if (LD_VACUUM)
      {
        dsum += cy * dc;
      }
      if (j < ny - 1)
      {
        const realv f = cy * ld_face_v(dc, LD_DV(p + sy));
        dsum += f;
        acc += f * LD_VLOAD(phi, p + sy);
      }
      else if (LD_VACUUM)
      {
        dsum += cy * dc;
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
      else if (LD_VACUUM)
      {
        dsum += cz * dc;
      }
      if (k < nz - 1)
      {
        dp = LD_DV(p + sz);
        fzp = cz * ld_face_v(dc, dp);
        dsum += fzp;
        acc += fzp * LD_VLOAD(phi, p + sz);
      }
      else if (LD_VACUUM)
      {
        dsum += cz * dc;
      }
    }
#if LD_KA_MODE == 1
    const realv ka = (realv)ka0;
#elif LD_KA_MODE == 2
    const realv ka = select((realv)INFINITY, kalb3 / dc, dc > (realv)0);
#elif LD_KA_MODE == 3
    const realv ka = LD_SVLOAD(kafield, p);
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

// Row sums over the whole grid, one work-item per (j, k) row: a.b, or (w = 1) r.(invdiag r) and r.r.
__kernel void ld_dot_rows(__global const real* restrict a, __global const real* restrict b,
  __global real* restrict partial, const int nx, const int rows, const int weighted)
{
  const int r = get_global_id(0);
  if (r >= rows)
  {
    return;
  }
  const long row = (long)r * nx;
  real s0 = (real)0, s1 = (real)0;
  for (int i = 0; i < nx; ++i)
  {
    const real x = a[row + i];
    if (weighted)
    {
      s0 += x * x * b[row + i];
      s1 += x * x;
    }
    else
    {
      s0 += x * b[row + i];
    }
  }
  partial[2 * r] = s0;
  partial[2 * r + 1] = s1;
}

// One work-group sums the pairs in partial[0 .. 2 rows) into s[slot0] and s[slot1].
__kernel void ld_reduce_pairs(__global const real* restrict partial, const int rows,
  __global real* restrict s, const int slot0, const int slot1, __local real* scratch)
{
  const int l = get_local_id(0), n = get_local_size(0);
  real a = (real)0, b = (real)0;
  for (int r = l; r < rows; r += n)
  {
    a += partial[2 * r];
    b += partial[2 * r + 1];
  }
  scratch[2 * l] = a;
  scratch[2 * l + 1] = b;
  barrier(CLK_LOCAL_MEM_FENCE);
  for (int width = n / 2; width > 0; width /= 2)
  {
    if (l < width)
    {
      scratch[2 * l] += scratch[2 * (l + width)];
      scratch[2 * l + 1] += scratch[2 * (l + width) + 1];
    }
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  if (l == 0)
  {
    s[slot0] = scratch[0];
    if (slot1 >= 0)
    {
      s[slot1] = scratch[1];
    }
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

// p = invdiag r + beta p with beta = s[rzNew] / s[rzOld] (first: beta = 0).
__kernel void ld_cg_p(__global real* restrict p, __global const real* restrict r,
  __global const real* restrict invdiag, __global const real* restrict s, const int rzOld,
  const int rzNew, const int first, const long n)
{
  const long i = get_global_id(0);
  if (i >= n)
  {
    return;
  }
  const real old = s[rzOld];
  const real beta = first || !(old > (real)0) ? (real)0 : s[rzNew] / old;
  p[i] = invdiag[i] * r[i] + (first ? (real)0 : beta * p[i]);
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

// Energy bookkeeping over the box, one work-item per row: sum phi', sum Ka phi' (absorption
// rate) and the outflow rate through vacuum faces, sum_faces D phi / h^2, from the state before
// the step (c* = 1/h^2 here). Three values per row.
__kernel void ld_energy_rows(__global const store* restrict before, __global const store* restrict after,
  __global const store* restrict dfield, __global const store* restrict kafield,
  __global real* restrict partial, const real d0, const real ka0, const real kalb3, const real cx,
  const real cy, const real cz, const int nx, const int ny, const int nz, const int ox,
  const int oy, const int oz, const int bx, const int by, const int bz)
{
  const int lj = get_global_id(0), lk = get_global_id(1);
  if (lj >= by || lk >= bz)
  {
    return;
  }
  const int j = lj + oy, k = lk + oz;
  const long row = (long)j * nx + (long)k * nx * ny;
  const real wyz = (ny > 1 ? cy * ((j == 0) + (j == ny - 1)) : (real)0) +
    (nz > 1 ? cz * ((k == 0) + (k == nz - 1)) : (real)0);
  real total = (real)0, absorbed = (real)0, outflow = (real)0;
  for (int i = ox; i < ox + bx; ++i)
  {
    const long p = row + i;
    const real pn = LD_LD(after, p);
    const real dc = LD_D(p);
    total += pn;
    if (pn > (real)0)
    {
      absorbed += ld_absorption(dc, p, kafield, ka0, kalb3) * pn;
    }
#if LD_VACUUM
    const real w = wyz + (nx > 1 ? cx * ((i == 0) + (i == nx - 1)) : (real)0);
    outflow += w * dc * LD_LD(before, p);
#endif
  }
  const long r = lj + (long)lk * by;
  partial[3 * r] = total;
  partial[3 * r + 1] = absorbed;
  partial[3 * r + 2] = outflow;
}

// Distributed conjugate gradients: the sums of ld_dot_rows over the rows of one box (the
// points a rank owns), one pair per row; the host adds them over rows and ranks.
__kernel void ld_dot_box(__global const real* restrict a, __global const real* restrict b,
  __global real* restrict partial, const int nx, const int ny, const int ox, const int oy,
  const int oz, const int bx, const int by, const int bz, const int weighted)
{
  const int lj = get_global_id(0), lk = get_global_id(1);
  if (lj >= by || lk >= bz)
  {
    return;
  }
  const long row = (long)ox + (long)(lj + oy) * nx + (long)(lk + oz) * nx * ny;
  real s0 = (real)0, s1 = (real)0;
  for (int i = 0; i < bx; ++i)
  {
    const real x = a[row + i];
    if (weighted)
    {
      s0 += x * x * b[row + i];
      s1 += x * x;
    }
    else
    {
      s0 += x * b[row + i];
    }
  }
  const long r = lj + (long)lk * by;
  partial[2 * r] = s0;
  partial[2 * r + 1] = s1;
}

// Distributed runs: copies a box of a per-point buffer to (unpack = 0) or from a contiguous
// buffer, so that a face one point thick in x (a y-z plane) crosses to the host in one transfer
// instead of one per row. Raw elements of `units` 16-bit words (1 half, 2 floats, 4 doubles).
__kernel void ld_pack_box(__global ushort* restrict grid, __global ushort* restrict packed,
  const int nx, const int ny, const int ox, const int oy, const int oz, const int bx,
  const int by, const int bz, const int units, const int unpack)
{
  const int li = get_global_id(0), lj = get_global_id(1), lk = get_global_id(2);
  if (li >= bx || lj >= by || lk >= bz)
  {
    return;
  }
  const long p = ((long)(li + ox) + (long)(lj + oy) * nx + (long)(lk + oz) * nx * ny) * units;
  const long q = ((long)li + (long)lj * bx + (long)lk * bx * by) * units;
  for (int u = 0; u < units; ++u)
  {
    if (unpack)
    {
      grid[p + u] = packed[q + u];
    }
    else
    {
      packed[q + u] = grid[p + u];
    }
  }
}
