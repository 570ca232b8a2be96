// SPDX-License-Identifier: BSD-3-Clause
#include "ldProblem.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace ld
{

double Problem::Ka(std::int64_t i) const
{
  switch (this->AbsorptionKind)
  {
    case Absorption::Constant:
      return this->KaConstant;
    case Absorption::FromAlbedo:
    {
      if (this->Albedo >= 1.0)
      {
        return 0.0;
      }
      const double d = this->D(i);
      return d > 0.0 ? (1.0 - this->Albedo) / (3.0 * d) : std::numeric_limits<double>::infinity();
    }
    case Absorption::Field:
      return static_cast<double>(this->KaField[i]) * this->KaFieldScale;
  }
  return 0.0;
}

double Problem::PowerOfTwo(double x)
{
  if (!(x > 0.0) || !std::isfinite(x))
  {
    return 1.0;
  }
  int e = 0;
  const double m = std::frexp(x, &e); // x = m 2^e, m in [0.5, 1)
  return std::ldexp(1.0, m < 0.70710678118654752 ? e - 1 : e);
}

bool Problem::HasAbsorption() const
{
  switch (this->AbsorptionKind)
  {
    case Absorption::Constant:
      return this->KaConstant != 0.0;
    case Absorption::FromAlbedo:
      return this->Albedo < 1.0;
    case Absorption::Field:
      return true;
  }
  return false;
}

double Problem::VoxelVolume() const
{
  double v = 1.0;
  for (int a = 0; a < 3; ++a)
  {
    if (this->Dims[a] > 1)
    {
      v *= this->Spacing[a];
    }
  }
  return v;
}

double Problem::InverseSpacingSquared(int axis) const
{
  return this->Dims[axis] > 1 ? 1.0 / (this->Spacing[axis] * this->Spacing[axis]) : 0.0;
}

namespace
{
template <typename T>
std::int64_t CountBad(const std::vector<T>& v)
{
  return std::count_if(v.begin(), v.end(), [](T x) { return !std::isfinite(x) || x < 0; });
}
}

std::string Problem::Validate() const
{
  std::ostringstream os;
  for (int a = 0; a < 3; ++a)
  {
    if (this->Dims[a] < 1)
    {
      os << "grid dimension " << a << " is " << this->Dims[a] << "; it must be at least 1";
      return os.str();
    }
    if (!(std::isfinite(this->Spacing[a]) && this->Spacing[a] > 0.0))
    {
      os << "voxel spacing along axis " << a << " is " << this->Spacing[a]
         << "; it must be finite and positive";
      return os.str();
    }
  }
  const std::int64_t n = this->NumberOfPoints();
  if (!(std::isfinite(this->DFieldScale) && this->DFieldScale > 0.0 &&
        std::isfinite(this->KaFieldScale) && this->KaFieldScale > 0.0))
  {
    return "the scale of the diffusion or absorption field must be finite and positive";
  }
  if (this->HasDField())
  {
    if (static_cast<std::int64_t>(this->DField.size()) != n)
    {
      return "the diffusion-coefficient field does not have one value per point";
    }
    if (const std::int64_t bad = CountBad(this->DField))
    {
      os << bad << " points have a negative or non-finite diffusion coefficient";
      return os.str();
    }
  }
  else if (!(std::isfinite(this->DConstant) && this->DConstant >= 0.0))
  {
    os << "the diffusion coefficient is " << this->DConstant << "; it must be finite and >= 0";
    return os.str();
  }
  switch (this->AbsorptionKind)
  {
    case Absorption::Constant:
      if (!(std::isfinite(this->KaConstant) && this->KaConstant >= 0.0))
      {
        os << "the absorption coefficient is " << this->KaConstant
           << "; it must be finite and >= 0";
        return os.str();
      }
      break;
    case Absorption::FromAlbedo:
      if (!(this->Albedo >= 0.0 && this->Albedo <= 1.0))
      {
        os << "the albedo is " << this->Albedo << "; it must lie in [0, 1]";
        return os.str();
      }
      break;
    case Absorption::Field:
      if (static_cast<std::int64_t>(this->KaField.size()) != n)
      {
        return "the absorption field does not have one value per point";
      }
      if (const std::int64_t bad = CountBad(this->KaField))
      {
        os << bad << " points have a negative or non-finite absorption coefficient";
        return os.str();
      }
      break;
  }
  if (!this->InitialFluence.empty())
  {
    if (static_cast<std::int64_t>(this->InitialFluence.size()) != n)
    {
      return "the initial fluence does not have one value per point";
    }
    if (const std::int64_t bad = CountBad(this->InitialFluence))
    {
      os << bad << " points have a negative or non-finite initial fluence";
      return os.str();
    }
  }
  for (std::size_t s = 0; s < this->Sources.size(); ++s)
  {
    const SourceVoxel& v = this->Sources[s];
    if (v.Index < 0 || v.Index >= n)
    {
      return "a source voxel lies outside the grid";
    }
    if (s > 0 && v.Index <= this->Sources[s - 1].Index)
    {
      return "source voxels must be sorted by index without repeats";
    }
    if (!(std::isfinite(v.Rate) && v.Rate >= 0.0))
    {
      return "a source rate is negative or not finite";
    }
  }
  return std::string();
}

double Problem::StabilityLimit() const
{
  const int lo[3] = { 0, 0, 0 };
  return this->StabilityLimit(lo, this->Dims);
}

double Problem::StabilityLimit(const int lo[3], const int hi[3]) const
{
  const int nx = this->Dims[0], ny = this->Dims[1], nz = this->Dims[2];
  const double c[3] = { this->InverseSpacingSquared(0), this->InverseSpacingSquared(1),
    this->InverseSpacingSquared(2) };
  const bool vacuum = this->BoundaryKind == Boundary::Vacuum;
  double worst = 0.0;
  if (!this->HasDField())
  {
    // Every interior point has two faces per axis; boundary points have as many in vacuum.
    for (int a = 0; a < 3; ++a)
    {
      const int n = this->Dims[a];
      const double faces = (vacuum || n > 2) ? 2.0 : (n == 2 ? 1.0 : 0.0);
      worst += faces * c[a] * this->DConstant;
    }
  }
  else
  {
    const std::int64_t sy = nx, sz = static_cast<std::int64_t>(nx) * ny;
    const int n[3] = { nx, ny, nz };
    const std::int64_t stride[3] = { 1, sy, sz };
    for (int k = lo[2]; k < hi[2]; ++k)
    {
      for (int j = lo[1]; j < hi[1]; ++j)
      {
        for (int i = lo[0]; i < hi[0]; ++i)
        {
          const int idx[3] = { i, j, k };
          const std::int64_t p = i + j * sy + k * sz;
          const double dp = this->DField[p];
          double sum = 0.0;
          for (int a = 0; a < 3; ++a)
          {
            if (n[a] < 2)
            {
              continue;
            }
            double faces = 0.0;
            if (idx[a] > 0)
            {
              faces += FaceD(dp, this->DField[p - stride[a]]);
            }
            else if (vacuum)
            {
              faces += dp;
            }
            if (idx[a] < n[a] - 1)
            {
              faces += FaceD(dp, this->DField[p + stride[a]]);
            }
            else if (vacuum)
            {
              faces += dp;
            }
            sum += faces * c[a];
          }
          worst = std::max(worst, sum);
        }
      }
    }
    worst *= this->DFieldScale; // the faces are homogeneous of degree 1 in D
  }
  return worst > 0.0 ? 1.0 / worst : std::numeric_limits<double>::infinity();
}

} // namespace ld
