// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkLightDiffusionHalo
 * @brief   ld::Distribution over a vtkMultiProcessController: ghost exchange and global sums.
 *
 * Used by vtkLightDiffusion when it runs on several ranks (pvbatch or pvserver under mpirun).
 * Each exchange sends, to every rank whose local box overlaps the points this rank owns, those
 * points (restricted to the region light may have reached), and receives its own ghost points
 * from their owners; pairs are served in the deadlock-free order of ld::Partition, with the
 * controller's blocking Send/Receive, so any controller (MPI or not) works.
 */
#ifndef vtkLightDiffusionHalo_h
#define vtkLightDiffusionHalo_h

#include "ldPartition.h"
#include "ldSolver.h"

#include <cstdint>
#include <vector>

class vtkMultiProcessController;
class vtkObject;

class vtkLightDiffusionHalo : public ld::Distribution
{
public:
  explicit vtkLightDiffusionHalo(vtkMultiProcessController* controller);

  ld::Partition& GetEditablePartition() { return this->Parts; }
  const ld::Partition& GetPartition() const override { return this->Parts; }
  void SumAll(double* values, int count) override;
  bool Exchange(ld::Solver& solver, const ld::Box& active, bool all) override;

  double MinAll(double value);
  double MaxAll(double value);
  /// True on every rank when `ok` is true on every rank.
  bool AllTrue(bool ok);

  /**
   * Whether a step succeeded everywhere. Distributed (`halo` not null), a step that failed on
   * one rank fails on all, so that none waits in a collective for it: the rank that failed gave
   * its own error, the others report on `reporter` that another rank could not do `what`.
   * Serial, `ok` itself.
   */
  static bool Agree(vtkLightDiffusionHalo* halo, vtkObject* reporter, bool ok, const char* what);

  /**
   * Fills `local` (this rank's local box, x fastest, `components` per point) from the values
   * every rank holds on its piece (`piece`, over this rank's piece box).
   */
  void ExchangeField(const double* piece, int components, std::vector<double>& local);

  /// Bytes this rank sent in ghost exchanges of the state, and how many exchanges ran.
  std::int64_t GetStateBytesSent() const { return this->StateBytes; }
  int GetExchanges() const { return this->Exchanges; }
  /// Wall time spent in state exchanges (device reads and writes, messages, waiting).
  double GetExchangeSeconds() const { return this->Seconds; }
  void ResetCounters()
  {
    this->StateBytes = 0;
    this->Exchanges = 0;
    this->Seconds = 0.0;
  }

private:
  vtkMultiProcessController* Controller;
  ld::Partition Parts;
  std::vector<double> Buffer;
  std::vector<double> Sums; // AllReduce needs separate send and receive buffers
  std::int64_t StateBytes = 0;
  int Exchanges = 0;
  double Seconds = 0.0;
};

#endif
