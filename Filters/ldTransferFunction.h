// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::TransferFunction
 * @brief   Piecewise-linear map from a scalar value to a coefficient, clamped at both ends.
 *
 * Points may be added in any order (they are sorted); two points at the same scalar value
 * are refused, since the map would be ambiguous there.
 */
#ifndef ldTransferFunction_h
#define ldTransferFunction_h

#include "LightDiffusionFiltersModule.h"

#include <string>
#include <utility>
#include <vector>

namespace ld
{

class LIGHTDIFFUSIONFILTERS_EXPORT TransferFunction
{
public:
  void Clear() { this->Points.clear(); }
  void AddPoint(double x, double y) { this->Points.emplace_back(x, y); }
  std::size_t GetNumberOfPoints() const { return this->Points.size(); }
  const std::vector<std::pair<double, double>>& GetPoints() const { return this->Points; }

  /// Sorts the points and checks them; returns an empty string or a message naming the problem.
  std::string Prepare(const char* what);
  /// Requires Prepare() to have succeeded.
  double Evaluate(double x) const;

private:
  std::vector<std::pair<double, double>> Points;
};

} // namespace ld

#endif
