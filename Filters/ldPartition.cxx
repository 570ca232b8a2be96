// SPDX-License-Identifier: BSD-3-Clause
#include "ldPartition.h"

#include <algorithm>
#include <sstream>

namespace ld
{

Box Box::Intersect(const Box& o) const
{
  Box b;
  for (int a = 0; a < 3; ++a)
  {
    b.Lo[a] = std::max(this->Lo[a], o.Lo[a]);
    b.Hi[a] = std::max(b.Lo[a], std::min(this->Hi[a], o.Hi[a]));
  }
  return b;
}

Box Box::Grown(int n, const Box& limit) const
{
  Box b;
  if (this->IsEmpty())
  {
    return b;
  }
  for (int a = 0; a < 3; ++a)
  {
    b.Lo[a] = std::max(limit.Lo[a], this->Lo[a] - n);
    b.Hi[a] = std::min(limit.Hi[a], this->Hi[a] + n);
  }
  return b;
}

Box Box::Union(const Box& o) const
{
  if (o.IsEmpty())
  {
    return *this;
  }
  if (this->IsEmpty())
  {
    return o;
  }
  Box b;
  for (int a = 0; a < 3; ++a)
  {
    b.Lo[a] = std::min(this->Lo[a], o.Lo[a]);
    b.Hi[a] = std::max(this->Hi[a], o.Hi[a]);
  }
  return b;
}

bool Box::Contains(const Box& o) const
{
  if (o.IsEmpty())
  {
    return true;
  }
  for (int a = 0; a < 3; ++a)
  {
    if (o.Lo[a] < this->Lo[a] || o.Hi[a] > this->Hi[a])
    {
      return false;
    }
  }
  return true;
}

Box Box::FromExtent(const int extent[6], const int origin[3])
{
  Box b;
  for (int a = 0; a < 3; ++a)
  {
    b.Lo[a] = extent[2 * a] - origin[a];
    b.Hi[a] = std::max(b.Lo[a], extent[2 * a + 1] - origin[a] + 1);
  }
  return b;
}

namespace
{
// Whether the slabs starting at the plane of `cut` along axis a cover the face of piece p: the
// cells that the slabs' edges make in the other two axes, each inside one of them.
bool CoversFace(const std::vector<Box>& slabs, const Box& cut, const Box& p, int a)
{
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  std::vector<int> eb = { p.Lo[b], p.Hi[b] }, ec = { p.Lo[c], p.Hi[c] };
  for (const Box& s : slabs)
  {
    if (s.Lo[a] == cut.Lo[a])
    {
      eb.insert(eb.end(), { s.Lo[b], s.Hi[b] });
      ec.insert(ec.end(), { s.Lo[c], s.Hi[c] });
    }
  }
  std::sort(eb.begin(), eb.end());
  eb.erase(std::unique(eb.begin(), eb.end()), eb.end());
  std::sort(ec.begin(), ec.end());
  ec.erase(std::unique(ec.begin(), ec.end()), ec.end());
  for (std::size_t u = 0; u + 1 < eb.size(); ++u)
  {
    for (std::size_t v = 0; v + 1 < ec.size(); ++v)
    {
      bool hit = false;
      for (const Box& s : slabs)
      {
        hit = hit ||
          (s.Lo[a] == cut.Lo[a] && s.Lo[b] <= eb[u] && eb[u + 1] <= s.Hi[b] && s.Lo[c] <= ec[v] &&
            ec[v + 1] <= s.Hi[c]);
      }
      if (!hit)
      {
        return false;
      }
    }
  }
  return true;
}
}

Partition::Layout Partition::Compute(
  const std::vector<int>& extents, const int whole[6], int rank, int ghostLayers)
{
  this->Rank = rank;
  this->Ghost = std::max(1, ghostLayers);
  this->Error.clear();
  this->Transfers.clear();
  this->Refresh.clear();
  if (!this->SetPieces(extents, whole))
  {
    return Layout::Invalid;
  }
  const bool replicated = this->IsReplicated();
  this->Owned = this->Pieces;
  for (int r = 0; r < this->GetNumberOfRanks(); ++r)
  {
    this->CutSharedPlanes(r);
  }
  this->DropDuplicates();
  this->KeepNestedPlanes();
  if (replicated)
  {
    this->Owned.assign(this->Pieces.size(), this->Whole);
    this->Local = this->Owned;
    return Layout::Replicated;
  }
  if (!this->CheckTiling())
  {
    return Layout::Invalid;
  }
  this->GrowLocalBoxes();
  this->PlanTransfers();
  return Layout::Tiled;
}

bool Partition::SetPieces(const std::vector<int>& extents, const int whole[6])
{
  const int ranks = static_cast<int>(extents.size() / 6);
  const int origin[3] = { whole[0], whole[2], whole[4] };
  this->Whole = Box::FromExtent(whole, origin);
  this->Pieces.assign(ranks, Box());
  for (int r = 0; r < ranks; ++r)
  {
    this->Pieces[r] = Box::FromExtent(&extents[6 * r], origin);
    if (!this->Whole.Contains(this->Pieces[r]))
    {
      std::ostringstream os;
      os << "the piece of rank " << r << " lies outside the whole extent";
      this->Error = os.str();
      return false;
    }
  }
  return true;
}

bool Partition::IsReplicated() const
{
  bool replicated = true;
  for (const Box& p : this->Pieces)
  {
    for (int a = 0; a < 3; ++a)
    {
      replicated = replicated && p.Lo[a] == this->Whole.Lo[a] && p.Hi[a] == this->Whole.Hi[a];
    }
  }
  return replicated;
}

void Partition::CutSharedPlanes(int r)
{
  // Where neighbours' pieces start inside this one along an axis and run to its upper end
  // (the plane VTK's split shares), and together cover its whole face, they own that slab.
  const Box& p = this->Pieces[r];
  if (p.IsEmpty())
  {
    return;
  }
  for (int a = 0; a < 3; ++a)
  {
    std::vector<Box> slabs;
    for (std::size_t q = 0; q < this->Pieces.size(); ++q)
    {
      const Box both = p.Intersect(this->Pieces[q]);
      if (static_cast<int>(q) != r && !both.IsEmpty() && both.Lo[a] > p.Lo[a] &&
        both.Hi[a] == p.Hi[a])
      {
        slabs.push_back(both);
      }
    }
    for (const Box& cut : slabs)
    {
      if (cut.Lo[a] < this->Owned[r].Hi[a] && CoversFace(slabs, cut, p, a))
      {
        this->Owned[r].Hi[a] = cut.Lo[a];
      }
    }
  }
}

void Partition::DropDuplicates()
{
  // ... and can give two ranks the same piece: the lower rank owns it.
  for (std::size_t r = 0; r < this->Pieces.size(); ++r)
  {
    for (std::size_t q = 0; q < r; ++q)
    {
      const Box& p = this->Pieces[r];
      const Box& o = this->Pieces[q];
      if (!p.IsEmpty() && p.Contains(o) && o.Contains(p))
      {
        this->Owned[r] = Box();
      }
    }
  }
}

void Partition::KeepNestedPlanes()
{
  // With more pieces than points along an axis, VTK nests a piece in the lower end of
  // another (3 points split in 3: 0..0, 0..1, 1..2): the nested piece keeps its planes.
  const std::size_t ranks = this->Pieces.size();
  for (std::size_t r = 0; r < ranks; ++r)
  {
    const Box& p = this->Pieces[r];
    for (std::size_t q = 0; q < ranks && !this->Owned[r].IsEmpty(); ++q)
    {
      const Box& o = this->Pieces[q];
      if (q == r || o.IsEmpty() || !p.Contains(o) || o.Contains(p))
      {
        continue;
      }
      for (int a = 0; a < 3; ++a)
      {
        const int b = (a + 1) % 3, c = (a + 2) % 3;
        if (o.Lo[a] == p.Lo[a] && o.Hi[a] < p.Hi[a] && o.Lo[b] == p.Lo[b] && o.Hi[b] == p.Hi[b] &&
          o.Lo[c] == p.Lo[c] && o.Hi[c] == p.Hi[c])
        {
          this->Owned[r].Lo[a] = std::max(this->Owned[r].Lo[a], o.Hi[a]);
          this->Owned[r].Hi[a] = std::max(this->Owned[r].Hi[a], this->Owned[r].Lo[a]);
        }
      }
    }
  }
}

bool Partition::CheckTiling()
{
  const int ranks = this->GetNumberOfRanks();
  std::int64_t covered = 0;
  for (int r = 0; r < ranks; ++r)
  {
    covered += this->Owned[r].Size();
    for (int q = r + 1; q < ranks; ++q)
    {
      if (!this->Owned[r].Intersect(this->Owned[q]).IsEmpty())
      {
        std::ostringstream os;
        os << "the pieces of ranks " << r << " and " << q
           << " overlap by more than the one shared plane of VTK's split";
        this->Error = os.str();
        return false;
      }
    }
  }
  if (covered != this->Whole.Size())
  {
    std::ostringstream os;
    os << "the pieces cover " << covered << " of the " << this->Whole.Size()
       << " points of the whole extent";
    this->Error = os.str();
    return false;
  }
  return true;
}

void Partition::GrowLocalBoxes()
{
  this->Local.assign(this->Pieces.size(), Box());
  for (std::size_t r = 0; r < this->Pieces.size(); ++r)
  {
    if (this->Owned[r].IsEmpty())
    {
      // A piece another rank owns (a duplicate): its values all come from the owners.
      this->Local[r] = this->Pieces[r].Grown(2, this->Whole);
      continue;
    }
    this->Local[r] = this->Owned[r]
                       .Grown(this->Ghost + 1, this->Whole)
                       .Union(this->Pieces[r].Grown(2, this->Whole));
  }
}

void Partition::PlanTransfers()
{
  // Peers in increasing order is this rank's part of the global pair order (0,1), (0,2), ...,
  // (1,2), ...: in each pair the lower rank sends first.
  const int rank = this->Rank;
  const Box& mine = this->Owned[rank];
  for (int q = 0; q < this->GetNumberOfRanks(); ++q)
  {
    if (q == rank)
    {
      continue;
    }
    const Box& theirs = this->Owned[q];
    const bool sendFirst = rank < q;
    auto add = [&](std::vector<Transfer>& list, const Box& out, const Box& in) {
      const Transfer send{ q, out, true }, receive{ q, in, false };
      for (const Transfer& t : { sendFirst ? send : receive, sendFirst ? receive : send })
      {
        if (!t.Region.IsEmpty())
        {
          list.push_back(t);
        }
      }
    };
    add(this->Transfers, mine.Intersect(this->Local[q]), theirs.Intersect(this->Local[rank]));
    if (!mine.IsEmpty() && !theirs.IsEmpty())
    {
      add(this->Refresh, mine.Intersect(theirs.Grown(this->Ghost, this->Whole)),
        theirs.Intersect(mine.Grown(this->Ghost, this->Whole)));
    }
  }
}

} // namespace ld
