#pragma once
// Host/device building blocks shared by the CPU batch path and the CUDA
// kernels (one numeric body): which pair functions exist, placing a
// body-attached geometry in W, and the per-frame-minimum comparator.
#include <type_traits>
#include <utility>

#include "trajlut/gpu_collision/distance_result.h"
#include "trajlut/gpu_collision/primitives.h"
#include "trajlut/gpu_collision/signed_distance.h"

namespace trajlut::collision::detail {

template <class P>
struct ScalarOf;
template <template <class> class P, class S>
struct ScalarOf<P<S>> {
  using type = S;
};
template <class P>
using scalar_t = typename ScalarOf<P>::type;

template <ShapeType T, class S>
struct PrimitiveOf;
template <class S>
struct PrimitiveOf<ShapeType::kSphere, S> { using type = Sphere<S>; };
template <class S>
struct PrimitiveOf<ShapeType::kCapsule, S> { using type = Capsule<S>; };
template <class S>
struct PrimitiveOf<ShapeType::kObb, S> { using type = Obb<S>; };
template <class S>
struct PrimitiveOf<ShapeType::kAabb, S> { using type = Aabb<S>; };

template <class P>
struct ShapeOf;
template <class S>
struct ShapeOf<Sphere<S>> { static constexpr ShapeType value = ShapeType::kSphere; };
template <class S>
struct ShapeOf<Capsule<S>> { static constexpr ShapeType value = ShapeType::kCapsule; };
template <class S>
struct ShapeOf<Obb<S>> { static constexpr ShapeType value = ShapeType::kObb; };
template <class S>
struct ShapeOf<Aabb<S>> { static constexpr ShapeType value = ShapeType::kAabb; };

const char* shape_name(ShapeType t);

// Whether the pair header defines signed_distance(const A&, const B&).
template <class A, class B, class = void>
struct HasSignedDistance : std::false_type {};
template <class A, class B>
struct HasSignedDistance<
    A, B, std::void_t<decltype(signed_distance(std::declval<const A&>(), std::declval<const B&>()))>>
    : std::true_type {};

// A pair is computable when either argument order is defined.
template <class A, class B>
inline constexpr bool kPairAvailable = HasSignedDistance<A, B>::value || HasSignedDistance<B, A>::value;

// The (A, B) query, from the (B, A) function when only that order exists.
template <class A, class B>
TRAJLUT_HD DistanceResult<scalar_t<A>> pair_distance(const A& a, const B& b) {
  if constexpr (HasSignedDistance<A, B>::value) {
    return signed_distance(a, b);
  } else {
    return swapped(signed_distance(b, a));
  }
}

// A geometry of the model in the scalar type of the computation.
template <class S>
struct GeometryRecord {
  Pose<S> X_BG;
  Vec3<S> half;
  S radius;
  S half_length;
  int body;
};

// The geometry in W for the body pose X_WB.  An AABB keeps its half extents
// along W's axes (the body's rotation moves its centre only).
template <class P, class S>
TRAJLUT_HD P place(const GeometryRecord<S>& g, const Pose<S>& X_WB) {
  if constexpr (std::is_same_v<P, Sphere<S>>) {
    return {X_WB * g.X_BG.p, g.radius};
  } else if constexpr (std::is_same_v<P, Capsule<S>>) {
    const Pose<S> X_WG = X_WB * g.X_BG;
    const Vec3<S> h_W = g.half_length * X_WG.R.col(2);
    return {X_WG.p - h_W, X_WG.p + h_W, g.radius};
  } else if constexpr (std::is_same_v<P, Obb<S>>) {
    const Pose<S> X_WG = X_WB * g.X_BG;
    return {X_WG.p, X_WG.R, g.half};
  } else {
    static_assert(std::is_same_v<P, Aabb<S>>, "unknown primitive");
    return {X_WB * g.X_BG.p, g.half};
  }
}

// Per-frame minimum candidate; `better` is the one order used by the CPU
// path, the device warp reduction and the host's merge over pair groups:
// smaller distance first, then the lower pair index.
template <class S>
struct MinCandidate {
  S distance;
  int pair;
};
template <class S>
TRAJLUT_HD bool better(S d, int pair, S best_d, int best_pair) {
  return d < best_d || (d == best_d && pair < best_pair);
}

}  // namespace trajlut::collision::detail
