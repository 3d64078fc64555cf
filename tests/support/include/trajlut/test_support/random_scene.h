#pragma once
// Seeded random primitives, poses and collision models for the batch tests and
// the GPU check (bench/collision): positions of order 1 m, sizes 0.05-0.4 m,
// so that about half of the pairs overlap.
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "trajlut/gpu_collision/batch.h"
#include "trajlut/gpu_collision/primitives.h"

namespace trajlut::collision::testing {

class RandomScene {
 public:
  explicit RandomScene(std::uint64_t seed) : rng_(seed) {}

  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }

  // Uniformly distributed rotation (normalized Gaussian quaternion).
  Mat3<double> rotation() {
    std::normal_distribution<double> g;
    double w = g(rng_), x = g(rng_), y = g(rng_), z = g(rng_);
    const double n = std::sqrt(w * w + x * x + y * y + z * z);
    if (n < 1e-12) return Mat3<double>::identity();  // probability ~0; keeps the draw finite
    w /= n, x /= n, y /= n, z /= n;
    return {{{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
             {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
             {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}}};
  }
  Vec3<double> point(double half_width) {
    return {uniform(-half_width, half_width), uniform(-half_width, half_width), uniform(-half_width, half_width)};
  }
  Pose<double> pose(double half_width) { return {rotation(), point(half_width)}; }

  template <class S>
  Sphere<S> sphere() {
    return {cast<S>(point(0.6)), static_cast<S>(uniform(0.05, 0.4))};
  }
  template <class S>
  Capsule<S> capsule() {
    const Vec3<double> c = point(0.6);
    // One in eight capsules has a zero-length segment (a sphere).
    const double h = integer(0, 7) == 0 ? 0.0 : uniform(0.0, 0.4);
    const Vec3<double> axis = rotation().col(2);
    return {cast<S>(c - h * axis), cast<S>(c + h * axis), static_cast<S>(uniform(0.05, 0.3))};
  }
  template <class S>
  Obb<S> obb() {
    const Mat3<double> R = rotation();
    Obb<S> b{cast<S>(point(0.6)), {}, cast<S>(half_extents())};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) b.R.m[i][j] = static_cast<S>(R.m[i][j]);
    return b;
  }
  template <class S>
  Aabb<S> aabb() {
    return {cast<S>(point(0.6)), cast<S>(half_extents())};
  }
  template <class P>
  P primitive();

  // n_bodies bodies, n_geoms geometries of all four types, every pair of
  // geometries on different bodies, about a third listed in reverse order.
  CollisionModel model(int n_bodies, int n_geoms) {
    CollisionModel m;
    m.n_bodies = n_bodies;
    for (int i = 0; i < n_geoms; ++i) {
      GeometrySpec g{static_cast<ShapeType>(i % 4), integer(0, n_bodies - 1), pose(0.3)};
      g.radius = uniform(0.05, 0.3);
      g.half_length = integer(0, 7) == 0 ? 0.0 : uniform(0.0, 0.4);
      g.half = half_extents();
      m.geometries.push_back(g);
    }
    for (int i = 0; i < n_geoms; ++i)
      for (int j = i + 1; j < n_geoms; ++j)
        if (m.geometries[i].body != m.geometries[j].body)
          m.pairs.push_back(integer(0, 2) == 0 ? std::pair{j, i} : std::pair{i, j});
    return m;
  }
  std::vector<Pose<double>> frames(int n_frames, int n_bodies) {
    std::vector<Pose<double>> X(static_cast<std::size_t>(n_frames) * n_bodies);
    for (Pose<double>& X_WB : X) X_WB = pose(0.5);
    return X;
  }

 private:
  Vec3<double> half_extents() { return {uniform(0.05, 0.4), uniform(0.05, 0.4), uniform(0.05, 0.4)}; }
  template <class S = double>
  static Vec3<S> cast(const Vec3<double>& v) {
    return {static_cast<S>(v.x), static_cast<S>(v.y), static_cast<S>(v.z)};
  }

  std::mt19937_64 rng_;
};

template <> inline Sphere<float> RandomScene::primitive<Sphere<float>>() { return sphere<float>(); }
template <> inline Sphere<double> RandomScene::primitive<Sphere<double>>() { return sphere<double>(); }
template <> inline Capsule<float> RandomScene::primitive<Capsule<float>>() { return capsule<float>(); }
template <> inline Capsule<double> RandomScene::primitive<Capsule<double>>() { return capsule<double>(); }
template <> inline Obb<float> RandomScene::primitive<Obb<float>>() { return obb<float>(); }
template <> inline Obb<double> RandomScene::primitive<Obb<double>>() { return obb<double>(); }
template <> inline Aabb<float> RandomScene::primitive<Aabb<float>>() { return aabb<float>(); }
template <> inline Aabb<double> RandomScene::primitive<Aabb<double>>() { return aabb<double>(); }

}  // namespace trajlut::collision::testing
