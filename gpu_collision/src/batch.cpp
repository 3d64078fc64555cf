// Host API entry points: backend choice, and whether a GPU can be used.
#include <stdexcept>
#include <string>

#include "batch_impl.h"
#if defined(TRAJLUT_HAVE_CUDA)
#include "trajlut/gpu_collision/cuda_support.h"
#endif

namespace trajlut::collision {

bool cuda_available() {
#if defined(TRAJLUT_HAVE_CUDA)
  return cuda::usable_device_count() > 0;
#else
  return false;
#endif
}

int cuda_device_count() {
#if defined(TRAJLUT_HAVE_CUDA)
  return cuda::usable_device_count();
#else
  return 0;
#endif
}

void set_cuda_device(int device) {
#if defined(TRAJLUT_HAVE_CUDA)
  const int count = cuda::usable_device_count();
  if (device < 0 || device >= count) {
    throw std::runtime_error("CUDA device " + std::to_string(device) + " requested, but " +
                             std::to_string(count) + " usable device(s) are present" +
                             (count > 0 ? " (valid: 0.." + std::to_string(count - 1) + ")" : ""));
  }
  TRAJLUT_CUDA_CHECK(cudaSetDevice(device));
#else
  throw std::runtime_error("CUDA device " + std::to_string(device) +
                           " requested, but this trajlut build has no CUDA path (configured without nvcc)");
#endif
}

std::string cuda_device_name() {
#if defined(TRAJLUT_HAVE_CUDA)
  return cuda::device_properties(cuda::init_device()).name;
#else
  throw std::runtime_error("cuda_device_name(): this trajlut build has no CUDA path (configured without nvcc)");
#endif
}

std::unique_ptr<BatchEvaluator> make_evaluator(const CollisionModel& model, Backend backend,
                                               Precision precision) {
  return make_evaluator(model, backend, precision, EvaluatorOptions{});
}

std::unique_ptr<BatchEvaluator> make_evaluator(const CollisionModel& model, Backend backend, Precision precision,
                                               const EvaluatorOptions& options) {
  switch (backend) {
    case Backend::kCpu:
      return make_cpu_evaluator(model, precision, options);
    case Backend::kCuda:
#if defined(TRAJLUT_HAVE_CUDA)
      return make_cuda_evaluator(model, precision);
#else
      throw std::runtime_error(
          "make_evaluator(kCuda): this trajlut build has no CUDA path (configured without nvcc); "
          "use Backend::kCpu explicitly");
#endif
  }
  throw std::invalid_argument("make_evaluator: unknown backend");
}

}  // namespace trajlut::collision
