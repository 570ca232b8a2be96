// SPDX-License-Identifier: BSD-3-Clause
// Property-based test of vtkLightDiffusion (issue 20).
//
// Each case draws an input (every VTK numeric scalar type, 1-D/2-D/3-D and tiny extents that
// need not start at 0, tiny/huge/anisotropic spacings, origins, direction matrices), seeds (a
// vtkPolyData, vtkUnstructuredGrid or vtkStructuredGrid, inside, outside, NaN, none, many) and
// every property of the filter, including extremes (0, negative, NaN, +-Inf, 1e-300, 1e300,
// values around float's range). Every run must then be EITHER a refusal (Update fails, with at
// least one error message, and an empty output: no points, no Fluence, also after a valid run
// on the same filter object) OR a success whose Fluence is finite and >= 0 (Irradiance finite)
// and agrees with the same case on the C++ reference backend (Backend 1); a refusal on one
// backend and a result on the other is a failure.
//
// Two kinds of case:
//  * "extreme": a random valid problem with 1 to 4 properties or inputs replaced by extremes.
//    Checked as above.
//  * "equivalence": a valid problem at unit scale (the canonical one: extent from 0, origin 0,
//    identity direction) and a transformed copy that is the same discrete problem: lengths
//    (spacing, origin, seeds, SourceRadius, AutomaticRadius) times s, D times s*c, Ka times c/s,
//    GradientContrast over s, an explicit TimeStep times s/c, SourceStrength times k*c*s^(d-1)
//    (continuous) or k*s^d (impulse; d = axes with more than one point), any extent start,
//    origin and rotation. The scheme is invariant under this (dt D/h^2, dt Ka and dt q/phi are
//    unchanged), so Fluence(transformed) = k Fluence(canonical) and, in world axes,
//    Irradiance(transformed) = k c M Irradiance(canonical). A SourceRadius above 2^31 voxels
//    must act like one that covers the grid. The transformed case is checked as above and
//    against the canonical one (reference backend), which catches errors both backends share.
//    The scales are drawn so that every float-stored quantity (D, Ka, Fluence, Irradiance)
//    stays well inside float's normal range: a refusal of the transformed case is a failure.
//
// Tolerances (relative L2 over the points, after allowing one float rounding per value, since
// Fluence and Irradiance are float arrays and cannot agree to better than that):
//  * OpenCL single vs reference: 1e-4. Float FTCS rounds ~6e-8 per step; <= 300 steps give
//    ~1e-6 typically (TestLightDiffusionRandomized passes at 2e-5); 1e-4 leaves room for stiff
//    media (Ka dt >> 1) and the coarse-grid interpolation.
//  * OpenCL double vs reference: 1e-9 (both double; the remaining differences are the order
//    of operations, ~1e-13 after 300 steps).
//  * OpenCL half vs reference: 3e-2. Half storage rounds 4.9e-4 relative per step
//    (documented); over <= 300 steps that random-walks to ~1e-2. Values below 6e-8 of the
//    brightest source flush to 0 and the subnormal range above has that absolute step
//    (documented), so N steps may each lose 6e-8 of the brightest source per point: that much
//    is allowed per point, the brightest source taken in fluence units as seeds x strength /
//    voxel volume (impulse), times the time step (continuous: what one step adds).
//  * Steady state (CG to the relative residual ConvergenceTolerance, or 1e-6): the error of a
//    CG iterate is up to cond(A) times its residual, which no fixed tolerance bounds. So the
//    case is also solved on the reference to a residual of 1e-12 (at most 5000 iterations),
//    and e_ref, the distance of the reference run at the case's settings from that, measures
//    how far a solve at these settings may be from the solution. Where OpenCL and the
//    reference stop at different iterations, they must agree within precision tolerance +
//    3 e_ref + max(10 a tol, float floor), with a = e_ref / (the reference's residual), at
//    most 1e6; where they stop at the same iteration (the same CG steps), within precision
//    tolerance + float floor. The float floor is max(1e-3, 1e-6 cond(A)) for single (a float CG
//    cannot bring the error below ~16 eps cond(A); cond(A) is estimated from the stability
//    limit and the solution's Rayleigh quotient, see the code) and 1e-14 cond(A) for double.
//    Equivalent problems on the reference that stop at the same iteration run the same
//    (scale-invariant) CG steps: 1e-5 + 60 x 6e-8 cond(A).
//  * Early stops (time stepping with ConvergenceTolerance > 0): when the two runs stop at
//    different iterations, 2 |delta iterations| tol is added (each step then changes the
//    field by less than tol).
//  * Equivalent problems (reference vs reference): 1e-5. The coefficients are stored as float
//    (D, Ka fields), so the two problems differ by one float rounding (6e-8) per coefficient.
//  * Irradiance: 10 times the fluence tolerance (it is a difference of neighbouring fluences),
//    and per component 10 x tolerance x a bound on |E|: |E_a| <= 2 D max(phi) / h_a <=
//    2 max(phi) h_a / (stability limit), so that a field that is 0 on one side and rounding
//    noise on the other passes.
// The reference run is never skipped: every case is small (<= 20^3 points, <= 300 iterations
// or steps, the automatic count being 100 steps or max(200, 20 n) CG iterations there).
//
// Failure classes: silent wrong answer (OpenCL vs reference / vs equivalent problem /
// Irradiance), NaN or negative output, stale output after refusal, state leak (a known valid
// run differs after other runs on the same filter, or a time request that continues an earlier
// one differs from the same request on a fresh filter), error without message, error without
// failure (an error event, or an error from another object of the pipeline, during a run that
// succeeded), inconsistent refusal (between backends / between equivalent problems; the
// documented exceptions: half storage on OpenCL has no steady-state solver, and refuses a field
// that flushed to zero entirely, below its resolution), malformed output,
// exception; a crash or a hang (a case over LD_PROPERTY_CASE_TIMEOUT seconds) stops the run
// after printing the case and a backtrace.
//
// Runs: CI runs the default 200 cases (15-35 s on a 2-core machine). The long run, LD_PROPERTY_SEED=20
// LD_PROPERTY_CASES=3000 LightDiffusionCxxTests TestLightDiffusionProperties, ran once:
// 0 of 3000 failed (1233 ran on both backends, 1686 refused by both, 81 refused by half storage
// alone, its documented exceptions). Documentation/TESTING.md states the same.
//
// Environment:
//   LD_PROPERTY_CASES    number of cases (default 200)
//   LD_PROPERTY_START    index of the first case (default 0)
//   LD_PROPERTY_SEED     base seed (default 20); case i is drawn from (seed, i) alone
//   LD_PROPERTY_GROUP    cases that share filter objects (default 4): cases g*G .. g*G+G-1 run
//                        on the same three filters in turn, so that a case can meet the state
//                        an earlier one left. A failing case prints the exact replay command
//                        (START at its group's first case).
//   LD_PROPERTY_VERBOSE  1: one line per case; 2: every case's settings and comparisons
//   LD_PROPERTY_CASE_TIMEOUT  seconds per case before it counts as a hang (default 120)
//   LD_PROPERTY_PLAIN_UPDATE  1: UpdateTimeStep(t) / Executive::Update() as they are, instead of
//                        requesting the whole extent explicitly (see Run())
#include "vtkLightDiffusion.h"

#include "ldOpenCLContext.h"
#include "ldTestUtilities.h"

#include "vtkCellArray.h"
#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkExecutive.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkLogger.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkOutputWindow.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkRectilinearGrid.h"
#include "vtkSmartPointer.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkStructuredGrid.h"
#include "vtkStructuredPoints.h"
#include "vtkUniformGrid.h"
#include "vtkUnstructuredGrid.h"

#include <algorithm>
#include <array>
#include <cfloat>
#include <chrono>
#include <climits>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <execinfo.h>
#include <unistd.h>
#include <vector>

namespace
{
using Vec3 = std::array<double, 3>;
const double NaN = std::numeric_limits<double>::quiet_NaN();
const double Inf = std::numeric_limits<double>::infinity();

// ---- Deterministic random numbers (the same on every platform) ---------------------------
struct Rng
{
  std::uint64_t State;
  explicit Rng(std::uint64_t seed)
    : State(seed)
  {
  }
  std::uint64_t Next()
  {
    std::uint64_t z = (this->State += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double U01() { return static_cast<double>(this->Next() >> 11) * 0x1.0p-53; }
  double Uniform(double a, double b) { return a + (b - a) * this->U01(); }
  int Integer(int a, int b)
  {
    const std::uint64_t span = static_cast<std::uint64_t>(static_cast<std::int64_t>(b) - a + 1);
    return static_cast<int>(a + static_cast<std::int64_t>(this->Next() % span));
  }
  bool Chance(double p) { return this->U01() < p; }
  double Pow10(double a, double b) { return std::pow(10.0, this->Uniform(a, b)); }
  template <typename T>
  T Pick(const std::vector<T>& v)
  {
    return v[this->Next() % v.size()];
  }
  double Gaussian()
  {
    const double u = std::max(1e-300, this->U01()), v = this->U01();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * M_PI * v);
  }
};

std::uint64_t CaseSeed(std::uint64_t base, int index)
{
  Rng r(base * 0x100000001B3ull ^ (static_cast<std::uint64_t>(index) + 0x51ED27ull));
  r.Next();
  return r.Next();
}

// ---- What a case is: every setting, concrete ---------------------------------------------
struct TFPoint
{
  double X, Y;
};

/// D or Ka as a point array (input array 1 or 2), named "D" or "Ka".
struct FieldArray
{
  int Type = VTK_FLOAT;
  int Components = 1;
  bool Present = true;
  double Lo = 0.1, Hi = 1.0; // log-uniform values in [Lo, Hi]
  double ZeroFraction = 0.0;
  double Scale = 1.0; // multiplies every value (the equivalence transforms)
  double Special = 0.0;
  int SpecialCount = 0; // points set to Special (NaN, -1, 1e300, ...)
  std::uint64_t Seed = 1;
};

enum InputKind
{
  IN_IMAGE = 0,
  IN_STRUCTURED_POINTS,
  IN_UNIFORM_GRID,
  IN_RECTILINEAR_GRID, // wrong type for port 0
  IN_EMPTY_IMAGE,
  IN_NO_SCALARS,
  IN_THREE_COMPONENTS
};
const char* InputKindName(int k)
{
  static const char* names[] = { "vtkImageData", "vtkStructuredPoints", "vtkUniformGrid",
    "vtkRectilinearGrid(wrong type)", "empty vtkImageData", "vtkImageData without scalars",
    "vtkImageData with 3-component scalars" };
  return k >= 0 && k < 7 ? names[k] : "?";
}
enum SeedKind
{
  SEEDS_POLYDATA = 0,
  SEEDS_UNSTRUCTURED,
  SEEDS_STRUCTURED,
  SEEDS_NONE,       // nothing on port 1
  SEEDS_IMAGE_DATA, // wrong type for port 1
};
const char* SeedKindName(int k)
{
  static const char* names[] = { "vtkPolyData", "vtkUnstructuredGrid", "vtkStructuredGrid",
    "none (port 1 empty)", "vtkImageData(wrong type)" };
  return k >= 0 && k < 5 ? names[k] : "?";
}
const char* PatternName(int p)
{
  static const char* names[] = { "constant", "tube", "noise", "slab", "sphere", "ramp" };
  return p >= 0 && p < 6 ? names[p] : "?";
}

struct Settings
{
  // The image.
  int Input = IN_IMAGE;
  int ScalarType = VTK_FLOAT;
  int Dims[3] = { 6, 5, 4 };
  int Start[3] = { 0, 0, 0 };
  double Spacing[3] = { 1, 1, 1 };
  double Origin[3] = { 0, 0, 0 };
  double Direction[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
  std::string DirectionName = "identity";
  int Pattern = 1;
  double Low = 0.0, High = 10.0;
  int NonFinite = 0; // NaN/Inf scalars injected (float and double types only)
  std::uint64_t ValueSeed = 7;
  FieldArray DArray, KaArray;
  // The seeds: continuous indices relative to the extent start; world = o + M h (start + ijk).
  int Seeds = SEEDS_POLYDATA;
  bool FloatPoints = false;
  std::vector<Vec3> SeedIndex = { { 2.6, 2.2, 1.4 } };
  int NaNSeeds = 0; // the first NaNSeeds seeds get a NaN world coordinate
  // The properties (the filter's defaults).
  int Precision = 0;
  int DiffusionMode = 1;
  double D0 = 1.0;
  double Kappa = 25.0;
  std::vector<TFPoint> DTF;
  int AbsorptionMode = 1;
  double Albedo = 0.995;
  double Ka = 3e-4;
  std::vector<TFPoint> KaTF;
  double Radius = 0.0;
  double Strength = 1.0;
  int Emission = 0;
  int TimeStepMode = 0;
  double Fraction = 0.9;
  double TimeStep = 0.0;
  double StepOfLimit = 0.0; // > 0: TimeStep = StepOfLimit x the stability limit (probed)
  int Solver = 0;
  int Boundary = 0;
  int Resolution = 1;
  int Iterations = 0;
  double Tolerance = 1e-5;
  int CheckInterval = 20;
  int IterationsPerTimeStep = 0;
  std::vector<double> TimeRequests; // UpdateTimeStep(t) for each, in turn (timed runs only)
  double RegionThreshold = 0.0;
  int RegionScale = 1;
  double RegionDecades = 4.0;
  bool AutoContrast = false, AutoAbsorption = false;
  double AutoRadius = 0.0;
  bool Irradiance = true;
  double MemoryLimit = 0.0;

  bool Timed() const
  {
    return this->IterationsPerTimeStep > 0 && this->Solver == 0 && !this->TimeRequests.empty();
  }
  int DiscretisedAxes() const
  {
    return (this->Dims[0] > 1) + (this->Dims[1] > 1) + (this->Dims[2] > 1);
  }
  double MinSpacing() const
  {
    return std::min({ this->Spacing[0], this->Spacing[1], this->Spacing[2] });
  }
  double MaxSpacing() const
  {
    return std::max({ this->Spacing[0], this->Spacing[1], this->Spacing[2] });
  }
};

/// The transformation from a canonical case to an equivalent one.
struct Transform
{
  double S = 1.0, C = 1.0, K = 1.0;
  double HugeRadiusVoxels = 0.0; // > 0: SourceRadius = this x the largest spacing
};

struct Case
{
  int Index = 0;
  std::uint64_t Seed = 0;
  bool Equivalence = false;
  bool Prime = false; // a known valid run on the same filters first
  Settings Trans;     // what is run on both backends
  Settings Canon;     // equivalence cases: the unit-scale problem (reference backend)
  Transform T;
  std::vector<std::string> Mutations;
};

std::string Num(double v)
{
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string Triple(const double* v)
{
  return "(" + Num(v[0]) + ", " + Num(v[1]) + ", " + Num(v[2]) + ")";
}

std::string DescribeField(const FieldArray& f)
{
  std::ostringstream os;
  os << "{" << vtkImageScalarTypeNameMacro(f.Type) << " comps=" << f.Components
     << " present=" << f.Present << " lo=" << Num(f.Lo) << " hi=" << Num(f.Hi)
     << " zeros=" << Num(f.ZeroFraction) << " scale=" << Num(f.Scale)
     << " special=" << Num(f.Special) << " x" << f.SpecialCount << " seed=" << f.Seed << "}";
  return os.str();
}

std::string DescribeTF(const std::vector<TFPoint>& tf)
{
  std::string s = "[";
  for (std::size_t i = 0; i < tf.size(); ++i)
  {
    s += (i ? ", (" : "(") + Num(tf[i].X) + ", " + Num(tf[i].Y) + ")";
  }
  return s + "]";
}

Vec3 SeedWorld(const Settings& s, std::size_t i)
{
  Vec3 w;
  const Vec3& ijk = s.SeedIndex[i];
  for (int r = 0; r < 3; ++r)
  {
    w[r] = s.Origin[r];
    for (int c = 0; c < 3; ++c)
    {
      w[r] += s.Direction[3 * r + c] * s.Spacing[c] * (s.Start[c] + ijk[c]);
    }
  }
  if (static_cast<int>(i) < s.NaNSeeds)
  {
    w[i % 3] = NaN;
  }
  return w;
}

std::string Describe(const Settings& s)
{
  std::ostringstream os;
  os << "    input: " << InputKindName(s.Input) << ", scalars "
     << (s.ScalarType == VTK_BIT ? "bit" : vtkImageScalarTypeNameMacro(s.ScalarType)) << " "
     << PatternName(s.Pattern) << " low=" << Num(s.Low) << " high=" << Num(s.High)
     << " nonFinite=" << s.NonFinite << " valueSeed=" << s.ValueSeed << "\n";
  os << "    dims " << s.Dims[0] << "x" << s.Dims[1] << "x" << s.Dims[2] << ", extent start ("
     << s.Start[0] << ", " << s.Start[1] << ", " << s.Start[2] << "), spacing " << Triple(s.Spacing)
     << ", origin " << Triple(s.Origin) << "\n    direction " << s.DirectionName << " ["
     << Num(s.Direction[0]);
  for (int i = 1; i < 9; ++i)
  {
    os << ", " << Num(s.Direction[i]);
  }
  os << "]\n    D array " << DescribeField(s.DArray) << ", Ka array " << DescribeField(s.KaArray)
     << "\n";
  os << "    seeds: " << SeedKindName(s.Seeds)
     << (s.FloatPoints ? " (float points)" : " (double points)") << ", " << s.SeedIndex.size()
     << " point(s), " << s.NaNSeeds << " with a NaN coordinate:";
  for (std::size_t i = 0; i < s.SeedIndex.size() && i < 4; ++i)
  {
    const Vec3 w = SeedWorld(s, i);
    os << " index(" << Num(s.SeedIndex[i][0]) << ", " << Num(s.SeedIndex[i][1]) << ", "
       << Num(s.SeedIndex[i][2]) << ")=world" << Triple(w.data());
  }
  if (s.SeedIndex.size() > 4)
  {
    os << " ...";
  }
  os << "\n    Precision=" << s.Precision << " DiffusionMode=" << s.DiffusionMode
     << " DiffusionCoefficient=" << Num(s.D0) << " GradientContrast=" << Num(s.Kappa)
     << " DiffusionPoints=" << DescribeTF(s.DTF) << "\n    AbsorptionMode=" << s.AbsorptionMode
     << " Albedo=" << Num(s.Albedo) << " AbsorptionCoefficient=" << Num(s.Ka)
     << " AbsorptionPoints=" << DescribeTF(s.KaTF) << "\n    SourceRadius=" << Num(s.Radius)
     << " SourceStrength=" << Num(s.Strength) << " EmissionMode=" << s.Emission
     << " TimeStepMode=" << s.TimeStepMode << " TimeStepFraction=" << Num(s.Fraction)
     << " TimeStep=" << Num(s.TimeStep);
  if (s.StepOfLimit > 0.0)
  {
    os << " (" << Num(s.StepOfLimit) << " x the stability limit)";
  }
  os << "\n    Solver=" << s.Solver << " BoundaryCondition=" << s.Boundary
     << " ResolutionFactor=" << s.Resolution << " NumberOfIterations=" << s.Iterations
     << " ConvergenceTolerance=" << Num(s.Tolerance)
     << " ConvergenceCheckInterval=" << s.CheckInterval
     << " IterationsPerTimeStep=" << s.IterationsPerTimeStep << " time requests [";
  for (std::size_t i = 0; i < s.TimeRequests.size(); ++i)
  {
    os << (i ? ", " : "") << Num(s.TimeRequests[i]);
  }
  os << "]\n    RegionThreshold=" << Num(s.RegionThreshold) << " RegionScale=" << s.RegionScale
     << " RegionDecades=" << Num(s.RegionDecades) << " AutomaticContrast=" << s.AutoContrast
     << " AutomaticAbsorption=" << s.AutoAbsorption << " AutomaticRadius=" << Num(s.AutoRadius)
     << " ComputeIrradiance=" << s.Irradiance << " DeviceMemoryLimit=" << Num(s.MemoryLimit)
     << "\n";
  return os.str();
}

// ---- Building the inputs -----------------------------------------------------------------
bool IsFloatType(int t)
{
  return t == VTK_FLOAT || t == VTK_DOUBLE;
}

/// The range of values a scalar type holds that converts from double without overflow.
void TypeRange(int type, double& lo, double& hi)
{
  if (type == VTK_BIT)
  {
    lo = 0.0;
    hi = 1.0;
    return;
  }
  lo = vtkDataArray::GetDataTypeMin(type);
  hi = vtkDataArray::GetDataTypeMax(type);
  if (!IsFloatType(type) && hi > 9.0e15)
  {
    // 64-bit integers: their extremes are not doubles; stay just inside.
    lo *= 0.999;
    hi *= 0.999;
  }
  if (type == VTK_DOUBLE)
  {
    lo = -1e300;
    hi = 1e300;
  }
}

double PatternValue(const Settings& s, int i, int j, int k, Rng& noise)
{
  const int* n = s.Dims;
  const int axis = n[0] >= n[1] && n[0] >= n[2] ? 0 : n[1] >= n[2] ? 1 : 2;
  const int idx[3] = { i, j, k };
  switch (s.Pattern)
  {
    case 0:
      return s.Low;
    case 1:
    {
      const double cx = 0.5 * (n[0] - 1), cy = 0.5 * (n[1] - 1);
      const double r = 0.3 * std::max(1, std::min(n[0], n[1]));
      return (i - cx) * (i - cx) + (j - cy) * (j - cy) < r * r ? s.Low : s.High;
    }
    case 2:
      return s.Low + (s.High - s.Low) * noise.U01();
    case 3:
      return idx[axis] < n[axis] / 2 ? s.Low : s.High;
    case 4:
    {
      double r2 = 0.0, R = 0.35 * std::max({ n[0], n[1], n[2] });
      for (int a = 0; a < 3; ++a)
      {
        r2 += (idx[a] - 0.5 * (n[a] - 1)) * (idx[a] - 0.5 * (n[a] - 1));
      }
      return r2 < R * R ? s.Low : s.High;
    }
    default:
      return n[axis] > 1 ? s.Low + (s.High - s.Low) * idx[axis] / (n[axis] - 1) : s.Low;
  }
}

vtkSmartPointer<vtkDataArray> MakeScalars(const Settings& s, int components)
{
  auto a = vtkSmartPointer<vtkDataArray>::Take(vtkDataArray::CreateDataArray(s.ScalarType));
  const vtkIdType n = static_cast<vtkIdType>(s.Dims[0]) * s.Dims[1] * s.Dims[2];
  a->SetName("scalars");
  a->SetNumberOfComponents(components);
  a->SetNumberOfTuples(n);
  double lo, hi;
  TypeRange(s.ScalarType, lo, hi);
  Rng r(s.ValueSeed);
  vtkIdType p = 0;
  for (int k = 0; k < s.Dims[2]; ++k)
  {
    for (int j = 0; j < s.Dims[1]; ++j)
    {
      for (int i = 0; i < s.Dims[0]; ++i, ++p)
      {
        double v = std::min(hi, std::max(lo, PatternValue(s, i, j, k, r)));
        if (s.ScalarType == VTK_BIT)
        {
          v = v == s.Low ? 0.0 : 1.0;
        }
        for (int c = 0; c < components; ++c)
        {
          a->SetComponent(p, c, v);
        }
      }
    }
  }
  if (IsFloatType(s.ScalarType))
  {
    for (int m = 0; m < s.NonFinite; ++m)
    {
      a->SetComponent(static_cast<vtkIdType>(r.Next() % static_cast<std::uint64_t>(n)), 0,
        m % 3 == 0     ? NaN
          : m % 3 == 1 ? Inf
                       : -Inf);
    }
  }
  return a;
}

vtkSmartPointer<vtkDataArray> MakeField(const FieldArray& f, const char* name, vtkIdType n)
{
  auto a = vtkSmartPointer<vtkDataArray>::Take(vtkDataArray::CreateDataArray(f.Type));
  a->SetName(name);
  a->SetNumberOfComponents(f.Components);
  a->SetNumberOfTuples(n);
  Rng r(f.Seed);
  for (vtkIdType i = 0; i < n; ++i)
  {
    const bool zero = r.U01() < f.ZeroFraction;
    const double u = r.U01();
    const double v = zero ? 0.0 : f.Lo * std::pow(f.Hi / f.Lo, u);
    for (int c = 0; c < f.Components; ++c)
    {
      a->SetComponent(i, c, v * f.Scale);
    }
  }
  for (int m = 0; m < f.SpecialCount && n > 0; ++m)
  {
    a->SetComponent(static_cast<vtkIdType>(r.Next() % static_cast<std::uint64_t>(n)), 0, f.Special);
  }
  return a;
}

vtkSmartPointer<vtkDataObject> MakeInput(const Settings& s)
{
  const vtkIdType n = static_cast<vtkIdType>(s.Dims[0]) * s.Dims[1] * s.Dims[2];
  if (s.Input == IN_RECTILINEAR_GRID)
  {
    auto grid = vtkSmartPointer<vtkRectilinearGrid>::New();
    grid->SetDimensions(s.Dims[0], s.Dims[1], s.Dims[2]);
    for (int a = 0; a < 3; ++a)
    {
      vtkNew<vtkDoubleArray> c;
      for (int i = 0; i < s.Dims[a]; ++i)
      {
        c->InsertNextValue(s.Origin[a] + s.Spacing[a] * (s.Start[a] + i));
      }
      a == 0     ? grid->SetXCoordinates(c)
        : a == 1 ? grid->SetYCoordinates(c)
                 : grid->SetZCoordinates(c);
    }
    grid->GetPointData()->SetScalars(MakeScalars(s, 1));
    return grid;
  }
  vtkSmartPointer<vtkImageData> image;
  switch (s.Input)
  {
    case IN_STRUCTURED_POINTS:
      image = vtkSmartPointer<vtkStructuredPoints>::New();
      break;
    case IN_UNIFORM_GRID:
      image = vtkSmartPointer<vtkUniformGrid>::New();
      break;
    default:
      image = vtkSmartPointer<vtkImageData>::New();
  }
  if (s.Input == IN_EMPTY_IMAGE)
  {
    return image;
  }
  // Start + (Dims - 1): the extent may end at INT_MAX, and Start + Dims would overflow first.
  image->SetExtent(s.Start[0], s.Start[0] + (s.Dims[0] - 1), s.Start[1],
    s.Start[1] + (s.Dims[1] - 1), s.Start[2], s.Start[2] + (s.Dims[2] - 1));
  image->SetSpacing(s.Spacing[0], s.Spacing[1], s.Spacing[2]);
  image->SetOrigin(s.Origin[0], s.Origin[1], s.Origin[2]);
  image->SetDirectionMatrix(s.Direction);
  if (s.Input != IN_NO_SCALARS)
  {
    image->GetPointData()->SetScalars(MakeScalars(s, s.Input == IN_THREE_COMPONENTS ? 3 : 1));
  }
  if (s.DArray.Present)
  {
    image->GetPointData()->AddArray(MakeField(s.DArray, "D", n));
  }
  if (s.KaArray.Present)
  {
    image->GetPointData()->AddArray(MakeField(s.KaArray, "Ka", n));
  }
  return image;
}

vtkSmartPointer<vtkDataObject> MakeSeeds(const Settings& s)
{
  if (s.Seeds == SEEDS_NONE)
  {
    return nullptr;
  }
  if (s.Seeds == SEEDS_IMAGE_DATA)
  {
    auto image = vtkSmartPointer<vtkImageData>::New();
    image->SetDimensions(2, 2, 2);
    image->SetOrigin(s.Origin);
    return image;
  }
  vtkNew<vtkPoints> points;
  if (!s.FloatPoints)
  {
    points->SetDataTypeToDouble();
  }
  const vtkIdType n = static_cast<vtkIdType>(s.SeedIndex.size());
  points->SetNumberOfPoints(n);
  for (vtkIdType i = 0; i < n; ++i)
  {
    points->SetPoint(i, SeedWorld(s, static_cast<std::size_t>(i)).data());
  }
  if (s.Seeds == SEEDS_UNSTRUCTURED)
  {
    auto grid = vtkSmartPointer<vtkUnstructuredGrid>::New();
    grid->SetPoints(points);
    return grid;
  }
  if (s.Seeds == SEEDS_STRUCTURED)
  {
    auto grid = vtkSmartPointer<vtkStructuredGrid>::New();
    grid->SetDimensions(static_cast<int>(n), 1, 1);
    grid->SetPoints(points);
    return grid;
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  vtkNew<vtkCellArray> verts;
  for (vtkIdType i = 0; i < n; ++i)
  {
    verts->InsertNextCell(1, &i);
  }
  poly->SetVerts(verts);
  return poly;
}

// ---- Drawing cases -----------------------------------------------------------------------
const std::vector<int>& ScalarTypes()
{
  static const std::vector<int> types = { VTK_CHAR, VTK_SIGNED_CHAR, VTK_UNSIGNED_CHAR, VTK_SHORT,
    VTK_UNSIGNED_SHORT, VTK_INT, VTK_UNSIGNED_INT, VTK_LONG, VTK_UNSIGNED_LONG, VTK_LONG_LONG,
    VTK_UNSIGNED_LONG_LONG, VTK_ID_TYPE, VTK_FLOAT, VTK_DOUBLE, VTK_BIT };
  return types;
}

const std::vector<double>& ExtremePool()
{
  static const std::vector<double> pool = { 0.0, -0.0, -1.0, NaN, Inf, -Inf, 1e-300, 1e300, -1e300,
    1e-38, 1e38, 3.4e38, 3.5e38, 1.1e-38, 1e-45, 4.9e-324, DBL_MAX, 1e-20, 1e20 };
  return pool;
}

double Extreme(Rng& r)
{
  return r.Pick(ExtremePool());
}

void DrawScalarRange(Settings& s, Rng& r)
{
  double lo, hi;
  TypeRange(s.ScalarType, lo, hi);
  if (s.ScalarType == VTK_BIT)
  {
    s.Low = 0.0;
    s.High = 1.0;
  }
  else if (r.Chance(0.15))
  {
    s.Low = lo;
    s.High = hi;
  }
  else
  {
    const double a = std::min(hi, std::max(lo, std::round(r.Uniform(-50.0, 50.0))));
    s.Low = a;
    s.High = std::min(hi, std::max(lo, std::round(a + r.Pow10(0.0, 3.0))));
  }
  if (r.Chance(0.5))
  {
    std::swap(s.Low, s.High);
  }
}

std::vector<TFPoint> DrawTF(Rng& r, const Settings& s, double ylo, double yhi, double zeroChance)
{
  const int count = r.Integer(2, 5);
  const double a = std::min(s.Low, s.High), b = std::max(s.Low, s.High);
  const double span = b > a ? b - a : 1.0;
  std::vector<TFPoint> tf;
  for (int i = 0; i < count; ++i)
  {
    const double x = a - 0.1 * span + 1.2 * span * (i + r.Uniform(0.1, 0.9)) / count;
    tf.push_back({ x, r.Chance(zeroChance) ? 0.0 : ylo * std::pow(yhi / ylo, r.U01()) });
  }
  if (std::all_of(tf.begin(), tf.end(), [](const TFPoint& p) { return p.Y == 0.0; }))
  {
    tf[0].Y = yhi;
  }
  if (r.Chance(0.5))
  {
    // Out of order: the filter sorts them (documented).
    for (std::size_t i = tf.size() - 1; i > 0; --i)
    {
      std::swap(tf[i], tf[r.Next() % (i + 1)]);
    }
  }
  return tf;
}

/// A valid problem at unit scale: extent from 0, origin 0, identity direction.
Settings DrawCanonical(Rng& r)
{
  Settings s;
  const int shape = r.Integer(0, 9);
  for (int a = 0; a < 3; ++a)
  {
    s.Dims[a] = 1;
  }
  if (shape == 9)
  {
    for (int a = 0; a < 3; ++a)
    {
      s.Dims[a] = r.Integer(1, 3);
    }
  }
  else
  {
    const int axes = shape < 2 ? 1 : shape < 4 ? 2 : 3;
    int order[3] = { 0, 1, 2 };
    for (int i = 2; i > 0; --i)
    {
      std::swap(order[i], order[r.Next() % (i + 1)]);
    }
    for (int d = 0; d < axes; ++d)
    {
      s.Dims[order[d]] = r.Integer(2, 20);
    }
  }
  const bool anisotropic = r.Chance(0.5);
  const double h0 = r.Pow10(-0.3, 0.3);
  for (int a = 0; a < 3; ++a)
  {
    s.Spacing[a] = anisotropic ? h0 * r.Pow10(-0.4, 0.4) : h0;
  }
  s.Input = r.Chance(0.7) ? IN_IMAGE : r.Chance(0.5) ? IN_STRUCTURED_POINTS : IN_UNIFORM_GRID;
  s.ScalarType = r.Pick(ScalarTypes());
  s.Pattern = r.Chance(0.08) ? 0 : r.Integer(1, 5);
  DrawScalarRange(s, r);
  s.ValueSeed = r.Next();

  const int seeds = r.Chance(0.6) ? 1 : r.Chance(0.7) ? r.Integer(2, 5) : r.Integer(20, 300);
  s.SeedIndex.clear();
  for (int i = 0; i < seeds; ++i)
  {
    Vec3 p;
    for (int a = 0; a < 3; ++a)
    {
      // Away from the half-voxel borders, so that no rounding can move a seed to another voxel.
      p[a] = r.Integer(0, s.Dims[a] - 1) + r.Uniform(-0.35, 0.35);
    }
    s.SeedIndex.push_back(p);
  }
  s.Seeds = r.Integer(0, 2);

  const double u = r.U01();
  s.Precision = u < 0.5 ? 0 : u < 0.75 ? 1 : 2;
  const double m = r.U01();
  s.DiffusionMode = m < 0.25 ? 0 : m < 0.6 ? 1 : m < 0.8 ? 2 : 3;
  s.D0 = r.Pow10(-1.0, 0.7);
  const double contrast = std::abs(s.High - s.Low);
  const double gmax = contrast / s.MinSpacing();
  s.Kappa = gmax > 0.0 ? gmax * r.Pow10(-1.5, 1.0) : r.Pow10(-1.0, 2.0);
  s.DTF = DrawTF(r, s, 1e-3, 10.0, 0.15);
  s.DArray.Type = r.Chance(0.5) ? VTK_FLOAT : VTK_DOUBLE;
  s.DArray.Lo = r.Pow10(-3.0, -1.0);
  s.DArray.Hi = r.Pow10(-0.5, 1.0);
  s.DArray.ZeroFraction = r.Chance(0.3) ? r.Uniform(0.0, 0.3) : 0.0;
  s.DArray.Seed = r.Next();
  const double am = r.U01();
  s.AbsorptionMode = am < 0.2 ? 0 : am < 0.6 ? 1 : am < 0.8 ? 2 : 3;
  s.Albedo = r.Chance(0.2) ? 1.0 : r.Chance(0.1) ? 0.0 : r.Uniform(0.5, 1.0);
  s.Ka = r.Chance(0.2) ? 0.0 : r.Pow10(-4.0, -0.3);
  s.KaTF = DrawTF(r, s, 1e-4, 1.0, 0.2);
  s.KaArray.Type = r.Chance(0.5) ? VTK_FLOAT : VTK_DOUBLE;
  s.KaArray.Lo = r.Pow10(-4.0, -2.0);
  s.KaArray.Hi = r.Pow10(-2.0, 0.0);
  s.KaArray.ZeroFraction = r.Chance(0.3) ? r.Uniform(0.0, 0.3) : 0.0;
  s.KaArray.Seed = r.Next();

  const double ru = r.U01();
  s.Radius = ru < 0.5 ? 0.0 : s.MinSpacing() * r.Uniform(0.3, 3.5);
  s.Strength = r.Pow10(-1.0, 1.0);
  s.Emission = r.Chance(0.25) ? 1 : 0;
  s.TimeStepMode = r.Chance(0.25) ? 1 : 0;
  s.Fraction = r.Chance(0.2) ? 1.0 : r.Uniform(0.1, 1.0);
  if (s.TimeStepMode == 1)
  {
    s.StepOfLimit = r.Chance(0.8) ? r.Uniform(0.1, 0.95) : r.Uniform(1.05, 3.0);
  }
  s.Solver = r.Chance(0.3) ? 1 : 0;
  s.Boundary = r.Integer(0, 1);
  const double res = r.U01();
  s.Resolution = res < 0.75 ? 1 : res < 0.9 ? 2 : r.Integer(3, 4);
  // Small grids: the automatic count (0) is max(100, (n/2)^2) = 100 iterations here.
  s.Iterations = r.Chance(0.08) ? 0 : static_cast<int>(r.Pow10(0.0, std::log10(300.0)));
  const double tu = r.U01();
  if (s.Solver == 1)
  {
    s.Tolerance = r.Chance(0.15) ? 0.0 : r.Pow10(-9.0, -3.0);
  }
  else
  {
    s.Tolerance = tu < 0.35 ? 0.0 : tu < 0.65 ? 1e-5 : r.Pow10(-8.0, -2.0);
  }
  s.CheckInterval = r.Chance(0.6) ? 20 : r.Integer(1, 50);
  if (s.Solver == 0 && r.Chance(0.2))
  {
    s.IterationsPerTimeStep = r.Integer(1, 40);
    const int last = s.Iterations > 0 ? s.Iterations : 100;
    const int requests = r.Chance(0.6) ? 1 : 2;
    for (int q = 0; q < requests; ++q)
    {
      s.TimeRequests.push_back(
        r.Chance(0.4) ? static_cast<double>(r.Integer(0, last)) : r.Uniform(0.0, 1.2 * last));
    }
  }
  s.RegionThreshold = r.Chance(0.2) ? r.Uniform(0.05, 1.0) : 0.0;
  s.RegionScale = r.Integer(0, 1);
  s.RegionDecades = r.Chance(0.7) ? 4.0 : r.Uniform(1.0, 8.0);
  s.AutoContrast = s.DiffusionMode == 1 && r.Chance(0.12);
  s.AutoAbsorption = r.Chance(0.1);
  s.AutoRadius = r.Chance(0.8) ? 0.0 : s.MinSpacing() * r.Uniform(1.0, 10.0);
  s.Irradiance = r.Chance(0.7);
  return s;
}

void Rotation(Rng& r, double m[9], std::string& name)
{
  const double u = r.U01();
  for (int i = 0; i < 9; ++i)
  {
    m[i] = i % 4 == 0 ? 1.0 : 0.0;
  }
  name = "identity";
  if (u < 0.3)
  {
    return;
  }
  if (u < 0.6)
  {
    int perm[3] = { 0, 1, 2 };
    for (int i = 2; i > 0; --i)
    {
      std::swap(perm[i], perm[r.Next() % (i + 1)]);
    }
    name = "signed permutation";
    for (int row = 0; row < 3; ++row)
    {
      for (int c = 0; c < 3; ++c)
      {
        m[3 * row + c] = c == perm[row] ? (r.Chance(0.5) ? -1.0 : 1.0) : 0.0;
      }
    }
    return;
  }
  double q[4], norm = 0.0;
  for (double& v : q)
  {
    v = r.Gaussian();
    norm += v * v;
  }
  norm = std::sqrt(norm);
  const double w = q[0] / norm, x = q[1] / norm, y = q[2] / norm, z = q[3] / norm;
  const double rot[9] = { 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
    2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x), 2 * (x * z - w * y),
    2 * (y * z + w * x), 1 - 2 * (x * x + y * y) };
  std::copy(rot, rot + 9, m);
  name = "random rotation";
  if (u > 0.9)
  {
    for (int row = 0; row < 3; ++row)
    {
      m[3 * row] = -m[3 * row]; // times diag(-1, 1, 1): a mirror
    }
    name = "random rotation with a mirror";
  }
}

/// Lengths x s, D x s c, Ka x c/s, strength as the emission requires; any placement.
Settings ApplyTransform(const Settings& canon, const Transform& t)
{
  Settings x = canon;
  const double s = t.S, c = t.C;
  for (int a = 0; a < 3; ++a)
  {
    x.Spacing[a] = canon.Spacing[a] * s;
  }
  x.D0 = canon.D0 * s * c;
  x.Kappa = canon.Kappa / s;
  for (TFPoint& p : x.DTF)
  {
    p.Y *= s * c;
  }
  x.DArray.Scale = canon.DArray.Scale * s * c;
  x.Ka = canon.Ka * c / s;
  for (TFPoint& p : x.KaTF)
  {
    p.Y *= c / s;
  }
  x.KaArray.Scale = canon.KaArray.Scale * c / s;
  x.Radius = canon.Radius * s;
  if (t.HugeRadiusVoxels > 0.0)
  {
    x.Radius = t.HugeRadiusVoxels * x.MaxSpacing();
  }
  const int d = canon.DiscretisedAxes();
  x.Strength = canon.Emission == 1 ? canon.Strength * t.K * std::pow(s, d)
                                   : canon.Strength * t.K * c * std::pow(s, d - 1);
  x.TimeStep = canon.TimeStep * s / c;
  x.AutoRadius = canon.AutoRadius * s;
  return x;
}

/// A radius that covers the whole grid from any seed.
double CoveringRadius(const Settings& s)
{
  double d2 = 0.0;
  for (int a = 0; a < 3; ++a)
  {
    d2 += (s.Dims[a] + 1.0) * s.Spacing[a] * (s.Dims[a] + 1.0) * s.Spacing[a];
  }
  return 2.0 * std::sqrt(d2);
}

void DrawPlacement(Rng& r, Settings& x)
{
  Rotation(r, x.Direction, x.DirectionName);
  const double ou = r.U01();
  for (int a = 0; a < 3; ++a)
  {
    x.Origin[a] = ou < 0.4 ? 0.0
      : ou < 0.8           ? r.Uniform(-100.0, 100.0) * x.MaxSpacing()
                           : r.Uniform(-1e6, 1e6) * x.MaxSpacing();
  }
  const double su = r.U01();
  for (int a = 0; a < 3; ++a)
  {
    x.Start[a] = su < 0.4 ? 0
      : su < 0.8          ? r.Integer(-1000, 1000)
                          : r.Integer(-100000000, 100000000);
  }
}

Transform DrawTransform(Rng& r, const Settings& canon)
{
  Transform t;
  const bool albedo = canon.AbsorptionMode == 0 && !canon.AutoAbsorption;
  const bool readsGradient = canon.DiffusionMode == 1 || canon.AutoContrast || canon.AutoAbsorption;
  for (int attempt = 0; attempt < 50; ++attempt)
  {
    const double su = r.U01();
    t.S = su < 0.25 ? 1.0
      : su < 0.6    ? r.Pick(std::vector<double>{ 1e-20, 1e20, 1e-10, 1e10, 1e3, 1e-3 })
                    : r.Pow10(-20.0, 20.0);
    const double cu = r.U01();
    // The albedo mode ties Ka to 1/D: only the length scale is a symmetry there.
    t.C = albedo || cu < 0.4 ? 1.0 : cu < 0.55 ? 1e36 / (canon.D0 * t.S) : r.Pow10(-25.0, 25.0);
    t.K = r.Chance(0.5) ? 1.0 : r.Pow10(-8.0, 8.0);
    const double sc = t.S * t.C, cs = t.C / t.S, kc = t.K * t.C;
    // Float-stored D in [3e-5, 10] x sc, Ka in [1e-4, 200] x cs, Irradiance ~ k c; where the
    // scalar gradient is read, its square and GradientContrast / s stay finite in double.
    const double gradient = std::abs(canon.High - canon.Low) / canon.MinSpacing() / t.S;
    const double kappa = canon.Kappa / t.S;
    const bool gradientOk = !readsGradient ||
      (gradient <= 1e150 && kappa >= 1e-300 && kappa <= 1e300);
    if (sc >= 1e-30 && sc <= 1e36 && cs >= 1e-26 && cs <= 1e34 && kc >= 1e-25 && kc <= 1e25 &&
      gradientOk)
    {
      break;
    }
    t.S = t.C = t.K = 1.0;
  }
  if (r.Chance(0.12))
  {
    t.HugeRadiusVoxels = r.Pick(std::vector<double>{ 2147483649.0, 3e9, 1e12, 1e18, 1e30 });
  }
  return t;
}

// The extreme mutations: each replaces one property or input with an extreme value.
using Mutation = std::function<std::string(Settings&, Rng&)>;
const std::vector<Mutation>& Mutations()
{
  static const std::vector<Mutation> all = {
    [](Settings& s, Rng& r)
    {
      const int a = r.Integer(0, 2);
      s.Spacing[a] = r.Pick(std::vector<double>{ 0.0, -0.0, -s.Spacing[a], NaN, Inf, -Inf, 1e-300,
        1e300, 1e-20, 1e20, 1e-38, 1e38, 4.9e-324, DBL_MAX, 1e-10 });
      return "spacing[" + std::to_string(a) + "] = " + Num(s.Spacing[a]);
    },
    [](Settings& s, Rng& r)
    {
      const double h = r.Pick(std::vector<double>{ 1e-20, 1e20, 1e-150, 1e150, 1000.0 });
      for (double& v : s.Spacing)
      {
        v *= h;
      }
      return "all spacings times " + Num(h) + " (nothing else scaled)";
    },
    [](Settings& s, Rng& r)
    {
      const int a = r.Integer(0, 2);
      s.Origin[a] = r.Pick(std::vector<double>{ NaN, Inf, -Inf, 1e300, -1e300, 1e20 });
      return "origin[" + std::to_string(a) + "] = " + Num(s.Origin[a]);
    },
    [](Settings& s, Rng& r)
    {
      const int k = r.Integer(0, 3);
      double* m = s.Direction;
      if (k == 0)
      {
        std::fill(m, m + 9, 0.0);
        s.DirectionName = "singular (zero)";
      }
      else if (k == 1)
      {
        m[4] = NaN;
        s.DirectionName = "with a NaN entry";
      }
      else if (k == 2)
      {
        m[1] += 0.5;
        s.DirectionName = "sheared (not orthonormal)";
      }
      else
      {
        for (int i = 0; i < 9; ++i)
        {
          m[i] *= 2.0;
        }
        s.DirectionName = "scaled by 2 (not orthonormal)";
      }
      return "direction " + s.DirectionName;
    },
    [](Settings& s, Rng& r)
    {
      const int a = r.Integer(0, 2);
      s.Start[a] = r.Chance(0.5) ? INT_MAX - s.Dims[a] + 1 : INT_MIN;
      return "extent start[" + std::to_string(a) + "] = " + std::to_string(s.Start[a]);
    },
    [](Settings& s, Rng& r)
    {
      for (int a = 0; a < 3; ++a)
      {
        s.Dims[a] = r.Integer(1, 2);
      }
      for (Vec3& p : s.SeedIndex)
      {
        for (int a = 0; a < 3; ++a)
        {
          p[a] = std::min(p[a], s.Dims[a] - 1 + 0.3);
        }
      }
      return "tiny grid " + std::to_string(s.Dims[0]) + "x" + std::to_string(s.Dims[1]) + "x" +
        std::to_string(s.Dims[2]);
    },
    [](Settings& s, Rng& r)
    {
      if (!IsFloatType(s.ScalarType))
      {
        s.ScalarType = r.Chance(0.5) ? VTK_FLOAT : VTK_DOUBLE;
      }
      s.NonFinite = r.Integer(1, 3);
      return std::to_string(s.NonFinite) + " NaN/Inf scalar value(s)";
    },
    [](Settings& s, Rng& r)
    {
      double lo, hi;
      TypeRange(s.ScalarType, lo, hi);
      const int k = r.Integer(0, 2);
      s.Pattern = k == 0 ? 0 : s.Pattern;
      s.Low = k == 2 ? hi : lo;
      s.High = k == 1 ? lo : hi;
      return "scalars at the type's extremes (pattern " + std::string(PatternName(s.Pattern)) + ")";
    },
    [](Settings& s, Rng& r)
    {
      s.Input = r.Pick(std::vector<int>{
        IN_RECTILINEAR_GRID, IN_EMPTY_IMAGE, IN_NO_SCALARS, IN_THREE_COMPONENTS });
      return std::string("input ") + InputKindName(s.Input);
    },
    [](Settings& s, Rng& r)
    {
      const int k = r.Integer(0, 7);
      switch (k)
      {
        case 0:
          s.Seeds = SEEDS_NONE;
          return std::string("no seed input");
        case 1:
          s.SeedIndex.clear();
          return std::string("an empty seed set");
        case 2:
          for (Vec3& p : s.SeedIndex)
          {
            p[r.Integer(0, 2)] = r.Chance(0.5) ? -3.0 : s.Dims[0] + s.Dims[1] + s.Dims[2] + 2.0;
          }
          return std::string("every seed outside");
        case 3:
          s.NaNSeeds = static_cast<int>(s.SeedIndex.size());
          return std::string("every seed with a NaN coordinate");
        case 4:
          s.SeedIndex.push_back({ -7.0, 0.0, 0.0 });
          s.NaNSeeds = 1;
          std::rotate(s.SeedIndex.rbegin(), s.SeedIndex.rbegin() + 1, s.SeedIndex.rend());
          return std::string("one NaN seed and one outside besides the others");
        case 5:
        {
          const int n = r.Integer(1000, 3000);
          for (int i = 0; i < n; ++i)
          {
            s.SeedIndex.push_back({ r.Uniform(-0.5, s.Dims[0] - 0.5),
              r.Uniform(-0.5, s.Dims[1] - 0.5), r.Uniform(-0.5, s.Dims[2] - 0.5) });
          }
          return "many seeds (" + std::to_string(s.SeedIndex.size()) + ")";
        }
        case 6:
        {
          const int a = r.Integer(0, 2);
          if (s.SeedIndex.empty())
          {
            s.SeedIndex.push_back({ 0.0, 0.0, 0.0 });
          }
          s.SeedIndex[0][a] = r.Chance(0.5) ? -0.5 : s.Dims[a] - 0.5;
          return "a seed exactly on the half-voxel border of axis " + std::to_string(a);
        }
        default:
          s.Seeds = SEEDS_IMAGE_DATA;
          return std::string("seeds as vtkImageData (wrong type)");
      }
    },
    [](Settings& s, Rng&)
    {
      s.FloatPoints = true;
      return std::string("seed points stored as float");
    },
    [](Settings& s, Rng& r)
    {
      s.D0 = Extreme(r);
      s.DiffusionMode = r.Chance(0.5) ? 0 : 1;
      return "DiffusionMode " + std::to_string(s.DiffusionMode) +
        ", DiffusionCoefficient = " + Num(s.D0);
    },
    [](Settings& s, Rng& r)
    {
      s.Kappa = Extreme(r);
      s.DiffusionMode = 1;
      return "gradient mode, GradientContrast = " + Num(s.Kappa);
    },
    [](Settings& s, Rng& r)
    {
      s.DiffusionMode = 2;
      if (s.DTF.empty())
      {
        s.DTF = { { s.Low, 1.0 }, { s.High + 1.0, 0.5 } }; // an earlier mutation emptied it
      }
      const int k = r.Integer(0, 8);
      switch (k)
      {
        case 0:
          s.DTF.clear();
          return std::string("diffusion transfer function empty");
        case 1:
          s.DTF.resize(1);
          return std::string("diffusion transfer function with one point");
        case 2:
          s.DTF.push_back(s.DTF[0]);
          return std::string("diffusion transfer function with a duplicate scalar");
        case 3:
          s.DTF[0].X = NaN;
          return std::string("diffusion transfer function with a NaN scalar");
        default:
        {
          const double y =
            r.Pick(std::vector<double>{ Inf, -1.0, 1e300, 1e-300, 3.5e38, 1e38, NaN, 0.0 });
          s.DTF[r.Next() % s.DTF.size()].Y = y;
          return "diffusion transfer function with the value " + Num(y);
        }
      }
    },
    [](Settings& s, Rng& r)
    {
      s.DiffusionMode = r.Pick(std::vector<int>{ -1, 4, 99, INT_MIN });
      return "DiffusionMode = " + std::to_string(s.DiffusionMode);
    },
    [](Settings& s, Rng& r)
    {
      s.DiffusionMode = 3;
      const int k = r.Integer(0, 3);
      if (k == 0)
      {
        s.DArray.Present = false;
        return std::string("D array missing");
      }
      if (k == 1)
      {
        s.DArray.Components = 2;
        return std::string("D array with 2 components");
      }
      s.DArray.Type = r.Chance(0.7) ? VTK_DOUBLE : VTK_FLOAT;
      s.DArray.Special =
        r.Pick(std::vector<double>{ NaN, -1.0, 1e300, 1e-300, 3.5e38, 1e38, Inf, 0.0 });
      s.DArray.SpecialCount = r.Integer(1, 5);
      return "D array (" + std::string(s.DArray.Type == VTK_DOUBLE ? "double" : "float") +
        ") with " + std::to_string(s.DArray.SpecialCount) + " value(s) " + Num(s.DArray.Special);
    },
    [](Settings& s, Rng& r)
    {
      s.AbsorptionMode = r.Pick(std::vector<int>{ -1, 4, 99 });
      return "AbsorptionMode = " + std::to_string(s.AbsorptionMode);
    },
    [](Settings& s, Rng& r)
    {
      s.AbsorptionMode = 0;
      s.Albedo = r.Pick(
        std::vector<double>{ 0.0, 1.0, -1e-300, 1.0000001, NaN, Inf, -Inf, 1e300, 4.9e-324 });
      return "albedo mode, Albedo = " + Num(s.Albedo);
    },
    [](Settings& s, Rng& r)
    {
      s.AbsorptionMode = 1;
      s.Ka = Extreme(r);
      return "constant absorption, AbsorptionCoefficient = " + Num(s.Ka);
    },
    [](Settings& s, Rng& r)
    {
      s.AbsorptionMode = 2;
      if (s.KaTF.empty())
      {
        s.KaTF = { { s.Low, 0.01 }, { s.High + 1.0, 0.1 } }; // an earlier mutation emptied it
      }
      const int k = r.Integer(0, 4);
      if (k == 0)
      {
        s.KaTF.clear();
        return std::string("absorption transfer function empty");
      }
      if (k == 1)
      {
        s.KaTF.push_back(s.KaTF.back());
        return std::string("absorption transfer function with a duplicate scalar");
      }
      const double y = r.Pick(std::vector<double>{ Inf, -1.0, 1e300, 1e-300, 3.5e38, 1e38, NaN });
      s.KaTF[r.Next() % s.KaTF.size()].Y = y;
      return "absorption transfer function with the value " + Num(y);
    },
    [](Settings& s, Rng& r)
    {
      s.AbsorptionMode = 3;
      if (r.Chance(0.2))
      {
        s.KaArray.Present = false;
        return std::string("Ka array missing");
      }
      s.KaArray.Type = r.Chance(0.7) ? VTK_DOUBLE : VTK_FLOAT;
      s.KaArray.Special =
        r.Pick(std::vector<double>{ NaN, -1.0, 1e300, 1e-300, 3.5e38, 1e38, Inf });
      s.KaArray.SpecialCount = r.Integer(1, 5);
      return "Ka array (" + std::string(s.KaArray.Type == VTK_DOUBLE ? "double" : "float") +
        ") with " + std::to_string(s.KaArray.SpecialCount) + " value(s) " + Num(s.KaArray.Special);
    },
    [](Settings& s, Rng& r)
    {
      if (r.Chance(0.5))
      {
        s.Radius = Extreme(r);
      }
      else
      {
        s.Radius = r.Pick(std::vector<double>{ 2147483649.0, 3e9, 1e12, 1e18 }) * s.MaxSpacing();
      }
      return "SourceRadius = " + Num(s.Radius);
    },
    [](Settings& s, Rng& r)
    {
      s.Strength = Extreme(r);
      return "SourceStrength = " + Num(s.Strength);
    },
    [](Settings& s, Rng& r)
    {
      s.Emission = r.Pick(std::vector<int>{ -1, 2, 99 });
      return "EmissionMode = " + std::to_string(s.Emission);
    },
    [](Settings& s, Rng& r)
    {
      s.TimeStepMode = 1;
      s.StepOfLimit = 0.0;
      s.TimeStep = Extreme(r);
      return "explicit TimeStep = " + Num(s.TimeStep);
    },
    [](Settings& s, Rng& r)
    {
      s.TimeStepMode = r.Pick(std::vector<int>{ -1, 2, 0, 0 });
      s.Fraction = r.Pick(std::vector<double>{
        0.0, -0.5, NaN, Inf, 1.0, 1.0000000000000002, 1.0000001, 1e-300, 4.9e-324, 1e300 });
      return "TimeStepMode = " + std::to_string(s.TimeStepMode) +
        ", TimeStepFraction = " + Num(s.Fraction);
    },
    [](Settings& s, Rng& r)
    {
      s.Solver = r.Pick(std::vector<int>{ -1, 2, 99 });
      return "Solver = " + std::to_string(s.Solver);
    },
    [](Settings& s, Rng& r)
    {
      s.Precision = r.Pick(std::vector<int>{ -1, 3, 99 });
      return "Precision = " + std::to_string(s.Precision);
    },
    [](Settings& s, Rng& r)
    {
      s.Boundary = r.Pick(std::vector<int>{ -1, 2, 99 });
      return "BoundaryCondition = " + std::to_string(s.Boundary);
    },
    [](Settings& s, Rng& r)
    {
      s.Resolution = r.Pick(std::vector<int>{ 0, -3, 8, 9, 1000 });
      return "ResolutionFactor = " + std::to_string(s.Resolution) + " (refused outside [1, 8])";
    },
    [](Settings& s, Rng& r)
    {
      s.Iterations = r.Pick(std::vector<int>{ -1, INT_MIN, 0, 1, 2 });
      return "NumberOfIterations = " + std::to_string(s.Iterations);
    },
    [](Settings& s, Rng& r)
    {
      s.Tolerance = Extreme(r);
      return "ConvergenceTolerance = " + Num(s.Tolerance);
    },
    [](Settings& s, Rng& r)
    {
      s.CheckInterval = r.Pick(std::vector<int>{ 0, -1, 1, 1000000, INT_MIN });
      return "ConvergenceCheckInterval = " + std::to_string(s.CheckInterval);
    },
    [](Settings& s, Rng& r)
    {
      s.Solver = 0;
      s.IterationsPerTimeStep = r.Pick(std::vector<int>{ -1, INT_MIN, 1, 1000000 });
      s.TimeRequests = { r.Pick(
        std::vector<double>{ NaN, -1.0, 1e300, Inf, -Inf, 0.0, 2.5, 1e9 }) };
      return "IterationsPerTimeStep = " + std::to_string(s.IterationsPerTimeStep) +
        ", time request " + Num(s.TimeRequests[0]);
    },
    [](Settings& s, Rng& r)
    {
      s.RegionThreshold =
        r.Pick(std::vector<double>{ -0.1, 1.0000001, NaN, Inf, 1e-300, 1.0, 4.9e-324 });
      return "RegionThreshold = " + Num(s.RegionThreshold);
    },
    [](Settings& s, Rng& r)
    {
      s.RegionThreshold = 0.5;
      s.RegionDecades = Extreme(r);
      s.RegionScale = r.Pick(std::vector<int>{ 0, 1, -1, 2 });
      return "RegionThreshold 0.5, RegionScale = " + std::to_string(s.RegionScale) +
        ", RegionDecades = " + Num(s.RegionDecades);
    },
    [](Settings& s, Rng& r)
    {
      s.DiffusionMode = 1;
      s.AutoContrast = true;
      s.AutoAbsorption = r.Chance(0.5);
      if (r.Chance(0.4))
      {
        s.Pattern = 0;
      }
      return std::string("AutomaticContrast on") +
        (s.AutoAbsorption ? ", AutomaticAbsorption on" : "") + " (pattern " +
        PatternName(s.Pattern) + ")";
    },
    [](Settings& s, Rng& r)
    {
      s.AutoAbsorption = true;
      s.AutoRadius = Extreme(r);
      return "AutomaticAbsorption on, AutomaticRadius = " + Num(s.AutoRadius);
    },
    [](Settings& s, Rng& r)
    {
      s.MemoryLimit = r.Pick(std::vector<double>{ NaN, -1.0, 1e-300, 1e-3, 1e300, Inf });
      return "DeviceMemoryLimit = " + Num(s.MemoryLimit);
    },
  };
  return all;
}

Case DrawCase(int index, std::uint64_t baseSeed)
{
  Case c;
  c.Index = index;
  c.Seed = CaseSeed(baseSeed, index);
  Rng r(c.Seed);
  c.Equivalence = r.Chance(0.45);
  c.Prime = r.Chance(0.3);
  c.Canon = DrawCanonical(r);
  c.T = DrawTransform(r, c.Canon);
  if (c.Equivalence && c.T.HugeRadiusVoxels > 0.0)
  {
    c.Canon.Radius = CoveringRadius(c.Canon);
  }
  c.Trans = ApplyTransform(c.Canon, c.T);
  DrawPlacement(r, c.Trans);
  if (!c.Equivalence)
  {
    const std::vector<Mutation>& all = Mutations();
    const int count = r.Integer(1, 4);
    for (int i = 0; i < count; ++i)
    {
      c.Mutations.push_back(all[r.Next() % all.size()](c.Trans, r));
    }
  }
  return c;
}

// ---- Running -----------------------------------------------------------------------------
/// Records the errors and warnings that no observer took (the seeds' producer, say).
class CaptureWindow : public vtkOutputWindow
{
public:
  static CaptureWindow* New();
  vtkTypeMacro(CaptureWindow, vtkOutputWindow);
  void DisplayErrorText(const char* text) override { this->Errors.push_back(text ? text : ""); }
  void DisplayWarningText(const char* text) override { this->Warnings.push_back(text ? text : ""); }
  void DisplayGenericWarningText(const char* text) override
  {
    this->Warnings.push_back(text ? text : "");
  }
  void DisplayText(const char*) override {}
  std::vector<std::string> Errors, Warnings;
};
vtkStandardNewMacro(CaptureWindow);
CaptureWindow* Captured = nullptr;

std::string Message(std::string e)
{
  // "ERROR: In file, line N\nvtkClass (0x...): message": keep "vtkClass: message".
  if (e.compare(0, 9, "ERROR: In") == 0 || e.compare(0, 11, "Warning: In") == 0 ||
    e.compare(0, 18, "Generic Warning: In") == 0)
  {
    const std::size_t nl = e.find('\n');
    e = nl == std::string::npos ? e : e.substr(nl + 1);
  }
  while (!e.empty() && (e.back() == '\n' || e.back() == ' '))
  {
    e.pop_back();
  }
  std::replace(e.begin(), e.end(), '\n', ' ');
  return e.size() > 300 ? e.substr(0, 300) + "..." : e;
}

struct Outcome
{
  bool Ran = false;
  bool Threw = false;
  std::string Exception;
  std::vector<std::string> Errors, ExecutiveErrors, Warnings;
  std::vector<std::string> OtherErrors; // from other objects of the pipeline (the output window)
  vtkIdType Points = 0, InputPoints = 0;
  bool HasFluence = false, FluenceIsFloat = false, HasIrradiance = false, HasRegion = false;
  int IrradianceComponents = 0;
  std::vector<float> Phi, E;
  double Iterations = -1.0, Residual = -1.0, Limit = -1.0, TimeStep = -1.0;
  std::string Automatic; // the automatic medium's choices (field data), when made
  std::string Backend;
  bool PriorValid = false; // the filter's previous execution had succeeded
  double Seconds = 0.0;

  /// A message that says what went wrong: from the filter, or from the executive other than
  /// its generic "returned failure".
  bool ClearError() const
  {
    if (!this->Errors.empty())
    {
      return true;
    }
    for (const std::string& e : this->ExecutiveErrors)
    {
      if (e.find("returned failure for request") == std::string::npos)
      {
        return true;
      }
    }
    return false;
  }
  std::string FirstError() const
  {
    std::string e = !this->Errors.empty() ? this->Errors.front()
      : !this->ExecutiveErrors.empty()    ? this->ExecutiveErrors.front()
                                          : std::string("(no message)");
    e = Message(e);
    const std::size_t colon = e.find("): ");
    return colon != std::string::npos && colon < 80 ? e.substr(colon + 3) : e;
  }
  std::string Summary() const
  {
    std::ostringstream os;
    if (this->Threw)
    {
      os << "threw " << this->Exception;
    }
    else if (!this->Ran)
    {
      os << "refused: " << this->FirstError();
    }
    else
    {
      double mx = 0.0;
      for (float v : this->Phi)
      {
        mx = std::max(mx, static_cast<double>(v));
      }
      os << "ran (" << this->Backend << ", " << this->Iterations << " iterations, max Fluence "
         << mx << (this->Automatic.empty() ? "" : "; automatic medium: " + this->Automatic) << ")";
    }
    os << "; output " << this->Points << " points" << (this->HasFluence ? " with Fluence" : "");
    return os.str();
  }
};

struct Runner
{
  vtkSmartPointer<vtkLightDiffusion> Filter;
  vtkNew<ldtest::MessageObserver> Own, Executive;
  bool LastRan = false;
  void Reset()
  {
    this->Filter = vtkSmartPointer<vtkLightDiffusion>::New();
    this->Filter->AddObserver(vtkCommand::ErrorEvent, this->Own);
    this->Filter->AddObserver(vtkCommand::WarningEvent, this->Own);
    this->Filter->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, this->Executive);
    this->Filter->GetExecutive()->AddObserver(vtkCommand::WarningEvent, this->Executive);
    this->LastRan = false;
  }
};

void Apply(vtkLightDiffusion* f, const Settings& s, int backend)
{
  f->SetBackend(backend);
  f->SetDevice("");
  f->SetDeviceMemoryLimit(s.MemoryLimit);
  f->SetPrecision(s.Precision);
  f->SetDiffusionMode(s.DiffusionMode);
  f->SetDiffusionCoefficient(s.D0);
  f->SetGradientContrast(s.Kappa);
  f->RemoveAllDiffusionPoints();
  for (const TFPoint& p : s.DTF)
  {
    f->AddDiffusionPoint(p.X, p.Y);
  }
  f->SetAbsorptionMode(s.AbsorptionMode);
  f->SetAlbedo(s.Albedo);
  f->SetAbsorptionCoefficient(s.Ka);
  f->RemoveAllAbsorptionPoints();
  for (const TFPoint& p : s.KaTF)
  {
    f->AddAbsorptionPoint(p.X, p.Y);
  }
  f->SetSourceRadius(s.Radius);
  f->SetSourceStrength(s.Strength);
  f->SetEmissionMode(s.Emission);
  f->SetTimeStepMode(s.TimeStepMode);
  f->SetTimeStepFraction(s.Fraction);
  f->SetTimeStep(s.TimeStep);
  f->SetSolver(s.Solver);
  f->SetBoundaryCondition(s.Boundary);
  f->SetResolutionFactor(s.Resolution);
  f->SetNumberOfIterations(s.Iterations);
  f->SetConvergenceTolerance(s.Tolerance);
  f->SetConvergenceCheckInterval(s.CheckInterval);
  f->SetIterationsPerTimeStep(s.IterationsPerTimeStep);
  f->SetRegionThreshold(s.RegionThreshold);
  f->SetRegionScale(s.RegionScale);
  f->SetRegionDecades(s.RegionDecades);
  f->SetAutomaticContrast(s.AutoContrast);
  f->SetAutomaticAbsorption(s.AutoAbsorption);
  f->SetAutomaticRadius(s.AutoRadius);
  f->SetComputeIrradiance(s.Irradiance);
  f->SetUseInitialFluence(false);
  f->SetComputeHistory(false);
  f->SetSeedLabelArray("");
  f->SetInputArrayToProcess(
    0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, vtkDataSetAttributes::SCALARS);
  f->SetInputArrayToProcess(1, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "D");
  f->SetInputArrayToProcess(2, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "Ka");
}

/// LD_PROPERTY_PLAIN_UPDATE=1: UpdateTimeStep(t) and Executive::Update() as they are, with
/// whatever update extent an earlier request left on the filter's output.
bool PlainUpdate = false;

double FieldValue(vtkImageData* out, const char* name)
{
  vtkDataArray* a =
    out ? vtkDataArray::SafeDownCast(out->GetFieldData()->GetAbstractArray(name)) : nullptr;
  return a && a->GetNumberOfTuples() > 0 ? a->GetTuple1(0) : -1.0;
}

/// Runs the settings on the runner's filter; `timed` requests go through UpdateTimeStep.
/// Every outcome (the intermediate ones of several time requests too) is appended to `all`.
Outcome Run(Runner& rn, const Settings& s, vtkDataObject* input, vtkDataObject* seeds, int backend,
  std::vector<Outcome>* all = nullptr)
{
  vtkLightDiffusion* f = rn.Filter;
  Apply(f, s, backend);
  f->SetInputData(0, input);
  f->SetInputData(1, seeds);
  const vtkIdType inputPoints =
    vtkDataSet::SafeDownCast(input) ? vtkDataSet::SafeDownCast(input)->GetNumberOfPoints() : 0;
  std::vector<double> requests = s.Timed() ? s.TimeRequests : std::vector<double>{ NaN };
  Outcome o;
  for (std::size_t q = 0; q < requests.size(); ++q)
  {
    o = Outcome();
    o.InputPoints = inputPoints;
    o.PriorValid = rn.LastRan;
    rn.Own->Clear();
    rn.Executive->Clear();
    Captured->Errors.clear();
    const auto t0 = std::chrono::steady_clock::now();
    int status = 0;
    try
    {
      // As a consumer does: the whole extent (and the time, for timed runs) requested
      // explicitly, so that nothing of an earlier request on this filter carries over.
      vtkInformation* outInfo = f->GetOutputInformation(0);
      outInfo->Remove(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP());
      if (PlainUpdate)
      {
        status = s.Timed() ? f->UpdateTimeStep(requests[q]) : f->GetExecutive()->Update();
      }
      else
      {
        f->UpdateInformation();
        vtkNew<vtkInformation> request;
        if (outInfo->Has(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT()))
        {
          int whole[6];
          outInfo->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
          request->Set(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(), whole, 6);
        }
        if (s.Timed())
        {
          request->Set(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP(), requests[q]);
        }
        status = f->Update(request);
      }
    }
    catch (const std::exception& e)
    {
      o.Threw = true;
      o.Exception = e.what();
    }
    catch (...)
    {
      o.Threw = true;
      o.Exception = "(not a std::exception)";
    }
    o.Seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    o.Ran = status == 1 && !o.Threw;
    o.Errors = rn.Own->Errors;
    o.Warnings = rn.Own->Warnings;
    o.ExecutiveErrors = rn.Executive->Errors;
    o.OtherErrors = Captured->Errors;
    vtkImageData* out = f->GetOutput();
    o.Points = out ? out->GetNumberOfPoints() : 0;
    vtkDataArray* phi = out ? out->GetPointData()->GetArray("Fluence") : nullptr;
    o.HasFluence = phi != nullptr;
    o.FluenceIsFloat = vtkFloatArray::SafeDownCast(phi) != nullptr;
    if (phi)
    {
      o.Phi.resize(static_cast<std::size_t>(phi->GetNumberOfTuples()));
      for (vtkIdType i = 0; i < phi->GetNumberOfTuples(); ++i)
      {
        o.Phi[i] = static_cast<float>(phi->GetComponent(i, 0));
      }
    }
    vtkDataArray* e = out ? out->GetPointData()->GetArray("Irradiance") : nullptr;
    o.HasIrradiance = e != nullptr;
    if (e)
    {
      o.IrradianceComponents = e->GetNumberOfComponents();
      o.E.resize(static_cast<std::size_t>(e->GetNumberOfValues()));
      for (vtkIdType i = 0; i < e->GetNumberOfTuples(); ++i)
      {
        for (int c = 0; c < e->GetNumberOfComponents(); ++c)
        {
          o.E[i * e->GetNumberOfComponents() + c] = static_cast<float>(e->GetComponent(i, c));
        }
      }
    }
    o.HasRegion = out && out->GetPointData()->GetArray("Region") != nullptr;
    o.Iterations = FieldValue(out, "LightDiffusionIterations");
    o.Residual = FieldValue(out, "LightDiffusionRelativeChange");
    o.Limit = FieldValue(out, "LightDiffusionStabilityLimit");
    o.TimeStep = FieldValue(out, "LightDiffusionTimeStep");
    if (out && out->GetFieldData()->GetAbstractArray("LightDiffusionSeedValue"))
    {
      o.Automatic = "kappa " + Num(FieldValue(out, "LightDiffusionGradientContrast")) + ", seed value " +
        Num(FieldValue(out, "LightDiffusionSeedValue")) + ", edge value " +
        Num(FieldValue(out, "LightDiffusionEdgeValue"));
    }
    o.Backend = f->GetLastBackend();
    rn.LastRan = o.Ran;
    if (all)
    {
      all->push_back(o);
    }
  }
  return o;
}

/// Relative L2 distance of `a` from `expected`, after allowing `allowance` per value (one
/// float rounding of each side, and an absolute floor below float's normal range).
double Distance(const std::vector<float>& a, const std::vector<double>& expected,
  const std::vector<double>& allowance)
{
  if (a.size() != expected.size())
  {
    return Inf;
  }
  double d2 = 0.0, n2 = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    const double diff = std::max(0.0, std::abs(a[i] - expected[i]) - allowance[i]);
    d2 += diff * diff;
    n2 += expected[i] * expected[i];
  }
  if (!std::isfinite(d2) || !std::isfinite(n2))
  {
    return Inf;
  }
  return n2 > 0.0 ? std::sqrt(d2 / n2) : (d2 > 0.0 ? Inf : 0.0);
}

const double Ulp = 0x1.0p-23; // float's relative rounding, twice over (both sides)
const double Floor = 1e-36;   // below float's normal range (1.2e-38 x 100)

double CompareScalars(
  const std::vector<float>& a, const std::vector<float>& b, double factor, double absolute = 0.0)
{
  std::vector<double> e(b.size()), al(b.size());
  for (std::size_t i = 0; i < b.size(); ++i)
  {
    e[i] = factor * b[i];
    al[i] = Ulp * (std::abs(e[i]) + (i < a.size() ? std::abs(a[i]) : 0.0)) + Floor + absolute;
  }
  return Distance(a, e, al);
}

/// a (3 components) against factor * M * b; differences below `absolute` (per component) are
/// ignored: a scale for fields that are 0 on one side and rounding noise on the other.
double CompareVectors(const std::vector<float>& a, const std::vector<float>& b, double factor,
  const double* m, const Vec3& absolute)
{
  std::vector<double> e(b.size()), al(b.size());
  for (std::size_t p = 0; p + 2 < b.size(); p += 3)
  {
    for (int r = 0; r < 3; ++r)
    {
      double v = 0.0, mag = 0.0;
      for (int c = 0; c < 3; ++c)
      {
        v += m[3 * r + c] * b[p + c];
        mag += std::abs(m[3 * r + c] * b[p + c]);
      }
      e[p + r] = factor * v;
      al[p + r] = Ulp * (std::abs(factor) * mag + (p + r < a.size() ? std::abs(a[p + r]) : 0.0)) +
        Floor + absolute[r];
    }
  }
  return Distance(a, e, al);
}

/// Bounds on |Irradiance| along each index axis: E_a = -D dphi/dx_a, |dphi/dx_a| <= 2 max(phi)
/// / h_a, and the stability limit is 1 / max sum_faces D / h^2, so D / h_a <= h_a / limit
/// (times f^2 on a grid coarser by f). `extra` is added to max(phi): an absolute error per
/// point of the fluence (half storage's flush) bounds the irradiance's the same way.
Vec3 IrradianceScale(const Outcome& o, const Settings& s, double extra = 0.0)
{
  double phi = 0.0;
  for (float v : o.Phi)
  {
    phi = std::max(phi, static_cast<double>(v));
  }
  phi += extra;
  const double f = std::min(8, std::max(1, s.Resolution));
  Vec3 scale = { 0.0, 0.0, 0.0 };
  if (!(o.Limit > 0.0) || !std::isfinite(o.Limit))
  {
    return scale;
  }
  for (int a = 0; a < 3; ++a)
  {
    const double v = s.Dims[a] > 1 ? 2.0 * phi * s.Spacing[a] * f * f / o.Limit : 0.0;
    scale[a] = std::isfinite(v) ? v : 0.0;
  }
  return scale;
}

/// The same bounds in world axes (rows of M), and, `either`, the larger of those and the index
/// axes' ones (for two outputs in the same frame, whichever the filter uses).
Vec3 WorldScale(const Vec3& index, const double* m, double factor, bool either)
{
  Vec3 w;
  for (int r = 0; r < 3; ++r)
  {
    w[r] = 0.0;
    for (int c = 0; c < 3; ++c)
    {
      w[r] += std::abs(m[3 * r + c]) * index[c];
    }
    w[r] = std::abs(factor) * (either ? std::max(w[r], index[r]) : w[r]);
  }
  return w;
}

/// Half storage (documented): values below 6e-8 of the brightest source flush to 0, and the
/// subnormal range below 6.1e-5 of it has an absolute step of 6e-8 of it. In fluence units the
/// brightest source is at most (seeds x strength / voxel volume) for an impulse, and that times
/// the time step for continuous emission (what one step adds); each of N steps may lose one
/// such step, so differences up to N x 6e-8 x that are allowed per point.
double HalfAllowance(const Settings& s, const Outcome& reference)
{
  double volume = 1.0;
  for (int a = 0; a < 3; ++a)
  {
    volume *= s.Dims[a] > 1 ? s.Spacing[a] : 1.0;
  }
  double brightest = static_cast<double>(s.SeedIndex.size()) * std::abs(s.Strength) / volume;
  if (s.Emission != 1)
  {
    brightest *= reference.TimeStep;
  }
  const double allowance = 6e-8 * brightest * std::max(1.0, reference.Iterations);
  return std::isfinite(allowance) ? allowance : 0.0;
}

double PrecisionTolerance(int precision)
{
  return precision == 1 ? 1e-9 : precision == 2 ? 3e-2 : 1e-4;
}

// ---- Failures ----------------------------------------------------------------------------
const char* const SilentReference = "silent wrong answer (OpenCL vs reference)";
const char* const SilentEquivalent = "silent wrong answer (vs equivalent problem)";
const char* const SilentIrradiance = "silent wrong answer (Irradiance)";
const char* const NaNOutput = "NaN or negative output";
const char* const StaleOutput = "stale output after refusal";
const char* const StateLeak = "state leak (a known run differs on a used filter)";
const char* const NoMessage = "error without message";
const char* const ErrorOnSuccess = "error without failure";
const char* const PipelineError = "error without failure (pipeline error during a run)";
const char* const InconsistentBackends = "inconsistent refusal (OpenCL vs reference)";
const char* const InconsistentEquivalent = "inconsistent refusal (equivalent problems)";
const char* const Malformed = "malformed output";
const char* const ExceptionClass = "exception";

struct Failure
{
  std::string Class, Detail;
};

void CheckOutcome(
  const Outcome& o, const std::string& who, bool irradianceWanted, std::vector<Failure>& f)
{
  if (o.Threw)
  {
    f.push_back({ ExceptionClass, who + " threw " + o.Exception });
    return;
  }
  if (!o.Ran)
  {
    if (!o.ClearError())
    {
      f.push_back({ NoMessage,
        who + " failed without an error message (executive said: " + o.FirstError() + ")" });
    }
    if (o.Points != 0 || o.HasFluence)
    {
      f.push_back({ StaleOutput,
        who + " refused (" + o.FirstError() + ") but the output has " + std::to_string(o.Points) +
          " points" +
          (o.HasFluence ? " and a Fluence array of " + std::to_string(o.Phi.size()) + " values"
                        : "") +
          (o.PriorValid ? " (a valid run came first on this filter)" : "") });
    }
    return;
  }
  if (!o.Errors.empty())
  {
    f.push_back({ ErrorOnSuccess, who + " succeeded but reported the error: " + o.FirstError() });
  }
  if (!o.OtherErrors.empty())
  {
    f.push_back({ PipelineError,
      who + " succeeded but the pipeline reported " + std::to_string(o.OtherErrors.size()) +
        " error(s): " + Message(o.OtherErrors.front()) });
  }
  if (!o.HasFluence || !o.FluenceIsFloat || o.Points != o.InputPoints ||
    static_cast<vtkIdType>(o.Phi.size()) != o.InputPoints ||
    (irradianceWanted && (!o.HasIrradiance || o.IrradianceComponents != 3)) ||
    (o.HasIrradiance && static_cast<vtkIdType>(o.E.size()) != 3 * o.InputPoints))
  {
    std::ostringstream os;
    os << who << " output: " << o.Points << " points (input " << o.InputPoints << "), Fluence "
       << (o.HasFluence ? (o.FluenceIsFloat ? "float" : "not float") : "missing") << " with "
       << o.Phi.size() << " values, Irradiance "
       << (o.HasIrradiance ? std::to_string(o.IrradianceComponents) + " components, " +
                std::to_string(o.E.size()) + " values"
                           : "missing");
    f.push_back({ Malformed, os.str() });
  }
  vtkIdType bad = 0, negative = 0;
  for (float v : o.Phi)
  {
    bad += std::isfinite(v) ? 0 : 1;
    negative += v < 0.0f ? 1 : 0;
  }
  vtkIdType badE = 0;
  for (float v : o.E)
  {
    badE += std::isfinite(v) ? 0 : 1;
  }
  if (bad || negative || badE)
  {
    f.push_back({ NaNOutput,
      who + " succeeded with " + std::to_string(bad) + " non-finite and " +
        std::to_string(negative) + " negative Fluence values, " + std::to_string(badE) +
        " non-finite Irradiance values" });
  }
}

// ---- Crash and hang reports --------------------------------------------------------------
char CurrentCase[16384];
std::size_t CurrentLength = 0;

void Report(const char* what)
{
  ssize_t ignored = write(2, what, std::strlen(what));
  ignored = write(2, CurrentCase, CurrentLength);
  (void)ignored;
}

void OnSignal(int sig)
{
  const char* name = sig == SIGSEGV ? "SIGSEGV"
    : sig == SIGBUS                 ? "SIGBUS"
    : sig == SIGFPE                 ? "SIGFPE"
    : sig == SIGILL                 ? "SIGILL"
    : sig == SIGABRT                ? "SIGABRT"
                                    : "SIGALRM";
  ssize_t ignored = write(2, "\nsignal ", 8);
  ignored = write(2, name, std::strlen(name));
  (void)ignored;
  Report(sig == SIGALRM ? "\nHANG: the case below ran over LD_PROPERTY_CASE_TIMEOUT seconds\n"
                        : "\nCRASH: a fatal signal in the case below\n");
  void* frames[64];
  const int count = backtrace(frames, 64);
  backtrace_symbols_fd(frames, count, 2);
  _exit(sig == SIGALRM ? 4 : 3);
}

int EnvInt(const char* name, int fallback)
{
  const char* v = std::getenv(name);
  return v && *v ? std::atoi(v) : fallback;
}

std::uint64_t EnvU64(const char* name, std::uint64_t fallback)
{
  const char* v = std::getenv(name);
  return v && *v ? std::strtoull(v, nullptr, 10) : fallback;
}

/// Learns the stability limit of a setting: a fresh reference filter, fraction mode, 1 step.
double ProbeLimit(const Settings& s)
{
  Settings p = s;
  p.TimeStepMode = 0;
  p.Fraction = 1.0;
  p.StepOfLimit = 0.0;
  p.Solver = 0;
  p.Iterations = 1;
  p.IterationsPerTimeStep = 0;
  p.TimeRequests.clear();
  p.RegionThreshold = 0.0;
  p.Irradiance = false;
  Runner probe;
  probe.Reset();
  auto input = MakeInput(p);
  auto seeds = MakeSeeds(p);
  Run(probe, p, input, seeds, vtkLightDiffusion::BACKEND_REFERENCE);
  return probe.Filter->GetLastStabilityLimit();
}

/// The known valid problem run on used filters (a state-leak check).
Settings PrimeSettings()
{
  Settings s;
  s.Iterations = 20;
  s.Precision = 0;
  return s;
}

struct Stats
{
  int Cases = 0, Failed = 0;
  int BothRan = 0, BothRefused = 0, OneRefused = 0, Equivalence = 0, EquivalenceCompared = 0;
  double MaxRatio[3] = { 0, 0, 0 }; // worst distance / tolerance per precision (both ran)
  double MaxTwinRatio = 0.0;
  int MaxRatioCase[3] = { -1, -1, -1 }, MaxTwinCase = -1;
  std::map<std::string, int> Refusals; // first words of the refusal messages
  std::map<std::string, int> Observations;
};
} // namespace

int TestLightDiffusionProperties(int, char*[])
{
  const int cases = EnvInt("LD_PROPERTY_CASES", 200);
  const int first = EnvInt("LD_PROPERTY_START", 0);
  const std::uint64_t seed = EnvU64("LD_PROPERTY_SEED", 20);
  const int group = std::max(1, EnvInt("LD_PROPERTY_GROUP", 4));
  const int verbose = EnvInt("LD_PROPERTY_VERBOSE", 0);
  const int timeout = std::max(1, EnvInt("LD_PROPERTY_CASE_TIMEOUT", 120));
  PlainUpdate = EnvInt("LD_PROPERTY_PLAIN_UPDATE", 0) != 0;
  vtkNew<CaptureWindow> window;
  Captured = window;
  vtkOutputWindow::SetInstance(window);
  // The window records what no observer took; the logger would also print it to stderr.
  const vtkLogger::Verbosity verbosity = vtkLogger::GetCurrentVerbosityCutoff();
  vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_OFF);

  std::vector<ld::OpenCLDeviceInfo> devices;
  std::string why;
  const bool haveCL = ld::OpenCLContext::ListDevices(devices, why);
  std::printf(
    "TestLightDiffusionProperties: %d cases from %d, seed %llu, groups of %d; OpenCL %s\n", cases,
    first, static_cast<unsigned long long>(seed), group,
    haveCL ? (devices.front().PlatformName + " / " + devices.front().DeviceName).c_str()
           : ("not available (" + why + "): Backend 0 falls back to the reference").c_str());

  std::signal(SIGSEGV, OnSignal);
  std::signal(SIGBUS, OnSignal);
  std::signal(SIGFPE, OnSignal);
  std::signal(SIGILL, OnSignal);
  std::signal(SIGABRT, OnSignal);
  std::signal(SIGALRM, OnSignal);

  // The known valid problem, on a fresh reference filter.
  const Settings prime = PrimeSettings();
  auto primeInput = MakeInput(prime);
  auto primeSeeds = MakeSeeds(prime);
  std::vector<float> primeExpected;
  {
    Runner fresh;
    fresh.Reset();
    const Outcome o =
      Run(fresh, prime, primeInput, primeSeeds, vtkLightDiffusion::BACKEND_REFERENCE);
    if (!o.Ran)
    {
      std::printf("FAIL: the known valid problem does not run: %s\n", o.Summary().c_str());
      return 1;
    }
    primeExpected = o.Phi;
  }

  Runner A, B, C; // OpenCL, reference, canonical (reference)
  Stats stats;
  std::map<std::string, std::pair<int, int>> classes; // class -> (cases, first case)
  std::map<std::string, std::string> examples;
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::pair<double, int>> slowest;
  for (int index = first; index < first + cases; ++index)
  {
    if (index == first || index % group == 0)
    {
      A.Reset();
      B.Reset();
      C.Reset();
    }
    const auto caseStart = std::chrono::steady_clock::now();
    {
      const std::string drawing = "case " + std::to_string(index) +
        " while drawing it (LD_PROPERTY_SEED=" + std::to_string(seed) +
        " LD_PROPERTY_START=" + std::to_string(index) + " LD_PROPERTY_CASES=1)\n";
      CurrentLength = std::min(drawing.size(), sizeof CurrentCase);
      std::memcpy(CurrentCase, drawing.data(), CurrentLength);
    }
    Case c = DrawCase(index, seed);
    // Explicit steps as a fraction of the actual stability limit.
    if (c.Equivalence && c.Canon.TimeStepMode == 1 && c.Canon.StepOfLimit > 0.0)
    {
      const double limit = ProbeLimit(c.Canon);
      c.Canon.TimeStep = c.Canon.StepOfLimit * (std::isfinite(limit) && limit > 0.0 ? limit : 1.0);
      c.Trans.TimeStep = c.Canon.TimeStep * c.T.S / c.T.C;
    }
    else if (!c.Equivalence && c.Trans.TimeStepMode == 1 && c.Trans.StepOfLimit > 0.0)
    {
      const double limit = ProbeLimit(c.Trans);
      c.Trans.TimeStep = c.Trans.StepOfLimit * (std::isfinite(limit) && limit > 0.0 ? limit : 1.0);
    }

    std::ostringstream desc;
    const int groupStart = std::max(first, index - index % group);
    desc << "case " << index << " (" << (c.Equivalence ? "equivalence" : "extreme")
         << (c.Prime ? ", after a known valid run on the same filters" : "")
         << "), replay: LD_PROPERTY_SEED=" << seed << " LD_PROPERTY_START=" << groupStart
         << " LD_PROPERTY_CASES=" << (index - groupStart + 1) << " LD_PROPERTY_GROUP=" << group
         << " LightDiffusionCxxTests TestLightDiffusionProperties\n";
    if (c.Equivalence)
    {
      desc << "  transform: lengths x " << Num(c.T.S) << ", rates x " << Num(c.T.C)
           << ", fluence x " << Num(c.T.K);
      if (c.T.HugeRadiusVoxels > 0.0)
      {
        desc << ", SourceRadius " << Num(c.T.HugeRadiusVoxels)
             << " voxels (the canonical case: one that covers the grid)";
      }
      desc << "\n  run on both backends:\n"
           << Describe(c.Trans) << "  canonical (reference backend):\n"
           << Describe(c.Canon);
    }
    else
    {
      desc << "  drawn as a valid case with lengths x " << Num(c.T.S) << ", rates x " << Num(c.T.C)
           << ", fluence x " << Num(c.T.K)
           << (c.T.HugeRadiusVoxels > 0.0
                  ? ", SourceRadius " + Num(c.T.HugeRadiusVoxels) + " voxels"
                  : std::string())
           << ", then mutated:";
      for (const std::string& m : c.Mutations)
      {
        desc << " [" << m << "]";
      }
      desc << "\n  run on both backends:\n" << Describe(c.Trans);
    }
    const std::string description = desc.str();
    CurrentLength = std::min(description.size(), sizeof CurrentCase);
    std::memcpy(CurrentCase, description.data(), CurrentLength);
    alarm(static_cast<unsigned>(timeout));

    std::vector<Failure> failures;
    std::ostringstream notes;
    if (c.Prime)
    {
      for (Runner* rn : { &A, &B })
      {
        const int backend = rn == &A ? 0 : 1;
        const Outcome o = Run(*rn, prime, primeInput, primeSeeds, backend);
        const double d = o.Ran ? CompareScalars(o.Phi, primeExpected, 1.0) : Inf;
        const double tol = backend == 0 ? PrecisionTolerance(0) : 1e-9;
        if (!o.Ran || d > tol)
        {
          failures.push_back({ StateLeak,
            std::string(backend ? "reference" : "OpenCL") +
              " filter, the known valid problem after the earlier cases: " + o.Summary() +
              ", distance " + Num(d) + " from a fresh filter's result (tolerance " + Num(tol) +
              ")" });
        }
      }
    }

    auto input = MakeInput(c.Trans);
    auto seeds = MakeSeeds(c.Trans);
    const bool wantE = c.Trans.Irradiance;
    std::vector<Outcome> stepsA, stepsB;
    const Outcome a = Run(A, c.Trans, input, seeds, vtkLightDiffusion::BACKEND_OPENCL, &stepsA);
    const Outcome b = Run(B, c.Trans, input, seeds, vtkLightDiffusion::BACKEND_REFERENCE, &stepsB);
    for (std::size_t q = 0; q < stepsA.size(); ++q)
    {
      const std::string suffix =
        stepsA.size() > 1 ? " (time request " + std::to_string(q + 1) + ")" : "";
      CheckOutcome(stepsA[q], "OpenCL" + suffix, wantE, failures);
      CheckOutcome(stepsB[q], "reference" + suffix, wantE, failures);
    }
    notes << "  OpenCL: " << a.Summary() << "\n  reference: " << b.Summary() << "\n";
    if (b.Ran && c.Trans.Timed() && c.Trans.TimeRequests.size() > 1)
    {
      // A request that continues (or restarts) from an earlier one equals the same request on a
      // fresh filter.
      Settings alone = c.Trans;
      alone.TimeRequests = { c.Trans.TimeRequests.back() };
      Runner fresh;
      fresh.Reset();
      const Outcome o = Run(fresh, alone, input, seeds, vtkLightDiffusion::BACKEND_REFERENCE);
      const double d = o.Ran ? CompareScalars(b.Phi, o.Phi, 1.0) : Inf;
      notes << "  the last time request alone on a fresh reference filter: " << o.Summary()
            << ", distance " << d << "\n";
      if (!(d <= 1e-9))
      {
        failures.push_back({ StateLeak,
          "reference: the time request " + Num(c.Trans.TimeRequests.back()) + " after " +
            Num(c.Trans.TimeRequests.front()) + " differs by " + Num(d) +
            " from the same request on a fresh filter (" + o.Summary() + ")" });
      }
    }
    if (a.Ran && b.Ran)
    {
      ++stats.BothRan;
    }
    else if (!a.Ran && !b.Ran)
    {
      ++stats.BothRefused;
      ++stats.Refusals[b.FirstError().substr(0, 48)];
    }
    else
    {
      ++stats.OneRefused;
    }

    // One backend refuses, the other runs: a failure, except the documented cases of half
    // storage on OpenCL, which the reference computes in double: it has no steady-state
    // solver, and it refuses a field that flushed to zero entirely (below its resolution).
    if (a.Ran != b.Ran && !a.Threw && !b.Threw)
    {
      const bool documented = !a.Ran && c.Trans.Precision == 2 &&
        ((c.Trans.Solver == 1 && a.FirstError().find("alf") != std::string::npos) ||
          a.FirstError().find("below half storage's resolution") != std::string::npos);
      if (!documented)
      {
        failures.push_back(
          { InconsistentBackends, "OpenCL " + a.Summary() + "; reference " + b.Summary() });
      }
    }

    // The steady state: how far a solve at these settings may be from the solution.
    // Two steady solves that stop at the same iteration ran the same CG steps: they differ by
    // rounding, amplified by cond(A) (steadySame); stopping elsewhere, by up to how far a solve
    // at these settings may be from the solution (steadyAllowance).
    double steadyAllowance = 0.0, steadySame = 0.0, steadyCond = 1.0;
    if (b.Ran && c.Trans.Solver == 1)
    {
      Settings tight = c.Trans;
      tight.Tolerance = 1e-12;
      tight.Iterations = 5000;
      Runner T;
      T.Reset();
      const Outcome t = Run(T, tight, input, seeds, vtkLightDiffusion::BACKEND_REFERENCE);
      if (t.Ran)
      {
        const double eref = CompareScalars(b.Phi, t.Phi, 1.0);
        const double rref = b.Residual > 0.0 ? b.Residual : 1e-300;
        const double condition = std::min(1e6, std::max(1.0, eref / rref));
        const double tol = c.Trans.Tolerance > 0.0 ? c.Trans.Tolerance : 1e-6;
        // cond(A), estimated: lambda_max <= 2 / (stability limit) (Gershgorin), and the
        // Rayleigh quotient phi.A phi / phi.phi = phi.q / phi.phi of the solution, which its
        // smoothest modes dominate, for lambda_min. One step from 0 gives dt q / (1 + dt Ka),
        // with dt the limit (fraction 1): cond ~ 2 phi.phi / phi.step (Ka only lowers the step,
        // so the estimate errs high). A float CG cannot bring the error below ~cond x 16 eps.
        Settings one = c.Trans;
        one.Solver = 0;
        one.Iterations = 1;
        one.TimeStepMode = 0;
        one.Fraction = 1.0;
        one.StepOfLimit = 0.0;
        one.IterationsPerTimeStep = 0;
        one.TimeRequests.clear();
        one.RegionThreshold = 0.0;
        one.Irradiance = false;
        one.Tolerance = 0.0;
        Runner O;
        O.Reset();
        const Outcome step = Run(O, one, input, seeds, vtkLightDiffusion::BACKEND_REFERENCE);
        double pp = 0.0, ps = 0.0;
        for (std::size_t i = 0; step.Ran && i < t.Phi.size() && i < step.Phi.size(); ++i)
        {
          pp += static_cast<double>(t.Phi[i]) * t.Phi[i];
          ps += static_cast<double>(t.Phi[i]) * step.Phi[i];
        }
        const double cond = ps > 0.0 && std::isfinite(pp) ? std::min(1e12, std::max(1.0, 2.0 * pp / ps)) : 1e12;
        const double floatFloor = c.Trans.Precision == 1 ? 1e-14 * cond : std::max(1e-3, 1e-6 * cond);
        steadyAllowance = 3.0 * eref + std::max(10.0 * condition * tol, floatFloor);
        steadySame = floatFloor;
        steadyCond = cond;
        notes << "  steady state: reference at the settings is " << eref
              << " from the solution (residual " << b.Residual << "), cond(A) ~ " << cond
              << ", allowance " << steadyAllowance << "\n";
      }
      else
      {
        steadyAllowance = steadySame = 1.0;
        notes << "  steady state: no tight reference solution (" << t.Summary()
              << "), not compared\n";
      }
    }
    auto earlyStop = [&](const Outcome& x, const Outcome& y, const Settings& s)
    {
      if (s.Solver != 0 || !(s.Tolerance > 0.0) || s.Timed() || x.Iterations == y.Iterations)
      {
        return 0.0;
      }
      return 2.0 * std::abs(x.Iterations - y.Iterations) * s.Tolerance;
    };

    const int precision = c.Trans.Precision >= 0 && c.Trans.Precision <= 2 ? c.Trans.Precision : 0;
    if (a.Ran && b.Ran)
    {
      const double tol = PrecisionTolerance(precision) +
        (a.Iterations == b.Iterations ? steadySame : steadyAllowance) + earlyStop(a, b, c.Trans);
      const double half = precision == 2 ? HalfAllowance(c.Trans, b) : 0.0;
      const double d = CompareScalars(a.Phi, b.Phi, 1.0, half);
      if (d <= tol && d / tol > stats.MaxRatio[precision])
      {
        stats.MaxRatio[precision] = d / tol;
        stats.MaxRatioCase[precision] = index;
      }
      notes << "  OpenCL vs reference: Fluence " << d << " (tolerance " << tol;
      if (half > 0.0)
      {
        notes << ", after " << half << " per point for half storage's flush to 0";
      }
      notes << ")";
      if (!(d <= tol))
      {
        std::string where;
        if (c.Equivalence)
        {
          // Diagnosis: does OpenCL also disagree on the unit-scale problem? (Fresh filters.)
          Runner fa, fb;
          fa.Reset();
          fb.Reset();
          auto ci = MakeInput(c.Canon);
          auto cs = MakeSeeds(c.Canon);
          const Outcome ca = Run(fa, c.Canon, ci, cs, vtkLightDiffusion::BACKEND_OPENCL);
          const Outcome cb = Run(fb, c.Canon, ci, cs, vtkLightDiffusion::BACKEND_REFERENCE);
          where = ca.Ran && cb.Ran
            ? "; on the canonical (unit-scale) case they differ by " +
              Num(CompareScalars(ca.Phi, cb.Phi, 1.0))
            : "; the canonical case: OpenCL " + ca.Summary() + ", reference " + cb.Summary();
        }
        failures.push_back({ SilentReference,
          "Fluence differs by " + Num(d) + " (relative L2; tolerance " + Num(tol) +
            "); iterations " + Num(a.Iterations) + " vs " + Num(b.Iterations) + where });
      }
      if (d <= tol && a.HasIrradiance && b.HasIrradiance)
      {
        const double m[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
        // Half storage's flush (`half` per point of the fluence) allowed for as in the Fluence.
        Vec3 absolute = WorldScale(
          IrradianceScale(b, c.Trans, half / (10 * tol)), c.Trans.Direction, 10 * tol, true);
        const double dE = CompareVectors(a.E, b.E, 1.0, m, absolute);
        notes << ", Irradiance " << dE << " (tolerance " << 10 * tol << ")";
        if (!(dE <= 10 * tol))
        {
          failures.push_back({ SilentReference,
            "Irradiance differs by " + Num(dE) + " (tolerance " + Num(10 * tol) + ")" });
        }
      }
      notes << "\n";
    }

    if (c.Equivalence)
    {
      ++stats.Equivalence;
      auto canonInput = MakeInput(c.Canon);
      auto canonSeeds = MakeSeeds(c.Canon);
      std::vector<Outcome> stepsC;
      const Outcome k =
        Run(C, c.Canon, canonInput, canonSeeds, vtkLightDiffusion::BACKEND_REFERENCE, &stepsC);
      for (const Outcome& o : stepsC)
      {
        CheckOutcome(o, "canonical", c.Canon.Irradiance, failures);
      }
      notes << "  canonical: " << k.Summary() << "\n";
      if (k.Ran != b.Ran && !k.Threw && !b.Threw)
      {
        failures.push_back({ InconsistentEquivalent,
          "the transformed case on the reference " + b.Summary() + "; the canonical case " +
            k.Summary() });
      }
      if (k.Ran && k.Ran != a.Ran && !a.Threw && !(b.Ran))
      {
        failures.push_back({ InconsistentEquivalent,
          "the transformed case on OpenCL " + a.Summary() + "; the canonical case " +
            k.Summary() });
      }
      for (const Outcome* x : { &b, &a })
      {
        // OpenCL against the canonical case only where the reference has no result to compare.
        if (!(x->Ran && k.Ran) || (x == &a && b.Ran))
        {
          continue;
        }
        const bool isRef = x == &b;
        // The reference on equivalent problems: the same CG steps (scale-invariant) on
        // coefficients that differ by one float rounding, 6e-8, amplified by up to cond(A).
        const double steady = c.Trans.Solver != 1 ? 0.0
          : isRef && x->Iterations == k.Iterations ? 60.0 * 6e-8 * steadyCond
                                                   : steadyAllowance;
        const double twinTol = 1e-5 + std::min(steady, steadyAllowance);
        const double tol =
          twinTol + (isRef ? 0.0 : PrecisionTolerance(precision)) + earlyStop(*x, k, c.Trans);
        const double d = CompareScalars(x->Phi, k.Phi, c.T.K);
        if (isRef)
        {
          ++stats.EquivalenceCompared;
          if (d <= tol && d / tol > stats.MaxTwinRatio)
          {
            stats.MaxTwinRatio = d / tol;
            stats.MaxTwinCase = index;
          }
        }
        const std::string who = isRef ? "reference" : "OpenCL";
        notes << "  " << who << " vs canonical x " << c.T.K << ": Fluence " << d << " (tolerance "
              << tol << ")";
        if (!(d <= tol))
        {
          failures.push_back({ SilentEquivalent,
            who + ": Fluence differs from " + Num(c.T.K) + " x the canonical one by " + Num(d) +
              " (tolerance " + Num(tol) + ")" });
        }
        // Irradiance only where the fluence agrees (else it differs as a consequence).
        if (d <= tol && x->HasIrradiance && k.HasIrradiance)
        {
          const Vec3 absolute = WorldScale(
            IrradianceScale(k, c.Canon), c.Trans.Direction, 10 * tol * c.T.K * c.T.C, false);
          const double dE = CompareVectors(x->E, k.E, c.T.K * c.T.C, c.Trans.Direction, absolute);
          const double identity[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
          const double dIndex = CompareVectors(x->E, k.E, c.T.K * c.T.C, identity, absolute);
          notes << ", Irradiance " << dE << " (in index axes: " << dIndex << ")";
          if (!(dE <= 10 * tol))
          {
            failures.push_back({ SilentIrradiance,
              who + ": Irradiance differs from " + Num(c.T.K * c.T.C) +
                " x M x the canonical one by " + Num(dE) + " (tolerance " + Num(10 * tol) +
                "; without the rotation M it differs by " + Num(dIndex) + ", direction " +
                c.Trans.DirectionName + ")" });
          }
        }
        notes << "\n";
      }
    }
    alarm(0);

    // Observations: accepted settings that are outside the documented ranges.
    if (a.Ran && b.Ran)
    {
      const Settings& s = c.Trans;
      const std::pair<bool, const char*> seen[] = {
        { s.Precision < 0 || s.Precision > 2,
          "Precision outside {0, 1, 2} accepted (runs as single)" },
        { s.Emission < 0 || s.Emission > 1,
          "EmissionMode outside {0, 1} accepted (runs as continuous)" },
        { s.Boundary < 0 || s.Boundary > 1,
          "BoundaryCondition outside {0, 1} accepted (runs as vacuum)" },
        { s.TimeStepMode < 0 || s.TimeStepMode > 1,
          "TimeStepMode outside {0, 1} accepted (runs as fraction)" },
        { s.Resolution < 1 || s.Resolution > 8, "ResolutionFactor outside [1, 8] accepted" },
      };
      for (const auto& o : seen)
      {
        if (o.first)
        {
          ++stats.Observations[o.second];
        }
      }
    }

    ++stats.Cases;
    slowest.push_back(
      { std::chrono::duration<double>(std::chrono::steady_clock::now() - caseStart).count(),
        index });
    if (!failures.empty())
    {
      ++stats.Failed;
      std::printf("FAIL: %s%s", description.c_str(), notes.str().c_str());
      std::map<std::string, bool> seen;
      for (const Failure& f : failures)
      {
        std::printf("  -> %s: %s\n", f.Class.c_str(), f.Detail.c_str());
        if (!seen[f.Class])
        {
          seen[f.Class] = true;
          auto& entry = classes[f.Class];
          if (entry.first++ == 0)
          {
            entry.second = index;
            examples[f.Class] = f.Detail;
          }
        }
      }
      std::fflush(stdout);
    }
    else if (verbose >= 2)
    {
      std::printf("ok: %s%s", description.c_str(), notes.str().c_str());
    }
    else if (verbose)
    {
      std::printf("ok: case %d (%s) %s / %s\n", index, c.Equivalence ? "equivalence" : "extreme",
        a.Summary().c_str(), b.Summary().c_str());
    }
    if ((index - first + 1) % 500 == 0)
    {
      std::printf("... %d cases, %d failed\n", index - first + 1, stats.Failed);
      std::fflush(stdout);
    }
  }
  const double seconds =
    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::printf("\nSummary: %d cases (seed %llu, from %d) in %.1f s: %d failed.\n", stats.Cases,
    static_cast<unsigned long long>(seed), first, seconds, stats.Failed);
  std::printf(
    "  both backends ran %d, both refused %d, one refused %d; equivalence cases %d (%d compared)\n",
    stats.BothRan, stats.BothRefused, stats.OneRefused, stats.Equivalence,
    stats.EquivalenceCompared);
  std::printf(
    "  largest distance / tolerance among the comparisons that passed, OpenCL vs reference: "
    "single %.3g (case %d), double %.3g (case %d), half %.3g (case %d); equivalent problems %.3g "
    "(case %d)\n",
    stats.MaxRatio[0], stats.MaxRatioCase[0], stats.MaxRatio[1], stats.MaxRatioCase[1],
    stats.MaxRatio[2], stats.MaxRatioCase[2], stats.MaxTwinRatio, stats.MaxTwinCase);
  if (!stats.Refusals.empty())
  {
    std::printf("  refusals (both backends), by message:\n");
    for (const auto& r : stats.Refusals)
    {
      std::printf("    %5d  %s\n", r.second, r.first.c_str());
    }
  }
  if (!stats.Observations.empty())
  {
    std::printf("  observations (not failures):\n");
    for (const auto& o : stats.Observations)
    {
      std::printf("    %5d  %s\n", o.second, o.first.c_str());
    }
  }
  std::printf("\n  %-52s %6s  %s\n", "failure class", "cases", "first example");
  for (const auto& entry : classes)
  {
    const int index = entry.second.second;
    const int groupStart = std::max(first, index - index % group);
    std::printf("  %-52s %6d  case %d (LD_PROPERTY_SEED=%llu LD_PROPERTY_START=%d "
                "LD_PROPERTY_CASES=%d): %s\n",
      entry.first.c_str(), entry.second.first, index, static_cast<unsigned long long>(seed),
      groupStart, index - groupStart + 1, examples[entry.first].substr(0, 240).c_str());
  }
  if (classes.empty())
  {
    std::printf("  (none)\n");
  }
  std::printf("\n  slowest cases:");
  std::sort(slowest.rbegin(), slowest.rend());
  for (std::size_t i = 0; i < slowest.size() && i < 5; ++i)
  {
    std::printf(" %d (%.2f s)", slowest[i].second, slowest[i].first);
  }
  std::printf("\n");
  alarm(0);
  vtkOutputWindow::SetInstance(nullptr);
  vtkLogger::SetStderrVerbosity(verbosity);
  Captured = nullptr;
  return stats.Failed == 0 ? 0 : 1;
}
