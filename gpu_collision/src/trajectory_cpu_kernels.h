// Vectorized CPU kernels of the trajectory layout (declared in
// trajectory_cpu.h, instantiated per ISA and precision in
// cpu_kernels_isa.cpp): the (frame, pair) evaluations of one pair group, kWidth at a
// time, through the lane bodies of the flat kernels.  A block's lanes are
// gathered from the placed geometries by the pairs' indices (a block may
// span two frames), evaluated, and scattered to the pairs' output slots in
// the output precision (double), swapped where the model lists the pair as
// (B, A).  Lanes the lane body leaves uncertified (box pairs) and the tail
// run the scalar body.  Compiled like the flat kernels (see
// flat_cpu_kernels.h): one translation unit per ISA, -ffp-contract=off.
#pragma once
#include <cstring>

#include "flat_cpu_kernels.h"
#include "trajectory_cpu.h"

namespace trajlut::collision::detail::trajectory_lanes {
inline namespace TRAJLUT_CPU_ISA {

using namespace lanes;
using flat_lanes::body;
using flat_lanes::kFields;
using flat_lanes::LanesOf;
using flat_lanes::scatter_field;

// One pair evaluation of the group through the scalar body, out of line
// (the tail and uncertified lanes; rare except for the tail); flatten: see
// flat_lanes::scalar_pair.
template <class A, class B>
__attribute__((noinline, flatten)) DistanceResult<double> scalar_full(const A& a, const B& b, int swap) {
  const DistanceResult<scalar_t<A>> r = pair_distance(a, b);
  return to_double(swap ? swapped(r) : r);
}
template <class A, class B>
__attribute__((noinline, flatten)) double scalar_distance(const A& a, const B& b) {
  return static_cast<double>(pair_distance(a, b).distance);
}

template <class A, class B, bool kFull, class Out>
inline void run(const GroupFrames<A, B>& g, Out* out, std::size_t stride) {
  using S = scalar_t<A>;
  constexpr int W = kWidth<S>;
  const std::size_t n = static_cast<std::size_t>(g.n_frames) * static_cast<std::size_t>(g.n_group_pairs);
  const S* raw_a = reinterpret_cast<const S*>(g.placed_a);
  const S* raw_b = reinterpret_cast<const S*>(g.placed_b);
  // (f, j): frame and group pair of the next evaluation.
  int f = 0, j = 0;
  std::size_t k = 0;
  for (; k + W <= n; k += W) {
    const S* rec_a[W];
    const S* rec_b[W];
    const A* lane_a[W];
    const B* lane_b[W];
    std::size_t slot[W];
    M<S> swap;
    for (int l = 0; l < W; ++l) {
      const PairRef& p = g.pairs[j];
      lane_a[l] = g.placed_a + static_cast<std::size_t>(f) * g.n_a + p.a;
      lane_b[l] = g.placed_b + static_cast<std::size_t>(f) * g.n_b + p.b;
      rec_a[l] = raw_a + (lane_a[l] - g.placed_a) * kFields<A>;
      rec_b[l] = raw_b + (lane_b[l] - g.placed_b) * kFields<B>;
      slot[l] = static_cast<std::size_t>(f) * stride + p.pair;
      swap[l] = p.swap ? -1 : 0;
      if (++j == g.n_group_pairs) {
        j = 0;
        ++f;
      }
    }
    M<S> exact;
    const Result<S> r = body<S>(LanesOf<A>::load([&](int l) { return rec_a[l]; }),
                                LanesOf<B>::load([&](int l) { return rec_b[l]; }), exact);
    if constexpr (kFull) {
      // swapped(): witnesses exchanged, the normal negated.
      const V3<S> p_A = sel<S>(swap, r.p_B, r.p_A);
      const V3<S> p_B = sel<S>(swap, r.p_A, r.p_B);
      const V3<S> n_AB = sel<S>(swap, -r.n, r.n);
      alignas(64) S raw[10 * W];
      scatter_field<S, 10>(raw, 0, r.distance);
      scatter_field<S, 10>(raw, 1, p_A.x);
      scatter_field<S, 10>(raw, 2, p_A.y);
      scatter_field<S, 10>(raw, 3, p_A.z);
      scatter_field<S, 10>(raw, 4, p_B.x);
      scatter_field<S, 10>(raw, 5, p_B.y);
      scatter_field<S, 10>(raw, 6, p_B.z);
      scatter_field<S, 10>(raw, 7, n_AB.x);
      scatter_field<S, 10>(raw, 8, n_AB.y);
      scatter_field<S, 10>(raw, 9, n_AB.z);
      for (int l = 0; l < W; ++l) {
        double* o = &out[slot[l]].distance;
        if constexpr (std::is_same_v<S, double>) {
          std::memcpy(o, raw + 10 * l, 10 * sizeof(double));
        } else {
          for (int c = 0; c < 10; ++c) o[c] = static_cast<double>(raw[10 * l + c]);
        }
      }
      for (int l = 0; l < W; ++l)
        if (!exact[l]) out[slot[l]] = scalar_full(*lane_a[l], *lane_b[l], swap[l] != 0);
    } else {
      for (int l = 0; l < W; ++l)
        out[slot[l]] = exact[l] ? static_cast<double>(r.distance[l]) : scalar_distance(*lane_a[l], *lane_b[l]);
    }
  }
  for (; k < n; ++k) {
    const PairRef& p = g.pairs[j];
    const A& a = g.placed_a[static_cast<std::size_t>(f) * g.n_a + p.a];
    const B& b = g.placed_b[static_cast<std::size_t>(f) * g.n_b + p.b];
    if constexpr (kFull) out[static_cast<std::size_t>(f) * stride + p.pair] = scalar_full(a, b, p.swap);
    else out[static_cast<std::size_t>(f) * stride + p.pair] = scalar_distance(a, b);
    if (++j == g.n_group_pairs) {
      j = 0;
      ++f;
    }
  }
}

}  // namespace TRAJLUT_CPU_ISA
}  // namespace trajlut::collision::detail::trajectory_lanes

// The kernels of one pair type (expanded in namespace detail::<ISA>, see
// cpu_kernels_isa.h); flatten: the lane bodies are inlined.
#define TRAJLUT_TRAJECTORY_KERNELS(A, B, S)                                                                     \
  __attribute__((flatten)) void trajectory_kernel(const GroupFrames<A<S>, B<S>>& g, DistanceResult<double>* out, \
                                                  std::size_t stride) {                                        \
    trajectory_lanes::run<A<S>, B<S>, true>(g, out, stride);                                                   \
  }                                                                                                            \
  __attribute__((flatten)) void trajectory_kernel_distance(const GroupFrames<A<S>, B<S>>& g, double* out,       \
                                                           std::size_t stride) {                               \
    trajectory_lanes::run<A<S>, B<S>, false>(g, out, stride);                                                  \
  }
