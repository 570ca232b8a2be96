// SPDX-License-Identifier: BSD-3-Clause
#include "ldTransferFunction.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace ld
{

std::string TransferFunction::Prepare(const char* what)
{
  std::ostringstream os;
  if (this->Points.empty())
  {
    os << "the " << what << " transfer function has no points; add (scalar, value) pairs";
    return os.str();
  }
  std::stable_sort(this->Points.begin(), this->Points.end(),
    [](const std::pair<double, double>& a, const std::pair<double, double>& b) {
      return a.first < b.first;
    });
  for (std::size_t i = 0; i < this->Points.size(); ++i)
  {
    const double x = this->Points[i].first, y = this->Points[i].second;
    if (!std::isfinite(x) || !std::isfinite(y) || y < 0.0)
    {
      os << "the " << what << " transfer function has the point (" << x << ", " << y
         << "); scalars must be finite and values finite and >= 0";
      return os.str();
    }
    if (i > 0 && x == this->Points[i - 1].first)
    {
      os << "the " << what << " transfer function has two points at scalar " << x
         << "; each scalar value may appear once";
      return os.str();
    }
  }
  return std::string();
}

double TransferFunction::Evaluate(double x) const
{
  const auto& p = this->Points;
  if (x <= p.front().first)
  {
    return p.front().second;
  }
  if (x >= p.back().first)
  {
    return p.back().second;
  }
  const auto hi = std::upper_bound(p.begin(), p.end(), x,
    [](double v, const std::pair<double, double>& q) { return v < q.first; });
  const auto lo = hi - 1;
  const double t = (x - lo->first) / (hi->first - lo->first);
  return lo->second + t * (hi->second - lo->second);
}

} // namespace ld
