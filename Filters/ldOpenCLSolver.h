// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::OpenCLSolver
 * @brief   The OpenCL backend (PoCL on the CPU, or any OpenCL GPU).
 *
 * Device memory holds exactly what the scene needs (per point: 4 bytes per field in single
 * precision, 8 in double, 2 with half storage): two fluence buffers (ping-pong), a D
 * buffer only when D varies, a Ka buffer only when Ka is a per-point field (Ka from the albedo
 * is computed from D in the kernel), a few bytes per source voxel, and for the fused kernel with
 * continuous sources 4 bytes per z-plane (its ring of planes is local memory). Buffers, kernels and
 * programs are kept across SetProblem calls while the grid and the scene's shape do not change.
 * Nothing crosses to the host per iteration: the medium is uploaded once, the fluence is read
 * once, and convergence checks read one pair of sums per row of the active box.
 *
 * Its parts: OpenCLResources (the device, the kernel and buffer tables), OpenCLStepper (which
 * step kernel runs, and its launches) and OpenCLSteady (the conjugate-gradient primitives that
 * ld::ConjugateGradient drives). This class uploads the problem, measures the state and moves
 * it to and from the host.
 */
#ifndef ldOpenCLSolver_h
#define ldOpenCLSolver_h

#include "ldOpenCLContext.h"
#include "ldSolver.h"

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace ld
{

class OpenCLResources;
class OpenCLSteady;
class OpenCLStepper;

class LIGHTDIFFUSIONFILTERS_EXPORT OpenCLSolver : public Solver
{
public:
  /// Half stores the per-point fields (fluence, D, Ka) as IEEE half and computes in single
  /// precision: 2 bytes per field and point instead of 4. Time stepping only: the steady-state
  /// solver refuses it (its vectors need more than half's 11 bits).
  enum class Precision : int
  {
    Single = 0,
    Double = 1,
    Half = 2
  };

  OpenCLSolver();
  ~OpenCLSolver() override;

  /// Selects the device (see OpenCLContext::Select) and the arithmetic precision.
  bool Configure(const std::string& deviceRequest, Precision precision);

  const char* GetBackendName() const override { return "OpenCL"; }
  std::string GetDeviceName() const override;
  std::int64_t GetStateBytes() const override;
  bool ReadStateBox(const int lo[3], const int hi[3], double* out) override;
  bool WriteStateBox(const int lo[3], const int hi[3], const double* in) override;
  const OpenCLContext& GetContext() const;

  /// Which step kernel runs: one work-item per point, split (a point kernel
  /// without boundary tests on the interior of the box plus the point kernel on the slabs at
  /// the grid's faces), vector (explicit 8- or 16-wide vectors, see SetVectorWidth, marching up
  /// z over the whole box, grid faces included, in one launch; a narrower box runs split), or fused
  /// (vector, and several steps per pass through the cache once the active box is the whole
  /// grid: the default on CPU devices; split on GPUs). Half storage, and grids whose x-y plane
  /// exceeds 1/6 of 2 MiB (e.g. 512^2 in single), run points for Split (measured slower
  /// there). All give the same bits at every point.
  enum class KernelShape : int
  {
    Automatic = 0,
    Points = 1,
    Split = 3,
    Vector = 4,
    Fused = 5,
    /// Fused, its first step loading the faces stored once per medium (3 reals per point more
    /// device memory) instead of dividing; with a D field in single or double, else fused.
    FusedFaces = 6
  };
  void SetKernelShape(KernelShape k);
  /// The tile of the fused kernel: rows (y) and planes (z) of the output per work-item, and the
  /// steps per pass (2 or more); 0 chooses (the default). For tests and benchmarks.
  void SetFusedTile(int rows, int planes, int steps = 0);
  /// Software prefetch of the rows ahead in the fused kernel's first step, on CPU devices (on
  /// by default; off for A/B timing: ldFusedTiles). Takes effect at the next SetProblem.
  void SetCPUPrefetch(bool on);
  bool GetCPUPrefetch() const;
  /// Points per vector of the vector and fused kernels: 8 or 16, or 0 (the default) for one
  /// SIMD register of floats where the device's is 8 wide (AVX2) in single precision, else 16
  /// (doubles: 8). The
  /// results are the same bits at either width. For tests and A/B timing (ldFusedTiles); takes
  /// effect at the next SetProblem.
  void SetVectorWidth(int points);
  /// The width the last SetProblem built the kernels with.
  int GetVectorWidth() const;
  /// The fused kernel's tile after SetProblem (0 when it does not run).
  int GetFusedRows() const;
  int GetFusedPlanes() const;
  int GetFusedSteps() const;
  /// Device memory the solver may hold, in bytes (0: the device's own limits). A problem that
  /// needs more is refused by SetProblem with a message that gives both numbers.
  void SetMemoryLimit(std::uint64_t bytes) { this->MemoryLimit = bytes; }
  /// Bytes of device memory the time-stepping state of a problem needs.
  std::uint64_t RequiredBytes(const Problem& p) const;

  /// The kernel the last SetProblem chose ("points", "split", "vector" or "fused").
  const char* GetStepKernelName() const;
  /// The same with the fused kernel's steps per pass and rows ("fused:3:32"; the form that
  /// LD_STEP_KERNEL takes), and how it was chosen: "requested" (SetKernelShape),
  /// "environment" (LD_STEP_KERNEL), "cache" or "measured" (see ldStepTuning.h).
  std::string GetStepKernelChoice() const;
  std::string GetStepKernelOrigin() const;
  /// The key of the choice in the cache (device, driver, threads, program, problem class).
  std::string GetStepKernelKey() const;
  /// The candidates that the last measurement timed, with their ms per step (empty when the
  /// choice was not measured; negative: dropped after the warm-up's few planes, see
  /// OpenCLStepper::GetMeasurements).
  std::vector<std::pair<std::string, double>> GetStepKernelMeasurements() const;
  /// Wall-clock ms of that measurement (0 when none ran).
  double GetStepKernelMeasurementMs() const;

protected:
  bool Initialize() override;
  bool Iterate(int n) override;
  bool MeasureLastStep(double& change2, double& norm2) override;
  ConjugateGradientBackend* GetSteadyBackend() override;
  bool MeasureEnergy(EnergySums& sums) override;
  bool ReadFluence(float* out, double scale) override;
  bool ReadFluence(double* out, double scale) override;
  bool ReadIrradiance(float* out, double scale) override;
  bool FlushesSmallValues() const override;

private:
  bool CheckMemory(const Problem& p);
  /// The build options of the program for this problem and storage.
  std::string ProgramOptions(const Problem& p) const;
  /// The fluence buffers (zero, or the initial fluence) and the medium's fields.
  bool UploadFields(const Problem& p);
  /// The source voxels' indices and increments (or impulse), and the impulse into the state.
  bool UploadSources(const Problem& p);
  /// d0, Ka (constant, or the scale of the stored field), (1 - albedo)/3 and 1/h^2 per axis:
  /// the scalars of `unit` times the steady operator, for the stored D / DScale, Ka / KaScale.
  void OperatorScalars(double values[6], double unit) const;
  /// Reads the state in slices of the device's type and converts it to T, times scale.
  template <typename T>
  bool ReadState(T* out, double scale);
  /// False, with the reason, when `bad` stored values are not finite.
  bool StateInRange(std::size_t bad);
  /// Reads or writes a box of the state (BoxTarget, else the fluence) in its storage type.
  bool TransferBox(const int lo[3], const int hi[3], void* host, bool write);
  /// The same through a contiguous copy made on the device (ld_pack_box).
  bool TransferPacked(const int lo[3], const int hi[3], void* host, bool write);
  std::vector<char> BoxBytes;

  std::unique_ptr<OpenCLResources> Res;
  std::unique_ptr<OpenCLStepper> Stepper;
  std::unique_ptr<OpenCLSteady> Steady;
  std::uint64_t MemoryLimit = 0;
};

} // namespace ld

#endif
