#pragma once
// The vectorized CPU kernels of the trajectory layout (batch_cpu.cpp): one
// pair group over a run of frames whose geometries are already placed in W.
// Defined in trajectory_cpu_kernels_{double,float}.cpp with the lane bodies
// of the flat kernels (flat_cpu_kernels.h), bit-identical to the scalar loop
//   r = detail::pair_distance(placed_a[f * n_a + p.a], placed_b[f * n_b + p.b])
// for every frame f and PairRef p of the group (tests/collision_batch
// TrajectoryKernels* check it bit for bit).
#include <cstddef>
#include <type_traits>
#include <utility>

#include "trajlut/gpu_collision/batch_groups.h"

namespace trajlut::collision::detail {

// A pair group at n_frames consecutive frames: placed_a[f * n_a + i] is the
// group's A geometry i (PairGroup::geoms_a[i]) placed at frame f, likewise
// placed_b.
template <class A, class B>
struct GroupFrames {
  const A* placed_a;
  int n_a;
  const B* placed_b;
  int n_b;
  const PairRef* pairs;
  int n_group_pairs;
  int n_frames;
};

// Full results: out[f * stride + p.pair] = to_double(p.swap ? swapped(r) : r).
// Distances: out[f * stride + p.pair] = double(r.distance).
#define TRAJLUT_DECLARE_TRAJECTORY_KERNELS(A, B, S)                                                   \
  void trajectory_kernel(const GroupFrames<A<S>, B<S>>& g, DistanceResult<double>* out, std::size_t stride); \
  void trajectory_kernel_distance(const GroupFrames<A<S>, B<S>>& g, double* out, std::size_t stride);
TRAJLUT_DECLARE_TRAJECTORY_KERNELS(Sphere, Sphere, double)
TRAJLUT_DECLARE_TRAJECTORY_KERNELS(Sphere, Capsule, double)
TRAJLUT_DECLARE_TRAJECTORY_KERNELS(Sphere, Obb, double)
TRAJLUT_DECLARE_TRAJECTORY_KERNELS(Sphere, Aabb, double)
TRAJLUT_DECLARE_TRAJECTORY_KERNELS(Capsule, Capsule, double)
TRAJLUT_DECLARE_TRAJECTORY_KERNELS(Obb, Obb, double)
TRAJLUT_DECLARE_TRAJECTORY_KERNELS(Obb, Aabb, double)
TRAJLUT_DECLARE_TRAJECTORY_KERNELS(Sphere, Sphere, float)
TRAJLUT_DECLARE_TRAJECTORY_KERNELS(Sphere, Capsule, float)
TRAJLUT_DECLARE_TRAJECTORY_KERNELS(Sphere, Obb, float)
TRAJLUT_DECLARE_TRAJECTORY_KERNELS(Sphere, Aabb, float)
TRAJLUT_DECLARE_TRAJECTORY_KERNELS(Capsule, Capsule, float)
TRAJLUT_DECLARE_TRAJECTORY_KERNELS(Obb, Obb, float)
TRAJLUT_DECLARE_TRAJECTORY_KERNELS(Obb, Aabb, float)
#undef TRAJLUT_DECLARE_TRAJECTORY_KERNELS

template <class A, class B, class = void>
struct HasTrajectoryKernel : std::false_type {};
template <class A, class B>
struct HasTrajectoryKernel<A, B,
                           std::void_t<decltype(trajectory_kernel_distance(
                               std::declval<const GroupFrames<A, B>&>(), std::declval<double*>(), std::size_t{}))>>
    : std::true_type {};

// The group's results at its frames: the vectorized kernel where the pair
// type has one, else the scalar loop it is bit-identical to.
template <class A, class B>
void group_full(const GroupFrames<A, B>& g, DistanceResult<double>* out, std::size_t stride) {
  if constexpr (HasTrajectoryKernel<A, B>::value) {
    trajectory_kernel(g, out, stride);
  } else {
    for (int f = 0; f < g.n_frames; ++f)
      for (int j = 0; j < g.n_group_pairs; ++j) {
        const PairRef& p = g.pairs[j];
        const auto r = pair_distance(g.placed_a[f * g.n_a + p.a], g.placed_b[f * g.n_b + p.b]);
        out[f * stride + p.pair] = to_double(p.swap ? swapped(r) : r);
      }
  }
}
template <class A, class B>
void group_distance(const GroupFrames<A, B>& g, double* out, std::size_t stride) {
  if constexpr (HasTrajectoryKernel<A, B>::value) {
    trajectory_kernel_distance(g, out, stride);
  } else {
    for (int f = 0; f < g.n_frames; ++f)
      for (int j = 0; j < g.n_group_pairs; ++j) {
        const PairRef& p = g.pairs[j];
        out[f * stride + p.pair] =
            static_cast<double>(pair_distance(g.placed_a[f * g.n_a + p.a], g.placed_b[f * g.n_b + p.b]).distance);
      }
  }
}

}  // namespace trajlut::collision::detail
