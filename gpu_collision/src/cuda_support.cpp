// CUDA error reporting and device initialization.
#include "trajlut/gpu_collision/cuda_support.h"

#include <map>
#include <mutex>
#include <stdexcept>
#include <string>

namespace trajlut::collision::cuda {

void throw_cuda_error(cudaError_t e, const char* expr, const char* file, int line) {
  throw std::runtime_error(std::string(file) + ":" + std::to_string(line) + ": " + expr + ": " +
                           cudaGetErrorName(e) + ": " + cudaGetErrorString(e));
}

namespace {
struct DeviceCount {
  int count = 0;
  cudaError_t error = cudaSuccess;
};
const DeviceCount& device_count() {
  static const DeviceCount c = [] {
    DeviceCount r;
    r.error = cudaGetDeviceCount(&r.count);
    if (r.error != cudaSuccess) {
      r.count = 0;
      cudaGetLastError();  // clear the sticky-free error so later calls start clean
    }
    return r;
  }();
  return c;
}
}  // namespace

int usable_device_count() { return device_count().count; }

int init_device() {
  const DeviceCount& c = device_count();
  if (c.count == 0) {
    const std::string why = c.error == cudaSuccess ? std::string("the CUDA runtime reports no device")
                                                   : std::string(cudaGetErrorName(c.error)) + ": " +
                                                         cudaGetErrorString(c.error);
    throw std::runtime_error("trajlut CUDA backend: no usable GPU (" + why +
                             "); use Backend::kCpu explicitly");
  }
  int device = 0;
  TRAJLUT_CUDA_CHECK(cudaGetDevice(&device));
  TRAJLUT_CUDA_CHECK(cudaFree(nullptr));  // creates the primary context now, not inside a timed call
  return device;
}

const cudaDeviceProp& device_properties(int device) {
  static std::mutex mutex;
  static std::map<int, cudaDeviceProp> cache;  // node-based: references stay valid
  const std::lock_guard<std::mutex> lock(mutex);
  auto it = cache.find(device);
  if (it == cache.end()) {
    cudaDeviceProp p{};
    TRAJLUT_CUDA_CHECK(cudaGetDeviceProperties(&p, device));
    it = cache.emplace(device, p).first;
  }
  return it->second;
}

}  // namespace trajlut::collision::cuda
