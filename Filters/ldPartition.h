// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::Partition
 * @brief   Which points each rank owns, solves and exchanges when the grid is split in pieces.
 *
 * Under ParaView's MPI engine every rank holds a piece of the image. Neighbouring pieces made
 * by VTK's extent translator share one plane of points, marked as ghost on neither side, so
 * ownership is derived here: along each axis a piece owns its points up to (not including) the
 * first plane where an overlapping neighbour's piece starts. The owned boxes must tile the grid.
 *
 * A rank solves on its local box: its owned box grown by GhostLayers + 1 points on every side
 * that has a neighbour (and by 2 around its piece, so that the irradiance of every output point
 * sees correct neighbours). After the ghost layers are refreshed from their owners, the owned
 * points stay exact for GhostLayers steps: the errors that start at the box's faces (a wrong
 * boundary there, one-sided gradients of the scalars on the outermost layer) travel one point
 * per step. So the solver exchanges every GhostLayers steps, and then only the GhostLayers
 * layers next to the owned box (all ghost points once more after the last step, for the
 * output and the irradiance).
 *
 * All boxes are half-open [Lo, Hi) in global point indices (the whole extent's lower corner is
 * 0). Messages are sent pair by pair in one global order (lower rank sends first), which cannot
 * deadlock with blocking sends.
 */
#ifndef ldPartition_h
#define ldPartition_h

#include "LightDiffusionFiltersModule.h"

#include <cstdint>
#include <string>
#include <vector>

namespace ld
{

struct Box
{
  int Lo[3] = { 0, 0, 0 };
  int Hi[3] = { 0, 0, 0 };

  bool IsEmpty() const { return Hi[0] <= Lo[0] || Hi[1] <= Lo[1] || Hi[2] <= Lo[2]; }
  std::int64_t Size() const
  {
    return IsEmpty() ? 0
                     : static_cast<std::int64_t>(Hi[0] - Lo[0]) * (Hi[1] - Lo[1]) * (Hi[2] - Lo[2]);
  }
  Box Intersect(const Box& o) const;
  /// Grown by n on every side, then clamped to `limit`.
  Box Grown(int n, const Box& limit) const;
  /// The smallest box holding both (an empty box adds nothing).
  Box Union(const Box& o) const;
  bool Contains(const Box& o) const;
  /// From a VTK extent (inclusive), relative to the lower corner `origin`.
  static Box FromExtent(const int extent[6], const int origin[3]);
};

class LIGHTDIFFUSIONFILTERS_EXPORT Partition
{
public:
  enum class Layout
  {
    /// The owned boxes tile the grid: solve distributed.
    Tiled,
    /// Every rank holds the whole grid: each solves it alone, nothing to exchange.
    Replicated,
    /// Pieces overlap or leave holes: refused.
    Invalid
  };

  /**
   * `extents` holds 6 ints per rank (VTK extents, inclusive; an empty piece has max < min on
   * some axis), `whole` the whole extent. Returns the layout; for Invalid, GetError() says why.
   */
  Layout Compute(const std::vector<int>& extents, const int whole[6], int rank, int ghostLayers);

  int GetRank() const { return this->Rank; }
  int GetNumberOfRanks() const { return static_cast<int>(this->Owned.size()); }
  int GetGhostLayers() const { return this->Ghost; }
  const Box& GetWhole() const { return this->Whole; }
  const Box& GetOwned(int rank) const { return this->Owned[rank]; }
  const Box& GetLocal(int rank) const { return this->Local[rank]; }
  const Box& GetPiece(int rank) const { return this->Pieces[rank]; }
  const std::string& GetError() const { return this->Error; }

  struct Transfer
  {
    int Peer;
    /// Points to send to (or receive from) Peer, in global indices.
    Box Region;
    bool Send;
  };
  /// This rank's messages in the deadlock-free global order: all of its ghost points (the
  /// local box minus the owned one; after the last step, and for the input arrays).
  const std::vector<Transfer>& GetTransfers() const { return this->Transfers; }
  /// The same for the ghost points within GhostLayers of the owned box: between steps only
  /// those must be refreshed (the outer layers only feed points that are refreshed again
  /// before they reach an owned point).
  const std::vector<Transfer>& GetRefreshTransfers() const { return this->Refresh; }

private:
  // The steps of Compute, in their order.
  bool SetPieces(const std::vector<int>& extents, const int whole[6]);
  bool IsReplicated() const;
  void CutSharedPlanes(int rank);
  void DropDuplicates();
  void KeepNestedPlanes();
  bool CheckTiling();
  void GrowLocalBoxes();
  void PlanTransfers();

  int Rank = 0;
  int Ghost = 1;
  Box Whole;
  std::vector<Box> Pieces, Owned, Local;
  std::vector<Transfer> Transfers, Refresh;
  std::string Error;
};

} // namespace ld

#endif
