#pragma once
// The vectorized CPU kernels of the trajectory layout (batch_cpu.cpp): the
// evaluations of one pair group over a run of frames whose geometries are
// already placed in W.  Defined per ISA in cpu_kernels_isa.cpp with the lane
// bodies of the flat kernels (flat_cpu_kernels.h), bit-identical to the
// scalar pair bodies evaluated pair by pair (tests/collision_batch
// TrajectoryKernels* check it bit for bit against that loop).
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
