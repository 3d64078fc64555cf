#pragma once
// A CollisionModel split into pair groups of one canonical pair type each
// (sphere < capsule < obb < aabb: the lower type is A), the layout both the CPU
// batch path and the trajectory kernels loop over.  A pair listed as
// (capsule, sphere) joins the sphere-capsule group with swap = 1 and its
// result is swapped back.
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "trajlut/gpu_collision/batch.h"
#include "trajlut/gpu_collision/batch_detail.h"

namespace trajlut::collision {

struct PairRef {
  int a;     // index into the group's geoms_a (local)
  int b;     // index into the group's geoms_b (local)
  int pair;  // index into CollisionModel::pairs (the output slot)
  int swap;  // 1 when the model lists the pair as (B-type, A-type)
};

struct PairGroup {
  ShapeType type_a;
  ShapeType type_b;
  std::vector<int> geoms_a;  // model geometry indices, each once
  std::vector<int> geoms_b;
  std::vector<PairRef> pairs;  // in model order
};

struct ModelTables {
  int n_bodies = 0;
  int n_pairs = 0;
  std::vector<PairGroup> groups;  // in canonical pair-type order
};

// Validates the model and builds its groups; throws std::invalid_argument
// naming the offending geometry or pair.
ModelTables build_tables(const CollisionModel& model);

template <class S>
std::vector<detail::GeometryRecord<S>> geometry_records(const CollisionModel& model) {
  std::vector<detail::GeometryRecord<S>> out;
  out.reserve(model.geometries.size());
  const auto cast_vec = [](const Vec3<double>& v) {
    return Vec3<S>{static_cast<S>(v.x), static_cast<S>(v.y), static_cast<S>(v.z)};
  };
  for (const GeometrySpec& g : model.geometries) {
    detail::GeometryRecord<S> r{};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r.X_BG.R.m[i][j] = static_cast<S>(g.X_BG.R.m[i][j]);
    r.X_BG.p = cast_vec(g.X_BG.p);
    r.half = cast_vec(g.half);
    r.radius = static_cast<S>(g.radius);
    r.half_length = static_cast<S>(g.half_length);
    r.body = g.body;
    out.push_back(r);
  }
  return out;
}

template <class S>
Pose<S> cast_pose(const Pose<double>& X) {
  Pose<S> out{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out.R.m[i][j] = static_cast<S>(X.R.m[i][j]);
    out.p[i] = static_cast<S>(X.p[i]);
  }
  return out;
}

template <class S>
DistanceResult<double> to_double(const DistanceResult<S>& r) {
  const auto v = [](const Vec3<S>& a) {
    return Vec3<double>{static_cast<double>(a.x), static_cast<double>(a.y), static_cast<double>(a.z)};
  };
  return {static_cast<double>(r.distance), v(r.p_WCa), v(r.p_WCb), v(r.n_AB_W)};
}

// Calls f(A{}, B{}) with default-constructed primitives of the canonical pair
// type (a, b), a <= b; throws std::runtime_error when the pair's distance
// function is not part of this build.
template <class S, class F>
void visit_pair_type(ShapeType a, ShapeType b, F&& f) {
  const auto call = [&](auto pa, auto pb) {
    using A = decltype(pa);
    using B = decltype(pb);
    if constexpr (static_cast<int>(detail::ShapeOf<A>::value) > static_cast<int>(detail::ShapeOf<B>::value)) {
      throw std::invalid_argument("trajlut::collision: visit_pair_type needs a canonical pair (a <= b)");
    } else if constexpr (detail::kPairAvailable<A, B>) {
      f(pa, pb);
    } else {
      throw std::runtime_error(std::string("trajlut::collision: no signed_distance for ") +
                               detail::shape_name(a) + "-" + detail::shape_name(b) + " in this build");
    }
  };
  const auto with_b = [&](auto pa) {
    switch (b) {
      case ShapeType::kSphere: return call(pa, Sphere<S>{});
      case ShapeType::kCapsule: return call(pa, Capsule<S>{});
      case ShapeType::kObb: return call(pa, Obb<S>{});
      case ShapeType::kAabb: return call(pa, Aabb<S>{});
    }
    throw std::invalid_argument("trajlut::collision: unknown shape type");
  };
  switch (a) {
    case ShapeType::kSphere: return with_b(Sphere<S>{});
    case ShapeType::kCapsule: return with_b(Capsule<S>{});
    case ShapeType::kObb: return with_b(Obb<S>{});
    case ShapeType::kAabb: return with_b(Aabb<S>{});
  }
  throw std::invalid_argument("trajlut::collision: unknown shape type");
}

// The frame-row kernel's plan (frame_row_kernels.cuh): one block per
// frame computes every pair of the model at that frame, so a call is one
// launch whatever the number of groups.  The block's warps are split among
// the groups (ceil(n_p / 32) consecutive warps each, so no warp mixes two
// pair types), and its shared memory holds the frame's body poses, every
// group's placed primitives and the output row, staged so that the block
// writes its row [f * n_pairs, (f + 1) * n_pairs) contiguously (full-width
// stores, also when the row goes straight to pinned host memory).
struct FrameRowGroup {
  int warp_begin;        // the group's first warp in the block's warp space
  int n_warps;           // ceil(n_p / kFrameRowWarp)
  std::size_t placed_a;  // byte offsets of the placed A and B primitives in shared memory
  std::size_t placed_b;
};
inline constexpr int kFrameRowWarp = 32;
// Every region starts on 16 bytes: the widest member of any record is 8.
inline constexpr std::size_t kFrameRowAlign = 16;
struct FrameRowLayout {
  std::vector<FrameRowGroup> groups;  // parallel to ModelTables::groups
  int n_warps = 0;
  int n_pairs = 0;
  std::size_t row_offset = 0;  // the staged output row; the poses start at 0
  // Shared bytes of a block whose row holds `bytes_per_pair` per pair.
  std::size_t shared_bytes(std::size_t bytes_per_pair) const {
    return row_offset + static_cast<std::size_t>(n_pairs) * bytes_per_pair;
  }
};

inline std::size_t align_up(std::size_t n, std::size_t a) { return (n + a - 1) / a * a; }

template <class S>
FrameRowLayout frame_row_layout(const ModelTables& t) {
  FrameRowLayout out;
  out.n_pairs = t.n_pairs;
  std::size_t at = align_up(static_cast<std::size_t>(t.n_bodies) * sizeof(Pose<S>), kFrameRowAlign);
  for (const PairGroup& g : t.groups) {
    FrameRowGroup r{out.n_warps, static_cast<int>((g.pairs.size() + kFrameRowWarp - 1) / kFrameRowWarp), 0, 0};
    visit_pair_type<S>(g.type_a, g.type_b, [&](auto pa, auto pb) {
      r.placed_a = at;
      at = align_up(at + g.geoms_a.size() * sizeof(pa), kFrameRowAlign);
      r.placed_b = at;
      at = align_up(at + g.geoms_b.size() * sizeof(pb), kFrameRowAlign);
    });
    out.n_warps += r.n_warps;
    out.groups.push_back(r);
  }
  out.row_offset = at;
  return out;
}

}  // namespace trajlut::collision
