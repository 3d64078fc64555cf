#pragma once
// Private glue between the host API (batch.cpp) and the two backends.
#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>

#include "trajlut/gpu_collision/batch.h"

namespace trajlut::collision {

namespace detail {
inline void check_pose_count(std::size_t n_poses, int n_frames, int n_bodies) {
  if (n_frames < 0) throw std::invalid_argument("BatchEvaluator: n_frames < 0");
  const std::size_t expected = static_cast<std::size_t>(n_frames) * static_cast<std::size_t>(n_bodies);
  if (n_poses != expected)
    throw std::invalid_argument("BatchEvaluator: got " + std::to_string(n_poses) + " body poses, expected n_frames (" +
                                std::to_string(n_frames) + ") * n_bodies (" + std::to_string(n_bodies) +
                                ") = " + std::to_string(expected));
}
}  // namespace detail

std::unique_ptr<BatchEvaluator> make_cpu_evaluator(const CollisionModel& model, Precision precision,
                                                   const EvaluatorOptions& options);
#if defined(TRAJLUT_HAVE_CUDA)
std::unique_ptr<BatchEvaluator> make_cuda_evaluator(const CollisionModel& model, Precision precision);
#endif

}  // namespace trajlut::collision
