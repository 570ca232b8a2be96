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
 * Multigrid::CoarsestPoints points, one work-item): nothing waits for the host within a cycle.
 * The buffers are kept while the hierarchy is.
 */
#ifndef ldOpenCLMultigrid_h
#define ldOpenCLMultigrid_h

#include "ldMultigrid.h"
#include "ldOpenCLResources.h"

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

  /// Uploads the hierarchy of mg (all of it when `rebuilt` or when nothing is on the device).
  bool Upload(const Multigrid& mg, bool rebuilt);
  /// z = one cycle applied to r (device vectors of the finest level's size).
  bool Precondition(cl_mem r, cl_mem z);
  /// y = unit A x with the finest level's stencil (A: the host's operator, unit a power of two)
  /// and the rows' x.y into partial (pairs, for ld_reduce_pairs over Rows() rows): the solver's
  /// q = A p and p.q in one pass, cheaper than forming A's faces from D again.
  bool Apply(cl_mem x, cl_mem y, cl_mem partial, double unit);
  /// The finest level's rows (ny nz).
  int Rows() const { return this->Levels.empty() ? 0 : this->Levels[0].Dims[1] * this->Levels[0].Dims[2]; }
  /// Releases the device buffers (before the context goes).
  void Release();

private:
  struct Level
  {
    int Dims[3] = { 1, 1, 1 };
    int Ratio[3] = { 1, 1, 1 };
    cl_mem W[3] = { nullptr, nullptr, nullptr };
    cl_mem Diag = nullptr;
    cl_mem B = nullptr, X = nullptr, T = nullptr;
  };
  cl_mem Buffer(const std::vector<double>& values, double scale);
  cl_mem Buffer(std::size_t count);
  /// One cycle of ld::Multigrid's (V or W) on level l, from x = 0 when fromZero, else from x.
  bool Cycle(std::size_t l, cl_mem b, cl_mem x, bool fromZero);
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
  /// The NDRange over a level's x-rows.
  static void Range(const int n[3], std::size_t global[2], std::size_t local[2]);

  OpenCLResources& Res;
  std::vector<Level> Levels;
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
