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

// The lanes of v as doubles (exact for float), for the double outputs.
template <class S>
struct DoubleLanes {
  typedef double type __attribute__((vector_size(kWidth<S> * sizeof(double))));
};
template <class S>
inline typename DoubleLanes<S>::type to_double_lanes(V<S> v) {
  if constexpr (std::is_same_v<S, double>) return v;
  else return __builtin_convertvector(v, typename DoubleLanes<S>::type);
}
template <class S>
inline void scatter_double(double* raw, int f, V<S> v) {
  const typename DoubleLanes<S>::type d = to_double_lanes<S>(v);
  for (int l = 0; l < kWidth<S>; ++l) raw[l * 10 + f] = d[l];
}

template <class A, class B, bool kFull, class Out>
inline void run(const GroupRun<A, B>& g, Out* out) {
  using S = scalar_t<A>;
  constexpr int W = kWidth<S>;
  const S* raw_a = reinterpret_cast<const S*>(g.placed_a);
  const S* raw_b = reinterpret_cast<const S*>(g.placed_b);
  const auto slot = [&](std::size_t k) { return g.slot ? static_cast<std::size_t>(g.slot[k]) : k; };
  std::size_t k = 0;
  for (; k + W <= g.n; k += W) {
    const int* ia = g.a + k;
    const int* ib = g.b + k;
    M<S> exact;
    const Result<S> r = body<S>(LanesOf<A>::load([&](int l) { return raw_a + ia[l] * kFields<A>; }),
                                LanesOf<B>::load([&](int l) { return raw_b + ib[l] * kFields<B>; }), exact);
    // The block's slots, when consecutive, take one block copy.
    const std::size_t s0 = slot(k);
    bool consecutive = true;
    if (g.slot)
      for (int l = 0; l < W; ++l) consecutive &= g.slot[k + l] == g.slot[k] + l;
    if constexpr (kFull) {
      // swapped(): witnesses exchanged, the normal negated (skipped for a
      // block without swapped pairs, e.g. every same-type group).
      int any_swap = 0;
      for (int l = 0; l < W; ++l) any_swap |= g.swap[k + l];
      V3<S> p_A = r.p_A, p_B = r.p_B, n_AB = r.n;
      if (any_swap) {
        M<S> swap;
        for (int l = 0; l < W; ++l) swap[l] = -static_cast<decltype(swap[0] + 0)>(g.swap[k + l]);
        p_A = sel<S>(swap, r.p_B, r.p_A);
        p_B = sel<S>(swap, r.p_A, r.p_B);
        n_AB = sel<S>(swap, -r.n, r.n);
      }
      const V<S> fields[10] = {r.distance, p_A.x, p_A.y, p_A.z, p_B.x, p_B.y, p_B.z, n_AB.x, n_AB.y, n_AB.z};
      if constexpr (sizeof(typename DoubleLanes<S>::type) % sizeof(flat_lanes::D8) == 0 &&
                    TRAJLUT_LANE_BYTES == sizeof(flat_lanes::D8)) {
        // 8 lanes a register-wide transpose (a float block: two of them).
        constexpr int kHalves = W / 8;
        typename DoubleLanes<S>::type d[10];
        for (int c = 0; c < 10; ++c) d[c] = to_double_lanes<S>(fields[c]);
        for (int h = 0; h < kHalves; ++h) {
          flat_lanes::D8 f[10];
          for (int c = 0; c < 10; ++c) std::memcpy(&f[c], reinterpret_cast<const double*>(&d[c]) + 8 * h, sizeof(f[c]));
          flat_lanes::store_records8(f, [&](int l) {
            return consecutive ? &out[s0 + 8 * h + l].distance : &out[slot(k + 8 * h + l)].distance;
          });
        }
      } else {
        alignas(64) double raw[10 * W];
        for (int c = 0; c < 10; ++c) scatter_double<S>(raw, c, fields[c]);
        if (consecutive) {
          std::memcpy(&out[s0].distance, raw, sizeof(raw));
        } else {
          for (int l = 0; l < W; ++l) std::memcpy(&out[slot(k + l)].distance, raw + 10 * l, 10 * sizeof(double));
        }
      }
      for (int l = 0; l < W; ++l)
        if (!exact[l]) out[slot(k + l)] = scalar_full(g.placed_a[ia[l]], g.placed_b[ib[l]], g.swap[k + l]);
    } else {
      const typename DoubleLanes<S>::type d = to_double_lanes<S>(r.distance);
      if (consecutive) {
        std::memcpy(out + s0, &d, sizeof(d));
      } else {
        for (int l = 0; l < W; ++l) out[slot(k + l)] = d[l];
      }
      for (int l = 0; l < W; ++l)
        if (!exact[l]) out[slot(k + l)] = scalar_distance(g.placed_a[ia[l]], g.placed_b[ib[l]]);
    }
  }
  for (; k < g.n; ++k) {
    const A& a = g.placed_a[g.a[k]];
    const B& b = g.placed_b[g.b[k]];
    if constexpr (kFull) out[slot(k)] = scalar_full(a, b, g.swap[k]);
    else out[slot(k)] = scalar_distance(a, b);
  }
}

}  // namespace TRAJLUT_CPU_ISA
}  // namespace trajlut::collision::detail::trajectory_lanes

// The kernels of one pair type (expanded in namespace detail::<ISA>, see
// cpu_kernels_isa.h); flatten: the lane bodies are inlined.
#define TRAJLUT_TRAJECTORY_KERNELS(A, B, S)                                                                 \
  __attribute__((flatten)) void trajectory_kernel(const GroupRun<A<S>, B<S>>& g, DistanceResult<double>* out) { \
    trajectory_lanes::run<A<S>, B<S>, true>(g, out);                                                       \
  }                                                                                                        \
  __attribute__((flatten)) void trajectory_kernel_distance(const GroupRun<A<S>, B<S>>& g, double* out) {     \
    trajectory_lanes::run<A<S>, B<S>, false>(g, out);                                                      \
  }
