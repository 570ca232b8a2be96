// SPDX-License-Identifier: BSD-3-Clause
// Sums, one work-item per row of the grid or of a box, and their reduction on the device:
// ld_change_rows, ld_energy_rows, ld_dot_rows, ld_dot_box, ld_reduce_pairs.

// Row sums over the box, one work-item per (j, k) row: sum (b - a)^2 and sum b^2 (a step's
// relative change, for the convergence test).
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

// One row's sums of ld_dot_rows and ld_dot_box: the n values from `row` give a.b, or
// (weighted = 1) a.(b a) and a.a, or (weighted = 2) a.b and a.a, stored at partial[2 slot]
// and partial[2 slot + 1].
inline void ld_dot_row(__global const real* restrict a, __global const real* restrict b,
  const long row, const int n, const int weighted, __global real* restrict partial,
  const long slot)
{
  real s0 = (real)0, s1 = (real)0;
  for (int i = 0; i < n; ++i)
  {
    const real x = a[row + i];
    if (weighted == 1)
    {
      s0 += x * x * b[row + i];
      s1 += x * x;
    }
    else if (weighted == 2)
    {
      s0 += x * b[row + i];
      s1 += x * x;
    }
    else
    {
      s0 += x * b[row + i];
    }
  }
  partial[2 * slot] = s0;
  partial[2 * slot + 1] = s1;
}

// Row sums over the whole grid, one work-item per (j, k) row: a.b, or (weighted = 1)
// r.(invdiag r) and r.r, or (weighted = 2) a.b and a.a (r.z and r.r in one pass).
__kernel void ld_dot_rows(__global const real* restrict a, __global const real* restrict b,
  __global real* restrict partial, const int nx, const int rows, const int weighted)
{
  const int r = get_global_id(0);
  if (r >= rows)
  {
    return;
  }
  ld_dot_row(a, b, (long)r * nx, nx, weighted, partial, r);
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

// Energy bookkeeping over the box, one work-item per row: sum phi', sum Ka phi' (absorption
// rate) and the outflow rate through the grid's faces, the wall terms W D phi of the missing
// sides (ldBoundary.cl; c* = 1/h^2 here), from the state before the step. Three values per row.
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
#if LD_WALLS
  const real wyz = (ny > 1 ? ld_walls2(j == 0, j == ny - 1, cy) : (real)0) +
    (nz > 1 ? ld_walls2(k == 0, k == nz - 1, cz) : (real)0);
#endif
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
#if LD_WALLS
    const real w = wyz + (nx > 1 ? ld_walls2(i == 0, i == nx - 1, cx) : (real)0);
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
  ld_dot_row(a, b, row, bx, weighted, partial, lj + (long)lk * by);
}
