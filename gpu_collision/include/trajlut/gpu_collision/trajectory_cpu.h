#pragma once
// The vectorized CPU kernels of the trajectory layout (batch_cpu.cpp): the
// placement of a pair group's geometries in W at a frame, and the
// evaluations of the group over a run of frames so placed.  Defined per ISA
// in cpu_kernels_isa.cpp with the lane bodies of the flat kernels
// (flat_cpu_kernels.h), bit-identical to place() and the scalar pair bodies
// evaluated pair by pair (tests/collision_batch TrajectoryKernels* check it
// bit for bit against that loop).
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>
#include <vector>

#include "trajlut/gpu_collision/batch_flat.h"
#include "trajlut/gpu_collision/batch_groups.h"

namespace trajlut::collision::detail {

// How far the index pattern of a run continues from evaluation k, counting
// k itself (capped at kRunCap, more than any lane block): same_a, the
// evaluations k, k + 1, ... with a[k'] = a[k]; next_b, with b[k'] = b[k] +
// (k' - k); next_slot, likewise for slot; no_swap, with swap[k'] = 0.  A
// lane block of W evaluations starting at k whose runs reach W loads its A
// lanes as one record broadcast, its B lanes as W consecutive records, and
// stores to W consecutive slots; the others gather and scatter by index.
// Only the loads and stores differ, not the arithmetic.
struct BlockRuns {
  std::uint8_t same_a, next_b, next_slot, no_swap;
};
inline constexpr int kRunCap = 255;
// runs[k] for the index arrays of n evaluations (slot may be null: k itself).
std::vector<BlockRuns> block_runs(const int* a, const int* b, const int* slot, const int* swap, std::size_t n);

// The struct-of-arrays copy of a run's placed geometries that the kernels
// read their fast blocks from (trajectory_cpu_kernels.h): field f of record
// i at soa[f * soa_stride(n_records) + i], so that W consecutive records'
// field f is one vector load instead of W record loads and a transpose.
// Capsules carry kSoaDerived more fields after their own: the segment's
// direction p1 - p0, its squared length and that length's reciprocal, the
// per-segment terms of the segment-segment body, computed once per placed
// capsule instead of once per pair.
template <class P>
inline constexpr int kSoaOwnFields = sizeof(P) / sizeof(scalar_t<P>);
template <class P>
inline constexpr int kSoaDerived = std::is_same_v<P, Capsule<scalar_t<P>>> ? 5 : 0;
template <class P>
inline constexpr int kSoaFields = kSoaOwnFields<P> + kSoaDerived<P>;
inline std::size_t soa_stride(std::size_t n_records) { return (n_records + 15) / 16 * 16; }

// Evaluation k of a run (k in [0, n)) is the pair of placed_a[a[k]] and
// placed_b[b[k]]; its result goes to out[slot[k]] (out[k] when slot is
// null), swapped() when swap[k] = 1 (the model lists the pair as (B, A));
// runs = block_runs of the arrays (over these n or more evaluations: a
// prefix of a longer plan keeps its values wherever a block fits in the
// prefix).  batch_cpu.cpp builds the arrays once per pair group:
// frame-major, a[k] = f * n_a + PairRef::a for k = f * n_group_pairs + j.
// soa_a / soa_b: room for kSoaFields * soa_stride(n_placed) scalars each,
// which the vectorized kernel fills from placed_a / placed_b as it needs
// them.
template <class A, class B>
struct GroupRun {
  const A* placed_a;
  const B* placed_b;
  std::size_t n_placed_a, n_placed_b;
  scalar_t<A>* soa_a;
  scalar_t<B>* soa_b;
  const int* a;
  const int* b;
  const int* slot;
  const int* swap;
  const BlockRuns* runs;
  std::size_t n;
  // Where evaluation k's result goes.
  std::size_t slot_of(std::size_t k) const { return slot ? static_cast<std::size_t>(slot[k]) : k; }
};

// One side (A or B) of a pair group, for placing its geometries at a
// frame: geometry i is on body body[i], and its GeometryRecord's scalars
// (record_fields' order) are struct of arrays, field f at
// local[f * soa_stride(n) + i], so that the vectorized placement loads
// kWidth geometries' field f as one vector.
template <class S>
struct PlacementSide {
  const S* local;
  const int* body;
  std::size_t n;
};
// A GeometryRecord's scalars: X_BG.R row by row, X_BG.p, half, radius,
// half_length; and the record of such fields (T: a scalar or lanes of them).
inline constexpr int kRecordFields = 17;
template <class S>
void record_fields(const GeometryRecord<S>& r, S (&f)[kRecordFields]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) f[3 * i + j] = r.X_BG.R.m[i][j];
  for (int i = 0; i < 3; ++i) f[9 + i] = r.X_BG.p[i], f[12 + i] = r.half[i];
  f[15] = r.radius;
  f[16] = r.half_length;
}
template <class T>
GeometryRecord<T> record_from_fields(const T* f, int body) {
  GeometryRecord<T> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.X_BG.R.m[i][j] = f[3 * i + j];
  r.X_BG.p = {f[9], f[10], f[11]};
  r.half = {f[12], f[13], f[14]};
  r.radius = f[15];
  r.half_length = f[16];
  r.body = body;
  return r;
}
// The side of the geometries ids[0 .. n - 1] of `records`, into local and body.
template <class S>
void fill_placement_side(const GeometryRecord<S>* records, const int* ids, std::size_t n, std::vector<S>& local,
                         std::vector<int>& body) {
  const std::size_t stride = soa_stride(n);
  local.assign(kRecordFields * stride, S(0));
  body.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    S f[kRecordFields];
    record_fields(records[ids[i]], f);
    for (int k = 0; k < kRecordFields; ++k) local[k * stride + i] = f[k];
    body[i] = records[ids[i]].body;
  }
}

// placed[i] = place<P>(geometry i, X_W[body[i]]) for every geometry of the
// side, bit for bit (the same IEEE operations in the same order, kWidth
// geometries at a time; X_W: one frame's body poses).
#define TRAJLUT_DECLARE_PLACEMENT(P, S) \
  void place_geometries(const PlacementSide<S>& side, const Pose<S>* X_W, P<S>* placed);
#define TRAJLUT_FOR_EACH_PRIMITIVE(X, S) X(Sphere, S) X(Capsule, S) X(Obb, S) X(Aabb, S)
TRAJLUT_FOR_EACH_PRIMITIVE(TRAJLUT_DECLARE_PLACEMENT, double)
TRAJLUT_FOR_EACH_PRIMITIVE(TRAJLUT_DECLARE_PLACEMENT, float)

// Full results: out[slot[k]] = to_double(swap[k] ? swapped(r) : r).
// Distances: out[slot[k]] = double(r.distance).
#define TRAJLUT_DECLARE_TRAJECTORY_KERNELS(A, B, S)                                       \
  void trajectory_kernel(const GroupRun<A<S>, B<S>>& g, DistanceResult<double>* out); \
  void trajectory_kernel_distance(const GroupRun<A<S>, B<S>>& g, double* out);
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DECLARE_TRAJECTORY_KERNELS, double)
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DECLARE_TRAJECTORY_KERNELS, float)

template <class A, class B, class = void>
struct HasTrajectoryKernel : std::false_type {};
template <class A, class B>
struct HasTrajectoryKernel<A, B,
                           std::void_t<decltype(trajectory_kernel_distance(std::declval<const GroupRun<A, B>&>(),
                                                                           std::declval<double*>()))>>
    : std::true_type {};

}  // namespace trajlut::collision::detail
