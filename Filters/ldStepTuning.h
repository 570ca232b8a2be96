// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file    ldStepTuning.h
 * @brief   The OpenCL step kernel chosen by measurement: the choice, its text form, and the
 *          on-disk cache of choices per device and problem class.
 *
 * The step kernels give the same bits at every point, so the choice between them is one of
 * speed only, and the fastest depends on the device (vector width, caches, threads) more than
 * any rule written on one machine can say. OpenCLStepper times the candidates once per device
 * and problem class and keeps the winner here, so that later runs (in this process or the
 * next) start at once.
 *
 * The cache is a text file of "key<TAB>choice" lines: LD_STEP_KERNEL_CACHE names it (an empty
 * value or "off": no file, choices are kept for the process only), else
 * $XDG_CACHE_HOME/LightDiffusion/step-kernels.txt, else ~/.cache/LightDiffusion/step-kernels.txt.
 * A line that does not parse is ignored (a corrupt file costs one measurement, never a wrong
 * kernel), and a file that cannot be written is not an error: the choice then holds for the
 * process.
 */
#ifndef ldStepTuning_h
#define ldStepTuning_h

#include "LightDiffusionFiltersModule.h"

#include <string>

namespace ld
{

/// A step kernel and, for the fused one, its steps per pass and tile rows (0: the rule's).
struct LIGHTDIFFUSIONFILTERS_EXPORT StepChoice
{
  /// OpenCLSolver::KernelShape's values: 1 points, 3 split, 4 vector, 5 fused, 6 fused with
  /// stored faces ("faces").
  int Shape = 0;
  int Steps = 0;
  int Rows = 0;

  /// "points", "split", "vector", "fused" or "fused:STEPS" or "fused:STEPS:ROWS", and "faces"
  /// in the three forms of "fused".
  std::string ToString() const;
  /// Parses ToString's form; false (and c unchanged) for anything else.
  static bool Parse(const std::string& text, StepChoice& c);
  bool operator==(const StepChoice& o) const
  {
    return this->Shape == o.Shape && this->Steps == o.Steps && this->Rows == o.Rows;
  }
};

namespace StepTuning
{
/// The environment variable that forces a choice (StepChoice::Parse's form) over the cache
/// and the measurement.
constexpr const char* OverrideVariable = "LD_STEP_KERNEL";
/// The environment variable that names the cache file ("" or "off": none).
constexpr const char* CacheVariable = "LD_STEP_KERNEL_CACHE";

/// The cache file's path ("" when there is none).
LIGHTDIFFUSIONFILTERS_EXPORT std::string CachePath();
/// The choice stored for key in the process's memory, else the cache file; false if none.
LIGHTDIFFUSIONFILTERS_EXPORT bool Lookup(const std::string& key, StepChoice& c);
/// Keeps the choice for the process and writes it to the cache file (replacing the key's
/// line; the file is rewritten through a temporary and a rename). False, with the reason in
/// error, when the file could not be written (the choice still holds for the process).
LIGHTDIFFUSIONFILTERS_EXPORT bool Store(const std::string& key, const StepChoice& c, std::string& error);
/// Forgets the process's choices (for tests: the next Lookup reads the file).
LIGHTDIFFUSIONFILTERS_EXPORT void ClearMemory();
/// LD_STEP_KERNEL's choice: true and c when set and valid; false when unset; when set but
/// not valid, false with the reason in error.
LIGHTDIFFUSIONFILTERS_EXPORT bool FromEnvironment(StepChoice& c, std::string& error);
}

} // namespace ld

#endif
