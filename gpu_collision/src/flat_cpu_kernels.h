// Vectorized CPU flat kernels (instantiated per ISA and precision in
// cpu_kernels_isa.cpp): out[i] = the pair body of (a[i], b[i]) for sphere-sphere,
// sphere-capsule, sphere-OBB, sphere-AABB, capsule-capsule, capsule-OBB,
// capsule-AABB, OBB-OBB, OBB-AABB and AABB-AABB, computed kWidth pairs at a time by the branch-free
// lane twins of flat_cpu_lanes.h, bit-identical to the scalar pair bodies
// (box pairs: the certified fast path on lanes, the rare uncertified pair
// through the scalar body).
//
// Each kernel is compiled for AVX-512, AVX2 and the x86-64 baseline (SSE2),
// one translation unit each (see flat_cpu_lanes.h for why not
// target_clones); cpu_kernels.cpp picks the best the CPU has.  They are
// compiled with -ffp-contract=off: the AVX2 and AVX-512 builds could
// otherwise fuse a*b+c into one FMA, whose single rounding differs from the
// scalar body's two (see gpu_collision/CMakeLists.txt).
#pragma once
#include <cstring>
#include <type_traits>

#include "flat_cpu_lanes.h"
#include "trajlut/gpu_collision/batch_flat.h"

namespace trajlut::collision::detail::flat_lanes {
inline namespace TRAJLUT_CPU_ISA {

using namespace lanes;

// A primitive's fields as consecutive scalars (the flat record layout the
// GPU copies too): field f of pair i is raw[i * kFields + f].
template <class P>
inline constexpr int kFields = sizeof(P) / sizeof(scalar_t<P>);
static_assert(kFields<Sphere<double>> == 4 && kFields<Capsule<double>> == 7 && kFields<Obb<double>> == 15 &&
                  kFields<Aabb<double>> == 6 && kFields<Sphere<float>> == 4 && kFields<Obb<float>> == 15,
              "primitives must be packed records of scalars");
static_assert(sizeof(DistanceResult<double>) == 10 * sizeof(double) && sizeof(DistanceResult<float>) == 10 * sizeof(float),
              "DistanceResult must be 10 packed scalars");

// The lanes of field f of kWidth records; rec(l) is lane l's record as
// scalars (consecutive records in a flat list, indexed ones in a trajectory
// group).
template <class S, class Rec>
inline V<S> gather_field(const Rec& rec, int f) {
  V<S> v{};  // every lane set below ({}: GCC cannot see that)
  for (int l = 0; l < kWidth<S>; ++l) v[l] = rec(l)[f];
  return v;
}
template <class S, int F>
inline void scatter_field(S* raw, int f, V<S> v) {
  for (int l = 0; l < kWidth<S>; ++l) raw[l * F + f] = v[l];
}
#if defined(__AVX512F__) && TRAJLUT_LANE_BYTES == 64
// Fields [f0, f0 + nf) (nf <= 8) of 8 double records as lanes: one masked
// load per record (the mask keeps the load inside the record) and an 8 x 8
// transpose in registers (at most 24 shuffles), where gather_field costs a
// masked broadcast per field and lane (56 for a capsule); bits are only
// moved.
typedef long long I8x __attribute__((vector_size(64)));
template <class Rec>
inline void gather8_fields(const Rec& rec, int f0, int nf, V<double>* out) {
  const __mmask8 mask = static_cast<__mmask8>((1u << nf) - 1);
  V<double> r[8];
  for (int l = 0; l < 8; ++l) r[l] = _mm512_maskz_loadu_pd(mask, rec(l) + f0);
  const auto sh = [](V<double> a, V<double> b, I8x m) { return __builtin_shuffle(a, b, m); };
  // t[2k]: fields 0, 2, 4, 6 of records 2k, 2k + 1 interleaved (vunpcklpd); t[2k + 1]: fields 1, 3, 5, 7.
  V<double> t[8];
  for (int k = 0; k < 4; ++k) {
    t[2 * k] = sh(r[2 * k], r[2 * k + 1], I8x{0, 8, 2, 10, 4, 12, 6, 14});
    t[2 * k + 1] = sh(r[2 * k], r[2 * k + 1], I8x{1, 9, 3, 11, 5, 13, 7, 15});
  }
  // 128-bit pairs (vshuff64x2): lo = pairs 0, 2 of a then of b; hi = pairs 1, 3.
  const I8x lo{0, 1, 4, 5, 8, 9, 12, 13}, hi{2, 3, 6, 7, 10, 11, 14, 15};
  // u[h][j]: fields j and j + 4 of records 4h .. 4h + 3.
  V<double> u[2][4];
  for (int h = 0; h < 2; ++h) {
    u[h][0] = sh(t[4 * h], t[4 * h + 2], lo);
    u[h][2] = sh(t[4 * h], t[4 * h + 2], hi);
    u[h][1] = sh(t[4 * h + 1], t[4 * h + 3], lo);
    u[h][3] = sh(t[4 * h + 1], t[4 * h + 3], hi);
  }
  for (int f = 0; f < nf; ++f) out[f] = sh(u[0][f % 4], u[1][f % 4], f < 4 ? lo : hi);
}
#endif
// Fields 0 .. N - 1 of kWidth records as lanes.
template <class S, int N, class Rec>
inline void gather_fields(const Rec& rec, V<S> (&out)[N]) {
#if defined(__AVX512F__) && TRAJLUT_LANE_BYTES == 64
  if constexpr (std::is_same_v<S, double>) {
    for (int f0 = 0; f0 < N; f0 += 8) gather8_fields(rec, f0, N - f0 < 8 ? N - f0 : 8, out + f0);
    return;
  }
#endif
  for (int f = 0; f < N; ++f) out[f] = gather_field<S>(rec, f);
}

// load_lanes<P>(rec): the lanes of the records rec(0) .. rec(kWidth - 1);
// broadcast_lanes<P>(p): every lane the record p (a lane block against
// one geometry, as in the trajectory layout's link-against-targets runs);
// load_consecutive(p): of p[0] .. p[kWidth - 1].  Each takes the record's
// fields as lanes (from_fields: f[0 .. kFields - 1]), bits only moved.
template <class P>
struct LanesOf;
template <class P, class Rec>
inline LanesOf<P> load_lanes(const Rec& rec) {
  V<scalar_t<P>> f[kFields<P>];
  gather_fields<scalar_t<P>>(rec, f);
  return LanesOf<P>::from_fields(f);
}
template <class P>
inline LanesOf<P> broadcast_lanes(const scalar_t<P>* p) {
  using S = scalar_t<P>;
  V<S> f[kFields<P>];
  for (int i = 0; i < kFields<P>; ++i) f[i] = splat<S>(p[i]);
  return LanesOf<P>::from_fields(f);
}
template <class P>
inline LanesOf<P> load_consecutive(const P* p) {
  using S = scalar_t<P>;
  const S* raw = reinterpret_cast<const S*>(p);
  return load_lanes<P>([raw](int l) { return raw + l * kFields<P>; });
}
template <class S>
struct LanesOf<Sphere<S>> {
  V3<S> center;
  V<S> radius;
  static LanesOf from_fields(const V<S>* f) { return {{f[0], f[1], f[2]}, f[3]}; }
};
template <class S>
struct LanesOf<Capsule<S>> {
  V3<S> p0, p1;
  V<S> radius;
  static LanesOf from_fields(const V<S>* f) { return {{f[0], f[1], f[2]}, {f[3], f[4], f[5]}, f[6]}; }
};
template <class S>
struct LanesOf<Obb<S>> {
  V3<S> center;
  Mat3<V<S>> R;
  V3<S> half;
  static LanesOf from_fields(const V<S>* f) {
    LanesOf o;
    o.center = {f[0], f[1], f[2]};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) o.R.m[i][j] = f[3 + 3 * i + j];
    o.half = {f[12], f[13], f[14]};
    return o;
  }
};
template <class S>
struct LanesOf<Aabb<S>> {
  V3<S> center, half;
  static LanesOf from_fields(const V<S>* f) { return {{f[0], f[1], f[2]}, {f[3], f[4], f[5]}}; }
};

// The pair bodies of pairs/*.h on lanes.  `exact` marks the lanes whose
// result is the pair body's; the others (box pairs whose fast path is not
// certified) are recomputed by the scalar body.
template <class S>
M<S> all_lanes() {
  return splat<S>(0) == splat<S>(0);
}
template <class S>
Result<S> body(const LanesOf<Sphere<S>>& a, const LanesOf<Sphere<S>>& b, M<S>& exact) {
  exact = all_lanes<S>();
  const V<S> zero = splat<S>(0);
  return inflate_v<S>(point_point_v<S>(a.center, b.center, V3<S>{zero, zero, splat<S>(1)}), a.radius, b.radius);
}
template <class S>
Result<S> body(const LanesOf<Sphere<S>>& a, const LanesOf<Capsule<S>>& b, M<S>& exact) {
  exact = all_lanes<S>();
  return inflate_v<S>(point_segment_core_v<S>(a.center, b.p0, b.p1), a.radius, b.radius);
}
template <class S>
Result<S> body(const LanesOf<Sphere<S>>& a, const LanesOf<Obb<S>>& b, M<S>& exact) {
  exact = all_lanes<S>();
  return inflate_v<S>(point_box_core_v<S>(a.center, b.center, b.R, b.half), a.radius, splat<S>(0));
}
template <class S>
Result<S> body(const LanesOf<Sphere<S>>& a, const LanesOf<Aabb<S>>& b, M<S>& exact) {
  exact = all_lanes<S>();
  return inflate_v<S>(point_box_core_v<S>(a.center, b.center, pairs::IdentityRotation{}, b.half), a.radius, splat<S>(0));
}
template <class S>
Result<S> body(const LanesOf<Capsule<S>>& a, const LanesOf<Capsule<S>>& b, M<S>& exact) {
  exact = all_lanes<S>();
  return inflate_v<S>(segment_segment_core_v<S>(a.p0, a.p1, b.p0, b.p1), a.radius, b.radius);
}
template <class S>
Result<S> body(const LanesOf<Capsule<S>>& a, const LanesOf<Obb<S>>& b, M<S>& exact) {
  return inflate_v<S>(segment_box_fast_v<S>(a.p0, a.p1, b.center, b.R, b.half, exact), a.radius, splat<S>(0));
}
template <class S>
Result<S> body(const LanesOf<Capsule<S>>& a, const LanesOf<Aabb<S>>& b, M<S>& exact) {
  return inflate_v<S>(segment_box_fast_v<S>(a.p0, a.p1, b.center, pairs::IdentityRotation{}, b.half, exact), a.radius,
                      splat<S>(0));
}
template <class S>
Result<S> body(const LanesOf<Aabb<S>>& a, const LanesOf<Aabb<S>>& b, M<S>& exact) {
  exact = all_lanes<S>();
  return aabb_aabb_v<S>(a.center, a.half, b.center, b.half);
}
template <class S>
Result<S> body(const LanesOf<Obb<S>>& a, const LanesOf<Obb<S>>& b, M<S>& exact) {
  return box_box_fast_v<S>(a.center, a.R, a.half, b.center, b.R, b.half, exact);
}
template <class S>
Result<S> body(const LanesOf<Obb<S>>& a, const LanesOf<Aabb<S>>& b, M<S>& exact) {
  return box_box_fast_v<S>(a.center, a.R, a.half, b.center, pairs::IdentityRotation{}, b.half, exact);
}

// The scalar body for pair i (the tail, and lanes the vector body leaves
// to it), out of line; flatten: the pair body is inlined, so this ISA's
// translation unit emits no copy of the shared inline pair functions that
// the linker could pick for another ISA's caller.
template <class A, class B, bool kSwap, bool kFull, class Out>
__attribute__((noinline, flatten)) void scalar_pair(const A* a, const B* b, std::size_t i, Out* out) {
  const DistanceResult<scalar_t<A>> r = signed_distance(a[i], b[i]);
  if constexpr (kFull) out[i] = kSwap ? swapped(r) : r;
  else out[i] = r.distance;
}

// Prefetches `bytes` of records starting at p (the next blocks' inputs and
// outputs): one block's lane body is thousands of instructions, more than
// the out-of-order window, so without it every block would wait for memory.
inline void prefetch_bytes(const void* p, std::size_t bytes, bool for_write) {
  const char* c = static_cast<const char*>(p);
  for (std::size_t off = 0; off < bytes; off += 64) {
    if (for_write) __builtin_prefetch(c + off, 1);
    else __builtin_prefetch(c + off, 0);
  }
}

// Result records of 10 doubles, 8 lanes at a time, from the 10 field
// vectors f (distance, p_A, p_B, n; lane l = record l): record(l, r) gets
// r = fields 0-7 of record l, record by record as the transpose produces
// them; tail[p] = fields 8, 9 of records p, p + 2, p + 4, p + 6 (a 128-bit
// unit each).  Bits are only moved: vunpcklpd / vunpckhpd pair the fields
// (128-bit units, one per lane pair), then two vshuff64x2 steps gather each
// record's four units (24 shuffles).  Used where 8 doubles are one register.
typedef double D8 __attribute__((vector_size(64)));
typedef long long I8 __attribute__((vector_size(64)));
template <class Record>
inline void transpose_records8(const D8 (&f)[10], const Record& record, D8 (&tail)[2]) {
  const auto sh = [](D8 a, D8 b, I8 m) { return __builtin_shuffle(a, b, m); };
  // e[c]: fields 2c, 2c + 1 of lanes 0, 2, 4, 6 (unit u: lane 2u); o[c]: of lanes 1, 3, 5, 7.
  const I8 lo2{0, 8, 2, 10, 4, 12, 6, 14}, hi2{1, 9, 3, 11, 5, 13, 7, 15};
  D8 e[5], o[5];
  for (int c = 0; c < 5; ++c) e[c] = sh(f[2 * c], f[2 * c + 1], lo2), o[c] = sh(f[2 * c], f[2 * c + 1], hi2);
  // Units 0, 2 (even) or 1, 3 (odd) of a, then of b.
  const I8 even{0, 1, 4, 5, 8, 9, 12, 13}, odd{2, 3, 6, 7, 10, 11, 14, 15};
  for (int par = 0; par < 2; ++par) {
    const D8* x = par == 0 ? e : o;
    for (int i = 0; i < 2; ++i) {
      // Units i, i + 2 (lanes par + 2i, par + 2i + 4) of fields (0,1), (2,3) and of (4,5), (6,7) ...
      const D8 w01 = sh(x[0], x[1], i == 0 ? even : odd), w23 = sh(x[2], x[3], i == 0 ? even : odd);
      // ... then each lane's four units.
      record(par + 2 * i, sh(w01, w23, even));
      record(par + 2 * i + 4, sh(w01, w23, odd));
    }
  }
  tail[0] = e[4];
  tail[1] = o[4];
}
// The records to dst(0) .. dst(7): one 64-byte and one 16-byte store each.
template <class Dst>
inline void store_records8(const D8 (&f)[10], const Dst& dst) {
  D8 tail[2];
  transpose_records8(f, [&](int l, const D8& r) { std::memcpy(dst(l), &r, sizeof(r)); }, tail);
  for (int l = 0; l < 8; ++l)
    std::memcpy(dst(l) + 8, reinterpret_cast<const double*>(&tail[l % 2]) + 2 * (l / 2), 2 * sizeof(double));
}
// The same records, 8 consecutive ones (80 doubles from dst): each 64-byte
// piece of the output assembled from at most three vectors (14 more
// shuffles) and stored whole: 10 stores where store_records8 makes 16 (8 of
// them 64 bytes, most across a cache line).
inline void store_records8_consecutive(const D8 (&f)[10], double* dst) {
  const auto sh = [](D8 a, D8 b, I8 m) { return __builtin_shuffle(a, b, m); };
  // rec[l]: fields 0-7 of record l; t[h]: fields 8, 9 of records 4h .. 4h + 3.
  D8 rec[8], tail[2];
  transpose_records8(f, [&](int l, const D8& r) { rec[l] = r; }, tail);
  const D8 t[2] = {sh(tail[0], tail[1], I8{0, 1, 8, 9, 2, 3, 10, 11}), sh(tail[0], tail[1], I8{4, 5, 12, 13, 6, 7, 14, 15})};
  // Records 4h .. 4h + 3 are the 40 doubles from 40h: five 64-byte pieces.
  for (int h = 0; h < 2; ++h) {
    const D8* r = rec + 4 * h;
    const D8 piece[5] = {
        r[0],
        sh(t[h], r[1], I8{0, 1, 8, 9, 10, 11, 12, 13}),
        sh(sh(r[1], t[h], I8{6, 7, 10, 11, 0, 0, 0, 0}), r[2], I8{0, 1, 2, 3, 8, 9, 10, 11}),
        sh(sh(r[2], t[h], I8{4, 5, 6, 7, 12, 13, 0, 0}), r[3], I8{0, 1, 2, 3, 4, 5, 8, 9}),
        sh(r[3], t[h], I8{2, 3, 4, 5, 6, 7, 14, 15}),
    };
    for (int j = 0; j < 5; ++j) std::memcpy(dst + 40 * h + 8 * j, &piece[j], sizeof(piece[j]));
  }
}

// kFull: DistanceResult records (swapped() ones when kSwap: the (B, A)
// query), else distances only.  The tail of fewer than kWidth pairs runs the
// scalar body itself.
template <class A, class B, bool kSwap, bool kFull, class Out>
inline void run(const A* a, const B* b, std::size_t n, Out* out) {
  using S = scalar_t<A>;
  constexpr int W = kWidth<S>;
  constexpr std::size_t kAhead = 2 * W;  // pairs
  std::size_t i = 0;
  for (; i + W <= n; i += W) {
    if (i + kAhead + W <= n) {
      prefetch_bytes(a + i + kAhead, W * sizeof(A), false);
      prefetch_bytes(b + i + kAhead, W * sizeof(B), false);
      prefetch_bytes(out + i + kAhead, W * sizeof(Out), true);
    }
    M<S> exact;
    const Result<S> r = body<S>(load_consecutive(a + i), load_consecutive(b + i), exact);
    if constexpr (kFull) {
      const V3<S>& p_A = kSwap ? r.p_B : r.p_A;
      const V3<S>& p_B = kSwap ? r.p_A : r.p_B;
      const V3<S> n_AB = kSwap ? -r.n : r.n;
      if constexpr (std::is_same_v<V<S>, D8>) {
        const D8 f[10] = {r.distance, p_A.x, p_A.y, p_A.z, p_B.x, p_B.y, p_B.z, n_AB.x, n_AB.y, n_AB.z};
        store_records8(f, [&](int l) { return &out[i + l].distance; });
      } else {
      // Transposed into a local block first, then copied out whole: the
      // output stream is then written in full lines, in order.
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
      std::memcpy(out + i, raw, sizeof(raw));
      }
    } else {
      std::memcpy(out + i, &r.distance, sizeof(r.distance));
    }
    for (int l = 0; l < W; ++l)
      if (!exact[l]) scalar_pair<A, B, kSwap, kFull>(a, b, i + l, out);
  }
  for (; i < n; ++i) scalar_pair<A, B, kSwap, kFull>(a, b, i, out);
}

}  // namespace TRAJLUT_CPU_ISA
}  // namespace trajlut::collision::detail::flat_lanes

// The kernels of one pair type (expanded in namespace detail::<ISA>, see
// cpu_kernels_isa.h); flatten: the lane bodies are inlined.
#define TRAJLUT_FLAT_KERNELS(A, B, S)                                                                    \
  __attribute__((flatten)) void flat_kernel(const A<S>* a, const B<S>* b, std::size_t n, DistanceResult<S>* out, \
                                            bool swap) {                                                \
    if (swap) flat_lanes::run<A<S>, B<S>, true, true>(a, b, n, out);                                    \
    else flat_lanes::run<A<S>, B<S>, false, true>(a, b, n, out);                                        \
  }                                                                                                     \
  __attribute__((flatten)) void flat_kernel_distance(const A<S>* a, const B<S>* b, std::size_t n, S* out) { \
    flat_lanes::run<A<S>, B<S>, false, false>(a, b, n, out);                                            \
  }
