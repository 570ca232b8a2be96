// SPDX-License-Identifier: BSD-3-Clause
// ld::Partition on the pieces VTK's extent translator makes: every point has exactly one
// owner, local boxes hold the ghost layers the stencil needs, and the messages pair up
// (what a rank sends is what its peer expects). Counted point by point, independently of how
// Partition derives ownership.
#include "ldPartition.h"
#include "ldTestUtilities.h"

#include "vtkExtentTranslator.h"
#include "vtkNew.h"

#include <sstream>
#include <vector>

namespace
{
bool Inside(const ld::Box& b, int i, int j, int k)
{
  return i >= b.Lo[0] && i < b.Hi[0] && j >= b.Lo[1] && j < b.Hi[1] && k >= b.Lo[2] && k < b.Hi[2];
}
}

int TestLightDiffusionPartition(int, char*[])
{
  int failures = 0;
  const int wholes[][6] = { { 0, 36, 0, 28, 0, 22 }, { -5, 100, 3, 9, 0, 0 }, { 0, 0, 0, 63, 0, 40 },
    { 10, 12, 0, 1, 0, 30 }, { 0, 2, 0, 1, 0, 0 }, { 0, 1, 0, 0, 0, 0 } };
  for (const auto& whole : wholes)
  {
    for (int ranks = 1; ranks <= 9; ++ranks)
    {
      std::vector<int> extents(6 * ranks);
      vtkNew<vtkExtentTranslator> split;
      for (int r = 0; r < ranks; ++r)
      {
        split->SetWholeExtent(const_cast<int*>(whole));
        split->SetNumberOfPieces(ranks);
        split->SetPiece(r);
        split->SetGhostLevel(0);
        split->PieceToExtent();
        split->GetExtent(&extents[6 * r]);
      }
      for (int ghost : { 1, 3 })
      {
        std::vector<ld::Partition> parts(ranks);
        bool tiled = true;
        for (int r = 0; r < ranks; ++r)
        {
          const auto layout = parts[r].Compute(extents, whole, r, ghost);
          tiled = tiled &&
            (layout == ld::Partition::Layout::Tiled ||
              (ranks == 1 && layout == ld::Partition::Layout::Replicated));
        }
        std::ostringstream what;
        what << "whole " << whole[0] << ".." << whole[1] << " x " << whole[2] << ".." << whole[3]
             << " x " << whole[4] << ".." << whole[5] << ", " << ranks << " pieces, " << ghost
             << " ghost layers: ";
        if (!tiled)
        {
          ldtest::Check(false, what.str() + "tiled", failures);
          continue;
        }
        const ld::Partition& p = parts[0];
        const ld::Box& all = p.GetWhole();
        int multiple = 0, shortLocal = 0, outsidePiece = 0;
        for (int k = all.Lo[2]; k < all.Hi[2]; ++k)
        {
          for (int j = all.Lo[1]; j < all.Hi[1]; ++j)
          {
            for (int i = all.Lo[0]; i < all.Hi[0]; ++i)
            {
              int owners = 0;
              for (int r = 0; r < ranks; ++r)
              {
                owners += Inside(p.GetOwned(r), i, j, k) ? 1 : 0;
                outsidePiece += Inside(p.GetOwned(r), i, j, k) && !Inside(p.GetPiece(r), i, j, k);
              }
              multiple += owners != 1;
            }
          }
        }
        for (int r = 0; r < ranks && ranks > 1; ++r)
        {
          const ld::Box need = p.GetOwned(r).Grown(ghost + 1, all).Union(p.GetPiece(r).Grown(2, all));
          shortLocal += p.GetOwned(r).IsEmpty() ? 0 : !p.GetLocal(r).Contains(need);
          shortLocal += !p.GetLocal(r).Contains(p.GetPiece(r));
        }
        int unmatched = 0;
        for (int r = 0; r < ranks && ranks > 1; ++r)
        {
          for (const auto& t : parts[r].GetTransfers())
          {
            bool matched = false;
            for (const auto& u : parts[t.Peer].GetTransfers())
            {
              matched = matched ||
                (u.Peer == r && u.Send != t.Send && u.Region.Lo[0] == t.Region.Lo[0] &&
                  u.Region.Hi[0] == t.Region.Hi[0] && u.Region.Lo[1] == t.Region.Lo[1] &&
                  u.Region.Hi[1] == t.Region.Hi[1] && u.Region.Lo[2] == t.Region.Lo[2] &&
                  u.Region.Hi[2] == t.Region.Hi[2]);
            }
            unmatched += matched ? 0 : 1;
          }
        }
        ldtest::Check(multiple == 0 && outsidePiece == 0 && shortLocal == 0 && unmatched == 0,
          what.str() + "one owner per point inside its piece, local boxes hold the ghosts, "
                       "messages pair up",
          failures);
      }
    }
  }

  // Layouts that cannot be distributed are recognised.
  const int whole[6] = { 0, 9, 0, 9, 0, 9 };
  ld::Partition p;
  const std::vector<int> replicated = { 0, 9, 0, 9, 0, 9, 0, 9, 0, 9, 0, 9 };
  ldtest::Check(p.Compute(replicated, whole, 1, 1) == ld::Partition::Layout::Replicated,
    "two ranks with the whole grid each: replicated", failures);
  const std::vector<int> overlap = { 0, 6, 0, 9, 0, 9, 4, 9, 0, 9, 0, 9 };
  ldtest::Check(p.Compute(overlap, whole, 0, 1) == ld::Partition::Layout::Tiled &&
      p.GetOwned(0).Hi[0] == 4 && p.GetOwned(1).Lo[0] == 4,
    "pieces overlapping by 3 planes (ghost levels): the upper piece owns the overlap", failures);
  const std::vector<int> nested = { 0, 9, 0, 9, 0, 9, 3, 5, 0, 9, 0, 9 };
  bool refused = p.Compute(nested, whole, 0, 1) == ld::Partition::Layout::Invalid;
  ldtest::Check(refused && !p.GetError().empty(),
    "a piece inside another: refused with a reason (" + p.GetError() + ")", failures);
  const std::vector<int> hole = { 0, 3, 0, 9, 0, 9, 5, 9, 0, 9, 0, 9 };
  refused = p.Compute(hole, whole, 0, 1) == ld::Partition::Layout::Invalid;
  ldtest::Check(refused && !p.GetError().empty(),
    "pieces leaving planes 4 uncovered: refused with a reason (" + p.GetError() + ")", failures);
  const std::vector<int> disjoint = { 0, 4, 0, 9, 0, 9, 5, 9, 0, 9, 0, 9 };
  ldtest::Check(p.Compute(disjoint, whole, 0, 1) == ld::Partition::Layout::Tiled &&
      p.GetOwned(0).Hi[0] == 5 && p.GetOwned(1).Lo[0] == 5,
    "pieces that share no plane (0..4, 5..9) tile as they are", failures);
  return failures == 0 ? 0 : 1;
}
