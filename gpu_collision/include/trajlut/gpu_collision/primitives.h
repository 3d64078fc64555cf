#pragma once
// The four collision primitives, each expressed in the world frame W.
// These are the flat, fixed-size records a batch moves to the GPU.
#include "trajlut/gpu_collision/vec.h"

namespace trajlut::collision {

template <class S>
struct Sphere {
  Vec3<S> center;  // p_WC
  S radius;
};

// Capsule: the set of points within `radius` of the segment [p0, p1].
// A zero-length segment (p0 == p1) is a sphere.
template <class S>
struct Capsule {
  Vec3<S> p0, p1;
  S radius;
};

// Oriented box: centre, rotation R_WB (columns are the box axes in W) and
// half extents along those axes.
template <class S>
struct Obb {
  Vec3<S> center;
  Mat3<S> R;
  Vec3<S> half;
};

// Axis-aligned box in W: an Obb with R = identity.
template <class S>
struct Aabb {
  Vec3<S> center;
  Vec3<S> half;
};

enum class ShapeType : unsigned char { kSphere = 0, kCapsule = 1, kObb = 2, kAabb = 3 };

}  // namespace trajlut::collision
