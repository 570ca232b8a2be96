// SPDX-License-Identifier: BSD-3-Clause
// The step kernel chosen by measurement (ldStepTuning.h): the text form of a choice, the
// cache file's round trip, a corrupt and an unwritable cache, the precedence of SetKernelShape
// over LD_STEP_KERNEL over the cache over a measurement, and that the chosen kernel gives the
// bits of every candidate it was chosen from. No timing is judged: which kernel wins is the
// machine's business.
#include "ldOpenCLSolver.h"
#include "ldStepTuning.h"
#include "ldTestUtilities.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkLightDiffusion.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkStringArray.h"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace
{
int Failures = 0;

void Expect(bool ok, const std::string& what)
{
  std::printf("%s: %s\n", ok ? "ok" : "FAILED", what.c_str());
  Failures += ok ? 0 : 1;
}

std::string ReadAll(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteAll(const std::string& path, const std::string& text)
{
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

// A 40 x 24 x 20 grid (wider than a vector of 16, so that every layout can run) with a D
// field, a constant Ka and a source: small enough that a measurement takes milliseconds.
ld::Problem SmallProblem()
{
  ld::Problem p;
  p.Dims[0] = 40;
  p.Dims[1] = 24;
  p.Dims[2] = 20;
  p.Spacing[0] = p.Spacing[1] = p.Spacing[2] = 1.0;
  p.DConstant = 0.7;
  p.DField.resize(static_cast<std::size_t>(p.NumberOfPoints()));
  for (std::size_t i = 0; i < p.DField.size(); ++i)
  {
    p.DField[i] = static_cast<float>(0.6 + 0.3 * std::sin(0.37 * static_cast<double>(i)));
  }
  p.AbsorptionKind = ld::Absorption::Constant;
  p.KaConstant = 0.01;
  p.Sources.push_back({ 20 + 40 * (12 + 24 * 10), 1.0 });
  return p;
}

// Runs 30 steps with the shape and the fused kernel's steps; the fluence in phi.
bool Run(ld::OpenCLSolver& cl, const ld::Problem& p, std::vector<float>& phi)
{
  ld::RunOptions options;
  options.Iterations = 30;
  options.CheckInterval = 30;
  ld::RunResult result;
  phi.assign(static_cast<std::size_t>(p.NumberOfPoints()), 0.0f);
  return cl.Configure("", ld::OpenCLSolver::Precision::Single) &&
    cl.SetProblem(p, 0.9 * p.StabilityLimit()) && cl.Advance(options, result) &&
    cl.GetFluence(phi.data());
}

void TestChoiceText()
{
  for (const char* text : { "points", "split", "vector", "fused", "fused:3", "fused:4:32", "faces",
         "faces:2", "faces:3:16" })
  {
    ld::StepChoice c;
    Expect(ld::StepChoice::Parse(text, c) && c.ToString() == text,
      std::string("\"") + text + "\" parses and prints back");
  }
  for (const char* text : { "", "fast", "fused:1", "fused:3:x", "fused:3:8:2", "vector:2",
         "fused:-2", "Fused", "faces:1", "faces:3:8:2" })
  {
    ld::StepChoice c;
    Expect(!ld::StepChoice::Parse(text, c), std::string("\"") + text + "\" is refused");
  }
}

void TestCacheFile(const std::string& path)
{
  std::remove(path.c_str());
  ld::StepTuning::ClearMemory();
  ld::StepChoice a, b, got;
  ld::StepChoice::Parse("fused:4:16", a);
  ld::StepChoice::Parse("vector", b);
  std::string error;
  Expect(ld::StepTuning::Store("device A | options", a, error), "a choice is stored: " + error);
  Expect(ld::StepTuning::Store("device B\twith a tab", b, error), "a second one is stored");
  ld::StepTuning::ClearMemory();
  Expect(ld::StepTuning::Lookup("device A | options", got) && got == a,
    "the first is read back from the file");
  Expect(ld::StepTuning::Lookup("device B\twith a tab", got) && got == b,
    "the second too (a tab in the key does not break the line)");
  Expect(!ld::StepTuning::Lookup("device C", got), "an unknown key is not found");
  Expect(ReadAll(path).find("device A | options\tfused:4:16\n") != std::string::npos,
    "the file holds key<TAB>choice lines");

  // Garbage around one valid line: the valid line is found, the rest ignored, and the next
  // store rewrites the file clean.
  WriteAll(path, std::string("\x01\x02\xff garbage\nno tab here\nkey X\tnonsense\n") +
      "key Y\tsplit\n\tpoints\nkey Z\tfused:1\n" + std::string(3, '\0') + "\n");
  ld::StepTuning::ClearMemory();
  Expect(!ld::StepTuning::Lookup("key X", got), "a line with a bad choice is ignored");
  Expect(!ld::StepTuning::Lookup("key Z", got), "an out-of-range fused choice is ignored");
  Expect(ld::StepTuning::Lookup("key Y", got) && got.ToString() == "split",
    "a valid line among garbage is found");
  Expect(ld::StepTuning::Store("key W", b, error), "storing over a corrupt file works");
  const std::string clean = ReadAll(path);
  Expect(clean == "key W\tvector\nkey Y\tsplit\n", "the corrupt lines are gone: \"" + clean + "\"");
}

void TestUnwritable(const ld::Problem& p, const std::string& cacheFile)
{
  setenv(ld::StepTuning::CacheVariable, "/proc/no-such-dir/step-kernels.txt", 1);
  ld::StepTuning::ClearMemory();
  ld::StepChoice c, got;
  ld::StepChoice::Parse("points", c);
  std::string error;
  Expect(!ld::StepTuning::Store("key", c, error) && !error.empty(),
    "an unwritable cache is reported: " + error);
  Expect(ld::StepTuning::Lookup("key", got) && got == c, "the choice still holds for the process");
  ld::StepTuning::ClearMemory();
  ld::OpenCLSolver cl;
  std::vector<float> phi;
  Expect(Run(cl, p, phi) && cl.GetStepKernelOrigin() == "measured",
    "a solver measures and runs with an unwritable cache: " + cl.GetError());
  setenv(ld::StepTuning::CacheVariable, cacheFile.c_str(), 1);
}

void TestPrecedenceAndBits(const ld::Problem& p, const std::string& path)
{
  std::remove(path.c_str());
  ld::StepTuning::ClearMemory();
  unsetenv(ld::StepTuning::OverrideVariable);
  ld::OpenCLSolver measured;
  std::vector<float> phiChosen;
  Expect(Run(measured, p, phiChosen) && measured.GetStepKernelOrigin() == "measured",
    "the first automatic run measures: " + measured.GetError());
  const auto candidates = measured.GetStepKernelMeasurements();
  Expect(candidates.size() >= 3, "it timed several candidates");
  // A D field on a CPU device: the fused kernel with stored faces is among them.
  bool faces = false;
  for (const auto& m : candidates)
  {
    faces = faces || m.first.compare(0, 5, "faces") == 0;
  }
  Expect(faces || measured.GetContext().GetDevice().IsGPU, "the stored-faces kernel was timed");
  const std::string key = measured.GetStepKernelKey();
  Expect(ReadAll(path).find(key + "\t") != std::string::npos, "and stored its choice");

  // Every candidate gives the chosen kernel's bits.
  for (const auto& m : candidates)
  {
    ld::StepChoice c;
    ld::StepChoice::Parse(m.first, c);
    ld::OpenCLSolver cl;
    cl.SetKernelShape(static_cast<ld::OpenCLSolver::KernelShape>(c.Shape));
    cl.SetFusedTile(c.Rows, 0, c.Steps);
    std::vector<float> phi;
    const bool ran = Run(cl, p, phi);
    Expect(ran && cl.GetStepKernelOrigin() == "requested" &&
        std::memcmp(phi.data(), phiChosen.data(), phi.size() * sizeof(float)) == 0,
      "candidate " + m.first + " (" + cl.GetStepKernelChoice() + ") gives the bits of the choice " +
        measured.GetStepKernelChoice());
  }

  // The cache, then the environment, then SetKernelShape win.
  WriteAll(path, key + "\tpoints\n");
  ld::StepTuning::ClearMemory();
  ld::OpenCLSolver cached;
  std::vector<float> phi;
  Expect(Run(cached, p, phi) && cached.GetStepKernelOrigin() == "cache" &&
      std::string(cached.GetStepKernelName()) == "points",
    "a cached choice is taken without measuring");
  setenv(ld::StepTuning::OverrideVariable, "vector", 1);
  ld::OpenCLSolver env;
  Expect(Run(env, p, phi) && env.GetStepKernelOrigin() == "environment" &&
      std::string(env.GetStepKernelName()) == "vector",
    "LD_STEP_KERNEL wins over the cache");
  ld::OpenCLSolver requested;
  requested.SetKernelShape(ld::OpenCLSolver::KernelShape::Split);
  Expect(Run(requested, p, phi) && requested.GetStepKernelOrigin() == "requested" &&
      std::string(requested.GetStepKernelName()) == "split",
    "SetKernelShape wins over LD_STEP_KERNEL");
  setenv(ld::StepTuning::OverrideVariable, "fastest", 1);
  ld::OpenCLSolver bad;
  const bool ran = Run(bad, p, phi);
  Expect(!ran && bad.GetError().find("LD_STEP_KERNEL") != std::string::npos,
    "a bad LD_STEP_KERNEL fails with its name: " + bad.GetError());
  unsetenv(ld::StepTuning::OverrideVariable);
}

// The filter: StepKernel reaches the solver, the field data names the kernel that ran and how
// it was chosen, and a bad value is an error.
void TestFilter()
{
  vtkSmartPointer<vtkImageData> image = ldtest::TubeVolume();
  vtkNew<vtkPolyData> seeds;
  vtkNew<vtkPoints> points;
  points->InsertNextPoint(12.0, 11.0, 14.0);
  seeds->SetPoints(points);
  vtkNew<vtkLightDiffusion> filter;
  vtkNew<ldtest::MessageObserver> observer;
  filter->AddObserver(vtkCommand::ErrorEvent, observer);
  filter->SetInputData(image);
  filter->SetSourceData(seeds);
  filter->SetNumberOfIterations(20);
  auto kernelOf = [&]() -> std::string {
    vtkImageData* out = filter->GetOutput();
    auto* a = vtkStringArray::SafeDownCast(
      out->GetFieldData()->GetAbstractArray("LightDiffusionStepKernel"));
    return a && a->GetNumberOfValues() == 1 ? a->GetValue(0) : std::string("(none)");
  };
  std::vector<std::vector<float>> results;
  for (const char* kernel : { "", "vector", "fused:2:8", "points" })
  {
    filter->SetStepKernel(kernel);
    filter->Update();
    const std::string ran = kernelOf();
    const std::string want = kernel[0] ? std::string(kernel) : std::string();
    Expect(kernel[0] ? ran.compare(0, want.size() + 12, want + " (requested)") == 0 &&
          ran.size() == want.size() + 12
                     : ran.find(" (measured)") != std::string::npos ||
          ran.find(" (cache)") != std::string::npos,
      std::string("StepKernel \"") + kernel + "\": field data says " + ran);
    vtkDataArray* phi = filter->GetOutput()->GetPointData()->GetArray("Fluence");
    std::vector<float> v(phi ? static_cast<std::size_t>(phi->GetNumberOfTuples()) : 0);
    for (std::size_t i = 0; i < v.size(); ++i)
    {
      v[i] = static_cast<float>(phi->GetTuple1(static_cast<vtkIdType>(i)));
    }
    results.push_back(v);
    Expect(!v.empty() && v == results.front(),
      std::string("StepKernel \"") + kernel + "\" gives the automatic choice's bits");
  }
  observer->Clear();
  filter->SetStepKernel("fastest");
  filter->Update();
  Expect(observer->ErrorContains("StepKernel \"fastest\""), "a bad StepKernel is an error");
}
}

// The stored faces are a candidate only where they fit beside the state: under a memory limit
// with room for one more field but not their three, the measurement leaves them out and the
// solver holds no more than the limit.
void TestFacesMemory(const ld::Problem& p, const std::string& path)
{
  setenv(ld::StepTuning::CacheVariable, "off", 1);
  ld::StepTuning::ClearMemory();
  const std::uint64_t n = static_cast<std::uint64_t>(p.NumberOfPoints());
  // Single precision: two fluence buffers and D, and each source's index and increment.
  const std::uint64_t state = 3 * n * sizeof(float) + p.Sources.size() * (8 + sizeof(float));
  ld::OpenCLSolver tight;
  tight.SetMemoryLimit(state + n * sizeof(float));
  std::vector<float> phi;
  bool faces = false;
  const bool ran = Run(tight, p, phi);
  for (const auto& m : tight.GetStepKernelMeasurements())
  {
    faces = faces || m.first.compare(0, 5, "faces") == 0;
  }
  Expect(ran && tight.GetStepKernelOrigin() == "measured" && !faces &&
      std::string(tight.GetStepKernelName()) != "faces" &&
      static_cast<std::uint64_t>(tight.GetStateBytes()) <= state + n * sizeof(float),
    "no stored faces where they do not fit the memory limit (" + tight.GetStepKernelChoice() +
      ", " + std::to_string(tight.GetStateBytes()) + " bytes held)");
  ld::StepTuning::ClearMemory();
  setenv(ld::StepTuning::CacheVariable, path.c_str(), 1);
}

int TestLightDiffusionTuning(int, char*[])
{
  const std::string path = std::string(LD_BINARY_DIR) + "/TestLightDiffusionTuning-cache.txt";
  setenv(ld::StepTuning::CacheVariable, path.c_str(), 1);
  Expect(ld::StepTuning::CachePath() == path, "LD_STEP_KERNEL_CACHE names the cache");
  setenv(ld::StepTuning::CacheVariable, "off", 1);
  Expect(ld::StepTuning::CachePath().empty(), "LD_STEP_KERNEL_CACHE=off: no file");
  setenv(ld::StepTuning::CacheVariable, path.c_str(), 1);
  TestChoiceText();
  TestCacheFile(path);

  std::vector<ld::OpenCLDeviceInfo> devices;
  std::string why;
  if (!ld::OpenCLContext::ListDevices(devices, why))
  {
    std::printf("OpenCL parts skipped: %s\n", why.c_str());
    return Failures == 0 ? ldtest::Skip : 1;
  }
  const ld::Problem p = SmallProblem();
  TestUnwritable(p, path);
  TestPrecedenceAndBits(p, path);
  TestFacesMemory(p, path);
  std::remove(path.c_str());
  ld::StepTuning::ClearMemory();
  TestFilter();
  std::remove(path.c_str());
  return Failures == 0 ? 0 : 1;
}
