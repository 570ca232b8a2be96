// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::ReferenceSolver
 * @brief   Plain C++ backend in double precision: the test oracle and the fallback.
 *
 * Written for clarity rather than speed: it updates the whole grid every step (no active box),
 * so it also checks that the OpenCL backend's active-box bookkeeping changes nothing.
 */
#ifndef ldReferenceSolver_h
#define ldReferenceSolver_h

#include "ldSolver.h"

#include <memory>
#include <vector>

namespace ld
{

class LIGHTDIFFUSIONFILTERS_EXPORT ReferenceSolver : public Solver
{
public:
  ReferenceSolver();
  ~ReferenceSolver() override;
  const char* GetBackendName() const override { return "C++ reference"; }
  std::string GetDeviceName() const override { return "host CPU (double precision)"; }
  std::int64_t GetStateBytes() const override;
  bool ReadStateBox(const int lo[3], const int hi[3], double* out) override;
  bool WriteStateBox(const int lo[3], const int hi[3], const double* in) override;

protected:
  bool Initialize() override;
  bool Iterate(int n) override;
  bool MeasureLastStep(double& change2, double& norm2) override;
  ConjugateGradientBackend* GetSteadyBackend() override;
  bool MeasureEnergy(EnergySums& sums) override;
  bool ReadFluence(float* out, double scale) override;
  bool ReadFluence(double* out, double scale) override;
  bool ReadIrradiance(float* out, double scale) override;

private:
  template <typename T>
  void CopyFluence(T* out, double scale) const;
  /// Calls f(i, j, k, index) for every point of the box [lo, hi), x fastest.
  template <typename F>
  void ForEachPoint(const int lo[3], const int hi[3], F f) const;
  /// The same for the points that measurements sum over: those this rank owns.
  template <typename F>
  void ForEachMeasured(F f) const;
  void Step();
  /// y = A x (the steady operator); diag receives A's diagonal when not null.
  void Apply(const std::vector<double>& x, std::vector<double>& y, std::vector<double>* diag) const;
  std::vector<double> Phi;
  std::vector<double> Next;
  /// What ReadStateBox/WriteStateBox address (Phi unless a CG vector is being exchanged).
  std::vector<double>* BoxTarget = nullptr;
  /// The conjugate-gradient primitives (see ld::ConjugateGradient): host vectors and slots.
  class Steady;
  std::unique_ptr<Steady> SteadyPrimitives;
};

} // namespace ld

#endif
