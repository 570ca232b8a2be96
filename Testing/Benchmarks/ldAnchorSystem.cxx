// SPDX-License-Identifier: BSD-3-Clause
#include "ldAnchorSystem.h"

#include "ldReferenceSolver.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>

namespace anchor
{

namespace
{
// Row q of A: its diagonal (without Ka) and its couplings to the + neighbours, as
// ld::ReferenceSolver's operator forms them (harmonic-mean faces, the wall term D_i / h^2 on
// a vacuum side, nothing on a reflective one or along a single-point axis).
double FaceSums(const ld::Problem& p, std::int64_t q, const int idx[3], double plus[3])
{
  const int* n = p.Dims;
  const std::int64_t stride[3] = { 1, n[0], static_cast<std::int64_t>(n[0]) * n[1] };
  const bool vacuum = p.BoundaryKind == ld::Boundary::Vacuum;
  const double dc = p.D(q);
  double d = 0.0;
  for (int a = 0; a < 3; ++a)
  {
    plus[a] = 0.0;
    if (n[a] < 2)
    {
      continue;
    }
    const double c = p.InverseSpacingSquared(a);
    if (idx[a] > 0)
    {
      d += c * ld::Problem::FaceD(dc, p.D(q - stride[a]));
    }
    else if (vacuum)
    {
      d += c * dc;
    }
    if (idx[a] < n[a] - 1)
    {
      const double f = c * ld::Problem::FaceD(dc, p.D(q + stride[a]));
      d += f;
      plus[a] = -f;
    }
    else if (vacuum)
    {
      d += c * dc;
    }
  }
  return d;
}

bool IsHeld(double d, double ka)
{
  return std::isinf(ka) || d + ka == 0.0;
}
}

System Assemble(const ld::Problem& p)
{
  System s;
  std::copy(p.Dims, p.Dims + 3, s.Dims);
  const std::size_t n = static_cast<std::size_t>(p.NumberOfPoints());
  for (std::vector<double>* v : { &s.Diag, &s.Xp, &s.Yp, &s.Zp, &s.B })
  {
    v->assign(n, 0.0);
  }
  s.Held.assign(n, 0);
  std::int64_t q = 0;
  for (int k = 0; k < p.Dims[2]; ++k)
  {
    for (int j = 0; j < p.Dims[1]; ++j)
    {
      for (int i = 0; i < p.Dims[0]; ++i, ++q)
      {
        const int idx[3] = { i, j, k };
        double plus[3];
        const double d = FaceSums(p, q, idx, plus);
        const double ka = p.Ka(q);
        s.Held[q] = IsHeld(d, ka) ? 1 : 0;
        s.Diag[q] = s.Held[q] ? 1.0 : d + ka;
        s.Xp[q] = plus[0];
        s.Yp[q] = plus[1];
        s.Zp[q] = plus[2];
      }
    }
  }
  // No coupling into or out of a held row (there is none but through infinite Ka, where the
  // solution is 0 anyway): A stays symmetric.
  const std::int64_t sy = p.Dims[0], sz = static_cast<std::int64_t>(p.Dims[0]) * p.Dims[1];
  for (std::int64_t r = 0; r < static_cast<std::int64_t>(n); ++r)
  {
    const std::int64_t nb[3] = { r + 1, r + sy, r + sz };
    std::vector<double>* c[3] = { &s.Xp, &s.Yp, &s.Zp };
    for (int a = 0; a < 3; ++a)
    {
      const bool cut = s.Held[r] || (nb[a] < static_cast<std::int64_t>(n) && s.Held[nb[a]]);
      (*c[a])[r] = cut ? 0.0 : (*c[a])[r];
    }
  }
  for (const ld::SourceVoxel& v : p.Sources)
  {
    s.B[v.Index] += s.Held[v.Index] ? 0.0 : v.Rate;
  }
  return s;
}

void Multiply(const System& s, const std::vector<double>& x, std::vector<double>& y)
{
  const std::int64_t n = static_cast<std::int64_t>(s.Size());
  const std::int64_t sy = s.Dims[0], sz = static_cast<std::int64_t>(s.Dims[0]) * s.Dims[1];
  y.assign(s.Size(), 0.0);
  for (std::int64_t q = 0; q < n; ++q)
  {
    double v = s.Diag[q] * x[q];
    v += q + 1 < n ? s.Xp[q] * x[q + 1] : 0.0;
    v += q >= 1 ? s.Xp[q - 1] * x[q - 1] : 0.0;
    v += q + sy < n ? s.Yp[q] * x[q + sy] : 0.0;
    v += q >= sy ? s.Yp[q - sy] * x[q - sy] : 0.0;
    v += q + sz < n ? s.Zp[q] * x[q + sz] : 0.0;
    v += q >= sz ? s.Zp[q - sz] * x[q - sz] : 0.0;
    y[q] = v;
  }
}

double Norm(const std::vector<double>& v)
{
  double s = 0.0;
  for (double x : v)
  {
    s += x * x;
  }
  return std::sqrt(s);
}

double RelativeResidual(const System& s, const std::vector<double>& x)
{
  std::vector<double> ax;
  Multiply(s, x, ax);
  for (std::size_t i = 0; i < ax.size(); ++i)
  {
    ax[i] = s.B[i] - ax[i];
  }
  return Norm(ax) / Norm(s.B);
}

bool OperatorResidual(const ld::Problem& p, const std::vector<double>& x, std::vector<double>& r,
  std::string& error)
{
  ld::ReferenceSolver solver;
  const double dt = p.StabilityLimit();
  if (!solver.SetProblem(p, dt))
  {
    error = solver.GetError();
    return false;
  }
  const double scale = solver.GetStateScale();
  std::vector<double> state(x.size()), next(x.size());
  std::transform(x.begin(), x.end(), state.begin(), [scale](double v) { return v / scale; });
  const int lo[3] = { 0, 0, 0 };
  ld::RunOptions one;
  one.Iterations = 1;
  one.CheckInterval = 1;
  ld::RunResult result;
  if (!solver.WriteStateBox(lo, p.Dims, state.data()) || !solver.Advance(one, result) ||
    !solver.ReadStateBox(lo, p.Dims, next.data()))
  {
    error = solver.GetError();
    return false;
  }
  r.assign(x.size(), 0.0);
  const System held = Assemble(p);
  for (std::size_t i = 0; i < x.size(); ++i)
  {
    const double ka = p.Ka(static_cast<std::int64_t>(i));
    r[i] = held.Held[i] ? 0.0 : (next[i] - state[i]) * (1.0 + dt * ka) / dt * scale;
  }
  return true;
}

double SmallestEigenvalueBound(const System& s)
{
  const std::int64_t n = static_cast<std::int64_t>(s.Size());
  const std::int64_t sy = s.Dims[0], sz = static_cast<std::int64_t>(s.Dims[0]) * s.Dims[1];
  double bound = HUGE_VAL;
  for (std::int64_t q = 0; q < n; ++q)
  {
    if (s.Held[q])
    {
      continue;
    }
    double off = std::abs(s.Xp[q]) + std::abs(s.Yp[q]) + std::abs(s.Zp[q]);
    off += (q >= 1 ? std::abs(s.Xp[q - 1]) : 0.0) + (q >= sy ? std::abs(s.Yp[q - sy]) : 0.0) +
      (q >= sz ? std::abs(s.Zp[q - sz]) : 0.0);
    bound = std::min(bound, s.Diag[q] - off);
  }
  return std::isfinite(bound) && bound > 0.0 ? bound : 0.0;
}

bool WriteVector(const std::vector<double>& v, const std::string& path)
{
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(v.data()),
    static_cast<std::streamsize>(v.size() * sizeof(double)));
  return static_cast<bool>(out);
}

bool WriteSystem(const System& s, const std::string& dir)
{
  return WriteVector(s.Diag, dir + "/diag.f64") && WriteVector(s.Xp, dir + "/xp.f64") &&
    WriteVector(s.Yp, dir + "/yp.f64") && WriteVector(s.Zp, dir + "/zp.f64") &&
    WriteVector(s.B, dir + "/b.f64");
}

} // namespace anchor
