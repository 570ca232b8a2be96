// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::OpenCLMultigrid
 * @brief   ld::Multigrid's cycle (V or W) on the OpenCL device: the preconditioner of
 *          OpenCLSteady.
 *
 * The hierarchy is built on the host in double (ld::Multigrid::Prepare) and uploaded in the
 * arithmetic type, scaled by one power of two so that the finest diagonal is O(1) (the
 * preconditioner's scale does not matter to CG, but float's range does); the cycle then runs in
 * kernels (Kernels/ldMultigrid.cl): per level the smoothing steps (the first two from 0 in one
 * pass, the first after the coarse correction in one pass with the prolongation) and the
 * residual in one pass with its restriction (never stored), and the coarsest grid's exact solve
 * with its Cholesky factor (at most
 * Multigrid::CoarsestPoints points, one work-item). The levels of at most HostPoints points are
 * the host's (ld::Multigrid::Visit on the same hierarchy, in double): a visit of the level above
 * them reads the coarse right-hand side back and writes the correction, and nothing else waits
 * for the host within a cycle. The buffers are kept while the hierarchy is.
 */
#ifndef ldOpenCLMultigrid_h
#define ldOpenCLMultigrid_h

#include "ldMultigrid.h"
#include "ldOpenCLResources.h"

#include <cstdint>
#include <vector>

namespace ld
{

class OpenCLMultigrid
{
public:
  explicit OpenCLMultigrid(OpenCLResources& resources)
    : Res(resources)
  {
  }
  ~OpenCLMultigrid();
  OpenCLMultigrid(const OpenCLMultigrid&) = delete;
  OpenCLMultigrid& operator=(const OpenCLMultigrid&) = delete;

  /// Uploads the hierarchy of mg (all of it when `rebuilt`, when nothing is on the device or
  /// when HostPoints moved the device's last level). mg must outlive the uploaded hierarchy: it
  /// runs the levels left to the host.
  bool Upload(Multigrid& mg, bool rebuilt);
  /// The coarse levels of at most this many points run on the host (ld::Multigrid::Visit, in
  /// double) instead of the device: a visit of a level costs the device four or five kernel
  /// launches whatever its size and the W-cycle's visits double per level (on the CT 248 of the
  /// 315 launches per application are on its three levels below 2,500 points). A visit of the
  /// first host level reads its right-hand side back and writes its correction: one round trip
  /// per visit of the level above. 0: every level on the device. Takes effect at the next
  /// Upload. The same preconditioner either way; on PoCL it does not make the re-solve faster
  /// (ldSteadyBenchmark --ct Data/lung-airway.vti --host-points 0,2500), hence the default 0.
  void SetHostPoints(std::int64_t n) { this->HostPoints = n < 0 ? 0 : n; }
  std::int64_t GetHostPoints() const { return this->HostPoints; }
  /// HostPoints's default: 0, every level on the device, unless the environment variable
  /// HostPointsVariable holds a count.
  static std::int64_t DefaultHostPoints();
  static constexpr const char* HostPointsVariable = "LD_MULTIGRID_HOST_POINTS";
  /// z = one cycle applied to r (device vectors of the finest level's size).
  bool Precondition(cl_mem r, cl_mem z);
  /// y = unit A x with the finest level's stencil (A: the host's operator, unit a power of two)
  /// and the rows' x.y into partial (pairs, for ld_reduce_pairs over Rows() rows): the solver's
  /// q = A p and p.q in one pass, cheaper than forming A's faces from D again.
  bool Apply(cl_mem x, cl_mem y, cl_mem partial, double unit);
  /// The pairs Apply leaves in partial: one per chunk of Width points of the finest level's
  /// x-rows.
  int Rows() const;
  /// The pairs Apply leaves for a finest level of `dims` at `width` points per work-item.
  static int Pairs(const int dims[3], int width);
  /// The points per work-item along x (the kernels' LD_VW, OpenCLStepper::VectorWidth).
  void SetWidth(int points) { this->Width = points > 0 ? points : 1; }
  /// Releases the device buffers (before the context goes).
  void Release();

private:
  struct Level
  {
    int Dims[3] = { 1, 1, 1 };
    int Ratio[3] = { 1, 1, 1 };
    std::size_t Size() const
    {
      return static_cast<std::size_t>(this->Dims[0]) * this->Dims[1] * this->Dims[2];
    }
    cl_mem W[3] = { nullptr, nullptr, nullptr };
    cl_mem Diag = nullptr;
    cl_mem B = nullptr, X = nullptr, T = nullptr;
  };
  cl_mem Buffer(const std::vector<double>& values, double scale);
  cl_mem Buffer(std::size_t count);
  /// One cycle of ld::Multigrid's (V or W) on level l, from x = 0 when fromZero, else from x.
  bool Cycle(std::size_t l, cl_mem b, cl_mem x, bool fromZero);
  /// Level l's visit(s) from level l - 1 for its B into its X: on the device, or on the host.
  bool Visit(std::size_t l);
  bool HostVisit(const Level& C, std::size_t l);
  /// One smoothing step y = x + omega diag^-1 (b - A x) (x = nullptr: from x = 0; then
  /// omega0 > 0: the steps omega0 and omega, in one pass).
  bool Step(const Level& L, cl_mem b, cl_mem x, cl_mem y, double omega, double omega0 = 0.0);
  /// ld::Multigrid::Smooth's steps `from` to the last (from 0: from x = 0, or from start where
  /// given, which must be neither of step 0's output; else step from - 1 wrote its output
  /// already), into and spare in turn, the last writing into.
  bool Smooth(const Level& L, cl_mem b, cl_mem into, cl_mem spare, int from,
    cl_mem start = nullptr);
  /// The arguments of kernel k with L's stencil, b and x set (its first six).
  KernelArgs StencilArgs(KernelId k, const Level& L, cl_mem b, cl_mem x);
  /// Where smoothing step s of the level's steps writes, the last writing into.
  cl_mem Output(int s, cl_mem into, cl_mem spare) const;
  /// The coarse right-hand side C.B = R (b - A x), the residual not stored.
  bool RestrictResidual(const Level& L, const Level& C, cl_mem b, cl_mem x);
  /// y = the first smoothing step after the correction, from x + P C.X.
  bool Correct(const Level& L, const Level& C, cl_mem b, cl_mem x, cl_mem y);
  bool Coarsest(const Level& L, cl_mem b, cl_mem x);
  /// The NDRange over chunks of Width points of n[0] along x, n[1] rows in y and n[2] in z.
  void Range(const int n[3], std::size_t global[3], std::size_t local[3]) const;

  OpenCLResources& Res;
  /// The device's levels, the last of them the first host level (only its B and X) when
  /// HostLevel < the hierarchy's depth.
  std::vector<Level> Levels;
  Multigrid* Host = nullptr;
  std::int64_t HostPoints = 0;
  int Width = 8;
  /// The first level the host runs (the hierarchy's depth: none).
  std::size_t HostLevel = 0;
  /// The first host level's right-hand side and correction, in double and in the device's type.
  std::vector<double> HostB, HostX;
  std::vector<float> HostFloat;
  /// The device operator is Scale times the host's.
  double Scale = 1.0;
  std::vector<double> Weights;
  /// ld::Multigrid::VisitsTwice of each level.
  std::vector<bool> Twice;
  /// The coarsest grid's Cholesky factor of Scale A.
  cl_mem Factor = nullptr;
  bool Failed = false;
};

} // namespace ld

#endif
