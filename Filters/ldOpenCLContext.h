// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   ld::OpenCLContext
 * @brief   OpenCL device discovery and selection, one context and queue, a program cache.
 *
 * Device choice is never silent: Select() records which device was taken, and a request that
 * matches none fails with the list of available devices.
 */
#ifndef ldOpenCLContext_h
#define ldOpenCLContext_h

#include "LightDiffusionFiltersModule.h"

#include <cstdint>
#include <map>
#include <string>
#include <vector>

// Opaque OpenCL handles, so that this header does not need CL/cl.h.
typedef struct _cl_platform_id* cl_platform_id;
typedef struct _cl_device_id* cl_device_id;
typedef struct _cl_context* cl_context;
typedef struct _cl_command_queue* cl_command_queue;
typedef struct _cl_program* cl_program;

namespace ld
{

struct OpenCLDeviceInfo
{
  cl_platform_id Platform = nullptr;
  cl_device_id Device = nullptr;
  std::string PlatformName;
  std::string DeviceName;
  /// CL_DRIVER_VERSION (with the device name, the key of the cached step-kernel choice).
  std::string DriverVersion;
  bool IsGPU = false;
  bool HasDouble = false;
  std::uint64_t GlobalMemory = 0;
  std::uint64_t MaxAllocation = 0;
  /// Local memory per work-group, and compute units (PoCL: threads).
  std::uint64_t LocalMemory = 0;
  unsigned int ComputeUnits = 1;
  /// The global memory cache (0 when the device reports none).
  std::uint64_t CacheBytes = 0;
  /// CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT: floats in the device's SIMD register (PoCL: 8 with
  /// AVX2, 16 with AVX-512; 1 on most GPUs). Sets the vector kernels' width (OpenCLStepper).
  unsigned int NativeFloatWidth = 1;
  /// "Platform / Device (GPU|CPU|...)"
  std::string Describe() const;
};

class LIGHTDIFFUSIONFILTERS_EXPORT OpenCLContext
{
public:
  OpenCLContext() = default;
  ~OpenCLContext();
  OpenCLContext(const OpenCLContext&) = delete;
  OpenCLContext& operator=(const OpenCLContext&) = delete;

  /**
   * All devices of all platforms. Returns false with a message when the OpenCL runtime has no
   * platform at all (no ICD installed), which callers treat as "OpenCL unavailable".
   */
  static bool ListDevices(std::vector<OpenCLDeviceInfo>& devices, std::string& error);

  /**
   * Chooses a device: an empty request takes the first GPU, else the first device; otherwise
   * the first device whose description contains the request (case-insensitive). Creates the
   * context and queue. Re-selecting the same device keeps them (and the program cache).
   */
  bool Select(const std::string& request, std::string& error);

  bool IsReady() const { return this->Context != nullptr; }
  const OpenCLDeviceInfo& GetDevice() const { return this->Info; }
  cl_context GetContext() const { return this->Context; }
  cl_command_queue GetQueue() const { return this->Queue; }

  /// Builds (or returns the cached) program for these options; the build log is in error.
  cl_program GetProgram(const std::string& options, std::string& error);
  /// The same for another source (cached by source and options), e.g. to check that a build
  /// failure reports the compiler's log.
  cl_program GetProgram(const std::string& source, const std::string& options, std::string& error);

  /// "CL_OUT_OF_RESOURCES (-5)".
  static std::string ErrorName(int code);

private:
  void Release();
  OpenCLDeviceInfo Info;
  cl_context Context = nullptr;
  cl_command_queue Queue = nullptr;
  std::map<std::string, cl_program> Programs;
};

} // namespace ld

#endif
