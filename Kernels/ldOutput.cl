// SPDX-License-Identifier: BSD-3-Clause
// Output and exchange: ld_irradiance, ld_pack_box.

// E = -D grad(phi) at every point, the mean of the two face fluxes per axis (at a missing side
// its wall term, ldBoundary.cl); ih* = 1/h (0: skip).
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
#if LD_WALLS
      else
      {
        lower = -dc * pc * ld_wall(ih[a]);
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
#if LD_WALLS
      else
      {
        upper = dc * pc * ld_wall(ih[a]);
      }
#endif
    }
    e[3 * p + a] = (float)((real)0.5 * (lower + upper));
  }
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
