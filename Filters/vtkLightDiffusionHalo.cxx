// SPDX-License-Identifier: BSD-3-Clause
#include "vtkLightDiffusionHalo.h"

#include "vtkCommunicator.h"
#include "vtkMultiProcessController.h"

#include <algorithm>
#include <chrono>

namespace
{
// Tags of the two kinds of message; a field exchange never interleaves with a state one.
constexpr int StateTag = 47301;
constexpr int FieldTag = 47302;

// Copies box `b` (global indices) between a buffer and an array over box `frame`.
template <typename From, typename To>
void CopyBox(const ld::Box& b, const ld::Box& frame, int components, From from, To to)
{
  const std::int64_t nx = frame.Hi[0] - frame.Lo[0], ny = frame.Hi[1] - frame.Lo[1];
  std::int64_t packed = 0;
  for (int k = b.Lo[2]; k < b.Hi[2]; ++k)
  {
    for (int j = b.Lo[1]; j < b.Hi[1]; ++j)
    {
      const std::int64_t row =
        ((k - frame.Lo[2]) * ny + (j - frame.Lo[1])) * nx + (b.Lo[0] - frame.Lo[0]);
      const std::int64_t count = static_cast<std::int64_t>(b.Hi[0] - b.Lo[0]) * components;
      to(row * components, packed, count, from);
      packed += count;
    }
  }
}
}

vtkLightDiffusionHalo::vtkLightDiffusionHalo(vtkMultiProcessController* controller)
  : Controller(controller)
{
}

void vtkLightDiffusionHalo::SumAll(double* values, int count)
{
  std::vector<double> in(values, values + count);
  this->Controller->AllReduce(in.data(), values, count, vtkCommunicator::SUM_OP);
}

double vtkLightDiffusionHalo::MinAll(double value)
{
  double out = value;
  this->Controller->AllReduce(&value, &out, 1, vtkCommunicator::MIN_OP);
  return out;
}

double vtkLightDiffusionHalo::MaxAll(double value)
{
  double out = value;
  this->Controller->AllReduce(&value, &out, 1, vtkCommunicator::MAX_OP);
  return out;
}

bool vtkLightDiffusionHalo::AllTrue(bool ok)
{
  return this->MinAll(ok ? 1.0 : 0.0) > 0.0;
}

bool vtkLightDiffusionHalo::Exchange(ld::Solver& solver, const ld::Box& active, bool all)
{
  const ld::Partition& p = this->Parts;
  const ld::Box& local = p.GetLocal(p.GetRank());
  ++this->Exchanges;
  const auto start = std::chrono::steady_clock::now();
  struct Clock
  {
    double& Total;
    std::chrono::steady_clock::time_point Start;
    ~Clock() { Total += std::chrono::duration<double>(std::chrono::steady_clock::now() - Start).count(); }
  } clock{ this->Seconds, start };
  for (const ld::Partition::Transfer& t : all ? p.GetTransfers() : p.GetRefreshTransfers())
  {
    // Both sides cut the region by the same global active box, so they agree on its size.
    const ld::Box region = t.Region.Intersect(active);
    if (region.IsEmpty())
    {
      continue;
    }
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = region.Lo[a] - local.Lo[a];
      hi[a] = region.Hi[a] - local.Lo[a];
    }
    const vtkIdType count = static_cast<vtkIdType>(region.Size());
    this->Buffer.resize(static_cast<std::size_t>(count));
    if (t.Send)
    {
      if (!solver.ReadStateBox(lo, hi, this->Buffer.data()) ||
        !this->Controller->Send(this->Buffer.data(), count, t.Peer, StateTag))
      {
        return false;
      }
      this->StateBytes += count * static_cast<std::int64_t>(sizeof(double));
    }
    else if (!this->Controller->Receive(this->Buffer.data(), count, t.Peer, StateTag) ||
      !solver.WriteStateBox(lo, hi, this->Buffer.data()))
    {
      return false;
    }
  }
  return true;
}

void vtkLightDiffusionHalo::ExchangeField(
  const double* piece, int components, std::vector<double>& local)
{
  const ld::Partition& p = this->Parts;
  const ld::Box& mine = p.GetLocal(p.GetRank());
  const ld::Box& pieceBox = p.GetPiece(p.GetRank());
  local.assign(static_cast<std::size_t>(mine.Size()) * components, 0.0);
  // What this rank holds itself needs no message.
  {
    const ld::Box both = pieceBox.Intersect(mine);
    const std::int64_t pnx = pieceBox.Hi[0] - pieceBox.Lo[0], pny = pieceBox.Hi[1] - pieceBox.Lo[1];
    const std::int64_t lnx = mine.Hi[0] - mine.Lo[0], lny = mine.Hi[1] - mine.Lo[1];
    for (int k = both.Lo[2]; k < both.Hi[2]; ++k)
    {
      for (int j = both.Lo[1]; j < both.Hi[1]; ++j)
      {
        const std::int64_t src =
          ((k - pieceBox.Lo[2]) * pny + (j - pieceBox.Lo[1])) * pnx + (both.Lo[0] - pieceBox.Lo[0]);
        const std::int64_t dst =
          ((k - mine.Lo[2]) * lny + (j - mine.Lo[1])) * lnx + (both.Lo[0] - mine.Lo[0]);
        std::copy(piece + src * components, piece + (src + both.Hi[0] - both.Lo[0]) * components,
          local.begin() + dst * components);
      }
    }
  }
  for (const ld::Partition::Transfer& t : p.GetTransfers())
  {
    const ld::Box& region = t.Region;
    const vtkIdType count = static_cast<vtkIdType>(region.Size()) * components;
    this->Buffer.resize(static_cast<std::size_t>(count));
    if (t.Send)
    {
      // The owned box lies inside the piece.
      CopyBox(region, pieceBox, components, piece,
        [&](std::int64_t at, std::int64_t packed, std::int64_t n, const double* from) {
          std::copy(from + at, from + at + n, this->Buffer.begin() + packed);
        });
      this->Controller->Send(this->Buffer.data(), count, t.Peer, FieldTag);
    }
    else
    {
      this->Controller->Receive(this->Buffer.data(), count, t.Peer, FieldTag);
      CopyBox(region, mine, components, this->Buffer.data(),
        [&](std::int64_t at, std::int64_t packed, std::int64_t n, const double* from) {
          std::copy(from + packed, from + packed + n, local.begin() + at);
        });
    }
  }
}
