// SPDX-License-Identifier: BSD-3-Clause
#include "vtkLightDiffusionHalo.h"

#include "vtkCommunicator.h"
#include "vtkMultiProcessController.h"
#include "vtkObject.h"

#include <algorithm>
#include <chrono>

namespace
{
// Tags of the two kinds of message; a field exchange never interleaves with a state one.
constexpr int StateTag = 47301;
constexpr int FieldTag = 47302;

// Calls row(offset in frame, offset in the packed box, length) for each x-row of box `b`
// (global indices) inside an array laid out over box `frame`, `components` values per point.
template <typename Row>
void ForEachRow(const ld::Box& b, const ld::Box& frame, int components, Row row)
{
  const std::int64_t nx = frame.Hi[0] - frame.Lo[0], ny = frame.Hi[1] - frame.Lo[1];
  const std::int64_t length = static_cast<std::int64_t>(b.Hi[0] - b.Lo[0]) * components;
  std::int64_t packed = 0;
  for (int k = b.Lo[2]; k < b.Hi[2]; ++k)
  {
    for (int j = b.Lo[1]; j < b.Hi[1]; ++j)
    {
      const std::int64_t at =
        ((k - frame.Lo[2]) * ny + (j - frame.Lo[1])) * nx + (b.Lo[0] - frame.Lo[0]);
      row(at * components, packed, length);
      packed += length;
    }
  }
}

// Box `b` of an array over `frame` into a contiguous buffer, and back.
void Pack(const ld::Box& b, const ld::Box& frame, int components, const double* from, double* to)
{
  ForEachRow(b, frame, components, [&](std::int64_t at, std::int64_t packed, std::int64_t n) {
    std::copy(from + at, from + at + n, to + packed);
  });
}

void Unpack(const ld::Box& b, const ld::Box& frame, int components, const double* from, double* to)
{
  ForEachRow(b, frame, components, [&](std::int64_t at, std::int64_t packed, std::int64_t n) {
    std::copy(from + packed, from + packed + n, to + at);
  });
}
}

vtkLightDiffusionHalo::vtkLightDiffusionHalo(vtkMultiProcessController* controller)
  : Controller(controller)
{
}

void vtkLightDiffusionHalo::SumAll(double* values, int count)
{
  this->Sums.assign(values, values + count);
  this->Controller->AllReduce(this->Sums.data(), values, count, vtkCommunicator::SUM_OP);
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

bool vtkLightDiffusionHalo::Agree(
  vtkLightDiffusionHalo* halo, vtkObject* reporter, bool ok, const char* what)
{
  if (halo && !halo->AllTrue(ok))
  {
    if (ok)
    {
      vtkErrorWithObjectMacro(reporter, "Another rank could not " << what << " (see its error).");
    }
    return false;
  }
  return ok;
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
    ~Clock()
    {
      Total += std::chrono::duration<double>(std::chrono::steady_clock::now() - Start).count();
    }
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
  const ld::Box both = pieceBox.Intersect(mine);
  this->Buffer.resize(static_cast<std::size_t>(both.Size()) * components);
  Pack(both, pieceBox, components, piece, this->Buffer.data());
  Unpack(both, mine, components, this->Buffer.data(), local.data());
  for (const ld::Partition::Transfer& t : p.GetTransfers())
  {
    const ld::Box& region = t.Region;
    const vtkIdType count = static_cast<vtkIdType>(region.Size()) * components;
    this->Buffer.resize(static_cast<std::size_t>(count));
    if (t.Send)
    {
      // The owned box lies inside the piece.
      Pack(region, pieceBox, components, piece, this->Buffer.data());
      this->Controller->Send(this->Buffer.data(), count, t.Peer, FieldTag);
    }
    else
    {
      this->Controller->Receive(this->Buffer.data(), count, t.Peer, FieldTag);
      Unpack(region, mine, components, this->Buffer.data(), local.data());
    }
  }
}
