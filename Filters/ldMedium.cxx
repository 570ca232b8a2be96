// SPDX-License-Identifier: BSD-3-Clause
#include "ldMedium.h"

#include "ldTransferFunction.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace ld
{

void Medium::EdgeStopping(const double* s, const int dims[3], const double spacing[3], double d0,
  double kappa, std::vector<float>& d)
{
  const int nx = dims[0], ny = dims[1], nz = dims[2];
  const std::int64_t stride[3] = { 1, nx, static_cast<std::int64_t>(nx) * ny };
  d.resize(static_cast<std::size_t>(stride[2] * nz));
  // 1 / kappa^2 when kappa^2 is a normal double; for a tiny kappa (1e-200) it would be
  // 1 / 0 and 0 x inf a NaN D, so there (g^2 / kappa) / kappa, which may overflow to inf
  // (D = 0, the limit) but is never NaN. Any finite positive kappa works.
  const double k2 = kappa * kappa;
  const bool scaled = !(k2 >= std::numeric_limits<double>::min());
  const double inv2k2 = scaled ? 0.0 : 1.0 / k2;
  for (int k = 0; k < nz; ++k)
  {
    for (int j = 0; j < ny; ++j)
    {
      for (int i = 0; i < nx; ++i)
      {
        const std::int64_t p = i + j * stride[1] + k * stride[2];
        const double g2 = GradientSquared(s, dims, spacing, i, j, k);
        d[p] = static_cast<float>(d0 / (1.0 + (scaled ? g2 / kappa / kappa : g2 * inv2k2)));
      }
    }
  }
}

double Medium::TypicalGradient(const double* s, const int dims[3], const double spacing[3])
{
  std::vector<double> g2;
  g2.reserve(static_cast<std::size_t>(dims[0]) * dims[1] * dims[2]);
  for (int k = 0; k < dims[2]; ++k)
  {
    for (int j = 0; j < dims[1]; ++j)
    {
      for (int i = 0; i < dims[0]; ++i)
      {
        const double v = GradientSquared(s, dims, spacing, i, j, k);
        if (v > 0.0)
        {
          g2.push_back(v);
        }
      }
    }
  }
  if (g2.empty())
  {
    return 0.0;
  }
  // The upper median of the squares: a monotone map, so its root is the median gradient.
  const auto middle = g2.begin() + static_cast<std::ptrdiff_t>(g2.size() / 2);
  std::nth_element(g2.begin(), middle, g2.end());
  return std::sqrt(*middle);
}

double Medium::GradientSquared(
  const double* s, const int dims[3], const double spacing[3], int i, int j, int k)
{
  const std::int64_t stride[3] = { 1, dims[0], static_cast<std::int64_t>(dims[0]) * dims[1] };
  const int idx[3] = { i, j, k };
  const std::int64_t p = i + j * stride[1] + k * stride[2];
  double g2 = 0.0;
  for (int a = 0; a < 3; ++a)
  {
    if (dims[a] < 2)
    {
      continue;
    }
    const std::int64_t lo = idx[a] > 0 ? p - stride[a] : p;
    const std::int64_t hi = idx[a] < dims[a] - 1 ? p + stride[a] : p;
    const double h = spacing[a] * static_cast<double>((hi - lo) / stride[a]);
    const double g = (s[hi] - s[lo]) / h;
    g2 += g * g;
  }
  return g2;
}

void Medium::Map(
  const double* s, std::int64_t n, const TransferFunction& tf, std::vector<float>& out)
{
  out.resize(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i)
  {
    out[i] = static_cast<float>(tf.Evaluate(s[i]));
  }
}

} // namespace ld
