#pragma once
// CUDA layer of the collision batch (only with TRAJLUT_HAVE_CUDA): kernels'
// launchers for flat pair lists and for the trajectory layout.  Every
// launcher validates its sizes, launches on the given stream, checks the
// launch and throws std::runtime_error (file, line, CUDA's message) on error.
// Pointers named d_* are device memory; calls are asynchronous on `stream`.
#include <cuda_runtime_api.h>

#include <cstddef>
#include <vector>

#include "trajlut/gpu_collision/batch_detail.h"
#include "trajlut/gpu_collision/batch_groups.h"
#include "trajlut/gpu_collision/cuda_support.h"

namespace trajlut::collision::cuda {

// Work deferred by the two-pass box kernels (their first pass runs the
// certified fast path, the second the whole pair function on the few pairs
// it could not certify; src/fast_path.cuh): per-launch device counters and
// one list, grown to the worst case (every pair deferred) so nothing is ever
// dropped.  Launches sharing one must go to one stream at a time.
class DeferredList {
 public:
  // Room for `items` entries and `counters` counters, zeroed on `stream`.
  void prepare(std::size_t items, int counters, cudaStream_t stream) {
    items_.reserve(items);
    counters_.reserve(static_cast<std::size_t>(counters));
    TRAJLUT_CUDA_CHECK(cudaMemsetAsync(counters_.data(), 0, counters * sizeof(unsigned), stream));
  }
  unsigned* counter(int i) const { return counters_.data() + i; }
  unsigned* items() const { return items_.data(); }

 private:
  DeviceBuffer<unsigned> counters_;
  DeviceBuffer<unsigned> items_;
};

// Flat lists: d_out[i] = signed_distance(d_a[i], d_b[i]) for i < n, for the
// ten canonical pair types (A's type <= B's type) in float and double.
// `deferred` is used by the box pairs (and by no other type).
template <class A, class B>
void launch_flat(const A* d_a, const B* d_b, std::size_t n, DistanceResult<detail::scalar_t<A>>* d_out,
                 DeferredList& deferred, cudaStream_t stream);
template <class A, class B>
void launch_flat_distance(const A* d_a, const B* d_b, std::size_t n, detail::scalar_t<A>* d_out,
                          DeferredList& deferred, cudaStream_t stream);

// Host vectors in and out, synchronous, buffers allocated per call: for
// checks and tests, not for speed (use the launchers with resident data).
template <class A, class B>
void flat_gpu(const std::vector<A>& a, const std::vector<B>& b,
              std::vector<DistanceResult<detail::scalar_t<A>>>& out);

// A CollisionModel resident on the current device, in scalar type S: its pair
// groups (geometry records, pair references).  The trajectory kernels read
// each frame's body poses once into shared memory, place the group's
// geometries there, and compute every pair of the group for those frames.
// Box pairs run in two kernels (fast path, then the few pairs it defers) over
// a device list the model owns: launches of one DeviceModel must go to one
// stream at a time (one model per stream or thread).
template <class S>
class DeviceModel {
 public:
  // Validates like make_evaluator (std::invalid_argument) and throws
  // std::runtime_error when a pair type is missing from this build.
  explicit DeviceModel(const CollisionModel& model);

  int n_bodies() const { return tables_.n_bodies; }
  int n_pairs() const { return tables_.n_pairs; }
  int n_groups() const { return static_cast<int>(groups_.size()); }
  const ModelTables& tables() const { return tables_; }

  // d_X_W_bodies: n_frames * n_bodies poses, frame-major.
  // d_out[f * n_pairs + k]: pair k at frame f.
  void launch_full(const Pose<S>* d_X_W_bodies, int n_frames, DistanceResult<S>* d_out, cudaStream_t stream) const;
  void launch_distances(const Pose<S>* d_X_W_bodies, int n_frames, S* d_out, cudaStream_t stream) const;
  // d_out[g * n_frames + f]: the closest pair of group g at frame f (pair =
  // model pair index; tie-break: lowest index).  merge_group_minima() gives
  // the per-frame minimum over all groups.
  void launch_min_per_frame(const Pose<S>* d_X_W_bodies, int n_frames, detail::MinCandidate<S>* d_out,
                            cudaStream_t stream) const;

 private:
  struct Group {
    ShapeType type_a;
    ShapeType type_b;
    int n_a;
    int n_b;
    int n_p;
    DeviceBuffer<detail::GeometryRecord<S>> geoms_a;
    DeviceBuffer<detail::GeometryRecord<S>> geoms_b;
    DeviceBuffer<PairRef> pairs;
  };
  template <int kMode>
  void launch(const Pose<S>* d_X_W_bodies, int n_frames, void* d_out, cudaStream_t stream) const;

  ModelTables tables_;
  std::vector<Group> groups_;
  int device_;
  // Two-pass groups' deferred work: a counter per group, one list reused group after group.
  mutable DeferredList deferred_;
};

// out[f] = the best of group_minima[g * n_frames + f] over groups g, in the
// order of detail::better; +infinity and -1 when there are no groups.
template <class S>
void merge_group_minima(const detail::MinCandidate<S>* group_minima, int n_groups, int n_frames,
                        std::vector<FrameMinimum>& out);

}  // namespace trajlut::collision::cuda
