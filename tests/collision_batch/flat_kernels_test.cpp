// The vectorized CPU flat kernels (gpu_collision/src/flat_cpu_kernels.h)
// against the scalar pair bodies, bit for bit: random pairs of every
// vectorized type, both argument orders, float and double, full results and
// distances only, with degenerate configurations mixed in (coincident
// centres, points on segments and on box faces, box centres, zero-length,
// parallel, crossing and collinear segments, capsules inside, along, through
// and touching boxes, coincident, parallel and touching boxes), where the lanes' selects
// replace the scalar bodies' branches; for every ISA build of the kernels
// this machine has (AVX-512, AVX2, SSE2).  Tolerance: none (memcmp), because
// the GPU double path is held to equal the CPU double path bit for bit.
#include <gtest/gtest.h>

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "cpu_isas.h"
#include "trajlut/test_support/random_scene.h"
#include "trajlut/gpu_collision/batch_flat.h"
#include "trajlut/gpu_collision/signed_distance.h"

namespace trajlut::collision {
namespace {

using testing::RandomScene;

template <class S>
Vec3<S> lerp(const Vec3<S>& a, const Vec3<S>& b, double t) {
  return {static_cast<S>(a.x + t * (b.x - a.x)), static_cast<S>(a.y + t * (b.y - a.y)),
          static_cast<S>(a.z + t * (b.z - a.z))};
}

// b made degenerate relative to a, by kind (0..7); kinds that do not apply
// to a pair type leave b random.
template <class S>
void make_degenerate(Sphere<S>& a, Sphere<S>& b, int kind) {
  if (kind == 0) b.center = a.center;                                         // coincident centres
  if (kind == 1) b.center = {a.center.x, a.center.y, a.center.z + a.radius + b.radius};  // touching
}
template <class S>
void make_degenerate(Sphere<S>& a, Capsule<S>& b, int kind) {
  if (kind == 0) b.p1 = b.p0;                                   // zero length
  if (kind == 1) b.p0 = a.center;                                // centre on an endpoint
  if (kind == 2) b.p1 = lerp(a.center, b.p0, -1.0);              // centre at the midpoint, on the axis
  if (kind == 3) b.p0 = b.p1 = a.center;                         // zero length at the centre
  if (kind == 4) b.p1 = lerp(b.p0, a.center, 3.0);              // centre on the axis, inside the segment
}
template <class S>
void make_degenerate(Sphere<S>& a, Obb<S>& b, int kind) {
  if (kind == 0) b.center = a.center;                                            // centre at the box centre
  if (kind == 1) b.center = {a.center.x - b.R.m[0][0] * b.half.x, a.center.y - b.R.m[1][0] * b.half.x,
                             a.center.z - b.R.m[2][0] * b.half.x};               // centre on a face (to rounding)
  if (kind == 2) b.half = {0, b.half.y, 0};                                      // flat box (a segment)
  if (kind == 3) b.half = {b.half.x, b.half.x, b.half.x};                        // cube: equal depths tie
}
template <class S>
void make_degenerate(Sphere<S>& a, Aabb<S>& b, int kind) {
  if (kind == 0) b.center = a.center;
  if (kind == 1) b.center = {a.center.x - b.half.x, a.center.y, a.center.z};     // centre exactly on a face
  if (kind == 2) b.center = {a.center.x - b.half.x, a.center.y - b.half.y, a.center.z - b.half.z};  // on a vertex
  if (kind == 3) b.half = {b.half.x, b.half.x, b.half.x};
}
template <class S>
void make_degenerate(Capsule<S>& a, Capsule<S>& b, int kind) {
  const Vec3<S> d = a.p1 - a.p0;
  if (kind == 0) b = a;                                                      // identical
  if (kind == 1) b.p0 = b.p1;                                                // B zero length
  if (kind == 2) { b.p0 = a.p0 + Vec3<S>{0, 0, S(0.1)}; b.p1 = b.p0 + d; }  // parallel
  if (kind == 3) { b.p0 = lerp(a.p0, a.p1, -0.5); b.p1 = lerp(a.p0, a.p1, 0.7); }  // collinear, overlapping
  if (kind == 4) { b.p0 = lerp(a.p0, a.p1, 0.5) - (b.p1 - b.p0); }          // B's end on A's axis (crossing)
  if (kind == 5) { b.p0 = b.p1 = a.p0; }                                     // B zero length on A's endpoint
  if (kind == 6) { b.p0 = a.p1; b.p1 = a.p0; }                               // reversed copy
}
// Capsule against a box (R: the box's rotation, identity for an AABB).
template <class S>
void make_degenerate_capsule_box(Capsule<S>& a, const Vec3<S>& c, const Mat3<S>& R, Vec3<S>& h, int kind) {
  const Vec3<S> ax = R.col(0), ay = R.col(1), az = R.col(2);
  const Vec3<S> face = c + (h.x + a.radius) * ax;                         // on +x's face, capsule radius out
  if (kind == 0) a.p1 = a.p0;                                              // zero length (sphere-box)
  if (kind == 1) { a.p0 = c - S(0.3) * h.x * ax; a.p1 = c + S(0.3) * h.y * ay; }  // inside the box
  if (kind == 2) { a.p0 = face - h.y * ay; a.p1 = face + h.y * ay; }       // parallel to a face, touching
  if (kind == 3) { a.p0 = c + S(2) * h.x * ax; a.p1 = c + S(2) * h.x * ax + h.z * az; }  // parallel to a face, apart
  if (kind == 4) { a.p0 = c - S(3) * h.x * ax; a.p1 = c + S(3) * h.x * ax; }  // through the box along an axis
  if (kind == 5) { a.p0 = c + (h.x + a.radius) * ax + (h.y + a.radius) * ay - az;
                   a.p1 = a.p0 + S(2) * az; }                              // along an edge, touching
  if (kind == 6) { a.p0 = c; a.p1 = c + S(2) * (h.x + h.y + h.z) * (ax + ay + az); }  // from the centre out
  if (kind == 7) h = {h.x, h.x, h.x};                                      // cube: equal face overlaps tie
}
template <class S>
void make_degenerate(Capsule<S>& a, Obb<S>& b, int kind) {
  make_degenerate_capsule_box(a, b.center, b.R, b.half, kind);
}
template <class S>
void make_degenerate(Capsule<S>& a, Aabb<S>& b, int kind) {
  make_degenerate_capsule_box(a, b.center, Mat3<S>::identity(), b.half, kind);
}
template <class S>
void make_degenerate(Obb<S>& a, Obb<S>& b, int kind) {
  const Vec3<S> ax = a.R.col(0), ay = a.R.col(1);
  if (kind == 0) b = a;                                                    // coincident congruent boxes
  if (kind == 1) b.R = a.R;                                                // parallel axes: cross axes vanish
  if (kind == 2) { b.R = a.R; b.center = a.center + (a.half.x + b.half.x) * ax; }  // face-face touching
  if (kind == 3) b.center = a.center;                                      // concentric
  if (kind == 4) { b.R = a.R; b.center = a.center + (a.half.x + b.half.x) * ax + (a.half.y + b.half.y) * ay; }  // edge-edge
  if (kind == 5) b.half = {0, 0, b.half.z};                                // B flat (a segment)
}
template <class S>
void make_degenerate(Obb<S>& a, Aabb<S>& b, int kind) {
  if (kind == 0) { b.center = a.center; b.half = a.half; a.R = Mat3<S>::identity(); }  // coincident
  if (kind == 1) a.R = Mat3<S>::identity();                                             // parallel axes
  if (kind == 2) { a.R = Mat3<S>::identity(); b.center = a.center + Vec3<S>{a.half.x + b.half.x, 0, 0}; }  // touching
  if (kind == 3) b.center = a.center;
}

template <class S>
void make_degenerate(Aabb<S>& a, Aabb<S>& b, int kind) {
  if (kind == 0) b = a;                                                           // coincident
  if (kind == 1) b.center = a.center;                                             // concentric
  if (kind == 2) b.center = {a.center.x + a.half.x + b.half.x, a.center.y, a.center.z};  // face-face touching
  if (kind == 3) b.center = {a.center.x - a.half.x - b.half.x, a.center.y + a.half.y + b.half.y, a.center.z};  // edge
  if (kind == 4) { b.half = a.half; b.center = {a.center.x, a.center.y, a.center.z - S(0.5) * a.half.z}; }  // x, y tie
  if (kind == 5) b.half = {0, 0, 0};                                              // B a point
}

template <class A, class B>
void check_kernel_equals_scalar(std::uint64_t seed, std::size_t n) {
  using S = detail::scalar_t<A>;
  RandomScene scene(seed);
  std::vector<A> a(n);
  std::vector<B> b(n);
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = scene.primitive<A>();
    b[i] = scene.primitive<B>();
    // One pair in four is degenerate, kinds spread over the lanes.
    if (i % 4 == 0) make_degenerate(a[i], b[i], static_cast<int>((i / 4) % 8));
  }
  // A length that is no multiple of any lane width: the scalar tail runs too.
  const std::size_t m = n - 3;
  std::vector<DistanceResult<S>> ab(m), ba(m);
  std::vector<S> dist_ab(m), dist_ba(m);
  flat_cpu(a.data(), b.data(), m, ab.data(), 1);
  flat_cpu(b.data(), a.data(), m, ba.data(), 1);
  flat_cpu_distance(a.data(), b.data(), m, dist_ab.data(), 1);
  flat_cpu_distance(b.data(), a.data(), m, dist_ba.data(), 1);
  for (std::size_t i = 0; i < m; ++i) {
    const DistanceResult<S> r_ab = signed_distance(a[i], b[i]);
    const DistanceResult<S> r_ba = signed_distance(b[i], a[i]);
    ASSERT_EQ(std::memcmp(&r_ab, &ab[i], sizeof(r_ab)), 0)
        << "(A, B) pair " << i << ": scalar d " << r_ab.distance << " kernel d " << ab[i].distance;
    ASSERT_EQ(std::memcmp(&r_ba, &ba[i], sizeof(r_ba)), 0)
        << "(B, A) pair " << i << ": scalar d " << r_ba.distance << " kernel d " << ba[i].distance;
    ASSERT_EQ(std::memcmp(&r_ab.distance, &dist_ab[i], sizeof(S)), 0) << "distance-only (A, B) pair " << i;
    ASSERT_EQ(std::memcmp(&r_ba.distance, &dist_ba[i], sizeof(S)), 0) << "distance-only (B, A) pair " << i;
  }
}

// 100,000 pairs per type and precision (the shared numeric contract asks
// for at least that many).
constexpr std::size_t kPairs = 100'003;

template <class S>
void check_all_kernels() {
  check_kernel_equals_scalar<Sphere<S>, Sphere<S>>(101, kPairs);
  check_kernel_equals_scalar<Sphere<S>, Capsule<S>>(102, kPairs);
  check_kernel_equals_scalar<Sphere<S>, Obb<S>>(103, kPairs);
  check_kernel_equals_scalar<Sphere<S>, Aabb<S>>(104, kPairs);
  check_kernel_equals_scalar<Capsule<S>, Capsule<S>>(105, kPairs);
  check_kernel_equals_scalar<Capsule<S>, Obb<S>>(108, kPairs);
  check_kernel_equals_scalar<Capsule<S>, Aabb<S>>(109, kPairs);
  check_kernel_equals_scalar<Obb<S>, Obb<S>>(106, kPairs);
  check_kernel_equals_scalar<Obb<S>, Aabb<S>>(107, kPairs);
  check_kernel_equals_scalar<Aabb<S>, Aabb<S>>(110, kPairs);
}

TEST(FlatKernels, BitIdenticalToScalarBodiesDouble) { testing::for_each_cpu_isa(check_all_kernels<double>); }
TEST(FlatKernels, BitIdenticalToScalarBodiesFloat) { testing::for_each_cpu_isa(check_all_kernels<float>); }

TEST(FlatKernels, IsaSelection) {
  using detail::CpuIsa;
  // The x86-64 baseline always exists, and the default is the best present.
  EXPECT_TRUE(detail::cpu_supports(CpuIsa::kSse2));
  const CpuIsa best = detail::cpu_supports(CpuIsa::kAvx512) ? CpuIsa::kAvx512
                      : detail::cpu_supports(CpuIsa::kAvx2) ? CpuIsa::kAvx2
                                                            : CpuIsa::kSse2;
  EXPECT_EQ(detail::cpu_isa(), best);
  if (!detail::cpu_supports(CpuIsa::kAvx512)) {
    EXPECT_THROW(detail::set_cpu_isa(CpuIsa::kAvx512), std::invalid_argument);
  }
}

// The kernels exist in canonical order only; flat_cpu runs the reversed
// order through them with swapped results.
static_assert(detail::HasFlatKernel<Sphere<double>, Capsule<double>>::value);
static_assert(detail::HasFlatKernel<Capsule<float>, Capsule<float>>::value);
static_assert(detail::HasFlatKernel<Capsule<double>, Obb<double>>::value);
static_assert(detail::HasFlatKernel<Capsule<float>, Aabb<float>>::value);
static_assert(!detail::HasFlatKernel<Capsule<double>, Sphere<double>>::value);

}  // namespace
}  // namespace trajlut::collision
