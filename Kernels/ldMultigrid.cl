// SPDX-License-Identifier: BSD-3-Clause
// The multigrid V-cycle of the steady state's preconditioner (ld::Multigrid, ld::OpenCLMultigrid):
// every level is a 7-point stencil held as its face coefficients w0, w1, w2 (w_a[p] couples p to
// its +a neighbour; 0 on the last plane) and its diagonal; diag = 0 marks a point held at 0.
//
// One work-item per x-row (j, k), marching along it: whether the row has y and z neighbours is
// decided once per row, and a plain loop is what PoCL compiles well here (a work-item per point
// with six bounds checks measured several times slower than an FTCS step).

#define LD_MG_ROW                                                                                \
  const int j = get_global_id(0), k = get_global_id(1);                                          \
  if (j >= ny || k >= nz)                                                                        \
  {                                                                                              \
    return;                                                                                      \
  }                                                                                              \
  const long sy = nx, sz = (long)nx * ny, row = (long)nx * (j + (long)ny * k);                   \
  const int ym = j > 0, yp = j < ny - 1, zm = k > 0, zp = k < nz - 1;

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
    LD_MG_SMOOTH2(row, LD_MG_X2_END(row, 0))
    for (int i = 1; i < nx - 1; ++i)
    {
      const long p = row + i;
      LD_MG_SMOOTH2(p, LD_MG_X2(p))
    }
    if (nx > 1)
    {
      const long p = row + nx - 1;
      LD_MG_SMOOTH2(p, LD_MG_X2_END(p, nx - 1))
    }
    return;
  }
  LD_MG_SMOOTH(row, LD_MG_X_END(x, row, 0))
  for (int i = 1; i < nx - 1; ++i)
  {
    const long p = row + i;
    LD_MG_SMOOTH(p, LD_MG_X(x, p))
  }
  if (nx > 1)
  {
    const long p = row + nx - 1;
    LD_MG_SMOOTH(p, LD_MG_X_END(x, p, nx - 1))
  }
}

#define LD_MG_RESIDUAL(p, xsum)                                                                  \
  {                                                                                              \
    const real d = diag[p];                                                                      \
    const real s = b[p] - d * x[p] + (xsum) + LD_MG_YZ(x, p);                                    \
    r[p] = d > (real)0 ? s : (real)0;                                                            \
  }

// r = b - A x.
__kernel void ld_mg_residual(__global const real* restrict w0, __global const real* restrict w1,
  __global const real* restrict w2, __global const real* restrict diag,
  __global const real* restrict b, __global const real* restrict x, __global real* restrict r,
  const int nx, const int ny, const int nz)
{
  LD_MG_ROW
  LD_MG_OFFSETS
  LD_MG_RESIDUAL(row, LD_MG_X_END(x, row, 0))
  for (int i = 1; i < nx - 1; ++i)
  {
    const long p = row + i;
    LD_MG_RESIDUAL(p, LD_MG_X(x, p))
  }
  if (nx > 1)
  {
    const long p = row + nx - 1;
    LD_MG_RESIDUAL(p, LD_MG_X_END(x, p, nx - 1))
  }
}

// The coarse right-hand side: each coarse point sums the residual over its block of fine points
// (rx x ry x rz, each 1 or 2; cut at the fine grid's end). One work-item per coarse row.
__kernel void ld_mg_restrict(__global const real* restrict r, __global real* restrict bc,
  const int nx, const int ny, const int nz, const int rx, const int ry, const int rz,
  const int cx, const int cy, const int cz)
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
  for (int k = K * rz; k < min(K * rz + rz, nz); ++k)
  {
    for (int j = J * ry; j < min(J * ry + ry, ny); ++j)
    {
      const long row = (long)nx * (j + (long)ny * k);
      for (int i = 0; i < nx; ++i)
      {
        bc[crow + i / rx] += r[row + i];
      }
    }
  }
}

// y = x + the coarse correction of each fine point's block, except where the point is held at
// 0 (y may be x). One work-item per fine row.
__kernel void ld_mg_prolong(__global const real* restrict diag, __global const real* restrict xc,
  __global const real* x, __global real* y, const int nx, const int ny, const int nz, const int rx,
  const int ry, const int rz, const int cx, const int cy)
{
  const int j = get_global_id(0), k = get_global_id(1);
  if (j >= ny || k >= nz)
  {
    return;
  }
  const long row = (long)nx * (j + (long)ny * k);
  const long crow = (long)cx * (j / ry + (long)cy * (k / rz));
  for (int i = 0; i < nx; ++i)
  {
    y[row + i] = x[row + i] + (diag[row + i] > (real)0 ? xc[crow + i / rx] : (real)0);
  }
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
