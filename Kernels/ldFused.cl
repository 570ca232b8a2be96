// SPDX-License-Identifier: BSD-3-Clause
// The fused step, ld_step_fused: K explicit steps per pass through the cache (temporal blocking).
//
// For CPUs, over the whole grid: out = step^K(phi), with the continuous sources added after each
// step (as ld_add_sources does after a single step, so no launch of it follows). One work-item (a
// work-group of one) takes a tile of `rows` rows and `planes` planes of the output and sweeps it up
// z, K planes deep: when step 1 computes plane k, step s computes plane k - s + 1. Step s covers
// the tile grown by K - s rows and planes on every side (what step s + 1 reads), into a ring of
// three planes in local memory (step K writes out). So phi and D stream from memory once for K
// steps, and the first step's faces (the divisions) are stored in the ring and read again by the
// later steps: D does not change between them. Each step is ld_step_vector's arithmetic
// (ld_update_v, the same faces), so K steps here give the same bits as K launches of it (in half
// storage too: the ring keeps each step's values rounded to half, see LD_RING).
//
// The ring, in planes of the grown tile ((rows + 2 (K - 1) + 1) x nx values; the extra row is the
// y- face of the row above): the fluence of steps 1 .. K - 1 (3 planes each) and, with a D field,
// the first step's x- faces and y- faces (K planes each) and z- faces (K + 1 planes). A missing
// neighbour (outside the grid) is the point itself, read through a zero offset, so that the inner
// loops have no branches; its face is then face(D, D), finite, and multiplies a zero difference,
// and the wall terms (ldBoundary.cl) are subtracted, as in ld_step_vector. Sources: the continuous
// sources sorted by index, planestart[k] the first one in plane k. Needs nx >= LD_VW.
//
// ld_step_fused_faces is the same sweep with every step's faces loaded from three arrays that
// ld_faces fills once per medium (the host keeps them only while this kernel is the one chosen):
// no divisions, and a ring of the fluence only (3 (K - 1) planes instead of 6 K - 2, so tiles of
// twice the rows or more fit), for 12 more bytes read per point and pass (single precision).

// The first step reads the plane above (ozp) first: where the sweep meets it, its rows come from
// the L3 or DRAM, and the hardware prefetcher, which stays within 4 KiB pages, let the loads stall
// (perf annotate at 256^3: 15 % of the kernel's samples on those two loads). A software prefetch 4
// rows ahead of them (one cache line per 16-point chunk) hides that: without it the kernel took 4
// to 9 % longer from 64^3 to 512^3. On PoCL the OpenCL prefetch() built-in does nothing, and
// clang's builtin wants a private pointer: the address goes through an integer (one flat address
// space on a CPU). Prefetches never fault, so the rows past the grid's end need no test.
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

// The six faces of the chunk at point p from the faces that ld_faces stored (x-, y- and z- faces
// per point), for ld_step_fused_faces, whose steps all read them there (no faces in its ring):
// the x+, y+ and z+ faces are the x-, y- and z- faces of the neighbours, the same bits
// (ld_face_half is symmetric); where that neighbour is missing (offset 0; x: the last lane
// shifted in) any finite face does, as it multiplies a zero difference.
#define LD_STORED_FACES(gx, gy, gz, p, oyp, ozp)                                                   \
  fxm = LD_GL((gx) + (p));                                                                         \
  fxp = xhi ? LD_SHIFTL(fxm, LD_LAST(fxm)) : LD_GL((gx) + (p) + 1);                                \
  fym = LD_GL((gy) + (p));                                                                         \
  fyp = LD_GL((gy) + (p) + (oyp));                                                                 \
  fzm = LD_GL((gz) + (p));                                                                         \
  fzp = LD_GL((gz) + (p) + (ozp))

// The first step on the chunk at point p of phi (offsets to its y and z neighbours: 0 where
// missing). Stores its faces in the ring: FY + nx (the y- face of the row above) and FZp (the
// z- face of the plane above); reads FX (its x- faces, of the whole row: ld_row_x_faces), FY
// and FZm (its own y- and z- faces). Its x+ faces are FX one point on, the next chunk's first
// x- face included (the same bits: ld_face_half is symmetric), where a chunk of its own would
// need a scalar division and three shuffles; at x = nx - 1 the face, which multiplies a zero
// difference, is D there, as in LD_X_FACES_EDGE.
inline realv ld_first_chunk(__global const store* restrict phi, __global const store* restrict dfield,
  __global const store* restrict kafield, const long p, const long oym, const long oyp,
  const long ozm, const long ozp, __local real* restrict FX, __local real* restrict FY,
  __local real* restrict FZm, __local real* restrict FZp, const int nx, const real d0,
  const real kinv, const real kalb, const real dt, const real cx, const real cy, const real cz,
  const realv wallxy, const real wallz, const bool walls, const bool xlo, const bool xhi,
  __global const real* restrict gx, __global const real* restrict gy,
  __global const real* restrict gz, const bool stored)
{
  __global const store* c = phi + p;
  LD_PREFETCH(c + ozp + 4 * nx);
  const realv pc = LD_FGL(c);
  const realv pm = LD_FGL(c + ozm), pp = LD_FGL(c + ozp), ym = LD_FGL(c + oym), yp = LD_FGL(c + oyp);
#if LD_D_FIELD
  __global const store* d = dfield + p;
  if (stored)
  {
    LD_PREFETCH(gz + p + ozp + 4 * nx);
  }
  else
  {
    LD_PREFETCH(d + ozp + 4 * nx);
  }
  const realv dc = LD_FGL(d);
#else
  const realv dc = (realv)d0;
#endif
  const realv xm = xlo ? LD_SHIFTR(pc.s0, pc) : LD_FGL(c - 1);
  const realv xp = xhi ? LD_SHIFTL(pc, LD_LAST(pc)) : LD_FGL(c + 1);
#if LD_D_FIELD
  realv fxm, fxp, fym, fyp, fzm, fzp;
  if (stored)
  {
    LD_STORED_FACES(gx, gy, gz, p, oyp, ozp);
  }
  else
  {
    fxm = LD_LL(FX);
    fxp = xhi ? LD_SHIFTL(fxm, LD_LAST(dc)) : LD_LL(FX + 1);
    fym = LD_LL(FY);
    fzm = LD_LL(FZm);
    fyp = ld_face_half_v(dc, LD_FGL(d + oyp));
    fzp = ld_face_half_v(dc, LD_FGL(d + ozp));
    LD_LS(FY + nx, fyp);
    LD_LS(FZp, fzp);
  }
#else
  const realv fxm = dc, fxp = dc, fym = dc, fyp = dc, fzm = dc, fzp = dc;
#endif
  return LD_CHUNK_VALUE;
}

// The x- faces of the row at point pr of the grid into FX (the ring's row), for the first step:
// at x = 0 the face is face(D, D) (finite; it multiplies a zero difference).
inline void ld_row_x_faces(__global const store* restrict dfield, const long pr, const int chunks,
  const int last, __local real* restrict FX, const bool stored)
{
#if LD_D_FIELD
  if (stored)
  {
    return; // the steps read the stored faces
  }
  const realv d0v = LD_FGL(dfield + pr);
  LD_LS(FX, ld_face_half_v(d0v, LD_SHIFTR(d0v.s0, d0v)));
  for (int c = 1; c < chunks; ++c)
  {
    const int i0 = min(c * LD_VW, last);
    LD_LS(FX + i0, ld_face_half_v(LD_FGL(dfield + pr + i0), LD_FGL(dfield + pr + i0 - 1)));
  }
#endif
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
  const real wallz, const bool walls, const bool xlo, const bool xhi,
  __global const real* restrict gx, __global const real* restrict gy,
  __global const real* restrict gz, const long ozp, const bool stored)
{
  const realv pc = LD_LL(c);
  const realv pm = LD_LL(zm), pp = LD_LL(zp), ym = LD_LL(c + oym), yp = LD_LL(c + oyp);
  const realv xm = xlo ? LD_SHIFTR(pc.s0, pc) : LD_LL(c - 1);
  const realv xp = xhi ? LD_SHIFTL(pc, LD_LAST(pc)) : LD_LL(c + 1);
#if LD_D_FIELD
  const realv dc = LD_FGL(dfield + p);
  realv fxm, fxp, fym, fyp, fzm, fzp;
  if (stored)
  {
    // The ring's rows are the grid's (oyp: 0 or nx).
    LD_STORED_FACES(gx, gy, gz, p, oyp, ozp);
  }
  else
  {
    fxm = LD_LL(FX);
    fxp = xhi ? LD_SHIFTL(fxm, LD_LAST(fxm)) : LD_LL(FX + 1);
    fym = LD_LL(FY);
    fyp = LD_LL(FY + nx);
    fzm = LD_LL(FZm);
    fzp = LD_LL(FZp);
  }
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
      FZp + l, nx, dfield, kafield, p, d0, kinv, kalb, dt, cx, cy, cz, wxy, wallz, ws, xlo, xhi,   \
      gx, gy, gz, gozp, stored);                                                                   \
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

// The sweep of one tile, for ld_step_fused (stored false: the first step divides and keeps its
// faces in the ring) and ld_step_fused_faces (stored true: every step loads the faces that
// ld_faces stored, gf, in three arrays of fn values: x-, y- and z- faces). Always inlined, so that each kernel compiles its own
// branch-free code for its constant `stored`.
inline __attribute__((always_inline)) void ld_fused_sweep(__global const store* restrict phi,
  __global store* restrict out, __global const store* restrict dfield,
  __global const store* restrict kafield, const real d0, const real kinv, const real kalb,
  const real dt, const real cx, const real cy, const real cz, const int nx, const int ny,
  const int nz, const int rows, const int planes, const int ytiles,
  __global const long* restrict srcidx, __global const real* restrict srcinc,
  __global const int* restrict planestart, const int sources, __local real* restrict ring,
  const int K, __global const real* restrict gf, const long fn, const bool stored)
{
  __global const real* gx = gf;
  __global const real* gy = gf + fn;
  __global const real* gz = gf + 2 * fn;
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
      const real wallz = ld_walls2(zlo, zhi, cz);
      if (st == 1)
      {
        const long ozm = zlo ? 0 : -sz, ozp = zhi ? 0 : sz;
#if LD_D_FIELD
        // The faces that no earlier row or plane of the sweep computed: the y- faces of its
        // first row and, on its first plane, the z- faces.
        const bool first = m == m0; // the sweep's first plane
        for (int j = j0; !stored && j < (first ? j1 : j0 + 1); ++j)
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
          ld_row_x_faces(dfield, pr, chunks, last, FX + lr, stored);
          for (int c = 1; c < chunks - 1; ++c)
          {
            const int l = lr + c * LD_VW;
            LD_LS(P + l, LD_RING(ld_first_chunk(phi, dfield, kafield, pr + c * LD_VW, oym, oyp, ozm, ozp,
                           FX + l, FY + l, FZm + l, FZp + l, nx, d0, kinv, kalb, dt, cx, cy, cz,
                           wall, wallz, walls, false, false, gx, gy, gz, stored)));
          }
          // The edge chunks with constant flags (one chunk: both), so that each compiles to
          // its own straight code instead of both sides' code and selects.
          if (one)
          {
            LD_LS(P + lr, LD_RING(ld_first_chunk(phi, dfield, kafield, pr, oym, oyp, ozm, ozp, FX + lr,
                            FY + lr, FZm + lr, FZp + lr, nx, d0, kinv, kalb, dt, cx, cy, cz,
                            ld_wall_xy(true, true, ylo, yhi, cx, cy), wallz, true, true, true, gx, gy, gz, stored)));
          }
          else
          {
            LD_LS(P + lr, LD_RING(ld_first_chunk(phi, dfield, kafield, pr, oym, oyp, ozm, ozp, FX + lr,
                            FY + lr, FZm + lr, FZp + lr, nx, d0, kinv, kalb, dt, cx, cy, cz,
                            ld_wall_xy(true, false, ylo, yhi, cx, cy), wallz, true, true, false, gx, gy, gz, stored)));
            const int l = lr + last;
            LD_LS(P + l, LD_RING(ld_first_chunk(phi, dfield, kafield, pr + last, oym, oyp, ozm, ozp,
                           FX + l, FY + l, FZm + l, FZp + l, nx, d0, kinv, kalb, dt, cx, cy, cz,
                           ld_wall_xy(false, true, ylo, yhi, cx, cy), wallz, true, false, true, gx, gy, gz, stored)));
          }
        }
      }
      else
      {
        __local const real* in = ring + 3 * (st - 2) * slot;
        __local const real* Pc = in + (m % 3) * slot;
        __local const real* Pm = zlo ? Pc : in + ((m + 2) % 3) * slot;
        __local const real* Pp = zhi ? Pc : in + ((m + 1) % 3) * slot;
        const long gozp = zhi ? 0 : sz;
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

__kernel void ld_step_fused(__global const store* restrict phi, __global store* restrict out,
  __global const store* restrict dfield, __global const store* restrict kafield, const real d0,
  const real kinv, const real kalb, const real dt, const real cx, const real cy, const real cz,
  const int nx, const int ny, const int nz, const int rows, const int planes, const int ytiles,
  __global const long* restrict srcidx, __global const real* restrict srcinc,
  __global const int* restrict planestart, const int sources, __local real* restrict ring,
  const int K)
{
  ld_fused_sweep(phi, out, dfield, kafield, d0, kinv, kalb, dt, cx, cy, cz, nx, ny, nz, rows,
    planes, ytiles, srcidx, srcinc, planestart, sources, ring, K, 0, 0, false);
}

// ld_step_fused with the faces that ld_faces stored for the medium, read by every step instead of
// divided by the first one and kept in the ring; the same bits.
__kernel void ld_step_fused_faces(__global const store* restrict phi,
  __global store* restrict out, __global const store* restrict dfield,
  __global const store* restrict kafield, const real d0, const real kinv, const real kalb,
  const real dt, const real cx, const real cy, const real cz, const int nx, const int ny,
  const int nz, const int rows, const int planes, const int ytiles,
  __global const long* restrict srcidx, __global const real* restrict srcinc,
  __global const int* restrict planestart, const int sources, __local real* restrict ring,
  const int K, __global const real* restrict faces, const long fn)
{
  ld_fused_sweep(phi, out, dfield, kafield, d0, kinv, kalb, dt, cx, cy, cz, nx, ny, nz, rows,
    planes, ytiles, srcidx, srcinc, planestart, sources, ring, K, faces, fn, true);
}

// The faces of every point of an n[0] x n[1] x n[2] medium, for ld_step_fused_faces: at point p,
// faces[p], faces[fn + p] and faces[2 fn + p] are its x-, y- and z- faces, ld_face_half of D
// there and at the neighbour, as the step kernels compute them (the point itself where the
// neighbour is missing). Run once per medium, not per step.
__kernel void ld_faces(__global const store* restrict dfield, __global real* restrict faces,
  const int nx, const int ny, const int nz)
{
  const int i = get_global_id(0), j = get_global_id(1), k = get_global_id(2);
  if (i >= nx || j >= ny || k >= nz)
  {
    return;
  }
  const long sy = nx, sz = (long)nx * ny, fn = sz * nz;
  const long p = i + j * sy + k * sz;
  const real dc = LD_LD(dfield, p);
  faces[p] = ld_face_half(dc, i > 0 ? LD_LD(dfield, p - 1) : dc);
  faces[fn + p] = ld_face_half(dc, j > 0 ? LD_LD(dfield, p - sy) : dc);
  faces[2 * fn + p] = ld_face_half(dc, k > 0 ? LD_LD(dfield, p - sz) : dc);
}
