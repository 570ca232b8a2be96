// SPDX-License-Identifier: BSD-3-Clause
#include "ldSettings.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace ld
{

namespace
{
int AutomaticIterations(const int dims[3])
{
  const double half = 0.5 * std::max({ dims[0], dims[1], dims[2] });
  return static_cast<int>(std::min(1e8, std::max(100.0, std::ceil(half * half))));
}
}

std::string Settings::Number(double v)
{
  std::ostringstream os;
  for (int digits = 6; digits <= 17; ++digits)
  {
    os.str(std::string());
    os << std::setprecision(digits) << v;
    std::istringstream back(os.str());
    double read = 0.0;
    if (!std::isfinite(v) || ((back >> read) && read == v))
    {
      break;
    }
  }
  return os.str();
}

namespace
{
// "Name is v; it must be one of ..." for an enumeration outside [0, count).
bool Choice(std::ostringstream& os, const char* name, int value, int count, const char* values)
{
  if (value >= 0 && value < count)
  {
    return true;
  }
  os << name << " is " << value << "; it must be " << values << ".";
  return false;
}
}

std::string Settings::CheckChoices() const
{
  std::ostringstream os;
  const bool chosen = Choice(os, "Backend", this->Backend, 2, "0 (OpenCL) or 1 (C++ reference)") &&
    Choice(os, "Precision", this->Precision, 3, "0 (single), 1 (double) or 2 (half storage)") &&
    Choice(os, "DiffusionMode", this->DiffusionMode, 4,
      "0 (constant), 1 (gradient), 2 (transfer function) or 3 (array)") &&
    Choice(os, "AbsorptionMode", this->AbsorptionMode, 4,
      "0 (albedo), 1 (constant), 2 (transfer function) or 3 (array)") &&
    Choice(os, "EmissionMode", this->EmissionMode, 2, "0 (continuous) or 1 (impulse)") &&
    Choice(os, "TimeStepMode", this->TimeStepMode, 2, "0 (fraction of the limit) or 1 (explicit)") &&
    Choice(os, "Solver", this->Solver, 2, "0 (time stepping) or 1 (steady state)") &&
    Choice(os, "Preconditioner", this->Preconditioner, 2, "0 (Jacobi) or 1 (multigrid)") &&
    Choice(os, "BoundaryCondition", this->BoundaryCondition, 2, "0 (vacuum) or 1 (reflective)");
  if (!chosen)
  {
    return os.str();
  }
  if (std::isnan(this->DeviceMemoryLimit) || this->DeviceMemoryLimit < 0.0)
  {
    os << "DeviceMemoryLimit is " << Number(this->DeviceMemoryLimit)
       << "; it must be >= 0 MiB (0 or inf: the device's own limits).";
  }
  else if (this->DiffusionMode == DiffusionTransferFunction && this->DiffusionTFOddValues)
  {
    os << "DiffusionTransferFunction has " << this->DiffusionTFOddValues
       << " values; it takes (scalar, D) pairs, so the count must be even: give the D of the "
          "last scalar, or remove that scalar.";
  }
  else if (this->AbsorptionMode == AbsorptionTransferFunction && !this->AutomaticAbsorption &&
    this->AbsorptionTFOddValues)
  {
    os << "AbsorptionTransferFunction has " << this->AbsorptionTFOddValues
       << " values; it takes (scalar, Ka) pairs, so the count must be even: give the Ka of the "
          "last scalar, or remove that scalar.";
  }
  else if (this->ComputeBrightness &&
    !(std::isfinite(this->BrightnessDecades) && this->BrightnessDecades > 0.0))
  {
    os << "BrightnessDecades is " << Number(this->BrightnessDecades)
       << "; it must be finite and > 0.";
  }
  else if (this->AbsorptionMode == AbsorptionAlbedo && !this->AutomaticAbsorption &&
    !(this->Albedo >= 0.0 && this->Albedo <= 1.0))
  {
    os << "Albedo is " << Number(this->Albedo) << "; it must lie in [0, 1].";
  }
  else if (this->ResolutionFactor < 1 || this->ResolutionFactor > 8)
  {
    os << "ResolutionFactor is " << this->ResolutionFactor
       << "; it must lie in [1, 8] (1: the input grid, 2: a grid coarser by 2 per axis, ...).";
  }
  return os.str();
}

unsigned long long Settings::DeviceMemoryBytes() const
{
  const double bytes = this->DeviceMemoryLimit * 1024.0 * 1024.0;
  if (!(bytes > 0.0) || !(bytes < 18446744073709551615.0))
  {
    return 0; // 0, inf, beyond 64 bits (NaN and negative are refused by CheckChoices)
  }
  return static_cast<unsigned long long>(std::max(1.0, bytes));
}

bool Settings::UsesInputArray(int index) const
{
  switch (index)
  {
    case InputScalars:
      return this->DiffusionMode == DiffusionGradient ||
        this->DiffusionMode == DiffusionTransferFunction || this->AutomaticAbsorption ||
        this->AbsorptionMode == AbsorptionTransferFunction;
    case InputDiffusion:
      return this->DiffusionMode == DiffusionArray;
    case InputAbsorption:
      return this->AbsorptionMode == AbsorptionArray;
    case InputInitialFluence:
      return this->UseInitialFluence;
    default:
      return false;
  }
}

bool Settings::UsesAutomaticMedium() const
{
  return (this->AutomaticContrast && this->DiffusionMode == DiffusionGradient) ||
    this->AutomaticAbsorption;
}

bool Settings::IsTimed() const
{
  return this->IterationsPerTimeStep > 0 && this->Solver == SolverTimeStepping;
}

std::string Settings::CheckRegion() const
{
  std::ostringstream os;
  if (!(std::isfinite(this->RegionThreshold) && this->RegionThreshold >= 0.0 &&
        this->RegionThreshold <= 1.0))
  {
    os << "RegionThreshold is " << Number(this->RegionThreshold)
       << "; it must lie in (0, 1] (or be 0: no region).";
  }
  else if (this->RegionScale < 0 || this->RegionScale > 2)
  {
    os << "RegionScale is " << this->RegionScale
       << "; it must be 0 (linear), 1 (logarithmic) or 2 (local).";
  }
  else if (!(std::isfinite(this->RegionDecay) && this->RegionDecay > 0.0))
  {
    os << "RegionDecay is " << Number(this->RegionDecay) << "; it must be finite and > 0.";
  }
  else if (this->RegionRelays < 0 || this->RegionRelays > MaxRegionRelays)
  {
    os << "RegionRelays is " << this->RegionRelays << "; it must lie in [0, " << MaxRegionRelays
       << "].";
  }
  else if (!(std::isfinite(this->RegionDecades) && this->RegionDecades > 0.0))
  {
    os << "RegionDecades is " << Number(this->RegionDecades) << "; it must be finite and > 0.";
  }
  else if (!(std::isfinite(this->AutomaticRadius) && this->AutomaticRadius >= 0.0))
  {
    os << "AutomaticRadius is " << Number(this->AutomaticRadius)
       << "; it must be finite and >= 0 (0: automatic, max(12 hmin, 3 hmax)).";
  }
  return os.str();
}

std::string Settings::CheckIterations() const
{
  std::ostringstream os;
  if (this->NumberOfIterations < 0)
  {
    os << "NumberOfIterations is " << this->NumberOfIterations
       << "; it must be >= 0 (0 chooses automatically).";
  }
  else if (!(std::isfinite(this->ConvergenceTolerance) && this->ConvergenceTolerance >= 0.0) ||
    this->ConvergenceCheckInterval < 1 || this->IterationsPerTimeStep < 0)
  {
    os << "ConvergenceTolerance is " << Number(this->ConvergenceTolerance)
       << ", ConvergenceCheckInterval " << this->ConvergenceCheckInterval
       << " and IterationsPerTimeStep " << this->IterationsPerTimeStep
       << "; ConvergenceTolerance must be finite and >= 0, ConvergenceCheckInterval >= 1 "
          "and IterationsPerTimeStep >= 0.";
  }
  return os.str();
}

std::string Settings::CheckDistributed() const
{
  if (this->ResolutionFactor > 1 || this->RegionThreshold > 0.0 || this->AutomaticContrast ||
    this->AutomaticAbsorption)
  {
    return "On several ranks, ResolutionFactor must be 1 and RegionThreshold, AutomaticContrast "
           "and AutomaticAbsorption off (coarse grids, regions and the automatic medium are "
           "computed on one process): change them, or run serially.";
  }
  if (this->DiffusionMode == DiffusionGradient && this->GradientContrast == 0.0)
  {
    return "On several ranks, set GradientContrast (> 0): its automatic value (0), the image's "
           "median gradient, is computed on one process.";
  }
  if (this->Precision == PrecisionHalf && this->Backend == BackendOpenCL)
  {
    return "Precision = Half is not supported on several ranks yet: use Single.";
  }
  return std::string();
}

int Settings::Iterations(const int dims[3]) const
{
  return this->NumberOfIterations > 0 ? this->NumberOfIterations : AutomaticIterations(dims);
}

int Settings::SteadyIterations(const int dims[3]) const
{
  const int largest = std::max({ dims[0], dims[1], dims[2] });
  return this->NumberOfIterations > 0 ? this->NumberOfIterations : std::max(200, 20 * largest);
}

double Settings::SteadyTolerance() const
{
  return this->ConvergenceTolerance > 0.0 ? this->ConvergenceTolerance : 1e-6;
}

long long Settings::NumberOfTimeSteps(const int dims[3]) const
{
  if (!this->IsTimed())
  {
    return 0;
  }
  // 0, n, 2n, ... below the last iteration, and the last one.
  const long long last = this->Iterations(dims);
  const long long n = this->IterationsPerTimeStep;
  return (last + n - 1) / n + 1;
}

std::string Settings::CheckTimeSteps(const int dims[3]) const
{
  const long long count = this->NumberOfTimeSteps(dims);
  if (count <= MaximumTimeSteps)
  {
    return std::string();
  }
  const long long last = this->Iterations(dims);
  const long long least = (last + MaximumTimeSteps - 2) / (MaximumTimeSteps - 1);
  std::ostringstream os;
  os << "IterationsPerTimeStep = " << this->IterationsPerTimeStep << " with " << last
     << " iterations would advertise " << count << " time steps; at most " << MaximumTimeSteps
     << " are allowed (every pipeline update copies the list): raise IterationsPerTimeStep to at "
        "least "
     << least << ", lower NumberOfIterations, or set IterationsPerTimeStep to 0 (no time steps).";
  return os.str();
}

std::vector<double> Settings::TimeSteps(const int dims[3]) const
{
  std::vector<double> steps;
  if (!this->IsTimed() || !this->CheckTimeSteps(dims).empty())
  {
    return steps;
  }
  const int last = this->Iterations(dims);
  for (long long it = 0; it < last; it += this->IterationsPerTimeStep)
  {
    steps.push_back(static_cast<double>(it));
  }
  steps.push_back(static_cast<double>(last));
  return steps;
}

std::string Settings::ChooseTimeStep(double limit, double& dt) const
{
  std::ostringstream os;
  if (this->TimeStepMode == TimeStepModeExplicit)
  {
    if (!(std::isfinite(this->TimeStep) && this->TimeStep > 0.0))
    {
      os << "TimeStep is " << Number(this->TimeStep) << "; it must be finite and > 0.";
    }
    else if (this->TimeStep > limit)
    {
      // All digits: the user compares this limit with the step they typed.
      os << std::setprecision(17) << "The time step " << this->TimeStep
         << " exceeds the stability limit " << limit
         << " of this medium and spacing; FTCS would be unstable. Use a step <= " << limit
         << " or the fraction-of-limit mode.";
    }
    else
    {
      dt = this->TimeStep;
    }
    return os.str();
  }
  if (!(this->TimeStepFraction > 0.0 && this->TimeStepFraction <= 1.0))
  {
    os << "TimeStepFraction is " << Number(this->TimeStepFraction) << "; it must lie in (0, 1].";
  }
  else if (!std::isfinite(limit))
  {
    os << "D is zero everywhere, so nothing can diffuse and there is no stability "
          "limit to take a fraction of; raise D or give an explicit time step.";
  }
  else
  {
    dt = this->TimeStepFraction * limit;
  }
  return os.str();
}

} // namespace ld
