// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::History
 * @brief   The convergence history of a time-stepping run: one row per check.
 *
 * Each row holds the iteration, tau, the relative change of the last step, and the energies:
 * in the volume, injected so far, absorbed and flowed out so far (sums times the voxel volume).
 * The solvers report the absorption and outflow rates of the last step only, so the absorbed
 * and outflow columns add those rates times the iterations since the previous check: exact
 * with a check interval of 1, an estimate otherwise. A run that continues from its state keeps
 * adding rows. VTK-free.
 */
#ifndef ldHistory_h
#define ldHistory_h

#include "LightDiffusionFiltersModule.h"

#include <array>
#include <vector>

namespace ld
{

struct EnergySums;

class LIGHTDIFFUSIONFILTERS_EXPORT History
{
public:
  static constexpr int NumberOfColumns = 7;
  using Row = std::array<double, NumberOfColumns>;
  /// "Iteration", "Tau", "RelativeChange", "TotalEnergy", "InjectedEnergy", "AbsorbedEnergy",
  /// "OutflowEnergy".
  static const char* ColumnName(int column);

  /// Starts again at tau = 0: the sources inject `injectedRate` per unit tau after
  /// `injectedAtStart` at tau = 0 (see ld::SourceSummary).
  void Reset(double injectedRate, double injectedAtStart);
  /**
   * Adds the row of a check: `done` iterations since tau = 0, the relative `change` of the
   * last step, `chunk` iterations since the previous check, the solver's energy sums `e` of
   * the state and the last step, the time step and the voxel volume.
   */
  void Record(int done, double change, int chunk, const EnergySums& e, double dt, double voxel);
  const std::vector<Row>& GetRows() const { return this->Rows; }

private:
  double InjectedRate = 0.0;
  double InjectedAtStart = 0.0;
  double Absorbed = 0.0;
  double Outflow = 0.0;
  std::vector<Row> Rows;
};

} // namespace ld

#endif
