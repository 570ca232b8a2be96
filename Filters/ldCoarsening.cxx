// SPDX-License-Identifier: BSD-3-Clause
#include "ldCoarsening.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace ld
{

void Coarsening::CoarseDims(const int fine[3], int factor, int coarse[3])
{
  for (int a = 0; a < 3; ++a)
  {
    coarse[a] = fine[a] > 1 ? (fine[a] - 1 + factor - 1) / factor + 1 : 1;
  }
}

Problem Coarsening::Coarsen(const Problem& fine, int factor)
{
  if (factor <= 1)
  {
    return fine;
  }
  Problem c;
  CoarseDims(fine.Dims, factor, c.Dims);
  for (int a = 0; a < 3; ++a)
  {
    c.Spacing[a] = fine.Dims[a] > 1 ? fine.Spacing[a] * factor : fine.Spacing[a];
  }
  c.BoundaryKind = fine.BoundaryKind;
  c.DConstant = fine.DConstant;
  c.DFieldScale = fine.DFieldScale; // the block means are taken of the stored values
  c.KaFieldScale = fine.KaFieldScale;
  c.AbsorptionKind = fine.AbsorptionKind;
  c.KaConstant = fine.KaConstant;
  c.Albedo = fine.Albedo;
  c.EmissionKind = fine.EmissionKind;
  CoarsenFields(fine, factor, c);
  CoarsenSources(fine, factor, c);
  return c;
}

void Coarsening::CoarsenFields(const Problem& fine, int factor, Problem& c)
{
  const std::int64_t n = c.NumberOfPoints();
  const bool dfield = fine.HasDField(), kafield = !fine.KaField.empty(),
             initial = !fine.InitialFluence.empty();
  if (dfield)
  {
    c.DField.resize(n);
  }
  if (kafield)
  {
    c.KaField.resize(n);
  }
  if (initial)
  {
    c.InitialFluence.resize(n);
  }
  const int half = factor / 2;
  const std::int64_t fsy = fine.Dims[0], fsz = fsy * fine.Dims[1];
  for (int k = 0; k < c.Dims[2]; ++k)
  {
    for (int j = 0; j < c.Dims[1]; ++j)
    {
      for (int i = 0; i < c.Dims[0]; ++i)
      {
        const int centre[3] = { i * factor, j * factor, k * factor };
        int lo[3], hi[3];
        for (int a = 0; a < 3; ++a)
        {
          const int n1 = fine.Dims[a] - 1;
          lo[a] = fine.Dims[a] > 1 ? std::max(0, std::min(n1, centre[a]) - half) : 0;
          hi[a] = fine.Dims[a] > 1 ? std::min(n1, centre[a] + half) : 0;
        }
        double inverse = 0.0, ka = 0.0, phi = 0.0;
        bool wall = false;
        int count = 0;
        for (int z = lo[2]; z <= hi[2]; ++z)
          for (int y = lo[1]; y <= hi[1]; ++y)
            for (int x = lo[0]; x <= hi[0]; ++x)
            {
              const std::int64_t q = x + y * fsy + z * fsz;
              if (dfield)
              {
                const double d = fine.DField[q];
                wall = wall || d <= 0.0;
                inverse += d > 0.0 ? 1.0 / d : 0.0;
              }
              ka += kafield ? fine.KaField[q] : 0.0;
              phi += initial ? fine.InitialFluence[q] : 0.0;
              ++count;
            }
        const std::int64_t p = i + c.Dims[0] * (j + static_cast<std::int64_t>(c.Dims[1]) * k);
        if (dfield)
        {
          c.DField[p] = wall ? 0.0f : static_cast<float>(count / inverse);
        }
        if (kafield)
        {
          c.KaField[p] = static_cast<float>(ka / count);
        }
        if (initial)
        {
          c.InitialFluence[p] = static_cast<float>(phi / count);
        }
      }
    }
  }
}

void Coarsening::CoarsenSources(const Problem& fine, int factor, Problem& c)
{
  // Spread over the surrounding coarse points with the trilinear weights (the adjoint of the
  // interpolation back), so that the power and the centroid are kept.
  const std::int64_t fsy = fine.Dims[0], fsz = fsy * fine.Dims[1];
  const double ratio = fine.VoxelVolume() / c.VoxelVolume();
  std::map<std::int64_t, double> merged;
  for (const SourceVoxel& s : fine.Sources)
  {
    const int idx[3] = { static_cast<int>(s.Index % fsy),
      static_cast<int>((s.Index / fsy) % fine.Dims[1]), static_cast<int>(s.Index / fsz) };
    int l[3], h[3];
    double t[3];
    for (int a = 0; a < 3; ++a)
    {
      const double x = std::min(double(c.Dims[a] - 1), double(idx[a]) / factor);
      l[a] = static_cast<int>(std::floor(x));
      h[a] = std::min(c.Dims[a] - 1, l[a] + 1);
      t[a] = x - l[a];
    }
    for (int corner = 0; corner < 8; ++corner)
    {
      const double w = (corner & 1 ? t[0] : 1 - t[0]) * (corner & 2 ? t[1] : 1 - t[1]) *
        (corner & 4 ? t[2] : 1 - t[2]);
      if (w > 0.0)
      {
        const int cx = corner & 1 ? h[0] : l[0], cy = corner & 2 ? h[1] : l[1],
                  cz = corner & 4 ? h[2] : l[2];
        merged[cx + c.Dims[0] * (cy + static_cast<std::int64_t>(c.Dims[1]) * cz)] +=
          w * s.Rate * ratio;
      }
    }
  }
  for (const auto& m : merged)
  {
    c.Sources.push_back({ m.first, m.second });
  }
}

void Coarsening::Interpolate(
  const float* coarse, const int cd[3], int factor, int components, const int fd[3], float* fine)
{
  const std::int64_t csy = cd[0], csz = csy * cd[1];
  for (int k = 0; k < fd[2]; ++k)
  {
    for (int j = 0; j < fd[1]; ++j)
    {
      for (int i = 0; i < fd[0]; ++i)
      {
        const int idx[3] = { i, j, k };
        int l[3], h[3];
        double t[3];
        for (int a = 0; a < 3; ++a)
        {
          const double x = std::min(double(cd[a] - 1), double(idx[a]) / factor);
          l[a] = static_cast<int>(std::floor(x));
          h[a] = std::min(cd[a] - 1, l[a] + 1);
          t[a] = x - l[a];
        }
        const std::int64_t out =
          (i + fd[0] * (j + static_cast<std::int64_t>(fd[1]) * k)) * components;
        for (int comp = 0; comp < components; ++comp)
        {
          double v = 0.0;
          for (int corner = 0; corner < 8; ++corner)
          {
            const int cx = corner & 1 ? h[0] : l[0], cy = corner & 2 ? h[1] : l[1],
                      cz = corner & 4 ? h[2] : l[2];
            const double w = (corner & 1 ? t[0] : 1 - t[0]) * (corner & 2 ? t[1] : 1 - t[1]) *
              (corner & 4 ? t[2] : 1 - t[2]);
            v += w * coarse[(cx + cy * csy + cz * csz) * components + comp];
          }
          fine[out + comp] = static_cast<float>(v);
        }
      }
    }
  }
}

} // namespace ld
