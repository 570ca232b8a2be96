// SPDX-License-Identifier: BSD-3-Clause
// The copy bandwidth of an OpenCL device, for the benchmarks' "% of copy" (ldBenchmark,
// ldFusedTiles): clEnqueueCopyBuffer, a float and a float4 copy kernel (the better copy is
// the reference), and a 2-read-1-write kernel with the D-field step's traffic pattern, each
// timed over `count` back-to-back operations after a warm-up round.
#ifndef ldBenchmarkBandwidth_h
#define ldBenchmarkBandwidth_h

#include "ldBenchmarkCL.h"
#include "ldOpenCLContext.h"

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

namespace ldbench
{
inline double Median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

struct Stats
{
  double Median = 0.0, Min = 0.0, Max = 0.0;
};

inline Stats Summarise(const std::vector<double>& v)
{
  Stats s;
  s.Median = Median(v);
  s.Min = *std::min_element(v.begin(), v.end());
  s.Max = *std::max_element(v.begin(), v.end());
  return s;
}

static const char* const BandwidthSource = R"CLC(
__kernel void ld_bw_copy(__global const float* restrict a, __global float* restrict b)
{
  const size_t i = get_global_id(0);
  b[i] = a[i];
}
__kernel void ld_bw_copy4(__global const float4* restrict a, __global float4* restrict b)
{
  const size_t i = get_global_id(0);
  b[i] = a[i];
}
__kernel void ld_bw_add(__global const float* restrict a, __global const float* restrict b,
  __global float* restrict c)
{
  const size_t i = get_global_id(0);
  c[i] = 0.5f * (a[i] + b[i]); // stays bounded however often it runs
}
)CLC";

/// Copy bandwidth of one OpenCL device, on its own context (the same device as the solver's).
class DeviceBandwidth
{
public:
  struct Method
  {
    std::string Name;
    double BytesMoved = 0.0; // per repetition
    Stats Ms;                // per repetition
    double GBps(double ms) const { return this->BytesMoved / (ms * 1e-3) / 1e9; }
  };

  ~DeviceBandwidth()
  {
    for (cl_kernel k : { this->Copy, this->Copy4, this->Add })
    {
      if (k)
      {
        this->CL.ReleaseKernel(k);
      }
    }
    if (this->Program)
    {
      this->CL.ReleaseProgram(this->Program);
    }
  }

  bool Initialize(const std::string& device, std::string& error)
  {
    if (!this->CL.Load(error) || !this->Context.Select(device, error))
    {
      return false;
    }
    cl_int err = CL_SUCCESS;
    const char* src = BandwidthSource;
    this->Program =
      this->CL.CreateProgramWithSource(this->Context.GetContext(), 1, &src, nullptr, &err);
    if (err != CL_SUCCESS)
    {
      error = "clCreateProgramWithSource: " + ld::OpenCLContext::ErrorName(err);
      return false;
    }
    cl_device_id dev = this->Context.GetDevice().Device;
    err = this->CL.BuildProgram(this->Program, 1, &dev, "", nullptr, nullptr);
    if (err != CL_SUCCESS)
    {
      std::size_t size = 0;
      this->CL.GetProgramBuildInfo(this->Program, dev, CL_PROGRAM_BUILD_LOG, 0, nullptr, &size);
      std::string log(size, '\0');
      this->CL.GetProgramBuildInfo(
        this->Program, dev, CL_PROGRAM_BUILD_LOG, size, &log[0], nullptr);
      error = "clBuildProgram: " + ld::OpenCLContext::ErrorName(err) + "\n" + log;
      return false;
    }
    this->Copy = this->CL.CreateKernel(this->Program, "ld_bw_copy", &err);
    if (err == CL_SUCCESS)
    {
      this->Copy4 = this->CL.CreateKernel(this->Program, "ld_bw_copy4", &err);
    }
    if (err == CL_SUCCESS)
    {
      this->Add = this->CL.CreateKernel(this->Program, "ld_bw_add", &err);
    }
    if (err != CL_SUCCESS)
    {
      error = "clCreateKernel: " + ld::OpenCLContext::ErrorName(err);
      return false;
    }
    return true;
  }

  std::string GetDeviceName() const { return this->Context.GetDevice().Describe(); }

  /**
   * Times `count` back-to-back operations on buffers of `bytes` (rounded up to 16), ping-pong,
   * `repeats` times after one warm-up round; returns the copy-buffer, copy-kernel (float and
   * float4: the better one is reported as "copy kernel") and add-kernel results.
   */
  bool Measure(std::size_t bytes, int count, int repeats, std::vector<Method>& methods,
    std::string& error)
  {
    methods.clear();
    bytes = (bytes + 15) / 16 * 16;
    cl_context ctx = this->Context.GetContext();
    cl_command_queue q = this->Context.GetQueue();
    cl_mem buf[3] = { nullptr, nullptr, nullptr };
    bool ok = true;
    auto check = [&](cl_int err, const char* what) {
      if (ok && err != CL_SUCCESS)
      {
        error = std::string(what) + ": " + ld::OpenCLContext::ErrorName(err);
        ok = false;
      }
      return ok;
    };
    for (cl_mem& b : buf)
    {
      cl_int err = CL_SUCCESS;
      b = this->CL.CreateBuffer(ctx, CL_MEM_READ_WRITE, bytes, nullptr, &err);
      if (!check(err, "clCreateBuffer"))
      {
        break;
      }
      // First touch here, not in the timed loop.
      const float value = 1.0f;
      check(this->CL.EnqueueFillBuffer(q, b, &value, sizeof(value), 0, bytes, 0, nullptr, nullptr),
        "clEnqueueFillBuffer");
    }
    check(this->CL.Finish(q), "clFinish");

    const std::size_t floats = bytes / 4;
    auto time = [&](const char* name, double moved, auto&& enqueue) {
      if (!ok)
      {
        return;
      }
      std::vector<double> ms;
      for (int r = -1; r < repeats && ok; ++r) // r = -1: warm-up (kernel compilation)
      {
        const auto t0 = std::chrono::steady_clock::now();
        for (int c = 0; c < count && ok; ++c)
        {
          enqueue(c);
        }
        check(this->CL.Finish(q), "clFinish");
        const auto t1 = std::chrono::steady_clock::now();
        if (r >= 0)
        {
          ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count() / count);
        }
      }
      if (ok)
      {
        Method m;
        m.Name = name;
        m.BytesMoved = moved;
        m.Ms = Summarise(ms);
        methods.push_back(m);
      }
    };
    time("copy-buffer", 2.0 * bytes, [&](int c) {
      check(this->CL.EnqueueCopyBuffer(
              q, buf[c % 2], buf[1 - c % 2], 0, 0, bytes, 0, nullptr, nullptr),
        "clEnqueueCopyBuffer");
    });
    auto copyKernel = [&](cl_kernel k, std::size_t global) {
      return [&, k, global](int c) {
        cl_int err = this->CL.SetKernelArg(k, 0, sizeof(cl_mem), &buf[c % 2]);
        err |= this->CL.SetKernelArg(k, 1, sizeof(cl_mem), &buf[1 - c % 2]);
        check(err, "clSetKernelArg(copy)");
        check(this->CL.EnqueueNDRangeKernel(q, k, 1, nullptr, &global, nullptr, 0, nullptr, nullptr),
          "clEnqueueNDRangeKernel(copy)");
      };
    };
    time("copy-kernel-float", 2.0 * bytes, copyKernel(this->Copy, floats));
    time("copy-kernel-float4", 2.0 * bytes, copyKernel(this->Copy4, floats / 4));
    time("add-kernel", 3.0 * bytes, [&](int c) {
      // c = (a + b)/2, with the output rotating so that nothing stays in a cache on purpose.
      cl_int err = this->CL.SetKernelArg(this->Add, 0, sizeof(cl_mem), &buf[c % 3]);
      err |= this->CL.SetKernelArg(this->Add, 1, sizeof(cl_mem), &buf[(c + 1) % 3]);
      err |= this->CL.SetKernelArg(this->Add, 2, sizeof(cl_mem), &buf[(c + 2) % 3]);
      check(err, "clSetKernelArg(add)");
      check(this->CL.EnqueueNDRangeKernel(
              q, this->Add, 1, nullptr, &floats, nullptr, 0, nullptr, nullptr),
        "clEnqueueNDRangeKernel(add)");
    });
    for (cl_mem b : buf)
    {
      if (b)
      {
        this->CL.ReleaseMemObject(b);
      }
    }
    return ok;
  }

private:
  ldbench::CLApi CL;
  ld::OpenCLContext Context;
  cl_program Program = nullptr;
  cl_kernel Copy = nullptr, Copy4 = nullptr, Add = nullptr;
};


/// The best copy of `methods` (GB/s at the median), 0 if none.
inline double BestCopyGBps(const std::vector<DeviceBandwidth::Method>& methods)
{
  double best = 0.0;
  for (const auto& m : methods)
  {
    if (m.Name.compare(0, 4, "copy") == 0)
    {
      best = std::max(best, m.GBps(m.Ms.Median));
    }
  }
  return best;
}
}

#endif
