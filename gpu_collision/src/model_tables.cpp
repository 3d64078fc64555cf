// Validation of a CollisionModel and its split into canonical pair groups.
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "trajlut/gpu_collision/batch_groups.h"

namespace trajlut::collision {
namespace detail {

const char* shape_name(ShapeType t) {
  switch (t) {
    case ShapeType::kSphere: return "sphere";
    case ShapeType::kCapsule: return "capsule";
    case ShapeType::kObb: return "obb";
    case ShapeType::kAabb: return "aabb";
  }
  return "unknown";
}

}  // namespace detail

namespace {

constexpr int kShapeCount = 4;

[[noreturn]] void bad_geometry(std::size_t i, const std::string& what) {
  throw std::invalid_argument("CollisionModel: geometry " + std::to_string(i) + ": " + what);
}

bool finite_non_negative(double v) { return std::isfinite(v) && v >= 0; }

void validate_geometry(const GeometrySpec& g, std::size_t i, int n_bodies) {
  const int type = static_cast<int>(g.type);
  if (type < 0 || type >= kShapeCount) bad_geometry(i, "unknown shape type " + std::to_string(type));
  if (g.body < 0 || g.body >= n_bodies)
    bad_geometry(i, "body " + std::to_string(g.body) + " outside [0, " + std::to_string(n_bodies) + ")");
  for (int r = 0; r < 3; ++r) {
    if (!std::isfinite(g.X_BG.p[r])) bad_geometry(i, "X_BG translation is not finite");
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(g.X_BG.R.m[r][c])) bad_geometry(i, "X_BG rotation is not finite");
  }
  switch (g.type) {
    case ShapeType::kCapsule:
      if (!finite_non_negative(g.half_length)) bad_geometry(i, "capsule half_length must be finite and >= 0");
      [[fallthrough]];
    case ShapeType::kSphere:
      if (!finite_non_negative(g.radius)) bad_geometry(i, "radius must be finite and >= 0");
      break;
    case ShapeType::kObb:
    case ShapeType::kAabb:
      for (int r = 0; r < 3; ++r)
        if (!finite_non_negative(g.half[r])) bad_geometry(i, "box half extents must be finite and >= 0");
      break;
  }
}

}  // namespace

ModelTables build_tables(const CollisionModel& model) {
  if (model.n_bodies < 0) throw std::invalid_argument("CollisionModel: n_bodies < 0");
  for (std::size_t i = 0; i < model.geometries.size(); ++i)
    validate_geometry(model.geometries[i], i, model.n_bodies);

  const int n_geoms = static_cast<int>(model.geometries.size());
  // Groups indexed by canonical type pair (a * 4 + b, a <= b); local index of
  // each model geometry within a group's A and B lists (-1: not yet listed).
  std::vector<PairGroup> by_key(kShapeCount * kShapeCount);
  std::vector<std::vector<int>> local_a(by_key.size()), local_b(by_key.size());
  for (std::size_t k = 0; k < model.pairs.size(); ++k) {
    int ga = model.pairs[k].first;
    int gb = model.pairs[k].second;
    const std::string name = "CollisionModel: pair " + std::to_string(k);
    if (ga < 0 || ga >= n_geoms || gb < 0 || gb >= n_geoms)
      throw std::invalid_argument(name + " refers to a geometry outside [0, " + std::to_string(n_geoms) + ")");
    if (ga == gb) throw std::invalid_argument(name + " lists geometry " + std::to_string(ga) + " twice");
    ShapeType ta = model.geometries[ga].type;
    ShapeType tb = model.geometries[gb].type;
    int swap = 0;
    if (static_cast<int>(ta) > static_cast<int>(tb)) {
      std::swap(ga, gb);
      std::swap(ta, tb);
      swap = 1;
    }
    const int key = static_cast<int>(ta) * kShapeCount + static_cast<int>(tb);
    PairGroup& g = by_key[key];
    if (g.pairs.empty()) {
      g.type_a = ta;
      g.type_b = tb;
      local_a[key].assign(n_geoms, -1);
      local_b[key].assign(n_geoms, -1);
    }
    const auto local = [](std::vector<int>& map, std::vector<int>& list, int geom) {
      if (map[geom] < 0) {
        map[geom] = static_cast<int>(list.size());
        list.push_back(geom);
      }
      return map[geom];
    };
    const int la = local(local_a[key], g.geoms_a, ga);
    const int lb = local(local_b[key], g.geoms_b, gb);
    g.pairs.push_back({la, lb, static_cast<int>(k), swap});
  }
  ModelTables t;
  t.n_bodies = model.n_bodies;
  t.n_pairs = static_cast<int>(model.pairs.size());
  for (PairGroup& g : by_key)
    if (!g.pairs.empty()) t.groups.push_back(std::move(g));
  return t;
}

}  // namespace trajlut::collision
