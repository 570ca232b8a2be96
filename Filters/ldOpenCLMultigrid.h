// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::OpenCLMultigrid
 * @brief   ld::Multigrid's V-cycle on the OpenCL device: the preconditioner of OpenCLSteady.
 *
 * The hierarchy is built on the host in double (ld::Multigrid::Prepare) and uploaded in the
 * arithmetic type, scaled by one power of two so that the finest diagonal is O(1) (the
 * preconditioner's scale does not matter to CG, but float's range does); the cycle then runs in
 * kernels (Kernels/ldMultigrid.cl): the Chebyshev smoother's steps, residual, restriction and
 * prolongation per level, and the coarsest grid's exact solve with its Cholesky factor (at most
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
  /// z = one V-cycle applied to r (device vectors of the finest level's size).
  bool Precondition(cl_mem r, cl_mem z);
  /// Releases the device buffers (before the context goes).
  void Release();

private:
  struct Level
  {
    int Dims[3] = { 1, 1, 1 };
    int Ratio[3] = { 1, 1, 1 };
    cl_mem W[3] = { nullptr, nullptr, nullptr };
    cl_mem Diag = nullptr;
    cl_mem B = nullptr, X = nullptr, R = nullptr, T = nullptr;
  };
  cl_mem Buffer(const std::vector<double>& values, double scale);
  cl_mem Buffer(std::size_t count);
  bool Cycle(std::size_t l, cl_mem b, cl_mem x);
  /// One smoothing step y = x + omega diag^-1 (b - A x) (x = nullptr: from x = 0; then
  /// omega0 > 0: the steps omega0 and omega, in one pass).
  bool Step(const Level& L, cl_mem b, cl_mem x, cl_mem y, double omega, double omega0 = 0.0);
  /// ld::Multigrid::Smooth's steps: x and T in turn, the last writing x.
  bool Smooth(const Level& L, cl_mem b, cl_mem x, bool fromZero);
  bool Coarsest(const Level& L, cl_mem b, cl_mem x);
  /// The NDRange over a level's x-rows.
  static void Range(const int n[3], std::size_t global[2], std::size_t local[2]);

  OpenCLResources& Res;
  std::vector<Level> Levels;
  /// The device operator is Scale times the host's.
  double Scale = 1.0;
  std::vector<double> Weights;
  /// The coarsest grid's Cholesky factor of Scale A.
  cl_mem Factor = nullptr;
  bool Failed = false;
};

} // namespace ld

#endif
