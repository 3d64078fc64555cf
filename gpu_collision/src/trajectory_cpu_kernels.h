// Vectorized CPU kernels of the trajectory layout (declared in
// trajectory_cpu.h, instantiated per ISA and precision in
// cpu_kernels_isa.cpp): the (frame, pair) evaluations of one pair group,
// kWidth at a time, through the lane bodies of the flat kernels.  A block's
// lanes are gathered from the placed geometries by the pairs' indices (a
// block may span two frames; one A geometry against consecutive B
// geometries, the common pattern, loads as a broadcast and consecutive
// records: see BlockRuns), evaluated, and scattered to the pairs' output
// slots in the output precision (double; one block copy where the slots are
// consecutive), swapped where the model lists the pair as (B, A).  Lanes the
// lane body leaves uncertified (box pairs) and the tail run the scalar body.  Compiled like the flat kernels (see
// flat_cpu_kernels.h): one translation unit per ISA, -ffp-contract=off.
#pragma once
#include <cstring>

#include "flat_cpu_kernels.h"
#include "trajlut/gpu_collision/trajectory_cpu.h"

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

// Block k's lanes: A as one broadcast record and B as consecutive records
// where the runs allow (fast_block: the link-against-targets pattern of a
// collision matrix), else both gathered by index; the same body either way.
template <class A, class B>
inline bool fast_block(const GroupRun<A, B>& g, std::size_t k, int blocks) {
  const int lanes = blocks * kWidth<scalar_t<A>>;
  return g.runs[k].same_a >= lanes && g.runs[k].next_b >= lanes;
}
// A fast block's lanes: A's record k broadcast, B's records from b[k] on.
template <class A, class B>
inline LanesOf<A> broadcast_a(const GroupRun<A, B>& g, std::size_t k) {
  return flat_lanes::broadcast_lanes<A>(reinterpret_cast<const scalar_t<A>*>(g.placed_a) +
                                        static_cast<std::size_t>(g.a[k]) * kFields<A>);
}
// ... and B's records from b[k] on, from the run's struct-of-arrays copy:
// one vector load per field.
template <class A, class B>
inline LanesOf<B> consecutive_b(const GroupRun<A, B>& g, std::size_t k) {
  using S = scalar_t<B>;
  const S* base = g.soa_b + g.b[k];
  const std::size_t stride = soa_stride(g.n_placed_b);
  V<S> f[kSoaOwnFields<B>];
  for (int i = 0; i < kSoaOwnFields<B>; ++i) std::memcpy(&f[i], base + i * stride, sizeof(f[i]));
  return LanesOf<B>::from_fields(f);
}
// The segment terms of capsule A's record k broadcast, of B's from b[k] on.
template <class S>
inline SegmentV<S> broadcast_segment(const GroupRun<Capsule<S>, Capsule<S>>& g, std::size_t k) {
  const std::size_t stride = soa_stride(g.n_placed_a);
  const S* base = g.soa_a + g.a[k] + kSoaOwnFields<Capsule<S>> * stride;
  return {{splat<S>(base[0]), splat<S>(base[stride]), splat<S>(base[2 * stride])}, splat<S>(base[3 * stride]),
          splat<S>(base[4 * stride])};
}
template <class S>
inline SegmentV<S> consecutive_segment(const GroupRun<Capsule<S>, Capsule<S>>& g, std::size_t k) {
  const std::size_t stride = soa_stride(g.n_placed_b);
  const S* base = g.soa_b + g.b[k] + kSoaOwnFields<Capsule<S>> * stride;
  V<S> f[kSoaDerived<Capsule<S>>];
  for (int i = 0; i < kSoaDerived<Capsule<S>>; ++i) std::memcpy(&f[i], base + i * stride, sizeof(f[i]));
  return {{f[0], f[1], f[2]}, f[3], f[4]};
}

// Fills a run's struct-of-arrays copy (trajectory_cpu.h, soa_stride) from
// its n placed records: their fields, and for a capsule its segment terms,
// by the IEEE operations of segment_v in its order (so the bits the body
// would compute on lanes).  Called at the start of each run.
template <class P>
inline void fill_soa(const P* placed, std::size_t n, scalar_t<P>* soa) {
  using S = scalar_t<P>;
  const std::size_t stride = soa_stride(n);
  const S* raw = reinterpret_cast<const S*>(placed);
  for (std::size_t i = 0; i < n; ++i)
    for (int f = 0; f < kSoaOwnFields<P>; ++f) soa[f * stride + i] = raw[i * kSoaOwnFields<P> + f];
  if constexpr (kSoaDerived<P> > 0) {
    S* derived = soa + kSoaOwnFields<P> * stride;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3<S> d = placed[i].p1 - placed[i].p0;
      const S sq = squared_norm(d);  // squared_norm_v's order: (x x + y y) + z z
      derived[i] = d.x;
      derived[stride + i] = d.y;
      derived[2 * stride + i] = d.z;
      derived[3 * stride + i] = sq;
      derived[4 * stride + i] = S(1) / sq;
    }
  }
}
template <class A, class B>
inline Result<scalar_t<A>> block_body(const GroupRun<A, B>& g, std::size_t k, M<scalar_t<A>>& exact) {
  using S = scalar_t<A>;
  if (fast_block(g, k, 1)) return body<S>(broadcast_a(g, k), consecutive_b(g, k), exact);
  const S* raw_a = reinterpret_cast<const S*>(g.placed_a);
  const S* raw_b = reinterpret_cast<const S*>(g.placed_b);
  const int* ia = g.a + k;
  const int* ib = g.b + k;
  return body<S>(flat_lanes::load_lanes<A>([&](int l) { return raw_a + ia[l] * kFields<A>; }),
                 flat_lanes::load_lanes<B>([&](int l) { return raw_b + ib[l] * kFields<B>; }), exact);
}

// Block k's results into their slots (one block copy where the slots are
// consecutive), the lanes the body left uncertified through the scalar body.
template <class A, class B, bool kFull, class Out>
inline void store_block(const GroupRun<A, B>& g, std::size_t k, const Result<scalar_t<A>>& r,
                        M<scalar_t<A>> exact, Out* out) {
  using S = scalar_t<A>;
  constexpr int W = kWidth<S>;
  const bool consecutive = !g.slot || g.runs[k].next_slot >= W;
  Out* const out0 = out + g.slot_of(k);
  if constexpr (kFull) {
    // swapped(): witnesses exchanged, the normal negated (skipped for a
    // block without swapped pairs, e.g. every same-type group).
    V3<S> p_A = r.p_A, p_B = r.p_B, n_AB = r.n;
    if (g.runs[k].no_swap < W) {
      M<S> swap{};  // every lane set below ({}: GCC cannot see that)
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
        if (consecutive && std::is_same_v<S, float>) {
          // Float blocks are faster this way; double blocks slower (they are
          // shuffle-bound there; docs/decisions.md).
          flat_lanes::store_records8_consecutive(f, &out0[8 * h].distance);
        } else if (consecutive) {
          flat_lanes::store_records8(f, [&](int l) { return &out0[8 * h + l].distance; });
        } else {
          flat_lanes::store_records8(f, [&](int l) { return &out[g.slot[k + 8 * h + l]].distance; });
        }
      }
    } else {
      alignas(64) double raw[10 * W];
      for (int c = 0; c < 10; ++c) scatter_double<S>(raw, c, fields[c]);
      if (consecutive) {
        std::memcpy(&out0->distance, raw, sizeof(raw));
      } else {
        for (int l = 0; l < W; ++l) std::memcpy(&out[g.slot[k + l]].distance, raw + 10 * l, 10 * sizeof(double));
      }
    }
  } else {
    const typename DoubleLanes<S>::type d = to_double_lanes<S>(r.distance);
    if (consecutive) {
      std::memcpy(out0, &d, sizeof(d));
    } else {
      for (int l = 0; l < W; ++l) out[g.slot[k + l]] = d[l];
    }
  }
  if (any_lane<S>(~exact))
    for (int l = 0; l < W; ++l)
      if (!exact[l]) {
        const std::size_t kl = k + l;
        Out& o = out[g.slot_of(kl)];
        if constexpr (kFull) o = scalar_full(g.placed_a[g.a[kl]], g.placed_b[g.b[kl]], g.swap[kl]);
        else o = scalar_distance(g.placed_a[g.a[kl]], g.placed_b[g.b[kl]]);
      }
}

// GCC's first scheduling pass on one function (capsule_block_pair); other
// compilers have no such attribute (clang warns on it) and schedule as they do.
#if defined(__GNUC__) && !defined(__clang__)
#define TRAJLUT_SCHEDULE_FIRST_PASS __attribute__((noinline, flatten, optimize("schedule-insns", "sched-pressure")))
#else
#define TRAJLUT_SCHEDULE_FIRST_PASS __attribute__((noinline, flatten))
#endif

// Capsule-capsule: two fast blocks k and k + W with their main parts in
// one basic block, scheduled by the compiler's first scheduling pass
// (-fschedule-insns with register pressure, which GCC leaves off on x86)
// so that their instructions interleave.  One block's body is a dependency
// chain of about 140 cycles (three clamped projections, the noise
// rejection, a square root) but only about 60 cycles of issue, and the
// out-of-order window overlapped consecutive blocks little (a block about
// well above the issue time apart).  The tie-break normals (a
// branch, rare) come after both main parts; distances do not need them.
// Scheduling reorders independent instructions only: every value is the
// same IEEE operation on the same operands, so the bits are those of
// block_body's (tests/collision_batch TrajectoryKernels.*).
//
// Full results (kFull, Out = Result<S>): the two blocks' inflated results
// go to out[0], out[1] (plain vector stores: the caller's scratch), not to
// the output records: with the full result's swap, transpose and record
// stores in the same function the two blocks held ~30 vectors and spilled,
// and the stores waited behind the chains.  A chunk of block pairs first,
// then its stores (capsule_full_chunk), so the stores no longer wait behind
// the chains (docs/performance.md, trajlut-bench-collision).
// Distances (Out = double): each block's distance stored directly.
template <class S, bool kFull, class Out>
TRAJLUT_SCHEDULE_FIRST_PASS void capsule_block_pair(const GroupRun<Capsule<S>, Capsule<S>> g,  // g by value: as in run
                                                    std::size_t k, Out* out) {
  constexpr int W = kWidth<S>;
  const LanesOf<Capsule<S>> a = broadcast_a(g, k), b0 = consecutive_b(g, k), b1 = consecutive_b(g, k + W);
  const SegmentV<S> sa = broadcast_segment(g, k), sb0 = consecutive_segment(g, k), sb1 = consecutive_segment(g, k + W);
  M<S> touching0, touching1;
  Result<S> r0 = segment_segment_untied_v<S>(segment_axes_v<S>(sa, sb0), a.p0, b0.p0, touching0);
  Result<S> r1 = segment_segment_untied_v<S>(segment_axes_v<S>(sa, sb1), a.p0, b1.p0, touching1);
  // flat_lanes::body of a capsule pair: inflate_v of the core.
  if constexpr (kFull) {
    if (__builtin_expect(any_lane<S>(touching0 | touching1), 0)) {
      segment_segment_tie_break_v<S>(sa, sb0, touching0, r0);
      segment_segment_tie_break_v<S>(sa, sb1, touching1, r1);
    }
    out[0] = inflate_v<S>(r0, a.radius, b0.radius);
    out[1] = inflate_v<S>(r1, a.radius, b1.radius);
  } else {
    const M<S> exact = flat_lanes::all_lanes<S>();
    store_block<Capsule<S>, Capsule<S>, false>(g, k, inflate_v<S>(r0, a.radius, b0.radius), exact, out);
    store_block<Capsule<S>, Capsule<S>, false>(g, k + W, inflate_v<S>(r1, a.radius, b1.radius), exact, out);
  }
}
// Full results of the fast block pairs from k on (up to kChunkBlocks
// blocks; 4, 8 and 16 ran alike): evaluated into a scratch
// array, then stored.  Returns the first block not done (k when block k
// and k + W are not a fast pair).
template <class S>
inline std::size_t capsule_full_chunk(const GroupRun<Capsule<S>, Capsule<S>>& g, std::size_t k,
                                      DistanceResult<double>* out) {
  constexpr int W = kWidth<S>;
  constexpr int kChunkBlocks = 8;
  Result<S> r[kChunkBlocks];
  int n = 0;
  const std::size_t k0 = k;
  for (; n + 2 <= kChunkBlocks && k + 2 * W <= g.n && fast_block(g, k, 2); n += 2, k += 2 * W)
    capsule_block_pair<S, true>(g, k, r + n);
  for (int i = 0; i < n; ++i)
    store_block<Capsule<S>, Capsule<S>, true>(g, k0 + i * W, r[i], flat_lanes::all_lanes<S>(), out);
  return k;
}

template <class A, class B, bool kFull, class Out>
inline void run(const GroupRun<A, B>& run_in, Out* out) {
  using S = scalar_t<A>;
  constexpr int W = kWidth<S>;
  // A local copy: the stores to out cannot then change its fields, which
  // the compiler would otherwise reload after every store.
  const GroupRun<A, B> g = run_in;
  // A's copy only for capsule-capsule's broadcast segment terms (the other
  // fast blocks broadcast A's record itself).
  if constexpr (std::is_same_v<A, Capsule<S>> && std::is_same_v<B, Capsule<S>>) fill_soa(g.placed_a, g.n_placed_a, g.soa_a);
  fill_soa(g.placed_b, g.n_placed_b, g.soa_b);
  std::size_t k = 0;
  while (k + W <= g.n) {
    if constexpr (std::is_same_v<A, Capsule<S>> && std::is_same_v<B, Capsule<S>>) {
      if (k + 2 * W <= g.n && fast_block(g, k, 2)) {
        if constexpr (kFull) {
          k = capsule_full_chunk<S>(g, k, out);
        } else {
          capsule_block_pair<S, false>(g, k, out);
          k += 2 * W;
        }
        continue;
      }
    }
    M<S> exact;
    const Result<S> r = block_body(g, k, exact);
    store_block<A, B, kFull>(g, k, r, exact, out);
    k += W;
  }
  for (; k < g.n; ++k) {
    const A& a = g.placed_a[g.a[k]];
    const B& b = g.placed_b[g.b[k]];
    Out& o = out[g.slot_of(k)];
    if constexpr (kFull) o = scalar_full(a, b, g.swap[k]);
    else o = scalar_distance(a, b);
  }
}

// place_geometries (trajectory_cpu.h): kWidth geometries at a time, their
// records' fields loaded from the side's struct of arrays and their bodies'
// poses broadcast or gathered, through place() itself on lanes
// (Prim<V<S>>: the same operations per lane as place<Prim<S>> on one
// geometry, so the same bits), the lanes then written out as records; the
// tail one by one.  One by one, placement was a visible share of the
// cheap pairs' full results (sphere-sphere, capsule-capsule) in a profile
// of the trajectory evaluator.
template <template <class> class Prim, class S>
inline void place_side(const PlacementSide<S>& side, const Pose<S>* X_W, Prim<S>* placed) {
  constexpr int W = kWidth<S>;
  constexpr int kOut = kFields<Prim<S>>;
  static_assert(sizeof(Pose<S>) == 12 * sizeof(S));
  const std::size_t stride = soa_stride(side.n);
  std::size_t i = 0;
  for (; i + W <= side.n; i += W) {
    V<S> fields[kRecordFields];
    for (int f = 0; f < kRecordFields; ++f) std::memcpy(&fields[f], side.local + f * stride + i, sizeof(fields[f]));
    // One body for all lanes (a target's geometries, the common case): its
    // pose as a broadcast; else the lanes' poses gathered.
    V<S> x[12];
    const int* body = side.body + i;
    bool one_body = true;
    for (int l = 1; l < W; ++l) one_body &= body[l] == body[0];
    if (one_body) {
      const S* pose = reinterpret_cast<const S*>(X_W + body[0]);
      for (int f = 0; f < 12; ++f) x[f] = splat<S>(pose[f]);
    } else {
      flat_lanes::gather_fields<S>([&](int l) { return reinterpret_cast<const S*>(X_W + body[l]); }, x);
    }
    Pose<V<S>> X_WB;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) X_WB.R.m[r][c] = x[3 * r + c];
    X_WB.p = {x[9], x[10], x[11]};
    // (The lanes' record needs no body: place() reads only its geometry.)
    const Prim<V<S>> lanes = place<Prim<V<S>>>(record_from_fields(fields, 0), X_WB);
    static_assert(sizeof(lanes) == kOut * sizeof(V<S>));
    alignas(64) S out[kOut][W];
    std::memcpy(out, &lanes, sizeof(out));
    S* raw = reinterpret_cast<S*>(placed + i);
    for (int l = 0; l < W; ++l)
      for (int f = 0; f < kOut; ++f) raw[l * kOut + f] = out[f][l];
  }
  for (; i < side.n; ++i) {
    S f[kRecordFields];
    for (int k = 0; k < kRecordFields; ++k) f[k] = side.local[k * stride + i];
    placed[i] = place<Prim<S>>(record_from_fields(f, side.body[i]), X_W[side.body[i]]);
  }
}

}  // namespace TRAJLUT_CPU_ISA
}  // namespace trajlut::collision::detail::trajectory_lanes

// The placement of one primitive type (expanded in namespace detail::<ISA>).
#define TRAJLUT_PLACEMENT_KERNEL(P, S)                                                                  \
  __attribute__((flatten)) void place_geometries(const PlacementSide<S>& side, const Pose<S>* X_W, P<S>* placed) { \
    trajectory_lanes::place_side<P, S>(side, X_W, placed);                                              \
  }

// The kernels of one pair type (expanded in namespace detail::<ISA>, see
// cpu_kernels_isa.h); flatten: the lane bodies are inlined.
#define TRAJLUT_TRAJECTORY_KERNELS(A, B, S)                                                                 \
  __attribute__((flatten)) void trajectory_kernel(const GroupRun<A<S>, B<S>>& g, DistanceResult<double>* out) { \
    trajectory_lanes::run<A<S>, B<S>, true>(g, out);                                                       \
  }                                                                                                        \
  __attribute__((flatten)) void trajectory_kernel_distance(const GroupRun<A<S>, B<S>>& g, double* out) {     \
    trajectory_lanes::run<A<S>, B<S>, false>(g, out);                                                      \
  }
