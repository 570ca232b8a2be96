// SPDX-License-Identifier: BSD-3-Clause
// The multigrid V-cycle of the steady state's preconditioner (ld::Multigrid, ld::OpenCLMultigrid):
// every level is a 7-point stencil held as its face coefficients w0, w1, w2 (w_a[p] couples p to
// its +a neighbour; 0 on the last plane) and its diagonal; diag = 0 marks a point held at 0.
//
// One work-item per x-row (j, k), marching along it: whether the row has y and z neighbours is
// decided once per row, and a plain loop is what PoCL compiles well here (a work-item per point
// with six bounds checks measured several times slower than an FTCS step).

// The row (j, k): its start, its strides, which y and z neighbours it has.
#define LD_MG_ROW_AT(j, k)                                                                       \
  const long sy = nx, sz = (long)nx * ny, row = (long)nx * ((j) + (long)ny * (k));               \
  const int ym = (j) > 0, yp = (j) < ny - 1, zm = (k) > 0, zp = (k) < nz - 1;

#define LD_MG_ROW                                                                                \
  const int j = get_global_id(0), k = get_global_id(1);                                          \
  if (j >= ny || k >= nz)                                                                        \
  {                                                                                              \
    return;                                                                                      \
  }                                                                                              \
  LD_MG_ROW_AT(j, k)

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

// The x neighbours' sum inside a row (0 < i < nx - 1): the face before the row's first point
// is the previous row's last, 0, but it may lie outside the grid, hence the ends apart.
#define LD_MG_X(x, p) (w0[(p)-1] * x[(p)-1] + w0[p] * x[(p) + 1])
#define LD_MG_X_END(x, p, i)                                                                     \
  (((i) > 0 ? w0[(p)-1] * x[(p)-1] : (real)0) + ((i) < nx - 1 ? w0[p] * x[(p) + 1] : (real)0))

// OP(p, xsum) at every point of the row, xsum its x neighbours' term: INNER inside the row,
// END (bounds tested) at its two ends.
#define LD_MG_MARCH(OP, INNER, END)                                                              \
  OP(row, END(row, 0))                                                                           \
  for (int i = 1; i < nx - 1; ++i)                                                               \
  {                                                                                              \
    const long p = row + i;                                                                      \
    OP(p, INNER(p))                                                                              \
  }                                                                                              \
  if (nx > 1)                                                                                    \
  {                                                                                              \
    const long p = row + nx - 1;                                                                 \
    OP(p, END(p, nx - 1))                                                                        \
  }
#define LD_MG_XX(p) LD_MG_X(x, p)
#define LD_MG_XX_END(p, i) LD_MG_X_END(x, p, i)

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
#define LD_MG_X2(p) (w0[(p)-1] * LD_MG_FIRST((p)-1) + w0[p] * LD_MG_FIRST((p) + 1))
#define LD_MG_X2_END(p, i)                                                                       \
  (((i) > 0 ? w0[(p)-1] * LD_MG_FIRST((p)-1) : (real)0) +                                        \
    ((i) < nx - 1 ? w0[p] * LD_MG_FIRST((p) + 1) : (real)0))

// fromZero: 0, a step from x; 1, the first step from x = 0 (omega0 unused); 2, the first two
// from x = 0 (omega0 then omega), x unread.
__kernel void ld_mg_smooth(__global const real* restrict w0, __global const real* restrict w1,
  __global const real* restrict w2, __global const real* restrict diag,
  __global const real* restrict b, __global const real* restrict x, __global real* restrict y,
  const int nx, const int ny, const int nz, const real omega0, const real omega,
  const int fromZero)
{
  LD_MG_ROW
  if (fromZero == 1)
  {
    for (int i = 0; i < nx; ++i)
    {
      const long p = row + i;
      y[p] = diag[p] > (real)0 ? omega * b[p] / diag[p] : (real)0;
    }
    return;
  }
  LD_MG_OFFSETS
  if (fromZero == 2)
  {
    LD_MG_MARCH(LD_MG_SMOOTH2, LD_MG_X2, LD_MG_X2_END)
    return;
  }
  LD_MG_MARCH(LD_MG_SMOOTH, LD_MG_XX, LD_MG_XX_END)
}

// The row's b - A x at p, 0 where the point is held at 0.
#define LD_MG_RESIDUAL(p, xsum)                                                                  \
  (diag[p] > (real)0 ? b[p] - diag[p] * x[p] + (xsum) + LD_MG_YZ(x, p) : (real)0)

// The residual at fine column i of the row, at the row's ends or anywhere (bounds tested).
#define LD_MG_RES_END(i) LD_MG_RESIDUAL(row + (i), LD_MG_X_END(x, row + (i), i))

// The coarse right-hand side, the residual b - A x summed over each coarse point's block of fine
// points (rx x ry x rz, each 1 or 2; cut at the fine grid's end), in one pass: the fine residual
// is never stored. One work-item per coarse row, marching its block's fine rows; the interior of
// a row in a loop without tests (rx = 2: a pair of fine points per coarse point), so that it
// vectorises.
__kernel void ld_mg_restrict_residual(__global const real* restrict w0,
  __global const real* restrict w1, __global const real* restrict w2,
  __global const real* restrict diag, __global const real* restrict b,
  __global const real* restrict x, __global real* restrict bc, const int nx, const int ny,
  const int nz, const int rx, const int ry, const int rz, const int cx, const int cy, const int cz)
{
  const int J = get_global_id(0), K = get_global_id(1);
  if (J >= cy || K >= cz)
  {
    return;
  }
  const long crow = (long)cx * (J + (long)cy * K);
  for (int I = 0; I < cx; ++I)
  {
    bc[crow + I] = (real)0;
  }
  // The coarse columns [1, last) have all their fine points inside the row, away from its ends.
  const int last = rx == 2 ? (nx - 1) / 2 : nx - 1;
  for (int k = K * rz; k < min(K * rz + rz, nz); ++k)
  {
    for (int j = J * ry; j < min(J * ry + ry, ny); ++j)
    {
      LD_MG_ROW_AT(j, k)
      LD_MG_OFFSETS
      if (rx == 2)
      {
        for (int I = 1; I < last; ++I)
        {
          const long p = row + 2 * I;
          bc[crow + I] += LD_MG_RESIDUAL(p, LD_MG_X(x, p)) + LD_MG_RESIDUAL(p + 1, LD_MG_X(x, p + 1));
        }
      }
      else
      {
        for (int I = 1; I < last; ++I)
        {
          const long p = row + I;
          bc[crow + I] += LD_MG_RESIDUAL(p, LD_MG_X(x, p));
        }
      }
      // The ends: coarse column 0 and those from `last` on.
      for (int i = 0; i < min(rx, nx); ++i)
      {
        bc[crow] += LD_MG_RES_END(i);
      }
      for (int i = max(rx * last, rx); i < nx; ++i)
      {
        bc[crow + i / rx] += LD_MG_RES_END(i);
      }
    }
  }
}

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
// 0). One work-item per fine row; its interior as in ld_mg_restrict_residual.
__kernel void ld_mg_correct(__global const real* restrict w0, __global const real* restrict w1,
  __global const real* restrict w2, __global const real* restrict diag,
  __global const real* restrict b, __global const real* restrict x,
  __global const real* restrict xc, __global real* restrict y, const int nx, const int ny,
  const int nz, const int rx, const int ry, const int rz, const int cx, const int cy,
  const real omega)
{
  LD_MG_ROW
  LD_MG_OFFSETS
  // The coarse rows of this row and of its y and z neighbours (itself where it has none).
  const long c0 = (long)cx * (j / ry + (long)cy * (k / rz));
  const long cym = (long)cx * ((j - ym) / ry + (long)cy * (k / rz));
  const long cyp = (long)cx * ((j + yp) / ry + (long)cy * (k / rz));
  const long czm = (long)cx * (j / ry + (long)cy * ((k - zm) / rz));
  const long czp = (long)cx * (j / ry + (long)cy * ((k + zp) / rz));
  const int last = rx == 2 ? (nx - 1) / 2 : nx - 1;
  if (rx == 2)
  {
    for (int I = 1; I < last; ++I)
    {
      const long p = row + 2 * I;
      LD_MG_CORRECT(p, I, w0[p - 1] * LD_MG_XC(p - 1, c0, I - 1) + w0[p] * LD_MG_XC(p + 1, c0, I))
      LD_MG_CORRECT(
        p + 1, I, w0[p] * LD_MG_XC(p, c0, I) + w0[p + 1] * LD_MG_XC(p + 2, c0, I + 1))
    }
  }
  else
  {
    for (int I = 1; I < last; ++I)
    {
      const long p = row + I;
      LD_MG_CORRECT(p, I, w0[p - 1] * LD_MG_XC(p - 1, c0, I - 1) + w0[p] * LD_MG_XC(p + 1, c0, I + 1))
    }
  }
  for (int i = 0; i < min(rx, nx); ++i)
  {
    LD_MG_CORRECT_END(i)
  }
  for (int i = max(rx * last, rx); i < nx; ++i)
  {
    LD_MG_CORRECT_END(i)
  }
}

// y_p = unit (A x)_p (0 where the point is held at 0), added to the row's x.y in s.
#define LD_MG_APPLY(p, xsum)                                                                     \
  {                                                                                              \
    const real v = diag[p] > (real)0 ? unit * (diag[p] * x[p] - (xsum) - LD_MG_YZ(x, p)) : (real)0; \
    y[p] = v;                                                                                    \
    s += x[p] * v;                                                                               \
  }

// y = unit A x on a level and the row's x.y into partial (the pair's second 0, for
// ld_reduce_pairs): conjugate gradients' q = A p and p.q in one pass over the finest level's
// stencil (unit, a power of two, takes it to the units of the solver's operator).
__kernel void ld_mg_apply_rows(__global const real* restrict w0, __global const real* restrict w1,
  __global const real* restrict w2, __global const real* restrict diag,
  __global const real* restrict x, __global real* restrict y, __global real* restrict partial,
  const int nx, const int ny, const int nz, const real unit)
{
  LD_MG_ROW
  LD_MG_OFFSETS
  real s = (real)0;
  LD_MG_MARCH(LD_MG_APPLY, LD_MG_XX, LD_MG_XX_END)
  const long r = j + (long)ny * k;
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
