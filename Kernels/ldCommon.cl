// SPDX-License-Identifier: BSD-3-Clause
// Light-diffusion kernels (OpenCL C 1.2), the common part: types, storage, faces, absorption
// and the vector helpers.
//
// The program is the Kernels/*.cl files joined, in the fixed order of ld_kernel_sources in
// Filters/CMakeLists.txt, into one source at build time (CMake/ldJoinKernels.cmake) and
// embedded into the library; a file may use what the files before it define.
//
// The host specialises the program per scene with build options, so a kernel only reads the
// buffers and evaluates the terms that the scene has:
//   LD_DOUBLE      real is double (needs cl_khr_fp64), else float
//   LD_HALF        fields (fluence, D, Ka) are stored as half and computed in float: vload_half
//                  and vstore_half are core OpenCL 1.2, so no cl_khr_fp16 is needed. The host
//                  stores D / max D and Ka / max Ka (both in [0, 1]; in single and double
//                  divided by powers of two near the maxima) and folds the scales into the
//                  scalar arguments, formed in double
//   LD_D_FIELD     D varies per point (buffer), else the argument d0
//   LD_KA_MODE     0: no absorption; 1: constant (argument kinv = 1/(1+dt Ka));
//                  2: from the albedo, Ka = (1-albedo)/(3 D), computed from D
//                     (argument kalb = dt (1-albedo)/3);
//                  3: per-point buffer
//   LD_VACUUM      the boundary condition (ldBoundary.cl): phi = 0 one spacing outside the grid,
//                  else reflective (no flux)
// Indices are 64-bit so that grids over 2^31 points work.

// PoCL compiles for the CPU it runs on. Without AVX-512, clang warns (-Wpsabi) at every call
// that passes or returns a 512-bit vector (realv: float16, double8), the built-ins' included,
// that its ABI would differ with AVX-512 enabled: about a hundred lines per build. Every such
// call is within this one program, compiled for one target, so both sides of it always agree;
// silenced, so that a build log shows the warnings that matter.
#if defined(__clang__)
#pragma clang diagnostic ignored "-Wpsabi"
#endif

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

// Harmonic mean, written as 2 min (max/(a+b)): no overflow for large D, and exactly symmetric in a
// and b, so the flux leaving one point is bit for bit the flux entering its neighbour.
// LD_MIN/LD_MAX (used by ld_face_half) are comparisons, not fmin/fmax: D is never NaN, and
// fmin/fmax's NaN rules cost a compare and a blend each per vector on PoCL; for a == b both orders
// agree; they made ld_step_interior 10 % faster. ld_face (fmin/fmax) stays for the irradiance and
// steady-state kernels, whose results it defines; the step kernels use ld_face_half.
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

// ---- Explicit vectors: a chunk of LD_VW consecutive points of an x-row (ld_step_vector,
// ld_step_fused, ld_apply_vector). The host sets LD_VW: 8 or 16 floats (one AVX2 register or
// one AVX-512 register: OpenCLStepper::VectorWidth), 8 doubles; 16 without it, so that the
// source also compiles alone. The lanes are independent, so the width never changes the bits.
#ifndef LD_VW
#define LD_VW 16
#endif
#define LD_VCAT2(a, b) a##b
#define LD_VCAT(a, b) LD_VCAT2(a, b)
#if LD_DOUBLE
#define realv LD_VCAT(double, LD_VW)
#define intv LD_VCAT(long, LD_VW)
#define uintv LD_VCAT(ulong, LD_VW)
#else
#define realv LD_VCAT(float, LD_VW)
#define intv LD_VCAT(int, LD_VW)
#define uintv LD_VCAT(uint, LD_VW)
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
// ld_step_vector they were 13 % slower at 128^3, so it keeps vloadn/vstoren.
typedef realv __attribute__((aligned(sizeof(real)))) realv_u;
#define LD_GL(a) (*(__global const realv_u*)(a))
#define LD_LL(a) (*(__local const realv_u*)(a))
#define LD_GS(a, v) (*(__global realv_u*)(a) = (v))
#define LD_LS(a, v) (*(__local realv_u*)(a) = (v))
// LD_SHIFTL(v, x) = (v[1], ..., v[W-1], x); LD_SHIFTR(x, v) = (x, v[0], ..., v[W-2]): one
// permute each on AVX-512 through clang's builtin (PoCL and most OpenCL compilers), else
// shuffle2, whose mask has the element size of realv (uint for float, ulong for double).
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
#if defined(__clang__)
#define LD_SHIFTL(v, x) __builtin_shufflevector((v), (realv)(x), LD_IDX_L)
#define LD_SHIFTR(x, v) __builtin_shufflevector((v), (realv)(x), LD_IDX_R)
#else
#define LD_SHIFTL(v, x) shuffle2((v), (realv)(x), (uintv)(LD_IDX_L))
#define LD_SHIFTR(x, v) shuffle2((v), (realv)(x), (uintv)(LD_IDX_R))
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

// ---- Absorption ------------------------------------------------------------------------------
// Ka at point p (D there: dc) for the steady operator and the energy sums; kalb3 = (1-albedo)/3.
// The Ka field holds Ka / KaScale and ka0 is KaScale (times the steady operator's unit).
inline real ld_absorption(const real dc, const long p, __global const store* restrict kafield,
  const real ka0, const real kalb3)
{
#if LD_KA_MODE == 1
  return ka0;
#elif LD_KA_MODE == 2
  return dc > (real)0 ? kalb3 / dc : (real)INFINITY;
#elif LD_KA_MODE == 3
  return LD_LD(kafield, p) * ka0;
#else
  return (real)0;
#endif
}
