// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::OpenCLStepper
 * @brief   The OpenCL solver's time steps: which step kernel runs, the fused kernel's tile, and
 *          the launches of each step.
 *
 * The kernels (see OpenCLSolver::KernelShape) give the same bits at every point; the choice is
 * one of speed, made per problem and device from measurements on PoCL. The buffers and kernels
 * are OpenCLResources'; the state is its pair of fluence buffers.
 */
#ifndef ldOpenCLStepper_h
#define ldOpenCLStepper_h

#include "ldOpenCLResources.h"
#include "ldStepTuning.h"

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace ld
{

class OpenCLStepper
{
public:
  using KernelShape = OpenCLSolver::KernelShape;

  explicit OpenCLStepper(OpenCLResources& resources)
    : Res(resources)
  {
  }

  /// What the caller asks for (see OpenCLSolver::SetKernelShape, SetFusedTile, SetCPUPrefetch);
  /// 0 in a fused field chooses.
  struct Request
  {
    KernelShape Shape = KernelShape::Automatic;
    int FusedRows = 0;
    int FusedPlanes = 0;
    int FusedSteps = 0;
    bool CPUPrefetch = true;
    /// Points per vector of the vector kernels: 8 or 16 (0: VectorWidth's rule).
    int VectorWidth = 0;
    /// Device memory beyond what the state needs (OpenCLSolver::CheckMemory): the stored
    /// faces of FusedFaces (3 reals per point) are a candidate only where they fit in it.
    std::uint64_t SpareBytes = 0;
  };
  Request Requested;

  /// Points in a vector of the vector kernels (ld_step_vector, ld_step_fused, ld_apply_vector):
  /// LD_VW. The requested one, else one SIMD register of floats where the device's is 8 wide
  /// (AVX2, 16 registers: with 16 floats every vector operation is two instructions and the
  /// fused kernel's chunk values compete for half as many registers) and the storage is
  /// single, else 16 floats; doubles: 8.
  int VectorWidth() const;
  /// Whether the program is built with the fused kernel's software prefetch (LD_CPU_PREFETCH).
  bool CPUPrefetch() const { return this->Requested.CPUPrefetch && !this->Res.GetDevice().IsGPU; }

  /// Chooses the step kernel and the fused tile for p (Automatic: LD_STEP_KERNEL, else the
  /// cached choice for this device and problem class, else the fastest candidate measured on
  /// a slab of the grid; see ldStepTuning.h), uploads what the fused kernel needs for
  /// its sources and sets the arguments that stay the same for every step. After the fields and
  /// the sources are on the device.
  bool Prepare(const Problem& p, double timeStep);

  /// Box [lo, hi) that step number s (1-based, from the first of this call) updates.
  using BoxOfStep = std::function<void(int s, int lo[3], int hi[3])>;
  /// Runs n steps; the last stays unfused when `previousNeeded` (the state before it is then
  /// measured).
  bool Iterate(const Problem& p, int n, bool previousNeeded, const BoxOfStep& boxOf);

  /// Whether the vector layout is the one that runs (the steady operator follows it).
  bool UsesVector() const { return this->UseVector; }
  /// The NDRange of the vector kernels over a box of b points.
  void VectorRange(const int b[3], std::size_t global[3], std::size_t local[3]) const;
  /// "points", "split", "vector", "fused" or "faces" (fused with stored faces).
  const char* GetKernelName() const;
  /// The choice in StepChoice's text form ("fused:3:32", "vector", ...), how it was made
  /// ("requested", "environment", "cache" or "measured"), and the cache key of the problem.
  std::string GetChoice() const { return this->Chosen.ToString(); }
  const std::string& GetChoiceOrigin() const { return this->ChoiceOrigin; }
  const std::string& GetTuningKey() const { return this->TuningKey; }
  /// Each candidate of the last measurement and its time per step in ms on the slab (empty
  /// when none ran; negative: over twice the best on the warm-up's few planes, its time there,
  /// not timed on the slab).
  const std::vector<std::pair<std::string, double>>& GetMeasurements() const
  {
    return this->Measured;
  }
  /// Wall-clock ms that the last measurement took (0 when none ran).
  double GetMeasurementMs() const { return this->MeasurementMs; }
  /// The fused kernel's tile (0 when it does not run).
  int GetFusedRows() const { return this->UseFused ? this->FusedRows : 0; }
  int GetFusedPlanes() const { return this->UseFused ? this->FusedPlanes : 0; }
  int GetFusedSteps() const { return this->UseFused ? this->FusedSteps : 0; }

  /// z-planes that a work-item of the vector kernels marches (their kseg).
  static constexpr int VectorPlanes = 4;

private:
  /// The choice for an Automatic request (environment, cache, measurement).
  bool ChooseAutomatic(const Problem& p, double timeStep);
  /// The cache key: device, driver, threads, program options, plane size and memory class.
  std::string MakeTuningKey(const Problem& p) const;
  /// The candidates that Measure times for p (it sets the fused tile as it goes).
  std::vector<StepChoice> Candidates(const Problem& p);
  /// Times the candidates on the first planes of the grid (SlabPlanes; from the state, into
  /// Previous) and returns the fastest.
  bool Measure(const Problem& p, double timeStep, StepChoice& best);
  /// The z-planes of the slab that Measure times (see there: its working set meets the cache
  /// as the grid's does).
  int SlabPlanes(const Problem& p) const;
  /// Two launches of c on an n grid (a warm-up and one timed: ms per step; 0 where c would run
  /// another candidate's kernel).
  bool Warm(const StepChoice& c, const Problem& p, double timeStep, const int n[3], double& ms);
  /// One round of c on the slab: ms, its best round so far (0: none), becomes the best with
  /// this one (unchanged where c would run another candidate's kernel).
  bool TimeRound(const StepChoice& c, const Problem& p, double timeStep, const int slab[3],
    double bestMs, double& ms);
  /// Applies c on an n grid; false where that would run another candidate's kernel.
  bool Runs(const StepChoice& c, const Problem& p, const int n[3]);
  /// The time per step (ms) of `launches` launches of the current shape on an n grid.
  bool TimeShape(const int n[3], int launches, double& ms);
  /// Sets the flags and the fused tile for choice c on an n grid.
  void Apply(const StepChoice& c, const Problem& p, const int n[3]);
  /// Whether FusedFaces can run on p: a D field (else there are no divisions to save), a CPU
  /// device (the fused kernel's), single or double precision (not half storage, which saves
  /// memory) and room for its faces.
  bool FacesPossible(const Problem& p) const;
  /// Stores the faces of the first `planes` planes of p's medium (ld_faces: all of them for
  /// the run, the slab's for Measure, in arrays of that many planes' points) unless they are
  /// stored; with `keep` false releases them instead.
  bool StoreFaces(const Problem& p, bool keep, int planes);
  /// Chooses the tile and sets UseFused (false where the kernel cannot run); `dfield`: the
  /// ring also holds the faces (ld_step_fused with a D field, not ld_step_fused_faces).
  void ChooseFusedTile(const int n[3], bool dfield, int steps, int rows);
  /// The index of the first continuous source in each z-plane (nz + 1 entries; the sources
  /// are uploaded sorted by index), for the sources the fused kernel adds between its steps.
  bool UploadPlaneStarts(const Problem& p);
  bool SetCommonArgs(const Problem& p, double timeStep, const int n[3]);
  /// Steps of the next pass that the fused kernel takes on the box [lo, hi) of an n grid, with
  /// `fusible` steps left that may fuse (less than 2: none).
  int FusedStepsFor(const int n[3], const int lo[3], const int hi[3], int fusible) const;
  bool LaunchFused(cl_mem in, cl_mem out, int steps);
  /// One step on the box [lo, hi) with the chosen kernel (not the fused one).
  bool Step(const int n[3], const int lo[3], const int hi[3], cl_mem in, cl_mem out);
  bool StepSplit(const int n[3], const int lo[3], const int hi[3], cl_mem in, cl_mem out);
  /// Enqueues the step kernel k on the box [o, o + b) in the split's work-groups.
  bool LaunchSplit(KernelId k, const int o[3], const int b[3]);

  OpenCLResources& Res;
  StepChoice Chosen;
  std::string ChoiceOrigin, TuningKey;
  std::vector<std::pair<std::string, double>> Measured;
  double MeasurementMs = 0.0;
  bool UseSplit = false;
  bool UseVector = false;
  /// ld_step_fused: up to FusedSteps steps over the whole grid per launch, in tiles of FusedRows
  /// x FusedPlanes (y x z) per work-item, with a ring of FusedRingBytes of local memory each.
  bool UseFused = false;
  /// The fused kernel's variant ld_step_fused_faces, reading the faces that StoreFaces stored
  /// (for FacesPlanes planes; 0: none) instead of dividing.
  bool UseFaces = false;
  int FacesPlanes = 0;
  int FusedRows = 0, FusedPlanes = 0, FusedYTiles = 0, FusedTiles = 0, FusedSteps = 0;
  std::size_t FusedRingBytes = 0;
};

} // namespace ld

#endif
