// SPDX-License-Identifier: BSD-3-Clause
#include "ldHistory.h"

#include "ldSolver.h"

namespace ld
{

const char* History::ColumnName(int column)
{
  static const char* const names[NumberOfColumns] = { "Iteration", "Tau", "RelativeChange",
    "TotalEnergy", "InjectedEnergy", "AbsorbedEnergy", "OutflowEnergy" };
  return column >= 0 && column < NumberOfColumns ? names[column] : "";
}

void History::Reset(double injectedRate, double injectedAtStart)
{
  this->InjectedRate = injectedRate;
  this->InjectedAtStart = injectedAtStart;
  this->Absorbed = this->Outflow = 0.0;
  this->Rows.clear();
}

void History::Record(
  int done, double change, int chunk, const EnergySums& e, double dt, double voxel)
{
  this->Absorbed += chunk * dt * e.AbsorptionRate * voxel;
  this->Outflow += chunk * dt * e.OutflowRate * voxel;
  const double tau = done * dt;
  this->Rows.push_back({ static_cast<double>(done), tau, change, e.Total * voxel,
    this->InjectedAtStart + this->InjectedRate * tau, this->Absorbed, this->Outflow });
}

} // namespace ld
