// CPU batch path against direct single-pair calls and a brute-force loop;
// float vs double; threads; error handling.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "trajlut/test_support/random_scene.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/gpu_collision/batch_flat.h"
#include "trajlut/gpu_collision/signed_distance.h"

namespace trajlut::collision {
namespace {

using testing::RandomScene;

// Independent placement (not detail::place): composes X_WB * X_BG by
// explicit loops and maps the geometry's local points through it.
Vec3<double> transform(const Pose<double>& X, const Vec3<double>& p) {
  Vec3<double> out{};
  for (int i = 0; i < 3; ++i) out[i] = X.R.m[i][0] * p.x + X.R.m[i][1] * p.y + X.R.m[i][2] * p.z + X.p[i];
  return out;
}
Pose<double> compose(const Pose<double>& X_AB, const Pose<double>& X_BC) {
  Pose<double> X_AC{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      X_AC.R.m[i][j] = X_AB.R.m[i][0] * X_BC.R.m[0][j] + X_AB.R.m[i][1] * X_BC.R.m[1][j] + X_AB.R.m[i][2] * X_BC.R.m[2][j];
  X_AC.p = transform(X_AB, X_BC.p);
  return X_AC;
}

// signed_distance between geometry ga and gb of `model` at body poses X_W,
// through the public per-pair overloads.
DistanceResult<double> brute_force_pair(const CollisionModel& model, const Pose<double>* X_W, int ga, int gb) {
  const auto world = [&](int gi, auto&& f) {
    const GeometrySpec& g = model.geometries[gi];
    const Pose<double> X_WG = compose(X_W[g.body], g.X_BG);
    switch (g.type) {
      case ShapeType::kSphere: return f(Sphere<double>{X_WG.p, g.radius});
      case ShapeType::kCapsule:
        return f(Capsule<double>{transform(X_WG, {0, 0, -g.half_length}), transform(X_WG, {0, 0, g.half_length}),
                                 g.radius});
      case ShapeType::kObb: return f(Obb<double>{X_WG.p, X_WG.R, g.half});
      case ShapeType::kAabb: return f(Aabb<double>{X_WG.p, g.half});
    }
    throw std::logic_error("unknown shape");
  };
  return world(ga, [&](const auto& a) { return world(gb, [&](const auto& b) { return signed_distance(a, b); }); });
}

void expect_vec_near(const Vec3<double>& a, const Vec3<double>& b, double tol, const std::string& what) {
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], tol) << what << " component " << i;
}

CollisionModel random_model(RandomScene& scene) { return scene.model(5, 14); }

// --- flat lists -------------------------------------------------------------

template <class A, class B>
void check_flat_equals_direct(std::uint64_t seed) {
  RandomScene scene(seed);
  const std::size_t n = 2000;
  std::vector<A> a(n);
  std::vector<B> b(n);
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = scene.primitive<A>();
    b[i] = scene.primitive<B>();
  }
  using S = detail::scalar_t<A>;
  std::vector<DistanceResult<S>> full(n);
  std::vector<S> dist(n);
  flat_cpu(a.data(), b.data(), n, full.data(), 3);
  flat_cpu_distance(a.data(), b.data(), n, dist.data(), 2);
  for (std::size_t i = 0; i < n; ++i) {
    // Same inline function on the same inputs: bit-identical.
    const DistanceResult<S> r = signed_distance(a[i], b[i]);
    ASSERT_EQ(std::memcmp(&r, &full[i], sizeof(r)), 0) << "pair " << i;
    ASSERT_EQ(r.distance, dist[i]) << "pair " << i;
  }
}

template <class S>
void check_all_flat_pairs() {
  check_flat_equals_direct<Sphere<S>, Sphere<S>>(1);
  check_flat_equals_direct<Sphere<S>, Capsule<S>>(2);
  check_flat_equals_direct<Sphere<S>, Obb<S>>(3);
  check_flat_equals_direct<Sphere<S>, Aabb<S>>(4);
  check_flat_equals_direct<Capsule<S>, Capsule<S>>(5);
  check_flat_equals_direct<Capsule<S>, Obb<S>>(6);
  check_flat_equals_direct<Capsule<S>, Aabb<S>>(7);
  check_flat_equals_direct<Obb<S>, Obb<S>>(8);
  check_flat_equals_direct<Obb<S>, Aabb<S>>(9);
  check_flat_equals_direct<Aabb<S>, Aabb<S>>(10);
  check_flat_equals_direct<Capsule<S>, Sphere<S>>(11);  // reversed order through the swapping overload
}

TEST(FlatCpu, EqualsDirectCallsDouble) { check_all_flat_pairs<double>(); }
TEST(FlatCpu, EqualsDirectCallsFloat) { check_all_flat_pairs<float>(); }

TEST(FlatCpu, RejectsNullArrays) {
  std::vector<DistanceResult<double>> out(1);
  const Sphere<double> s{{0, 0, 0}, 1};
  const Sphere<double>* none = nullptr;
  EXPECT_THROW(flat_cpu(none, &s, 1, out.data()), std::invalid_argument);
  EXPECT_NO_THROW(flat_cpu(none, none, 0, static_cast<DistanceResult<double>*>(nullptr)));
}

// --- trajectory layout --------------------------------------------------------

TEST(BatchCpu, TrajectoryEqualsBruteForceLoop) {
  RandomScene scene(20);
  const CollisionModel model = random_model(scene);
  ASSERT_GT(model.pairs.size(), 40u);
  const int n_frames = 60;
  const std::vector<Pose<double>> X = scene.frames(n_frames, model.n_bodies);
  auto eval = make_evaluator(model, Backend::kCpu, Precision::kDouble);
  std::vector<DistanceResult<double>> out;
  eval->evaluate(X, n_frames, out);
  ASSERT_EQ(out.size(), n_frames * model.pairs.size());
  int overlapping = 0;
  for (int f = 0; f < n_frames; ++f)
    for (std::size_t k = 0; k < model.pairs.size(); ++k) {
      const auto [ga, gb] = model.pairs[k];
      const DistanceResult<double> ref = brute_force_pair(model, &X[f * model.n_bodies], ga, gb);
      const DistanceResult<double>& got = out[f * model.pairs.size() + k];
      // The batch places geometries with its own (differently ordered)
      // arithmetic: a few roundings of coordinates of order 1 m, 1e-12 is
      // ~5000 ulp of slack.  Witnesses and normals are continuous in the
      // inputs away from measure-zero ties, which random inputs avoid.
      const std::string what = "frame " + std::to_string(f) + " pair " + std::to_string(k);
      ASSERT_NEAR(got.distance, ref.distance, 1e-12) << what;
      expect_vec_near(got.p_WCa, ref.p_WCa, 1e-9, what + " p_WCa");
      expect_vec_near(got.p_WCb, ref.p_WCb, 1e-9, what + " p_WCb");
      expect_vec_near(got.n_AB_W, ref.n_AB_W, 1e-9, what + " n_AB_W");
      overlapping += ref.distance < 0;
    }
  // The scene must exercise both regimes for the comparison to mean something.
  EXPECT_GT(overlapping, static_cast<int>(out.size() / 10));
  EXPECT_LT(overlapping, static_cast<int>(out.size() * 9 / 10));
}

TEST(BatchCpu, DistancesAndMinimumMatchFullResults) {
  RandomScene scene(21);
  CollisionModel model = random_model(scene);
  model.pairs.push_back(model.pairs.front());  // a duplicate pair: the tie must go to the lower index
  const int n_frames = 40;
  const std::vector<Pose<double>> X = scene.frames(n_frames, model.n_bodies);
  for (const Precision p : {Precision::kDouble, Precision::kFloat}) {
    auto eval = make_evaluator(model, Backend::kCpu, p);
    std::vector<DistanceResult<double>> full;
    std::vector<double> dist;
    std::vector<FrameMinimum> mins;
    eval->evaluate(X, n_frames, full);
    eval->evaluate_distances(X, n_frames, dist);
    eval->evaluate_min_per_frame(X, n_frames, mins);
    ASSERT_EQ(dist.size(), full.size());
    ASSERT_EQ(mins.size(), static_cast<std::size_t>(n_frames));
    const std::size_t n_pairs = model.pairs.size();
    for (std::size_t i = 0; i < full.size(); ++i) ASSERT_EQ(dist[i], full[i].distance) << i;
    for (int f = 0; f < n_frames; ++f) {
      std::size_t best = 0;
      for (std::size_t k = 1; k < n_pairs; ++k)
        if (full[f * n_pairs + k].distance < full[f * n_pairs + best].distance) best = k;
      EXPECT_EQ(mins[f].pair, static_cast<int>(best)) << "frame " << f;
      EXPECT_EQ(mins[f].distance, full[f * n_pairs + best].distance) << "frame " << f;
    }
  }
}

TEST(BatchCpu, ReversedPairIsSwappedResult) {
  RandomScene scene(22);
  CollisionModel model = random_model(scene);
  const std::size_t n = model.pairs.size();
  for (std::size_t k = 0; k < n; ++k) model.pairs.push_back({model.pairs[k].second, model.pairs[k].first});
  const int n_frames = 10;
  const std::vector<Pose<double>> X = scene.frames(n_frames, model.n_bodies);
  std::vector<DistanceResult<double>> out;
  make_evaluator(model, Backend::kCpu, Precision::kDouble)->evaluate(X, n_frames, out);
  for (int f = 0; f < n_frames; ++f)
    for (std::size_t k = 0; k < n; ++k) {
      const DistanceResult<double> fwd = out[f * 2 * n + k];
      const DistanceResult<double> rev = swapped(out[f * 2 * n + n + k]);
      // Mixed types run the same canonical call, so they match bitwise; a
      // same-type pair is computed from the other side and differs by
      // rounding only (coordinates of order 1 m: 1e-12 is ~5000 ulp).
      const std::string what = "frame " + std::to_string(f) + " pair " + std::to_string(k);
      const auto [ga, gb] = model.pairs[k];
      if (model.geometries[ga].type != model.geometries[gb].type) {
        ASSERT_EQ(std::memcmp(&fwd, &rev, sizeof(fwd)), 0) << what;
      }
      ASSERT_NEAR(fwd.distance, rev.distance, 1e-12) << what;
      expect_vec_near(fwd.p_WCa, rev.p_WCa, 1e-12, what + " p_WCa");
      expect_vec_near(fwd.p_WCb, rev.p_WCb, 1e-12, what + " p_WCb");
      expect_vec_near(fwd.n_AB_W, rev.n_AB_W, 1e-12, what + " n_AB_W");
    }
}

TEST(BatchCpu, AabbIgnoresBodyRotation) {
  CollisionModel model;
  model.n_bodies = 2;
  GeometrySpec box{ShapeType::kAabb, 0, {Mat3<double>::identity(), {0.1, 0.2, 0.3}}};
  box.half = {0.2, 0.3, 0.4};
  GeometrySpec ball{ShapeType::kSphere, 1, Pose<double>::identity()};
  ball.radius = 0.1;
  model.geometries = {box, ball};
  model.pairs = {{0, 1}};
  RandomScene scene(23);
  const Pose<double> X_WB0 = scene.pose(0.5);
  const Pose<double> X_WB1 = scene.pose(0.5);
  std::vector<DistanceResult<double>> out;
  make_evaluator(model, Backend::kCpu, Precision::kDouble)->evaluate({X_WB0, X_WB1}, 1, out);
  // The box centre follows the body; its axes stay W's.
  const Aabb<double> expected_box{transform(X_WB0, {0.1, 0.2, 0.3}), {0.2, 0.3, 0.4}};
  const DistanceResult<double> ref = signed_distance(expected_box, Sphere<double>{X_WB1.p, 0.1});
  EXPECT_NEAR(out[0].distance, ref.distance, 1e-12);  // same reason as TrajectoryEqualsBruteForceLoop
  expect_vec_near(out[0].p_WCa, ref.p_WCa, 1e-12, "p_WCa");
}

TEST(BatchCpu, FloatAgreesWithDouble) {
  RandomScene scene(24);
  const CollisionModel model = random_model(scene);
  const int n_frames = 80;
  const std::vector<Pose<double>> X = scene.frames(n_frames, model.n_bodies);
  std::vector<double> d_double, d_float;
  make_evaluator(model, Backend::kCpu, Precision::kDouble)->evaluate_distances(X, n_frames, d_double);
  make_evaluator(model, Backend::kCpu, Precision::kFloat)->evaluate_distances(X, n_frames, d_float);
  double worst = 0;
  for (std::size_t i = 0; i < d_double.size(); ++i) worst = std::max(worst, std::abs(d_float[i] - d_double[i]));
  // Inputs rounded to float (6e-8 relative) and float arithmetic on
  // coordinates of order 1 m: tens of ulp (1.2e-7) per result; 2e-5 m bounds
  // that with margin, and a real bug (a wrong axis, a lost sign) is >> 1e-3.
  EXPECT_LT(worst, 2e-5);
  EXPECT_GT(worst, 0.0);  // float really ran in float
}

TEST(BatchCpu, ThreadedIsBitIdentical) {
  RandomScene scene(25);
  const CollisionModel model = random_model(scene);
  const int n_frames = 97;  // not a multiple of the thread counts
  const std::vector<Pose<double>> X = scene.frames(n_frames, model.n_bodies);
  for (const Precision p : {Precision::kDouble, Precision::kFloat}) {
    std::vector<DistanceResult<double>> one, many, all;
    make_evaluator(model, Backend::kCpu, p, EvaluatorOptions{1})->evaluate(X, n_frames, one);
    make_evaluator(model, Backend::kCpu, p, EvaluatorOptions{4})->evaluate(X, n_frames, many);
    make_evaluator(model, Backend::kCpu, p, EvaluatorOptions{0})->evaluate(X, n_frames, all);
    ASSERT_EQ(one.size(), many.size());
    ASSERT_EQ(one.size(), all.size());
    EXPECT_EQ(std::memcmp(one.data(), many.data(), one.size() * sizeof(one[0])), 0);
    EXPECT_EQ(std::memcmp(one.data(), all.data(), one.size() * sizeof(one[0])), 0);
  }
}

TEST(BatchCpu, ReusedAcrossCallsOfDifferentSizes) {
  RandomScene scene(26);
  const CollisionModel model = random_model(scene);
  auto eval = make_evaluator(model, Backend::kCpu, Precision::kFloat);
  const std::vector<Pose<double>> big = scene.frames(30, model.n_bodies);
  const std::vector<Pose<double>> small(big.begin(), big.begin() + 3 * model.n_bodies);
  std::vector<double> a, b;
  eval->evaluate_distances(big, 30, a);
  eval->evaluate_distances(small, 3, b);
  ASSERT_EQ(b.size(), 3 * model.pairs.size());
  for (std::size_t i = 0; i < b.size(); ++i) EXPECT_EQ(a[i], b[i]);
  eval->evaluate_distances({}, 0, b);
  EXPECT_TRUE(b.empty());
}

TEST(BatchCpu, EmptyModelMinimumIsInfinity) {
  CollisionModel model;
  model.n_bodies = 1;
  std::vector<FrameMinimum> mins;
  make_evaluator(model, Backend::kCpu, Precision::kDouble)->evaluate_min_per_frame({Pose<double>::identity()}, 1, mins);
  ASSERT_EQ(mins.size(), 1u);
  EXPECT_EQ(mins[0].distance, std::numeric_limits<double>::infinity());
  EXPECT_EQ(mins[0].pair, -1);
}

// --- errors -------------------------------------------------------------------

TEST(BatchErrors, WrongPoseCount) {
  RandomScene scene(27);
  const CollisionModel model = random_model(scene);
  auto eval = make_evaluator(model, Backend::kCpu, Precision::kDouble);
  std::vector<DistanceResult<double>> out;
  const std::vector<Pose<double>> X = scene.frames(2, model.n_bodies);
  EXPECT_THROW(eval->evaluate(X, 3, out), std::invalid_argument);
  EXPECT_THROW(eval->evaluate(X, -1, out), std::invalid_argument);
  std::vector<double> dist;
  try {
    eval->evaluate_distances(X, 1, dist);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("expected n_frames"), std::string::npos) << e.what();
  }
}

TEST(BatchErrors, InvalidModels) {
  RandomScene scene(28);
  const CollisionModel good = random_model(scene);
  const auto expect_invalid = [](CollisionModel m, const char* what) {
    EXPECT_THROW(make_evaluator(m, Backend::kCpu, Precision::kDouble), std::invalid_argument) << what;
  };
  CollisionModel m = good;
  m.geometries[0].body = good.n_bodies;
  expect_invalid(m, "body out of range");
  m = good;
  m.pairs.push_back({0, static_cast<int>(good.geometries.size())});
  expect_invalid(m, "pair geometry out of range");
  m = good;
  m.pairs.push_back({2, 2});
  expect_invalid(m, "pair of a geometry with itself");
  m = good;
  m.geometries[0].radius = -0.1;  // geometry 0 is a sphere
  expect_invalid(m, "negative radius");
  m = good;
  m.geometries[3].half.y = std::numeric_limits<double>::quiet_NaN();  // geometry 3 is an AABB
  expect_invalid(m, "NaN half extent");
  m = good;
  m.geometries[1].X_BG.p.x = std::numeric_limits<double>::infinity();
  expect_invalid(m, "infinite offset");
  EXPECT_THROW(make_evaluator(good, Backend::kCpu, Precision::kDouble, EvaluatorOptions{-1}), std::invalid_argument);
}

TEST(BatchErrors, CudaWithoutGpuThrowsClearly) {
  if (cuda_available()) GTEST_SKIP() << "a GPU is present; trajlut-gpu-check covers the CUDA path";
  RandomScene scene(29);
  const CollisionModel model = random_model(scene);
  try {
    make_evaluator(model, Backend::kCuda, Precision::kFloat);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_TRUE(msg.find("no usable GPU") != std::string::npos || msg.find("no CUDA path") != std::string::npos)
        << msg;
    EXPECT_NE(msg.find("kCpu"), std::string::npos) << msg;  // tells the caller what to do instead
  }
  EXPECT_THROW(cuda_device_name(), std::runtime_error);
}

}  // namespace
}  // namespace trajlut::collision
