// SPDX-License-Identifier: BSD-3-Clause
// The multigrid V-cycle of the steady state's preconditioner (ld::Multigrid, ld::OpenCLMultigrid):
// every level is a 7-point stencil held as its face coefficients w0, w1, w2 (w_a[p] couples p to
// its +a neighbour; 0 on the last plane) and its diagonal; diag = 0 marks a point held at 0.
//
// One work-item per x-row (j, k), marching along it: whether the row has y and z neighbours is
// decided once per row, and a plain loop is what PoCL compiles well here (a work-item per point
// with six bounds checks measured several times slower than an FTCS step).

// The neighbours' sum of w_f x_nb at p = row + i; ym, yp, zm, zp: the row has those neighbours.
#define LD_MG_NEIGHBOURS(s, x, p, i)                                                              \
  if ((i) > 0)                                                                                   \
    s += w0[(p)-1] * x[(p)-1];                                                                   \
  if ((i) < nx - 1)                                                                              \
    s += w0[p] * x[(p) + 1];                                                                     \
  if (ym)                                                                                        \
    s += w1[(p)-sy] * x[(p)-sy];                                                                 \
  if (yp)                                                                                        \
    s += w1[p] * x[(p) + sy];                                                                    \
  if (zm)                                                                                        \
    s += w2[(p)-sz] * x[(p)-sz];                                                                 \
  if (zp)                                                                                        \
    s += w2[p] * x[(p) + sz];

#define LD_MG_ROW                                                                                \
  const int j = get_global_id(0), k = get_global_id(1);                                          \
  if (j >= ny || k >= nz)                                                                        \
  {                                                                                              \
    return;                                                                                      \
  }                                                                                              \
  const long sy = nx, sz = (long)nx * ny, row = (long)nx * (j + (long)ny * k);                   \
  const int ym = j > 0, yp = j < ny - 1, zm = k > 0, zp = k < nz - 1;

// One Gauss-Seidel half sweep over the points of one colour, (i + j + k) % 2 == color: their
// neighbours are all of the other colour, so the rows of a colour update independently.
__kernel void ld_mg_relax(__global const real* restrict w0, __global const real* restrict w1,
  __global const real* restrict w2, __global const real* restrict diag,
  __global const real* restrict b, __global real* x, const int nx, const int ny, const int nz,
  const int color)
{
  LD_MG_ROW
  for (int i = (color + j + k) & 1; i < nx; i += 2)
  {
    const long p = row + i;
    const real d = diag[p];
    real s = b[p];
    LD_MG_NEIGHBOURS(s, x, p, i)
    x[p] = d > (real)0 ? s / d : (real)0;
  }
}

// r = b - A x.
__kernel void ld_mg_residual(__global const real* restrict w0, __global const real* restrict w1,
  __global const real* restrict w2, __global const real* restrict diag,
  __global const real* restrict b, __global const real* restrict x, __global real* restrict r,
  const int nx, const int ny, const int nz)
{
  LD_MG_ROW
  for (int i = 0; i < nx; ++i)
  {
    const long p = row + i;
    const real d = diag[p];
    real s = b[p] - d * x[p];
    LD_MG_NEIGHBOURS(s, x, p, i)
    r[p] = d > (real)0 ? s : (real)0;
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

// x += the coarse correction of each fine point's block, except where the point is held at 0.
// One work-item per fine row.
__kernel void ld_mg_prolong(__global const real* restrict diag, __global const real* restrict xc,
  __global real* restrict x, const int nx, const int ny, const int nz, const int rx,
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
    x[row + i] += diag[row + i] > (real)0 ? xc[crow + i / rx] : (real)0;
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
