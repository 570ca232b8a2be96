// SPDX-License-Identifier: BSD-3-Clause
// The few raw OpenCL entry points that ldBenchmark's copy-bandwidth measurement needs.
//
// The library links OpenCL privately, so the benchmark does not link libOpenCL itself: by
// default the entry points are looked up at run time in the libOpenCL.so.1 that the library
// has already loaded (the same ICD loader, hence the same platforms and devices). Building
// with LD_BENCHMARK_LINK_OPENCL defined (and OpenCL::OpenCL linked to ldBenchmark) calls
// them directly instead.
#ifndef ldBenchmarkCL_h
#define ldBenchmarkCL_h

#ifndef CL_TARGET_OPENCL_VERSION
#define CL_TARGET_OPENCL_VERSION 120
#endif
#include <CL/cl.h>

#ifndef LD_BENCHMARK_LINK_OPENCL
#include <dlfcn.h>
#endif

#include <string>

namespace ldbench
{

struct CLApi
{
  decltype(&clCreateBuffer) CreateBuffer = nullptr;
  decltype(&clReleaseMemObject) ReleaseMemObject = nullptr;
  decltype(&clEnqueueCopyBuffer) EnqueueCopyBuffer = nullptr;
  decltype(&clEnqueueFillBuffer) EnqueueFillBuffer = nullptr;
  decltype(&clFinish) Finish = nullptr;
  decltype(&clCreateProgramWithSource) CreateProgramWithSource = nullptr;
  decltype(&clBuildProgram) BuildProgram = nullptr;
  decltype(&clGetProgramBuildInfo) GetProgramBuildInfo = nullptr;
  decltype(&clReleaseProgram) ReleaseProgram = nullptr;
  decltype(&clCreateKernel) CreateKernel = nullptr;
  decltype(&clReleaseKernel) ReleaseKernel = nullptr;
  decltype(&clSetKernelArg) SetKernelArg = nullptr;
  decltype(&clEnqueueNDRangeKernel) EnqueueNDRangeKernel = nullptr;

  /// Fills the table; false (with a message) when an entry point cannot be found.
  bool Load(std::string& error)
  {
#ifdef LD_BENCHMARK_LINK_OPENCL
#define LDB_CL(name) this->name = &cl##name
#else
    void* lib = dlopen("libOpenCL.so.1", RTLD_NOW | RTLD_LOCAL);
    if (!lib)
    {
      lib = dlopen("libOpenCL.so", RTLD_NOW | RTLD_LOCAL);
    }
    if (!lib)
    {
      error = std::string("cannot load libOpenCL: ") + dlerror();
      return false;
    }
    // The handle is kept for the life of the process (the library holds the loader anyway).
#define LDB_CL(name)                                                                              \
  this->name = reinterpret_cast<decltype(this->name)>(dlsym(lib, "cl" #name));                     \
  if (!this->name)                                                                                 \
  {                                                                                                \
    error = "libOpenCL has no cl" #name;                                                           \
    return false;                                                                                  \
  }
#endif
    LDB_CL(CreateBuffer);
    LDB_CL(ReleaseMemObject);
    LDB_CL(EnqueueCopyBuffer);
    LDB_CL(EnqueueFillBuffer);
    LDB_CL(Finish);
    LDB_CL(CreateProgramWithSource);
    LDB_CL(BuildProgram);
    LDB_CL(GetProgramBuildInfo);
    LDB_CL(ReleaseProgram);
    LDB_CL(CreateKernel);
    LDB_CL(ReleaseKernel);
    LDB_CL(SetKernelArg);
    LDB_CL(EnqueueNDRangeKernel);
#undef LDB_CL
    (void)error;
    return true;
  }
};

} // namespace ldbench

#endif
