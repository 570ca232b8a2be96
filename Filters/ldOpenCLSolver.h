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
 */
#ifndef ldOpenCLSolver_h
#define ldOpenCLSolver_h

#include "ldOpenCLContext.h"
#include "ldSolver.h"

#include <initializer_list>
#include <memory>
#include <utility>
#include <vector>

typedef struct _cl_mem* cl_mem;
typedef struct _cl_kernel* cl_kernel;

namespace ld
{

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
  const OpenCLContext& GetContext() const { return *this->CL; }

  /// Which step kernel runs: one work-item per point, split (a point kernel
  /// without boundary tests on the interior of the box plus the point kernel on the slabs at
  /// the grid's faces), vector (explicit 16-wide vectors marching up z over the whole box,
  /// grid faces included, in one launch; a box narrower than 16 points runs split), or fused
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
    Fused = 5
  };
  void SetKernelShape(KernelShape k) { this->KernelChoice = k; }
  /// The tile of the fused kernel: rows (y) and planes (z) of the output per work-item, and the
  /// steps per pass (2 or more); 0 chooses (the default). For tests and benchmarks.
  void SetFusedTile(int rows, int planes, int steps = 0)
  {
    this->FusedRowsRequest = rows;
    this->FusedPlanesRequest = planes;
    this->FusedStepsRequest = steps;
  }
  /// Software prefetch of the rows ahead in the fused kernel's first step, on CPU devices (on
  /// by default; off for A/B timing: ldFusedTiles). Takes effect at the next SetProblem.
  void SetCPUPrefetch(bool on) { this->CPUPrefetch = on; }
  bool GetCPUPrefetch() const { return this->CPUPrefetch; }
  /// The fused kernel's tile after SetProblem (0 when it does not run).
  int GetFusedRows() const { return this->UseFused ? this->FusedRows : 0; }
  int GetFusedPlanes() const { return this->UseFused ? this->FusedPlanes : 0; }
  int GetFusedSteps() const { return this->UseFused ? this->FusedSteps : 0; }
  /// Device memory the solver may hold, in bytes (0: the device's own limits). A problem that
  /// needs more is refused by SetProblem with a message that gives both numbers.
  void SetMemoryLimit(std::uint64_t bytes) { this->MemoryLimit = bytes; }
  /// Bytes of device memory the time-stepping state of a problem needs.
  std::uint64_t RequiredBytes(const Problem& p) const;

  /// The kernel the last SetProblem chose ("points", "split", "vector" or "fused").
  const char* GetStepKernelName() const
  {
    return this->UseFused ? "fused"
                          : (this->UseVector ? "vector" : (this->UseSplit ? "split" : "points"));
  }

protected:
  bool Initialize() override;
  bool Iterate(int n) override;
  bool MeasureLastStep(double& change2, double& norm2) override;
  bool RunConjugateGradient(const SteadyOptions& options, SteadyResult& result) override;
  bool MeasureEnergy(EnergySums& sums) override;
  bool ReadFluence(float* out, double scale) override;
  bool ReadFluence(double* out, double scale) override;
  bool ReadIrradiance(float* out, double scale) override;

private:
  struct Buffer
  {
    cl_mem Mem = nullptr;
    std::size_t Bytes = 0;
  };
  bool Check(int err, const char* what);
  bool EnsureBuffer(Buffer& b, std::size_t bytes);
  void ReleaseBuffer(Buffer& b);
  bool Upload(Buffer& b, const void* data, std::size_t bytes);
  bool SetCommonKernels();
  bool Launch(cl_kernel k, unsigned int dims, const std::size_t* global, const std::size_t* local,
    const char* what);
  /// d0, constant Ka, (1 - albedo)/3 and 1/h^2 per axis: the scalars of the steady operator.
  void OperatorScalars(double values[6]) const;
  /// Reads `count` partial sums of the device's type from Partial into doubles.
  bool ReadPartials(std::size_t count, std::vector<double>& out);
  /// Reads the state in slices of the device's type and converts it to T, times scale.
  template <typename T>
  bool ReadState(T* out, double scale);
  /// Reads or writes a box of the state (BoxTarget, else the fluence) in its storage type.
  bool TransferBox(const int lo[3], const int hi[3], void* host, bool write);
  std::vector<char> BoxBytes;
  /// What ReadStateBox/WriteStateBox address (the fluence unless a CG vector is exchanged).
  cl_mem BoxTarget = nullptr;
  /// Packs boxes thin in x before they cross to the host (ld_pack_box), and its buffer.
  cl_kernel PackKernel = nullptr;
  std::string PackOptions;
  Buffer Packed;

  std::unique_ptr<OpenCLContext> CL;
  Precision Real = Precision::Single;
  /// Bytes of the arithmetic type (scalars, sums) and of a stored per-point value.
  std::size_t RealSize = 4;
  std::size_t StoreSize = 4;
  /// Half storage holds D / DScale and Ka / KaScale (the maxima), so that both fit half's range;
  /// the scales are folded into the kernels' scalar arguments. 1 otherwise.
  double DScale = 1.0;
  double KaScale = 1.0;
  /// Scalars of the steady operator (OperatorScalars) as the kernels need them for this storage.
  void StorageScalars(double values[6]) const;
  std::string ProgramOptions;
  cl_kernel StepKernel = nullptr;
  cl_kernel EnergyKernel = nullptr;
  KernelShape KernelChoice = KernelShape::Automatic;
  bool UseSplit = false;
  cl_kernel InteriorKernel = nullptr;
  /// ld_step_vector: explicit vectors of VectorWidth() points marching VectorPlanes z-planes.
  cl_kernel VectorKernel = nullptr;
  bool UseVector = false;
  static constexpr int VectorPlanes = 4;
  int VectorWidth() const { return this->Real == Precision::Double ? 8 : 16; }
  bool LaunchVector(const int o[3], const int b[3]);
  /// The NDRange of the vector kernels (ld_step_vector, ld_apply_vector) over a box of b points.
  void VectorRange(const int b[3], std::size_t global[3], std::size_t local[3]) const;
  /// ld_step_fused: up to FusedSteps steps over the whole grid per launch, in tiles of FusedRows
  /// x FusedPlanes (y x z) per work-item, with a ring of FusedRingBytes of local memory each.
  cl_kernel FusedKernel = nullptr;
  bool UseFused = false;
  int FusedRowsRequest = 0, FusedPlanesRequest = 0, FusedStepsRequest = 0;
  bool CPUPrefetch = true;
  int FusedRows = 0, FusedPlanes = 0, FusedYTiles = 0, FusedTiles = 0, FusedSteps = 0;
  std::size_t FusedRingBytes = 0;
  /// Chooses the tile and sets UseFused (false where the kernel cannot run).
  void ChooseFusedTile();
  bool LaunchFused(cl_mem in, cl_mem out, int steps);
  /// The index of the first continuous source in each z-plane (nz + 1 entries; the sources
  /// are uploaded sorted by index), for the sources the fused kernel adds between its steps.
  Buffer PlaneStart;
  /// Enqueues the step kernel k on the box [o, o + b).
  bool LaunchStep(cl_kernel k, const int o[3], const int b[3]);
  std::uint64_t MemoryLimit = 0;
  cl_kernel SourceKernel = nullptr;
  cl_kernel ChangeKernel = nullptr;
  cl_kernel IrradianceKernel = nullptr;
  Buffer Phi[2];
  Buffer DBuffer, KaBuffer, SourceIndex, SourceValue, Partial, Scratch;
  // Conjugate gradients (steady state only): residual, direction, A p, 1/diag(A), scalars,
  // per-row partial sums, and the source rates.
  enum CGKernel
  {
    Apply,
    DotRows,
    ReducePairs,
    UpdateXR,
    UpdateP,
    Clamp,
    DotBox,
    ApplyVector,
    CGKernelCount
  };
  cl_kernel CG[CGKernelCount] = {};
  std::string CGOptions;
  Buffer CGR, CGP, CGQ, CGInvDiag, CGScalars, CGPartial, SourceRate;
  int Current = 0;
};

} // namespace ld

#endif
