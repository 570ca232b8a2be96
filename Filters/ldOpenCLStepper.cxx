// SPDX-License-Identifier: BSD-3-Clause
#include "ldOpenCLStepper.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace ld
{

namespace
{
// Wall-clock ms after which the measurement adds no round beyond its third.
constexpr double MeasureBudgetMs = 400.0;

// The split kernels' work-groups. Measured on PoCL 3.1: 16 x 16 runs the interior
// kernel 1.7x faster at 64^3 and 128^3 than PointRange's 64 x 4, and the same at 256^3 (the
// point kernel, on the contrary, is 1.3x slower with it); a slab one point thick in x (the
// split's x faces) gets a long y run instead.
void SplitRange(const int box[3], std::size_t global[3], std::size_t local[3])
{
  auto pow2 = [](int n, std::size_t cap) {
    std::size_t v = 1;
    while (v < static_cast<std::size_t>(n) && v < cap)
    {
      v *= 2;
    }
    return v;
  };
  local[0] = pow2(box[0], 16);
  local[1] = pow2(box[1], std::min<std::size_t>(64, 256 / local[0]));
  local[2] = 1;
  for (int a = 0; a < 3; ++a)
  {
    global[a] = RoundUp(static_cast<std::size_t>(box[a]), local[a]);
  }
}

// The bytes per point of the fields a step reads and writes: both fluence buffers, D and Ka
// where they are fields.
std::uint64_t StepBytes(const Problem& p, std::size_t store)
{
  return store * (2 + (p.HasDField() ? 1 : 0) + (p.AbsorptionKind == Absorption::Field ? 1 : 0));
}

// The bytes of those fields over the whole grid.
std::uint64_t FieldBytes(const Problem& p, std::size_t store)
{
  return static_cast<std::uint64_t>(p.NumberOfPoints()) * StepBytes(p, store);
}

// Whether `bytes` fit the device's global-memory cache (a device that reports none: never).
bool FitsCache(const OpenCLDeviceInfo& dev, std::uint64_t bytes)
{
  return dev.CacheBytes > 0 && bytes <= dev.CacheBytes;
}

// ld_step_fused takes the step kernels' leading arguments, so that one loop sets them for all.
constexpr bool SameArgs(unsigned int fused, unsigned int step)
{
  return fused == step;
}
static_assert(SameArgs(FusedArgs::Phi, StepArgs::Phi) && SameArgs(FusedArgs::Out, StepArgs::Out) &&
    SameArgs(FusedArgs::DField, StepArgs::DField) &&
    SameArgs(FusedArgs::KaField, StepArgs::KaField) && SameArgs(FusedArgs::D0, StepArgs::D0) &&
    SameArgs(FusedArgs::Cz, StepArgs::Cz) && SameArgs(FusedArgs::Nx, StepArgs::Nx) &&
    SameArgs(FusedArgs::Nz, StepArgs::Nz),
  "ld_step_fused's leading arguments are those of ld_step");
}

int OpenCLStepper::VectorWidth() const
{
  const int asked = this->Requested.VectorWidth;
  if (asked == 8 || asked == 16)
  {
    return asked;
  }
  if (this->Res.IsDouble())
  {
    return 8;
  }
  // Half storage keeps 16: with 8, PoCL's AVX2 target made its fused step 2.8x slower (CPU
  // time at one thread, 128^3: the conversions of 8 halves at a time).
  return this->Res.GetDevice().NativeFloatWidth == 8 && !this->Res.IsHalf() ? 8 : 16;
}

const char* OpenCLStepper::GetKernelName() const
{
  return this->UseFused ? (this->UseFaces ? "faces" : "fused")
                        : (this->UseVector ? "vector" : (this->UseSplit ? "split" : "points"));
}

bool OpenCLStepper::Prepare(const Problem& p, double timeStep)
{
  this->Measured.clear();
  this->MeasurementMs = 0.0;
  // The faces are those of the medium just uploaded.
  this->FacesPlanes = 0;
  this->TuningKey = this->MakeTuningKey(p);
  if (this->Requested.Shape == KernelShape::Automatic)
  {
    if (!this->ChooseAutomatic(p, timeStep))
    {
      return false;
    }
  }
  else
  {
    this->Chosen.Shape = static_cast<int>(this->Requested.Shape);
    this->Chosen.Steps = this->Requested.FusedSteps;
    this->Chosen.Rows = this->Requested.FusedRows;
    this->ChoiceOrigin = "requested";
  }
  this->Apply(this->Chosen, p, p.Dims);
  return this->StoreFaces(p, this->UseFaces, p.Dims[2]) && this->UploadPlaneStarts(p) &&
    this->SetCommonArgs(p, timeStep, p.Dims);
}

bool OpenCLStepper::FacesPossible(const Problem& p) const
{
  const std::uint64_t bytes =
    3 * static_cast<std::uint64_t>(p.NumberOfPoints()) * this->Res.RealSize();
  // Not in half storage, which is there to save memory: its faces (reals) would triple it.
  return p.HasDField() && !this->Res.GetDevice().IsGPU && !this->Res.IsHalf() &&
    bytes <= this->Requested.SpareBytes && bytes <= this->Res.GetDevice().MaxAllocation;
}

bool OpenCLStepper::StoreFaces(const Problem& p, bool keep, int planes)
{
  if (!keep)
  {
    this->Res.Release(BufferId::Faces);
    this->FacesPlanes = 0;
    return true;
  }
  if (this->FacesPlanes == planes)
  {
    return true;
  }
  const int n[3] = { p.Dims[0], p.Dims[1], planes };
  const std::size_t bytes = 3 * static_cast<std::size_t>(n[0]) * n[1] * n[2] * this->Res.RealSize();
  if (!this->Res.Ensure(BufferId::Faces, bytes))
  {
    return false;
  }
  KernelArgs args = this->Res.Args(KernelId::Faces);
  args.Mem(FacesArgs::DField, this->Res.Mem(BufferId::DField))
    .Mem(FacesArgs::Faces, this->Res.Mem(BufferId::Faces))
    .Int3(FacesArgs::Nx, n);
  std::size_t global[3], local[3];
  PointRange(n, global, local);
  this->FacesPlanes = this->Res.Launch(KernelId::Faces, args, 3, global, local) ? planes : 0;
  return this->FacesPlanes == planes;
}

std::string OpenCLStepper::MakeTuningKey(const Problem& p) const
{
  // What changes the fastest kernel: the device and its driver, the threads PoCL runs
  // (POCL_MAX_PTHREAD_COUNT changes the compute units), the program (precision, D field,
  // absorption, boundary, vector width: the build options), the size of an x-y plane (which
  // sets the tiles and which planes stay in cache; to the nearest power of two) and whether
  // the fields fit in the device's cache.
  const OpenCLDeviceInfo& dev = this->Res.GetDevice();
  const double plane = static_cast<double>(p.Dims[0]) * p.Dims[1];
  const int log2Plane = static_cast<int>(std::lround(std::log2(std::max(plane, 1.0))));
  // Whether the fields fit, and (where they are a candidate) the fields with the stored faces:
  // the slab that the measurement times meets the cache as the grid does (SlabPlanes), so
  // grids that differ in either are measured apart.
  const std::uint64_t fields = FieldBytes(p, this->Res.StoreSize());
  const std::uint64_t faces = this->FacesPossible(p)
    ? 3 * static_cast<std::uint64_t>(p.NumberOfPoints()) * this->Res.RealSize()
    : 0;
  auto fits = [&](std::uint64_t bytes) { return FitsCache(dev, bytes); };
  std::ostringstream key;
  key << dev.DeviceName << " | " << dev.DriverVersion << " | units " << dev.ComputeUnits << " | "
      << this->Res.GetOptions() << " | plane 2^" << log2Plane
      << (fits(fields) ? " | cache" : " | memory");
  if (faces > 0)
  {
    key << (fits(fields + faces) ? ", faces cache" : ", faces memory");
  }
  return key.str();
}

bool OpenCLStepper::ChooseAutomatic(const Problem& p, double timeStep)
{
  std::string error;
  if (StepTuning::FromEnvironment(this->Chosen, error))
  {
    this->ChoiceOrigin = "environment";
    return true;
  }
  if (!error.empty())
  {
    return this->Res.Fail(error);
  }
  if (StepTuning::Lookup(this->TuningKey, this->Chosen))
  {
    this->ChoiceOrigin = "cache";
    return true;
  }
  const auto t0 = std::chrono::steady_clock::now();
  if (!this->Measure(p, timeStep, this->Chosen))
  {
    return false;
  }
  this->MeasurementMs =
    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  this->ChoiceOrigin = "measured";
  // An unwritable cache only costs a measurement in the next process.
  StepTuning::Store(this->TuningKey, this->Chosen, error);
  return true;
}

std::vector<StepChoice> OpenCLStepper::Candidates(const Problem& p)
{
  // The candidates: on CPUs every layout and the fused kernel at 2 to 4 steps per pass (with
  // stored faces 3 to 5), at the rule's tile and at half its rows; on GPUs the
  // work-item-per-point kernels (one float16 and a z-march per work-item is a CPU layout).
  std::vector<StepChoice> candidates;
  const bool gpu = this->Res.GetDevice().IsGPU;
  // With a D field, each fused candidate also with its faces stored (they are stored here
  // for the timing and kept only if it wins).
  const bool faces = this->FacesPossible(p);
  const bool fits = FitsCache(this->Res.GetDevice(), FieldBytes(p, this->Res.StoreSize()));
  if (!gpu && p.Dims[0] >= this->VectorWidth())
  {
    for (int steps : { 3, 2, 4, 5 })
    {
      for (KernelShape shape : { KernelShape::Fused, KernelShape::FusedFaces })
      {
        // Fused at 2 to 4 steps per pass, faces at 3 to 5: its ring of the fluence only
        // (3 (K - 1) planes, against 6K - 2) keeps 64-row tiles at 5 steps on 128^3, where it
        // ran 0.91x the CPU time of 4 steps (ldFusedTiles --cpu-time, 1 thread), and at 2
        // steps it never won.
        const bool stored = shape == KernelShape::FusedFaces;
        if ((stored && (!faces || steps == 2)) || (!stored && steps == 5))
        {
          continue;
        }
        // Its ring holds no faces, so its rule's tile is larger; only that one is timed, so
        // that the measurement stays well under a second at 256^3. Half the rows only where
        // the fields fit the cache: else a tile's halo rows come from memory a second time,
        // and half the rows always lost (EPYC, 256^3: 1.2-1.5x slower at 2, 3 and 4 steps).
        this->ChooseFusedTile(p.Dims, p.HasDField() && !stored, steps, 0);
        const int half = !stored && fits && this->UseFused && this->FusedRows >= 8
          ? this->FusedRows / 2
          : -1;
        candidates.push_back({ static_cast<int>(shape), steps, 0 });
        if (half > 0)
        {
          candidates.push_back({ static_cast<int>(shape), steps, half });
        }
      }
    }
    candidates.push_back({ static_cast<int>(KernelShape::Vector), 0, 0 });
  }
  candidates.push_back({ static_cast<int>(KernelShape::Split), 0, 0 });
  candidates.push_back({ static_cast<int>(KernelShape::Points), 0, 0 });
  return candidates;
}

bool OpenCLStepper::Measure(const Problem& p, double timeStep, StepChoice& best)
{
  const std::vector<StepChoice> candidates = this->Candidates(p);
  const bool faces = this->FacesPossible(p);
  const int slab[3] = { p.Dims[0], p.Dims[1], this->SlabPlanes(p) };
  // The warm-up slab: PoCL builds a kernel's work-group function at its first launch, which
  // must not count in any candidate's time (a few planes are enough).
  const int warm[3] = { p.Dims[0], p.Dims[1], std::min(slab[2], 8) };
  // No sources in the timing (the fused kernel's are added in its sweep; few points anyway).
  this->Res.Release(BufferId::PlaneStart);
  // The faces of the slab's planes only (the faces of its first planes are the grid's, and its
  // last plane's z+ neighbour is missing, as it is for the grid's last), in arrays of the
  // slab's points: the slab's working set, and the grid's faces are stored only if they win.
  if (faces && !this->StoreFaces(p, true, slab[2]))
  {
    return false;
  }
  // Round robin: every candidate once (after two launches on a few planes: a warm-up and a
  // time that drops those over twice the best there), then up to four more rounds of those
  // within 2x of the best (the second round) and then 1.3x, keeping each one's best round, so
  // that a burst of other work on the machine falls on one round of one candidate rather than
  // on all of one candidate's rounds, and one slow first round (a preempted thread) does not
  // drop the candidate that would win. A round lasts about 4 ms or one launch, well above the
  // timer and the launch overhead; the rounds after the second stop once the measurement has
  // taken MeasureBudgetMs.
  std::vector<double> ms(candidates.size(), 0.0);
  double bestMs = 0.0, bestWarm = 0.0;
  const auto start = std::chrono::steady_clock::now();
  for (int pass = 0; pass < 5; ++pass)
  {
    const double spent =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (pass >= 2 && spent > MeasureBudgetMs)
    {
      break;
    }
    const double keep = pass == 1 ? 2.0 : 1.3;
    for (std::size_t i = 0; i < candidates.size(); ++i)
    {
      if (pass > 0 && (ms[i] <= 0.0 || ms[i] > keep * bestMs))
      {
        continue;
      }
      if (pass == 0)
      {
        double w = 0.0;
        if (!this->Warm(candidates[i], p, timeStep, warm, w))
        {
          return false;
        }
        // An unfused kernel over twice the best on the few planes is not timed on the slab
        // (the vector and point kernels on CPUs, 2.5-10x slower than fused). The fused ones
        // always are: on few planes their z halo weighs more the more steps they fuse, which
        // only makes the test more lenient for the others.
        const bool fused = candidates[i].Shape == static_cast<int>(KernelShape::Fused) ||
          candidates[i].Shape == static_cast<int>(KernelShape::FusedFaces);
        const bool far = !fused && w > 0.0 && bestWarm > 0.0 && w > 2.0 * bestWarm;
        bestWarm = w > 0.0 && (bestWarm == 0.0 || w < bestWarm) ? w : bestWarm;
        if (w == 0.0 || far)
        {
          ms[i] = far ? -w : 0.0;
          continue;
        }
      }
      if (!this->TimeRound(candidates[i], p, timeStep, slab, bestMs, ms[i]))
      {
        return false;
      }
      if (ms[i] > 0.0 && (bestMs == 0.0 || ms[i] < bestMs))
      {
        bestMs = ms[i];
        best = candidates[i];
      }
    }
  }
  // Those not timed on the slab with their time on the few planes, negative.
  for (std::size_t i = 0; i < candidates.size(); ++i)
  {
    if (ms[i] != 0.0)
    {
      this->Measured.emplace_back(candidates[i].ToString(), ms[i]);
    }
  }
  // The timing wrote only Previous, which starts at zero.
  const std::size_t bytes =
    static_cast<std::size_t>(p.NumberOfPoints()) * this->Res.StoreSize();
  return this->Res.Zero(this->Res.Previous(), this->Res.StoreSize(), bytes) && this->Res.Finish();
}

bool OpenCLStepper::TimeRound(const StepChoice& c, const Problem& p, double timeStep,
  const int slab[3], double bestMs, double& ms)
{
  if (!this->Runs(c, p, slab))
  {
    return true;
  }
  if (!this->SetCommonArgs(p, timeStep, slab))
  {
    return false;
  }
  // A round lasts about 4 ms or one launch (two where a launch is shorter than 2 ms, then
  // more up to 32); the first round (ms 0) starts with a probe launch, which is the round
  // where a launch takes 2 ms or more, and none more where it is over twice the best so far.
  const int perLaunch = this->UseFused ? this->FusedSteps : 1;
  double t = ms;
  int launches = 1;
  if (ms == 0.0)
  {
    if (!this->TimeShape(slab, 1, t))
    {
      return false;
    }
    launches = (t * perLaunch >= 2.0 || (bestMs > 0.0 && t > 2.0 * bestMs)) ? 0 : 2;
  }
  const double launchMs = t * perLaunch;
  if (launches > 0 && launchMs < 2.0)
  {
    launches = std::max(2, std::min(32, static_cast<int>(4.0 / launchMs) + 1));
  }
  double round = t;
  if (launches > 0 && !this->TimeShape(slab, launches, round))
  {
    return false;
  }
  ms = ms == 0.0 ? std::min(t, round) : std::min(ms, round);
  return true;
}

int OpenCLStepper::SlabPlanes(const Problem& p) const
{
  // The measurement must see the memory system that the run will: a slab whose fields fit
  // the device's global-memory cache while the grid's do not picks a kernel that wins only
  // in cache (measured on the EPYC: at 256^3 a 2^20-point slab, 12 MiB of fields, chose a tile
  // 1.5x slower on the grid). So the slab is the whole grid up to a quarter more points than
  // the cache holds with the smallest working set (StepBytes per point), and beyond that that
  // many points (at least 2^20): every candidate's working set (the stored faces add 3 reals
  // per point) then fits the cache on the slab exactly where it fits on the grid, and overflows
  // it where that does, without timing a grid that is larger still.
  const std::uint64_t planePoints = static_cast<std::uint64_t>(p.Dims[0]) * p.Dims[1];
  const std::uint64_t cache = this->Res.GetDevice().CacheBytes;
  const std::uint64_t bytes = StepBytes(p, this->Res.StoreSize());
  const std::uint64_t points = std::max<std::uint64_t>(1u << 20, (cache + cache / 4) / bytes);
  const std::uint64_t planes = std::max<std::uint64_t>(4, (points + planePoints - 1) / planePoints);
  return static_cast<int>(std::min<std::uint64_t>(planes, static_cast<std::uint64_t>(p.Dims[2])));
}

bool OpenCLStepper::Warm(
  const StepChoice& c, const Problem& p, double timeStep, const int n[3], double& ms)
{
  // The first launch builds the work-group function (PoCL); the second is the time.
  ms = 0.0;
  if (!this->Runs(c, p, n))
  {
    return true; // it would run another candidate's kernel
  }
  return this->SetCommonArgs(p, timeStep, n) && this->TimeShape(n, 1, ms) &&
    this->TimeShape(n, 1, ms);
}

bool OpenCLStepper::Runs(const StepChoice& c, const Problem& p, const int n[3])
{
  this->Apply(c, p, n);
  const bool fusedShape = c.Shape == static_cast<int>(KernelShape::Fused) ||
    c.Shape == static_cast<int>(KernelShape::FusedFaces);
  return !((fusedShape && !this->UseFused) ||
    (c.Shape == static_cast<int>(KernelShape::Split) && !this->UseSplit));
}

bool OpenCLStepper::TimeShape(const int n[3], int launches, double& ms)
{
  // Reads the state and writes Previous (no swap: the state is kept).
  const int lo[3] = { 0, 0, 0 };
  cl_mem in = this->Res.State(), out = this->Res.Previous();
  const auto t0 = std::chrono::steady_clock::now();
  for (int l = 0; l < launches; ++l)
  {
    if (!(this->UseFused ? this->LaunchFused(in, out, this->FusedSteps)
                         : this->Step(n, lo, n, in, out)))
    {
      return false;
    }
  }
  if (!this->Res.Finish())
  {
    return false;
  }
  ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() /
    (launches * (this->UseFused ? this->FusedSteps : 1));
  return true;
}

void OpenCLStepper::Apply(const StepChoice& c, const Problem& p, const int n[3])
{
  // Split needs the six planes that a sweep reuses (phi and D at k-1, k, k+1) to fit in L2:
  // at 512^3 (6 MiB) its 16 x 16 work-groups, 16 short rows each, were 1.7x slower than
  // points on a 2 MiB L2. Half storage runs points for split: PoCL does not vectorise the
  // interior kernel's 16-wide vload_half work-groups (5.5x slower than points at 128^3).
  const bool planesFit =
    6.0 * n[0] * n[1] * static_cast<double>(this->Res.StoreSize()) <= 2.0 * 1024 * 1024;
  const KernelShape shape = static_cast<KernelShape>(c.Shape);
  const bool fused = shape == KernelShape::Fused || shape == KernelShape::FusedFaces;
  this->UseVector = shape == KernelShape::Vector || fused;
  // The vector kernels run split on boxes narrower than a vector (the growing active box).
  this->UseSplit = !this->Res.IsHalf() && planesFit &&
    (shape == KernelShape::Split || this->UseVector);
  this->UseFused = false;
  this->UseFaces = false;
  if (fused)
  {
    // Without a D field (or room for the faces) FusedFaces runs fused; with them its ring
    // holds the fluence only.
    const bool faces = shape == KernelShape::FusedFaces && this->FacesPossible(p);
    this->ChooseFusedTile(n, p.HasDField() && !faces, c.Steps, c.Rows);
    this->UseFaces = this->UseFused && faces;
    if (this->UseFused && this->Requested.Shape == static_cast<KernelShape>(c.Shape))
    {
      // An explicit tile's planes (tests and benchmarks).
      const int planes = this->Requested.FusedPlanes;
      if (planes > 0)
      {
        this->FusedPlanes = std::min(planes, n[2]);
        this->FusedTiles = this->FusedYTiles * ((n[2] + this->FusedPlanes - 1) / this->FusedPlanes);
      }
    }
  }
}

void OpenCLStepper::ChooseFusedTile(const int n[3], bool dfield, int steps, int rows)
{
  const OpenCLDeviceInfo& dev = this->Res.GetDevice();
  this->UseFused = n[0] >= this->VectorWidth();
  if (!this->UseFused)
  {
    return;
  }
  // Three steps per pass by default (the measurement tries 2 to 4).
  steps = steps >= 2 ? steps : 3;
  // Planes of (rows + 2 (steps - 1) + 1) x nx values in the ring (see ld_step_fused).
  const std::size_t ringPlanes = static_cast<std::size_t>(dfield ? 6 * steps - 2 : 3 * (steps - 1));
  auto ringBytes = [&](int r) {
    return ringPlanes * static_cast<std::size_t>(r + 2 * steps - 1) *
      static_cast<std::size_t>(n[0]) * this->Res.RealSize();
  };
  if (rows <= 0)
  {
    // Each step but the last also computes the rows and planes that its neighbour tiles
    // compute (the halo: 2 (K - s) of each on a side inside the grid), so tiles are as
    // large as the cache allows: up to 64 rows where the ring fits in 768 KiB and in the
    // device's local memory, else fewer (the measurement also tries half as many).
    const std::size_t budget = std::min<std::uint64_t>(768 * 1024, dev.LocalMemory);
    rows = std::min(n[1], 64);
    while (rows > 4 && ringBytes(rows) > budget)
    {
      rows /= 2;
    }
  }
  rows = std::max(1, std::min(rows, n[1]));
  const int ytiles = (n[1] + rows - 1) / rows;
  // One tile per compute unit at least, and no more z splits than that needs: more and
  // smaller tiles balanced no better and paid more halo (measured: 64^3 in 64 x 32 tiles,
  // 2 of them, 7-9 % faster than 4 or 8).
  const int want = static_cast<int>(dev.ComputeUnits);
  const int zsplit = std::max(1, (want + ytiles - 1) / ytiles);
  const int planes = std::max(1, std::min((n[2] + zsplit - 1) / zsplit, n[2]));
  const std::size_t bytes = ringBytes(rows);
  if (bytes > dev.LocalMemory)
  {
    this->UseFused = false;
    return;
  }
  this->FusedRows = rows;
  this->FusedPlanes = planes;
  this->FusedSteps = steps;
  this->FusedYTiles = ytiles;
  this->FusedTiles = ytiles * ((n[2] + planes - 1) / planes);
  this->FusedRingBytes = bytes;
}

bool OpenCLStepper::UploadPlaneStarts(const Problem& p)
{
  const bool continuous = p.EmissionKind == Emission::Continuous && !p.Sources.empty();
  if (!this->UseFused || !continuous)
  {
    this->Res.Release(BufferId::PlaneStart);
    return true;
  }
  // planestart[k]: the first source (in index order, as uploaded) in z-plane k.
  const std::int64_t sz = static_cast<std::int64_t>(p.Dims[0]) * p.Dims[1];
  std::vector<cl_int> start(static_cast<std::size_t>(p.Dims[2]) + 1);
  for (int k = 0; k <= p.Dims[2]; ++k)
  {
    start[k] = static_cast<cl_int>(std::lower_bound(p.Sources.begin(), p.Sources.end(), k * sz,
                                     [](const SourceVoxel& s, std::int64_t i) { return s.Index < i; }) -
      p.Sources.begin());
  }
  return this->Res.Upload(BufferId::PlaneStart, start.data(), start.size() * sizeof(cl_int));
}

bool OpenCLStepper::SetCommonArgs(const Problem& p, double dt, const int n[3])
{
  // A constant Ka (given, or from the albedo with a constant D) is folded into kinv.
  const bool constantKa = p.HasAbsorption() &&
    (p.AbsorptionKind == Absorption::Constant ||
      (p.AbsorptionKind == Absorption::FromAlbedo && !p.HasDField()));
  const double ka = constantKa ? p.Ka(0) : 0.0;
  // The kernels see D / DScale and Ka / KaScale (OpenCLResources::DScale). The face D is homogeneous of
  // degree 1 in the two D values, so multiplying dt/h^2 by DScale restores every flux (and
  // the vacuum wall terms, dt/h^2 D_i); the albedo term D/(D + kalb) needs kalb / DScale, and
  // the Ka field term dt Ka needs dt KaScale. Both neighbours of a face read the same stored
  // D, so fluxes stay exactly antisymmetric: the scheme is the fp32 scheme for a medium
  // rounded (toward zero) to half, stepped with half-rounded fluence.
  const double ds = this->Res.DScale;
  // d0, kinv, kalb, dt, cx, cy, cz
  // Every coefficient is formed here in double as a product of O(1) factors (dt D / h^2 is at
  // most 1/2 by the stability limit), so none overflows or flushes in float at extreme D or h.
  const double scalars[7] = { this->Res.D0Stored, 1.0 / (1.0 + dt * ka),
    p.AbsorptionKind == Absorption::FromAlbedo ? dt * (1.0 - p.Albedo) / 3.0 / ds : 0.0,
    dt * this->Res.KaScale, dt * ds * p.InverseSpacingSquared(0),
    dt * ds * p.InverseSpacingSquared(1), dt * ds * p.InverseSpacingSquared(2) };
  for (KernelId k : { KernelId::Step, KernelId::StepInterior, KernelId::StepVector,
         KernelId::StepFused, KernelId::StepFusedFaces })
  {
    KernelArgs args = this->Res.Args(k);
    args.Mem(StepArgs::DField, this->Res.Mem(BufferId::DField))
      .Mem(StepArgs::KaField, this->Res.Mem(BufferId::KaField))
      .Reals(StepArgs::D0, scalars, 7)
      .Int3(StepArgs::Nx, n);
    if (k == KernelId::StepVector)
    {
      args.Int(StepArgs::KSeg, VectorPlanes);
    }
    if ((k == KernelId::StepFused || k == KernelId::StepFusedFaces) && this->UseFused)
    {
      const bool sources = this->Res.Mem(BufferId::PlaneStart) != nullptr;
      args.Int(FusedArgs::Rows, this->FusedRows)
        .Int(FusedArgs::Planes, this->FusedPlanes)
        .Int(FusedArgs::YTiles, this->FusedYTiles)
        .Mem(FusedArgs::SrcIdx, sources ? this->Res.Mem(BufferId::SourceIndex) : nullptr)
        .Mem(FusedArgs::SrcInc, sources ? this->Res.Mem(BufferId::SourceValue) : nullptr)
        .Mem(FusedArgs::PlaneStart, sources ? this->Res.Mem(BufferId::PlaneStart) : nullptr)
        .Int(FusedArgs::Sources, sources ? 1 : 0)
        .Local(FusedArgs::Ring, this->FusedRingBytes);
      if (k == KernelId::StepFusedFaces)
      {
        // The faces stored for the n grid: the whole grid, or the measurement's slab.
        args.Mem(FusedFacesArgs::Faces, this->Res.Mem(BufferId::Faces))
          .Long(FusedFacesArgs::FacePoints, static_cast<std::int64_t>(n[0]) * n[1] * n[2]);
      }
    }
    if (!this->Res.Check(args.Error(), "clSetKernelArg(ld_step)"))
    {
      return false;
    }
  }
  return true;
}

bool OpenCLStepper::Iterate(const Problem& p, int n, bool previousNeeded, const BoxOfStep& boxOf)
{
  const bool continuous = p.EmissionKind == Emission::Continuous && !p.Sources.empty();
  for (int s = 1; s <= n;)
  {
    int lo[3], hi[3];
    boxOf(s, lo, hi);
    const int fused = this->FusedStepsFor(p.Dims, lo, hi, n - s + 1 - (previousNeeded ? 1 : 0));
    cl_mem in = this->Res.State();
    cl_mem out = this->Res.Previous();
    if (fused >= 2)
    {
      // The fused kernel adds the continuous sources itself, between its steps.
      if (!this->LaunchFused(in, out, fused))
      {
        return false;
      }
      s += fused;
    }
    else
    {
      if (!this->Step(p.Dims, lo, hi, in, out) ||
        (continuous && !this->Res.AddAtSources(out, BufferId::SourceValue, p.Sources.size())))
      {
        return false;
      }
      ++s;
    }
    this->Res.Swap();
  }
  return this->Res.Finish();
}

int OpenCLStepper::FusedStepsFor(
  const int n[3], const int lo[3], const int hi[3], int fusible) const
{
  // Up to FusedSteps steps in one pass, once the active box is the whole grid (then it stays
  // so).
  const bool whole = lo[0] == 0 && lo[1] == 0 && lo[2] == 0 && hi[0] == n[0] && hi[1] == n[1] &&
    hi[2] == n[2];
  int fused = this->UseFused && whole ? std::min(this->FusedSteps, fusible) : 0;
  if (fused > 2 && fusible - fused == 1)
  {
    // Not a lone step at the end (a vector step costs 2-3 fused steps): 4 left go as 2 + 2.
    --fused;
  }
  return fused;
}

bool OpenCLStepper::Step(const int n[3], const int lo[3], const int hi[3], cl_mem in, cl_mem out)
{
  const int box[3] = { hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2] };
  if (box[0] <= 0 || box[1] <= 0 || box[2] <= 0)
  {
    return true;
  }
  // The vector kernel runs the whole box, grid faces included, in one launch where the box is
  // wide enough; else split, or the point kernel.
  const bool vector = this->UseVector && box[0] >= this->VectorWidth();
  if (!vector && this->UseSplit)
  {
    return this->StepSplit(n, lo, hi, in, out);
  }
  const KernelId k = vector ? KernelId::StepVector : KernelId::Step;
  KernelArgs args = this->Res.Args(k);
  args.Mem(StepArgs::Phi, in)
    .Mem(StepArgs::Out, out)
    .Int3(StepArgs::Ox, lo)
    .Int3(StepArgs::Bx, box);
  std::size_t global[3], local[3];
  if (vector)
  {
    this->VectorRange(box, global, local);
  }
  else
  {
    PointRange(box, global, local);
  }
  return this->Res.Launch(k, args, 3, global, local);
}

bool OpenCLStepper::StepSplit(
  const int n[3], const int lo[3], const int hi[3], cl_mem in, cl_mem out)
{
  // The interior (all six neighbours inside the grid; an axis with one point has none)
  // without boundary tests, then the slabs of the box at the grid's faces with them:
  // z slabs over the whole box, y slabs between them, x slabs between those.
  const int box[3] = { hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2] };
  int ilo[3], ihi[3];
  for (int a = 0; a < 3; ++a)
  {
    ilo[a] = n[a] > 1 ? std::max(lo[a], 1) : lo[a];
    ihi[a] = n[a] > 1 ? std::min(hi[a], n[a] - 1) : hi[a];
  }
  for (KernelId k : { KernelId::Step, KernelId::StepInterior })
  {
    if (!this->Res.Check(this->Res.Args(k).Mem(StepArgs::Phi, in).Mem(StepArgs::Out, out).Error(),
          "clSetKernelArg(ld_step)"))
    {
      return false;
    }
  }
  if (ilo[0] >= ihi[0] || ilo[1] >= ihi[1] || ilo[2] >= ihi[2])
  {
    return this->LaunchSplit(KernelId::Step, lo, box);
  }
  const int inner[3] = { ihi[0] - ilo[0], ihi[1] - ilo[1], ihi[2] - ilo[2] };
  if (!this->LaunchSplit(KernelId::StepInterior, ilo, inner))
  {
    return false;
  }
  for (int a = 2; a >= 0; --a)
  {
    // Along axis a: [lo, ilo) and [ihi, hi); the axes above a span the interior, those
    // below the whole box.
    int o[3], b[3];
    for (int c = 0; c < 3; ++c)
    {
      o[c] = c < a ? lo[c] : ilo[c];
      b[c] = c < a ? box[c] : inner[c];
    }
    const int ends[2][2] = { { lo[a], ilo[a] }, { ihi[a], hi[a] } };
    for (const auto& e : ends)
    {
      o[a] = e[0];
      b[a] = e[1] - e[0];
      if (b[a] > 0 && !this->LaunchSplit(KernelId::Step, o, b))
      {
        return false;
      }
    }
  }
  return true;
}

bool OpenCLStepper::LaunchSplit(KernelId k, const int o[3], const int b[3])
{
  KernelArgs args = this->Res.Args(k);
  args.Int3(StepArgs::Ox, o).Int3(StepArgs::Bx, b);
  std::size_t global[3], local[3];
  SplitRange(b, global, local);
  return this->Res.Launch(k, args, 3, global, local);
}

void OpenCLStepper::VectorRange(const int b[3], std::size_t global[3], std::size_t local[3]) const
{
  // One work-item per chunk of VectorWidth() points of a row and per VectorPlanes planes; a
  // work-group is (up to 64 chunks of) one row, so the rows next to it in y are still in L1
  // when the next work-group of the same thread reads them.
  const std::size_t chunks = (static_cast<std::size_t>(b[0]) + this->VectorWidth() - 1) /
    static_cast<std::size_t>(this->VectorWidth());
  local[0] = std::min<std::size_t>(chunks, 64);
  local[1] = local[2] = 1;
  global[0] = RoundUp(chunks, local[0]);
  global[1] = static_cast<std::size_t>(b[1]);
  global[2] = (static_cast<std::size_t>(b[2]) + VectorPlanes - 1) / VectorPlanes;
}

bool OpenCLStepper::LaunchFused(cl_mem in, cl_mem out, int steps)
{
  const KernelId k = this->UseFaces ? KernelId::StepFusedFaces : KernelId::StepFused;
  KernelArgs args = this->Res.Args(k);
  args.Mem(FusedArgs::Phi, in).Mem(FusedArgs::Out, out).Int(FusedArgs::K, steps);
  // A work-group of one work-item per tile: it sweeps its tile alone, through its own ring.
  const std::size_t global = static_cast<std::size_t>(this->FusedTiles), local = 1;
  return this->Res.Launch(k, args, 1, &global, &local);
}

} // namespace ld
