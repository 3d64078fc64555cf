#pragma once
// Iteration over the 16 ordered primitive pairs for the property tests.
#include <cstdio>
#include <string>

#include "test_support.h"

namespace trajlut::collision::test {

template <class T> struct Tag { using type = T; };

template <class T> const char* shape_name();
template <> inline const char* shape_name<Sphere<double>>() { return "sphere"; }
template <> inline const char* shape_name<Capsule<double>>() { return "capsule"; }
template <> inline const char* shape_name<Obb<double>>() { return "obb"; }
template <> inline const char* shape_name<Aabb<double>>() { return "aabb"; }
template <class A, class B> std::string pair_name() {
  return std::string(shape_name<A>()) + "-" + shape_name<B>();
}
template <class T> constexpr bool is_aabb = std::is_same_v<T, Aabb<double>>;

// Calls f(Tag<A>{}, Tag<B>{}) for every ordered pair (A, B).
template <class F> void for_each_ordered_pair(const F& f) {
  const auto with_a = [&](auto ta) {
    f(ta, Tag<Sphere<double>>{});
    f(ta, Tag<Capsule<double>>{});
    f(ta, Tag<Obb<double>>{});
    f(ta, Tag<Aabb<double>>{});
  };
  with_a(Tag<Sphere<double>>{});
  with_a(Tag<Capsule<double>>{});
  with_a(Tag<Obb<double>>{});
  with_a(Tag<Aabb<double>>{});
}

// A random rigid transform; for pairs involving an AABB it must keep boxes
// axis-aligned, so its rotation is a random signed permutation.
inline Pose<double> random_rigid(Rng& r, bool axis_aligned) {
  if (!axis_aligned) return r.pose();
  int perm[3] = {0, 1, 2};
  std::shuffle(perm, perm + 3, r.gen);
  M R{{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}};
  for (int i = 0; i < 3; ++i) R.m[i][perm[i]] = r.uniform(0, 1) < 0.5 ? -1.0 : 1.0;
  return {R, r.vec(-3, 3)};
}

}  // namespace trajlut::collision::test
