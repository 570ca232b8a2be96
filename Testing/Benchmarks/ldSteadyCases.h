// SPDX-License-Identifier: BSD-3-Clause
// The steady-state benchmarks' synthetic medium, shared by ldSteadyBenchmark (the Jacobi and
// multigrid study) and ldAnchorBenchmark (hypre and PyAMG on the same matrices), so that both
// solve the same problem.
#ifndef ldSteadyCases_h
#define ldSteadyCases_h

#include "ldProblem.h"

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace ldbench
{

/// A size^3 grid whose D varies about 10x, with a slab 1000x less diffusive across x and a
/// D = 0 wall across z pierced by a central window; Ka gives a diffusion length of size/6
/// voxels. No source: see Seed.
inline ld::Problem HardMedium(int size)
{
  ld::Problem p;
  p.Dims[0] = p.Dims[1] = p.Dims[2] = size;
  const std::size_t n = static_cast<std::size_t>(p.NumberOfPoints());
  p.DField.resize(n);
  double mean = 0.0;
  for (int k = 0; k < size; ++k)
    for (int j = 0; j < size; ++j)
      for (int i = 0; i < size; ++i)
      {
        double d = 0.55 + 0.45 * std::sin(6.0 * i / size) * std::cos((4.0 * j + 3.0 * k) / size);
        d *= (8 * i / size == 2) ? 1e-3 : 1.0; // a slab across x
        const bool window = std::abs(2 * i - size) < size / 4 && std::abs(2 * j - size) < size / 4;
        d = (4 * k / size == 3 && 4 * k % size < 4 && !window) ? 0.0 : d; // a wall across z
        p.DField[i + size * (j + static_cast<std::size_t>(size) * k)] = static_cast<float>(d);
        mean += d;
      }
  mean /= n;
  const double length = size / 6.0;
  p.KaConstant = mean / (length * length);
  return p;
}

/// One unit source at x = where * size on the grid's central (y, z) line.
inline void Seed(ld::Problem& p, int size, double where)
{
  const std::int64_t c = size / 2, i = static_cast<std::int64_t>(where * size);
  p.Sources.assign(1, { i + size * (c + static_cast<std::int64_t>(size) * c), 1.0 });
}

} // namespace ldbench

#endif
