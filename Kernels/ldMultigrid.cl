// SPDX-License-Identifier: BSD-3-Clause
// The multigrid V-cycle of the steady state's preconditioner (ld::Multigrid, ld::OpenCLMultigrid):
// every level is a 7-point stencil held as its face coefficients w0, w1, w2 (w_a[p] couples p to
// its +a neighbour; 0 on the last plane) and its diagonal; diag = 0 marks a point held at 0.
//
// Every level's passes are one work-item per chunk of LD_VW points of an x-row (LD_MG_CHUNK
// below): the expressions per point are written out once for the rows' tails, and per chunk in
// vectors, in the same order.

// The row (j, k): its start, its strides, which y and z neighbours it has.
#define LD_MG_ROW_AT(j, k)                                                                       \
  const long sy = nx, sz = (long)nx * ny, row = (long)nx * ((j) + (long)ny * (k));               \
  const int ym = (j) > 0, yp = (j) < ny - 1, zm = (k) > 0, zp = (k) < nz - 1;

// The row's offsets to its y and z neighbours, 0 where it has none: the face coefficient of a
// missing + neighbour is 0 already (the last plane's), a missing - neighbour's term is dropped
// by fym, fzm. Branch-free, so that the row's interior loop vectorises.
#define LD_MG_OFFSETS                                                                            \
  const long oym = ym ? sy : 0, oyp = yp ? sy : 0, ozm = zm ? sz : 0, ozp = zp ? sz : 0;        \
  const real fym = ym ? (real)1 : (real)0, fzm = zm ? (real)1 : (real)0;

// The y and z neighbours' sum of w_f x_nb at p.
#define LD_MG_YZ(x, p)                                                                           \
  (fym * w1[(p)-oym] * x[(p)-oym] + w1[p] * x[(p) + oyp] + fzm * w2[(p)-ozm] * x[(p)-ozm] +      \
    w2[p] * x[(p) + ozp])

// The x neighbours' sum at fine column i of the row (bounds tested: the face before the row's
// first point is the previous row's last, 0, but it may lie outside the grid).
#define LD_MG_X_END(x, p, i)                                                                     \
  (((i) > 0 ? w0[(p)-1] * x[(p)-1] : (real)0) + ((i) < nx - 1 ? w0[p] * x[(p) + 1] : (real)0))

// One smoothing step y = x + omega (b - A x) / diag (from x = 0 when fromZero), 0 where the
// point is held at 0; y and x are different buffers, so every point updates independently.
#define LD_MG_SMOOTH(p, xsum)                                                                    \
  {                                                                                              \
    const real d = diag[p];                                                                      \
    const real s = b[p] - d * x[p] + (xsum) + LD_MG_YZ(x, p);                                    \
    y[p] = d > (real)0 ? x[p] + omega * s / d : (real)0;                                         \
  }

// The first step from x = 0 gives x = omega0 b / diag: v is that value at q.
#define LD_MG_FIRST(q) (diag[q] > (real)0 ? omega0 * b[q] / diag[q] : (real)0)

// The first two steps from x = 0 in one pass: the first's values are formed where the second
// needs them (b and diag are read anyway), so x is neither written nor read.
#define LD_MG_SMOOTH2(p, xsum)                                                                   \
  {                                                                                              \
    const real d = diag[p], v = LD_MG_FIRST(p);                                                  \
    const real s = b[p] - d * v + (xsum) + fym * w1[(p)-oym] * LD_MG_FIRST((p)-oym) +            \
      w1[p] * LD_MG_FIRST((p) + oyp) + fzm * w2[(p)-ozm] * LD_MG_FIRST((p)-ozm) +                \
      w2[p] * LD_MG_FIRST((p) + ozp);                                                            \
    y[p] = d > (real)0 ? v + omega * s / d : (real)0;                                            \
  }
#define LD_MG_X2_END(p, i)                                                                       \
  (((i) > 0 ? w0[(p)-1] * LD_MG_FIRST((p)-1) : (real)0) +                                        \
    ((i) < nx - 1 ? w0[p] * LD_MG_FIRST((p) + 1) : (real)0))

// ---- The chunk layout: one work-item per chunk of LD_VW points of an x-row, (c, j, k) its
// global id, as ld_step_vector and ld_apply_vector lay out the grid: PoCL vectorises across
// work-items, so with a work-item per row neighbouring lanes are rows apart and every load is a
// gather; a chunk's loads are contiguous vectors. The row's last nx % LD_VW points (all of it
// where nx < LD_VW, the coarse levels) are that work-item's scalar tail, with the bounds-tested
// expressions above: no chunk overlaps another, which the restriction and the row sums need.
#define LD_MG_CHUNK                                                                              \
  const int c = get_global_id(0), j = get_global_id(1), k = get_global_id(2);                    \
  if (c * LD_VW >= nx || j >= ny || k >= nz)                                                     \
  {                                                                                              \
    return;                                                                                      \
  }                                                                                              \
  LD_MG_ROW_AT(j, k)                                                                             \
  LD_MG_OFFSETS                                                                                  \
  const int i0 = c * LD_VW;                                                                      \
  const bool full = i0 + LD_VW <= nx, xlo = i0 == 0, xhi = i0 + LD_VW == nx;                     \
  const long p = row + i0;

// The chunk of a at p and its x neighbours' chunks, the lanes shifted by one with the points
// before and after it (0 outside the grid, where the face is 0 too).
#define LD_MG_VM(v, before) LD_SHIFTR(xlo ? (real)0 : (before), v)
#define LD_MG_VP(v, after) LD_SHIFTL(v, xhi ? (real)0 : (after))
// The y and z neighbours' sum of w_f x_nb over the chunk, LD_MG_YZ's terms in its order.
#define LD_MG_VYZ(x)                                                                             \
  (fym * LD_VLOAD(w1, p - oym) * LD_VLOAD(x, p - oym) + LD_VLOAD(w1, p) * LD_VLOAD(x, p + oyp) + \
    fzm * LD_VLOAD(w2, p - ozm) * LD_VLOAD(x, p - ozm) + LD_VLOAD(w2, p) * LD_VLOAD(x, p + ozp))
// The x neighbours' sum w0[-] x[-] + w0 x[+] over the chunk, v the chunk of x (vm, vp its
// neighbours' end values).
#define LD_MG_VX(v, vm, vp)                                                                      \
  (LD_MG_VM(w0v, xlo ? (real)0 : w0[p - 1]) * LD_MG_VM(v, vm) + w0v * LD_MG_VP(v, vp))
#define LD_MG_VSTENCIL                                                                           \
  const realv w0v = LD_VLOAD(w0, p), dv = LD_VLOAD(diag, p), bv = LD_VLOAD(b, p);
// y = v + omega s / diag over the chunk, 0 where the point is held at 0.
#define LD_MG_VUPDATE(v, s) select((realv)0, (v) + omega * (s) / dv, dv > (realv)0)

// The first step from x = 0 over the chunk at q (LD_MG_FIRST per lane).
#define LD_MG_VFIRST(q)                                                                          \
  select((realv)0, omega0 * LD_VLOAD(b, q) / LD_VLOAD(diag, q), LD_VLOAD(diag, q) > (realv)0)

// fromZero: 0, a step from x; 1, the first step from x = 0 (omega0 unused); 2, the first two
// from x = 0 (omega0 then omega), x unread.
__kernel void ld_mg_smooth(__global const real* restrict w0, __global const real* restrict w1,
  __global const real* restrict w2, __global const real* restrict diag,
  __global const real* restrict b, __global const real* restrict x, __global real* restrict y,
  const int nx, const int ny, const int nz, const real omega0, const real omega,
  const int fromZero)
{
  LD_MG_CHUNK
  if (!full)
  {
    for (int i = i0; i < nx; ++i)
    {
      const long q = row + i;
      if (fromZero == 1)
      {
        y[q] = diag[q] > (real)0 ? omega * b[q] / diag[q] : (real)0;
      }
      else if (fromZero == 2)
      {
        LD_MG_SMOOTH2(q, LD_MG_X2_END(q, i))
      }
      else
      {
        LD_MG_SMOOTH(q, LD_MG_X_END(x, q, i))
      }
    }
    return;
  }
  LD_MG_VSTENCIL
  if (fromZero == 1)
  {
    LD_VSTORE(y, p, select((realv)0, omega * bv / dv, dv > (realv)0));
    return;
  }
  if (fromZero == 2)
  {
    const realv v = LD_MG_VFIRST(p);
    const real vm = xlo ? (real)0 : LD_MG_FIRST(p - 1), vp = xhi ? (real)0 : LD_MG_FIRST(p + LD_VW);
    const realv s = bv - dv * v + LD_MG_VX(v, vm, vp) +
      (fym * LD_VLOAD(w1, p - oym) * LD_MG_VFIRST(p - oym) + LD_VLOAD(w1, p) * LD_MG_VFIRST(p + oyp) +
        fzm * LD_VLOAD(w2, p - ozm) * LD_MG_VFIRST(p - ozm) + LD_VLOAD(w2, p) * LD_MG_VFIRST(p + ozp));
    LD_VSTORE(y, p, LD_MG_VUPDATE(v, s));
    return;
  }
  const realv v = LD_VLOAD(x, p);
  const real vm = xlo ? (real)0 : x[p - 1], vp = xhi ? (real)0 : x[p + LD_VW];
  const realv s = bv - dv * v + LD_MG_VX(v, vm, vp) + LD_MG_VYZ(x);
  LD_VSTORE(y, p, LD_MG_VUPDATE(v, s));
}

// The residual b - A x over the chunk, 0 where the point is held at 0.
#define LD_MG_VRESIDUAL(v)                                                                       \
  select((realv)0,                                                                               \
    bv - dv * (v) + LD_MG_VX(v, xlo ? (real)0 : x[p - 1], xhi ? (real)0 : x[p + LD_VW]) +        \
      LD_MG_VYZ(x),                                                                              \
    dv > (realv)0)

// The row's b - A x at p (fine column i, bounds tested), 0 where the point is held at 0.
#define LD_MG_RES_END(i)                                                                         \
  (diag[row + (i)] > (real)0 ? b[row + (i)] - diag[row + (i)] * x[row + (i)] +                   \
      LD_MG_X_END(x, row + (i), i) + LD_MG_YZ(x, row + (i))                                     \
                             : (real)0)

// Half a chunk (the coarse points of a chunk of fine ones at rx = 2).
#if LD_VW == 16
#define LD_VH 8
#define LD_MG_DUP(h)                                                                             \
  (realv)((h).s0, (h).s0, (h).s1, (h).s1, (h).s2, (h).s2, (h).s3, (h).s3, (h).s4, (h).s4,        \
    (h).s5, (h).s5, (h).s6, (h).s6, (h).s7, (h).s7)
#else
#define LD_VH 4
#define LD_MG_DUP(h) (realv)((h).s0, (h).s0, (h).s1, (h).s1, (h).s2, (h).s2, (h).s3, (h).s3)
#endif
#if LD_DOUBLE
#define realh LD_VCAT(double, LD_VH)
#define real4 double4
#define real2 double2
#else
#define realh LD_VCAT(float, LD_VH)
#define real4 float4
#define real2 float2
#endif
#define LD_VHLOAD(b, i) LD_VCAT(vload, LD_VH)(0, (b) + (i))
#define LD_VHSTORE(b, i, v) LD_VCAT(vstore, LD_VH)((v), 0, (b) + (i))

// The coarse right-hand side, the residual b - A x summed over each coarse point's block of fine
// points (rx x ry x rz, each 1 or 2; cut at the fine grid's end), in one pass: the fine residual
// is never stored. One work-item per chunk of a coarse row's fine x range (LD_VW fine points,
// LD_VW / rx coarse ones), summing its block's fine rows in registers: (c, J, K), the chunk's
// tail (the coarse columns from i0 / rx on) point by point.
__kernel void ld_mg_restrict_residual(__global const real* restrict w0,
  __global const real* restrict w1, __global const real* restrict w2,
  __global const real* restrict diag, __global const real* restrict b,
  __global const real* restrict x, __global real* restrict bc, const int nx, const int ny,
  const int nz, const int rx, const int ry, const int rz, const int cx, const int cy, const int cz)
{
  const int c = get_global_id(0), J = get_global_id(1), K = get_global_id(2);
  const int i0 = c * LD_VW;
  if (i0 >= nx || J >= cy || K >= cz)
  {
    return;
  }
  const long crow = (long)cx * (J + (long)cy * K);
  const bool xlo = i0 == 0, xhi = i0 + LD_VW == nx;
  const int k1 = min(K * rz + rz, nz), j1 = min(J * ry + ry, ny);
  if (i0 + LD_VW > nx)
  {
    for (int I = i0 / rx; I < cx; ++I)
    {
      bc[crow + I] = (real)0;
    }
    for (int k = K * rz; k < k1; ++k)
    {
      for (int j = J * ry; j < j1; ++j)
      {
        LD_MG_ROW_AT(j, k)
        LD_MG_OFFSETS
        for (int i = i0; i < nx; ++i)
        {
          bc[crow + i / rx] += LD_MG_RES_END(i);
        }
      }
    }
    return;
  }
  realv sum = (realv)0;
  for (int k = K * rz; k < k1; ++k)
  {
    for (int j = J * ry; j < j1; ++j)
    {
      LD_MG_ROW_AT(j, k)
      LD_MG_OFFSETS
      const long p = row + i0;
      LD_MG_VSTENCIL
      sum += LD_MG_VRESIDUAL(LD_VLOAD(x, p));
    }
  }
  // The sums of the fine points' residuals, paired along x for rx = 2.
  if (rx == 2)
  {
    LD_VHSTORE(bc, crow + i0 / 2, sum.even + sum.odd);
  }
  else
  {
    LD_VSTORE(bc, crow + i0, sum);
  }
}

// The coarse correction over the chunk at fine column i0 of a row whose coarse row starts at cr:
// xc of each lane's block.
#define LD_MG_VXC(cr) (rx == 2 ? LD_MG_DUP(LD_VHLOAD(xc, (cr) + i0 / 2)) : LD_VLOAD(xc, (cr) + i0))
#define LD_MG_VXCV(q, cr) (LD_VLOAD(x, q) + LD_MG_VXC(cr))

// The corrected iterate x + P xc at p, whose block is coarse column I of the coarse row c: no
// test for points held at 0, whose faces are all 0 and whose own value is not used.
#define LD_MG_XC(p, c, I) (x[p] + xc[(c) + (I)])
#define LD_MG_XC_YZ(p, I)                                                                        \
  (fym * w1[(p)-oym] * LD_MG_XC((p)-oym, cym, I) + w1[p] * LD_MG_XC((p) + oyp, cyp, I) +          \
    fzm * w2[(p)-ozm] * LD_MG_XC((p)-ozm, czm, I) + w2[p] * LD_MG_XC((p) + ozp, czp, I))
// y at p (fine column i, coarse column I) from its x neighbours' sum xsum of w_f v_nb.
#define LD_MG_CORRECT(p, I, xsum)                                                                \
  {                                                                                              \
    const real d = diag[p], v = LD_MG_XC(p, c0, I);                                              \
    const real s = b[p] - d * v + (xsum) + LD_MG_XC_YZ(p, I);                                    \
    y[p] = d > (real)0 ? v + omega * s / d : (real)0;                                            \
  }
// At any fine column i of the row (bounds tested).
#define LD_MG_CORRECT_END(i)                                                                     \
  LD_MG_CORRECT(row + (i), (i) / rx,                                                             \
    ((i) > 0 ? w0[row + (i)-1] * LD_MG_XC(row + (i)-1, c0, ((i)-1) / rx) : (real)0) +            \
      ((i) < nx - 1 ? w0[row + (i)] * LD_MG_XC(row + (i) + 1, c0, ((i) + 1) / rx) : (real)0))

// The coarse correction and the first smoothing step after it, in one pass: y = v + omega (b -
// A v) / diag with v = x + P xc formed where it is read (y != x; 0 where the point is held at
// 0). One work-item per chunk of a fine row.
__kernel void ld_mg_correct(__global const real* restrict w0, __global const real* restrict w1,
  __global const real* restrict w2, __global const real* restrict diag,
  __global const real* restrict b, __global const real* restrict x,
  __global const real* restrict xc, __global real* restrict y, const int nx, const int ny,
  const int nz, const int rx, const int ry, const int rz, const int cx, const int cy,
  const real omega)
{
  LD_MG_CHUNK
  // The coarse rows of this row and of its y and z neighbours (itself where it has none).
  const long c0 = (long)cx * (j / ry + (long)cy * (k / rz));
  const long cym = (long)cx * ((j - ym) / ry + (long)cy * (k / rz));
  const long cyp = (long)cx * ((j + yp) / ry + (long)cy * (k / rz));
  const long czm = (long)cx * (j / ry + (long)cy * ((k - zm) / rz));
  const long czp = (long)cx * (j / ry + (long)cy * ((k + zp) / rz));
  if (!full)
  {
    for (int i = i0; i < nx; ++i)
    {
      LD_MG_CORRECT_END(i)
    }
    return;
  }
  LD_MG_VSTENCIL
  const realv v = LD_MG_VXCV(p, c0);
  const real vm = xlo ? (real)0 : LD_MG_XC(p - 1, c0, (i0 - 1) / rx);
  const real vp = xhi ? (real)0 : LD_MG_XC(p + LD_VW, c0, (i0 + LD_VW) / rx);
  const realv s = bv - dv * v + LD_MG_VX(v, vm, vp) +
    (fym * LD_VLOAD(w1, p - oym) * LD_MG_VXCV(p - oym, cym) + LD_VLOAD(w1, p) * LD_MG_VXCV(p + oyp, cyp) +
      fzm * LD_VLOAD(w2, p - ozm) * LD_MG_VXCV(p - ozm, czm) + LD_VLOAD(w2, p) * LD_MG_VXCV(p + ozp, czp));
  LD_VSTORE(y, p, LD_MG_VUPDATE(v, s));
}

// y_p = unit (A x)_p (0 where the point is held at 0), added to the chunk's x.y in s.
#define LD_MG_APPLY(p, xsum)                                                                     \
  {                                                                                              \
    const real v = diag[p] > (real)0 ? unit * (diag[p] * x[p] - (xsum) - LD_MG_YZ(x, p)) : (real)0; \
    y[p] = v;                                                                                    \
    s += x[p] * v;                                                                               \
  }

// y = unit A x on a level and each chunk's x.y into partial (the pair's second 0, for
// ld_reduce_pairs; pair c + chunks (j + ny k), chunks = ceil(nx / LD_VW)): conjugate
// gradients' q = A p and p.q in one pass over the finest level's stencil (unit, a power of two,
// takes it to the units of the solver's operator).
__kernel void ld_mg_apply_rows(__global const real* restrict w0, __global const real* restrict w1,
  __global const real* restrict w2, __global const real* restrict diag,
  __global const real* restrict x, __global real* restrict y, __global real* restrict partial,
  const int nx, const int ny, const int nz, const real unit)
{
  LD_MG_CHUNK
  real s = (real)0;
  if (!full)
  {
    for (int i = i0; i < nx; ++i)
    {
      const long q = row + i;
      LD_MG_APPLY(q, LD_MG_X_END(x, q, i))
    }
  }
  else
  {
    const realv w0v = LD_VLOAD(w0, p), dv = LD_VLOAD(diag, p), v = LD_VLOAD(x, p);
    const real vm = xlo ? (real)0 : x[p - 1], vp = xhi ? (real)0 : x[p + LD_VW];
    const realv a = select(
      (realv)0, unit * (dv * v - LD_MG_VX(v, vm, vp) - LD_MG_VYZ(x)), dv > (realv)0);
    LD_VSTORE(y, p, a);
    const realv t = v * a;
#if LD_VW == 16
    const realh u = t.lo + t.hi;
    const real4 e = u.lo + u.hi;
#else
    const real4 e = t.lo + t.hi;
#endif
    const real2 f = e.lo + e.hi;
    s = f.lo + f.hi;
  }
  const long r = c + (long)((nx + LD_VW - 1) / LD_VW) * (j + (long)ny * k);
  partial[2 * r] = s;
  partial[2 * r + 1] = (real)0;
}

// The coarsest grid's exact solve, x = (L L^T)^-1 b with its Cholesky factor L (m x m, row-major,
// lower triangle), 0 where the point is held at 0: one work-item, the grid is tiny.
__kernel void ld_mg_coarsest(__global const real* restrict factor,
  __global const real* restrict diag, __global const real* restrict b, __global real* restrict x,
  const int m)
{
  if (get_global_id(0) != 0)
  {
    return;
  }
  for (int i = 0; i < m; ++i)
  {
    real s = b[i];
    for (int c = 0; c < i; ++c)
      s -= factor[i * m + c] * x[c];
    x[i] = s / factor[i * m + i];
  }
  for (int i = m - 1; i >= 0; --i)
  {
    real s = x[i];
    for (int c = i + 1; c < m; ++c)
      s -= factor[c * m + i] * x[c];
    x[i] = s / factor[i * m + i];
  }
  for (int i = 0; i < m; ++i)
  {
    x[i] = diag[i] > (real)0 ? x[i] : (real)0;
  }
}
