// SPDX-License-Identifier: BSD-3-Clause
#include "ldMediumBuilder.h"

#include "ldMedium.h"
#include "ldProblem.h"
#include "ldSettings.h"
#include "ldTransferFunction.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace ld
{

namespace
{
bool IsFiniteNonNegative(double v)
{
  return std::isfinite(v) && v >= 0.0;
}

std::string AbsorptionCoefficientMessage(double ka)
{
  std::ostringstream os;
  os << "AbsorptionCoefficient is " << Settings::Number(ka) << "; it must be finite and >= 0.";
  return os.str();
}
}

std::string MediumBuilder::Build(const Settings& settings, const double* scalars,
  const SeedIndices& seeds, PointField& d, PointField& ka, Problem& problem, Choice& choice)
{
  if (settings.DiffusionMode != Settings::DiffusionTransferFunction &&
    settings.DiffusionMode != Settings::DiffusionArray &&
    !IsFiniteNonNegative(settings.DiffusionCoefficient))
  {
    std::ostringstream os;
    os << "DiffusionCoefficient is " << Settings::Number(settings.DiffusionCoefficient)
       << "; it must be finite and >= 0.";
    return os.str();
  }
  choice.GradientContrast = settings.GradientContrast;
  if (settings.DiffusionMode == Settings::DiffusionGradient && settings.GradientContrast == 0.0)
  {
    // In the scalars' own units, whatever they are (HU, 0-255, 0-1); a constant image has no
    // gradient, and any kappa then gives D = D0.
    const double typical = Medium::TypicalGradient(scalars, problem.Dims, problem.Spacing);
    choice.GradientContrast = typical > 0.0 ? typical : 1.0;
  }
  if (settings.UsesAutomaticMedium())
  {
    const std::string error = ChooseAutomatically(settings, scalars, seeds, problem, choice);
    if (!error.empty())
    {
      return error;
    }
  }
  const std::string error = BuildDiffusion(settings, scalars, d, problem, choice);
  return error.empty() ? BuildAbsorption(settings, scalars, ka, problem, choice) : error;
}

std::string MediumBuilder::ChooseAutomatically(const Settings& settings, const double* scalars,
  const SeedIndices& seeds, const Problem& problem, Choice& choice)
{
  if (seeds.empty())
  {
    return "AutomaticContrast and AutomaticAbsorption read the data around the seeds: "
           "connect seed points.";
  }
  AutoContrast::Estimate est;
  if (!AutoContrast::Choose(scalars, problem.Dims, problem.Spacing, seeds, settings.AutomaticRadius,
        settings.SourceRadius, est))
  {
    return "The automatic contrast found no seed inside the image, or no gradient "
           "around the seeds (a constant image): set GradientContrast by hand.";
  }
  if (settings.AutomaticContrast && settings.DiffusionMode == Settings::DiffusionGradient)
  {
    choice.GradientContrast = est.Kappa;
  }
  // Only the estimates the filter reports: the others keep the caller's values.
  choice.Estimate.SeedValue = est.SeedValue;
  choice.Estimate.EdgeValue = est.EdgeValue;
  choice.Estimate.Window = est.Window;
  choice.Estimate.NoiseGradient = est.NoiseGradient;
  choice.Estimate.EdgeGradient = est.EdgeGradient;
  return std::string();
}

std::string MediumBuilder::BuildDiffusion(const Settings& settings, const double* scalars,
  PointField& d, Problem& problem, const Choice& choice)
{
  std::ostringstream os;
  switch (settings.DiffusionMode)
  {
    case Settings::DiffusionConstant:
      problem.DConstant = settings.DiffusionCoefficient;
      break;
    case Settings::DiffusionGradient:
      if (!(std::isfinite(settings.GradientContrast) && settings.GradientContrast >= 0.0))
      {
        os << "GradientContrast is " << Settings::Number(settings.GradientContrast)
           << "; it must be finite and > 0, or 0 to take the image's median gradient.";
        break;
      }
      // D0 / (1 + ...) as float values times the double DFieldScale: D0 beyond float's range
      // (or near its ends) stays representable; a power of two, so ordinary D keep their bits.
      problem.DFieldScale = Problem::PowerOfTwo(settings.DiffusionCoefficient);
      Medium::EdgeStopping(scalars, problem.Dims, problem.Spacing,
        settings.DiffusionCoefficient / problem.DFieldScale, choice.GradientContrast,
        problem.DField);
      break;
    case Settings::DiffusionTransferFunction:
    {
      TransferFunction tf = settings.DiffusionTF;
      const std::string msg = tf.Prepare("diffusion");
      if (!msg.empty())
      {
        os << "Cannot map the scalars to D: " << msg << ".";
        break;
      }
      Medium::Map(scalars, problem.NumberOfPoints(), tf, problem.DField);
      break;
    }
    case Settings::DiffusionArray:
      return TakeField(
        d, Settings::InputDiffusion, "diffusion coefficient", problem.DField, &problem.DFieldScale);
    default:
      os << "Unknown DiffusionMode " << settings.DiffusionMode << ".";
  }
  return os.str();
}

std::string MediumBuilder::BuildAbsorption(const Settings& settings, const double* scalars,
  PointField& ka, Problem& problem, const Choice& choice)
{
  const double ka0 = settings.AbsorptionCoefficient;
  std::ostringstream os;
  if (settings.AutomaticAbsorption)
  {
    if (!IsFiniteNonNegative(ka0))
    {
      return AbsorptionCoefficientMessage(ka0);
    }
    const double* h = problem.Spacing;
    const double hmin = std::min({ h[0], h[1], h[2] });
    problem.AbsorptionKind = Absorption::Field;
    // In double, held as float values times KaFieldScale (see BuildDiffusion): 10 D0 / h^2
    // leaves float's range long before D0 or h do.
    const double outside = std::max(ka0, 10.0 * settings.DiffusionCoefficient / (hmin * hmin));
    problem.KaFieldScale = Problem::PowerOfTwo(outside);
    AutoContrast::Absorption(scalars, problem.Dims, choice.Estimate, ka0 / problem.KaFieldScale,
      outside / problem.KaFieldScale, problem.KaField);
    return std::string();
  }
  switch (settings.AbsorptionMode)
  {
    case Settings::AbsorptionAlbedo:
      if (!(settings.Albedo >= 0.0 && settings.Albedo <= 1.0))
      {
        os << "Albedo is " << Settings::Number(settings.Albedo) << "; it must lie in [0, 1].";
        break;
      }
      problem.AbsorptionKind = Absorption::FromAlbedo;
      problem.Albedo = settings.Albedo;
      break;
    case Settings::AbsorptionConstant:
      if (!IsFiniteNonNegative(ka0))
      {
        return AbsorptionCoefficientMessage(ka0);
      }
      problem.AbsorptionKind = Absorption::Constant;
      problem.KaConstant = ka0;
      break;
    case Settings::AbsorptionTransferFunction:
    {
      TransferFunction tf = settings.AbsorptionTF;
      const std::string msg = tf.Prepare("absorption");
      if (!msg.empty())
      {
        os << "Cannot map the scalars to Ka: " << msg << ".";
        break;
      }
      problem.AbsorptionKind = Absorption::Field;
      Medium::Map(scalars, problem.NumberOfPoints(), tf, problem.KaField);
      break;
    }
    case Settings::AbsorptionArray:
      problem.AbsorptionKind = Absorption::Field;
      return TakeField(ka, Settings::InputAbsorption, "absorption coefficient", problem.KaField,
        &problem.KaFieldScale);
    default:
      os << "Unknown AbsorptionMode " << settings.AbsorptionMode << ".";
  }
  return os.str();
}

std::string MediumBuilder::TakeField(
  PointField& field, int index, const char* what, std::vector<float>& out, double* scale)
{
  std::ostringstream os;
  if (!field.Selected)
  {
    os << "No point array selected for " << what << " (input array " << index << ").";
  }
  else if (!field.Usable)
  {
    os << "The " << what << " array \"" << field.Name
       << "\" must be a single-component point array of the image.";
  }
  else if (field.Invalid > 0)
  {
    os << "The " << what << " array \"" << field.Name << "\" has " << field.Invalid
       << " negative or non-finite values.";
  }
  else if (field.Lost > 0)
  {
    // Flushing them would change the medium (D = 1e-23 next to Ka = 1e18 still matters).
    os << "The " << what << " array \"" << field.Name << "\" spans " << Settings::Number(field.Smallest)
       << " to " << Settings::Number(field.Largest) << ": " << field.Lost
       << " values lie more than float's range (1e38) below the largest, and the medium is held "
          "in float; clip the smallest to 0 or the largest down, if that is what you mean.";
  }
  else if (!scale && field.Largest > std::numeric_limits<float>::max())
  {
    // Held without a scale (the initial fluence): the values must fit float as they are.
    os << "The " << what << " array \"" << field.Name << "\" holds values up to "
       << Settings::Number(field.Largest)
       << ", beyond float's range (3.4e38); the problem is linear in them: divide them by a "
          "constant and multiply the result by it.";
  }
  else
  {
    out = std::move(field.Values);
    if (scale)
    {
      *scale = field.Scale;
    }
  }
  return os.str();
}

} // namespace ld
