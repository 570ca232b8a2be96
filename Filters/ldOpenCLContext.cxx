// SPDX-License-Identifier: BSD-3-Clause
#include "ldOpenCLContext.h"

#include "ldKernels.h"

#define CL_TARGET_OPENCL_VERSION 120
#ifdef __APPLE__
#include <OpenCL/cl.h>
#else
#include <CL/cl.h>
#endif

#include <algorithm>
#include <cctype>
#include <cstring>
#include <functional>
#include <sstream>

namespace ld
{

namespace
{
std::string PlatformString(cl_platform_id p, cl_platform_info what)
{
  std::size_t size = 0;
  if (clGetPlatformInfo(p, what, 0, nullptr, &size) != CL_SUCCESS || size == 0)
  {
    return std::string();
  }
  std::string s(size, '\0');
  clGetPlatformInfo(p, what, size, &s[0], nullptr);
  s.resize(std::strlen(s.c_str()));
  return s;
}

std::string DeviceString(cl_device_id d, cl_device_info what)
{
  std::size_t size = 0;
  if (clGetDeviceInfo(d, what, 0, nullptr, &size) != CL_SUCCESS || size == 0)
  {
    return std::string();
  }
  std::string s(size, '\0');
  clGetDeviceInfo(d, what, size, &s[0], nullptr);
  s.resize(std::strlen(s.c_str()));
  return s;
}

std::string Lower(std::string s)
{
  std::transform(
    s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}
}

std::string OpenCLDeviceInfo::Describe() const
{
  return this->PlatformName + " / " + this->DeviceName + (this->IsGPU ? " (GPU)" : " (CPU)");
}

OpenCLContext::~OpenCLContext()
{
  this->Release();
}

void OpenCLContext::Release()
{
  for (auto& entry : this->Programs)
  {
    clReleaseProgram(entry.second);
  }
  this->Programs.clear();
  if (this->Queue)
  {
    clReleaseCommandQueue(this->Queue);
    this->Queue = nullptr;
  }
  if (this->Context)
  {
    clReleaseContext(this->Context);
    this->Context = nullptr;
  }
  this->Info = OpenCLDeviceInfo();
}

bool OpenCLContext::ListDevices(std::vector<OpenCLDeviceInfo>& devices, std::string& error)
{
  devices.clear();
  cl_uint np = 0;
  cl_int err = clGetPlatformIDs(0, nullptr, &np);
  if (err != CL_SUCCESS || np == 0)
  {
    error = "no OpenCL platform is installed (clGetPlatformIDs: " +
      (err == CL_SUCCESS ? std::string("0 platforms") : ErrorName(err)) +
      "); install an OpenCL driver such as pocl-opencl-icd";
    return false;
  }
  std::vector<cl_platform_id> platforms(np);
  clGetPlatformIDs(np, platforms.data(), nullptr);
  for (cl_platform_id p : platforms)
  {
    cl_uint nd = 0;
    if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, 0, nullptr, &nd) != CL_SUCCESS || nd == 0)
    {
      continue;
    }
    std::vector<cl_device_id> ids(nd);
    clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, nd, ids.data(), nullptr);
    for (cl_device_id d : ids)
    {
      OpenCLDeviceInfo info;
      info.Platform = p;
      info.Device = d;
      info.PlatformName = PlatformString(p, CL_PLATFORM_NAME);
      info.DeviceName = DeviceString(d, CL_DEVICE_NAME);
      info.DriverVersion = DeviceString(d, CL_DRIVER_VERSION);
      cl_device_type type = 0;
      clGetDeviceInfo(d, CL_DEVICE_TYPE, sizeof(type), &type, nullptr);
      info.IsGPU = (type & CL_DEVICE_TYPE_GPU) != 0;
      cl_device_fp_config fp64 = 0;
      clGetDeviceInfo(d, CL_DEVICE_DOUBLE_FP_CONFIG, sizeof(fp64), &fp64, nullptr);
      info.HasDouble = fp64 != 0;
      cl_ulong mem = 0;
      clGetDeviceInfo(d, CL_DEVICE_GLOBAL_MEM_SIZE, sizeof(mem), &mem, nullptr);
      info.GlobalMemory = mem;
      clGetDeviceInfo(d, CL_DEVICE_MAX_MEM_ALLOC_SIZE, sizeof(mem), &mem, nullptr);
      info.MaxAllocation = mem;
      clGetDeviceInfo(d, CL_DEVICE_LOCAL_MEM_SIZE, sizeof(mem), &mem, nullptr);
      info.LocalMemory = mem;
      mem = 0;
      clGetDeviceInfo(d, CL_DEVICE_GLOBAL_MEM_CACHE_SIZE, sizeof(mem), &mem, nullptr);
      info.CacheBytes = mem;
      cl_uint units = 1;
      clGetDeviceInfo(d, CL_DEVICE_MAX_COMPUTE_UNITS, sizeof(units), &units, nullptr);
      info.ComputeUnits = units > 0 ? units : 1;
      cl_uint width = 1;
      clGetDeviceInfo(d, CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT, sizeof(width), &width, nullptr);
      info.NativeFloatWidth = width > 0 ? width : 1;
      devices.push_back(info);
    }
  }
  if (devices.empty())
  {
    error = "the installed OpenCL platforms expose no device";
    return false;
  }
  return true;
}

bool OpenCLContext::Select(const std::string& request, std::string& error)
{
  std::vector<OpenCLDeviceInfo> devices;
  if (!ListDevices(devices, error))
  {
    return false;
  }
  const OpenCLDeviceInfo* chosen = nullptr;
  if (request.empty())
  {
    auto gpu = std::find_if(
      devices.begin(), devices.end(), [](const OpenCLDeviceInfo& d) { return d.IsGPU; });
    chosen = gpu != devices.end() ? &*gpu : &devices.front();
  }
  else
  {
    const std::string want = Lower(request);
    for (const OpenCLDeviceInfo& d : devices)
    {
      if (Lower(d.Describe()).find(want) != std::string::npos)
      {
        chosen = &d;
        break;
      }
    }
    if (!chosen)
    {
      std::ostringstream os;
      os << "no OpenCL device matches \"" << request << "\". Available devices:";
      for (const OpenCLDeviceInfo& d : devices)
      {
        os << "\n  " << d.Describe();
      }
      error = os.str();
      return false;
    }
  }
  if (this->Context && this->Info.Device == chosen->Device)
  {
    return true;
  }
  this->Release();
  cl_int err = CL_SUCCESS;
  cl_context_properties props[] = { CL_CONTEXT_PLATFORM,
    reinterpret_cast<cl_context_properties>(chosen->Platform), 0 };
  this->Context = clCreateContext(props, 1, &chosen->Device, nullptr, nullptr, &err);
  if (err != CL_SUCCESS)
  {
    this->Context = nullptr;
    error = "clCreateContext failed for " + chosen->Describe() + ": " + ErrorName(err);
    return false;
  }
  this->Queue = clCreateCommandQueue(this->Context, chosen->Device, 0, &err);
  if (err != CL_SUCCESS)
  {
    this->Queue = nullptr;
    error = "clCreateCommandQueue failed for " + chosen->Describe() + ": " + ErrorName(err);
    this->Release();
    return false;
  }
  this->Info = *chosen;
  return true;
}

cl_program OpenCLContext::GetProgram(const std::string& options, std::string& error)
{
  return this->GetProgram(std::string(ldKernels), options, error);
}

cl_program OpenCLContext::GetProgram(
  const std::string& text, const std::string& options, std::string& error)
{
  // Keyed by options and source: programs are specialised by their build options.
  const std::string key = options + '\n' + std::to_string(std::hash<std::string>()(text));
  auto found = this->Programs.find(key);
  if (found != this->Programs.end())
  {
    return found->second;
  }
  const char* source = text.c_str();
  cl_int err = CL_SUCCESS;
  cl_program program = clCreateProgramWithSource(this->Context, 1, &source, nullptr, &err);
  if (err != CL_SUCCESS)
  {
    error = "clCreateProgramWithSource: " + ErrorName(err);
    return nullptr;
  }
  err = clBuildProgram(program, 1, &this->Info.Device, options.c_str(), nullptr, nullptr);
  if (err != CL_SUCCESS)
  {
    std::string log = "(no log)";
    std::size_t size = 0;
    if (clGetProgramBuildInfo(program, this->Info.Device, CL_PROGRAM_BUILD_LOG, 0, nullptr, &size) ==
        CL_SUCCESS &&
      size > 1)
    {
      log.assign(size, '\0');
      clGetProgramBuildInfo(
        program, this->Info.Device, CL_PROGRAM_BUILD_LOG, size, &log[0], nullptr);
    }
    error = "building the light-diffusion kernels for " + this->Info.Describe() + " with \"" +
      options + "\" failed: " + ErrorName(err) + "\nBuild log:\n" + log;
    clReleaseProgram(program);
    return nullptr;
  }
  this->Programs[key] = program;
  return program;
}

std::string OpenCLContext::ErrorName(int code)
{
  const char* name = "unknown OpenCL error";
  switch (code)
  {
#define LD_CASE(x)                                                                                 \
  case x:                                                                                          \
    name = #x;                                                                                     \
    break
    LD_CASE(CL_DEVICE_NOT_FOUND);
    LD_CASE(CL_DEVICE_NOT_AVAILABLE);
    LD_CASE(CL_COMPILER_NOT_AVAILABLE);
    LD_CASE(CL_MEM_OBJECT_ALLOCATION_FAILURE);
    LD_CASE(CL_OUT_OF_RESOURCES);
    LD_CASE(CL_OUT_OF_HOST_MEMORY);
    LD_CASE(CL_BUILD_PROGRAM_FAILURE);
    LD_CASE(CL_INVALID_VALUE);
    LD_CASE(CL_INVALID_PLATFORM);
    LD_CASE(CL_INVALID_DEVICE);
    LD_CASE(CL_INVALID_CONTEXT);
    LD_CASE(CL_INVALID_COMMAND_QUEUE);
    LD_CASE(CL_INVALID_MEM_OBJECT);
    LD_CASE(CL_INVALID_BUILD_OPTIONS);
    LD_CASE(CL_INVALID_PROGRAM);
    LD_CASE(CL_INVALID_PROGRAM_EXECUTABLE);
    LD_CASE(CL_INVALID_KERNEL_NAME);
    LD_CASE(CL_INVALID_KERNEL);
    LD_CASE(CL_INVALID_ARG_INDEX);
    LD_CASE(CL_INVALID_ARG_VALUE);
    LD_CASE(CL_INVALID_ARG_SIZE);
    LD_CASE(CL_INVALID_KERNEL_ARGS);
    LD_CASE(CL_INVALID_WORK_DIMENSION);
    LD_CASE(CL_INVALID_WORK_GROUP_SIZE);
    LD_CASE(CL_INVALID_WORK_ITEM_SIZE);
    LD_CASE(CL_INVALID_GLOBAL_OFFSET);
    LD_CASE(CL_INVALID_BUFFER_SIZE);
    LD_CASE(CL_INVALID_GLOBAL_WORK_SIZE);
#undef LD_CASE
    case -1001:
      name = "CL_PLATFORM_NOT_FOUND_KHR";
      break;
    default:
      break;
  }
  std::ostringstream os;
  os << name << " (" << code << ")";
  return os.str();
}

} // namespace ld
