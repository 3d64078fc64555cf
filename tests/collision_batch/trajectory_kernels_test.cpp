// The CPU evaluator of the trajectory layout (vectorized trajectory kernels,
// gpu_collision/src/trajectory_cpu_kernels.h) against the scalar loop it
// replaces, bit for bit: each geometry placed in W by detail::place, each
// pair through detail::pair_distance in its canonical order (swapped back
// where the model lists it as (B, A)), converted to double; every output
// mode (full results, distances, minimum per frame), float and double, one
// and several threads, every ISA build of the kernels this machine has.  Models: a random one with all 10 pair types in both
// orders plus lattice geometries (round sizes and offsets) and copies of
// geometries on other bodies, at random frames, frames where all bodies
// share one pose (the copies coincide: coincident centres, identical and
// reversed capsules, coincident boxes) and lattice frames (identity
// rotations, positions on a 0.25 m grid: exactly touching spheres and boxes,
// parallel capsules and box axes, centres on faces); and examples/capture.yaml's
// collision model at random joint states.  Tolerance: none (memcmp), because
// the GPU double path is held to equal the CPU double path bit for bit and
// the planner's CPU and GPU runs to reach the same optimum.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "cpu_isas.h"
#include "trajlut/gpu_collision/trajectory_cpu.h"
#include "trajlut/test_support/random_scene.h"
#include "trajlut/common/robot.h"
#include "trajlut/common/scenario.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/gpu_collision/batch_groups.h"

namespace trajlut::collision {
namespace {

using testing::RandomScene;

// Every pair type has a kernel in canonical order, and the evaluator calls
// them directly, so the equality tests below test the kernels.
static_assert(detail::HasTrajectoryKernel<Sphere<double>, Capsule<double>>::value);
static_assert(detail::HasTrajectoryKernel<Capsule<float>, Capsule<float>>::value);
static_assert(detail::HasTrajectoryKernel<Obb<double>, Aabb<double>>::value);
static_assert(detail::HasTrajectoryKernel<Capsule<double>, Obb<double>>::value);
static_assert(detail::HasTrajectoryKernel<Capsule<float>, Aabb<float>>::value);
static_assert(detail::HasTrajectoryKernel<Aabb<double>, Aabb<double>>::value);

// f(placed primitive) for geometry `rec` of type t at body pose X_WB.
template <class S, class F>
auto with_placed(ShapeType t, const detail::GeometryRecord<S>& rec, const Pose<S>& X_WB, F&& f) {
  switch (t) {
    case ShapeType::kSphere: return f(detail::place<Sphere<S>>(rec, X_WB));
    case ShapeType::kCapsule: return f(detail::place<Capsule<S>>(rec, X_WB));
    case ShapeType::kObb: return f(detail::place<Obb<S>>(rec, X_WB));
    case ShapeType::kAabb: return f(detail::place<Aabb<S>>(rec, X_WB));
  }
  throw std::logic_error("unknown shape type");
}

// The scalar loop: out[f * n_pairs + k] for every frame and model pair.
template <class S>
std::vector<DistanceResult<double>> scalar_reference(const CollisionModel& model, const std::vector<Pose<double>>& X,
                                                     int n_frames) {
  const std::vector<detail::GeometryRecord<S>> geoms = geometry_records<S>(model);
  std::vector<DistanceResult<double>> out;
  out.reserve(static_cast<std::size_t>(n_frames) * model.pairs.size());
  for (int f = 0; f < n_frames; ++f) {
    const Pose<double>* X_W = X.data() + static_cast<std::size_t>(f) * model.n_bodies;
    for (const auto& [first, second] : model.pairs) {
      // Canonical order: the lower shape type is A (equal types: as listed).
      const bool swap = static_cast<int>(model.geometries[first].type) > static_cast<int>(model.geometries[second].type);
      const int ga = swap ? second : first, gb = swap ? first : second;
      const DistanceResult<S> r = with_placed<S>(
          model.geometries[ga].type, geoms[ga], cast_pose<S>(X_W[geoms[ga].body]), [&](const auto& a) {
            return with_placed<S>(model.geometries[gb].type, geoms[gb], cast_pose<S>(X_W[geoms[gb].body]),
                                  [&](const auto& b) { return detail::pair_distance(a, b); });
          });
      out.push_back(to_double(swap ? swapped(r) : r));
    }
  }
  return out;
}

// Index of the first record whose bytes differ (or whose count differs), -1 if none.
template <class T>
long first_mismatch(const std::vector<T>& a, const std::vector<T>& b) {
  if (a.size() != b.size()) return 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(&a[i], &b[i], sizeof(T)) != 0) return static_cast<long>(i);
  return -1;
}

std::string describe(const CollisionModel& model, long i) {
  const std::size_t n_pairs = model.pairs.size();
  const auto [ga, gb] = model.pairs[i % n_pairs];
  return "frame " + std::to_string(i / n_pairs) + " pair " + std::to_string(i % n_pairs) + " (" +
         detail::shape_name(model.geometries[ga].type) + "-" + detail::shape_name(model.geometries[gb].type) + ")";
}

// The scalar loop's outputs in every mode.
struct Reference {
  std::vector<DistanceResult<double>> full;
  std::vector<double> dist;
  std::vector<FrameMinimum> mins;
};
template <class S>
Reference reference(const CollisionModel& model, const std::vector<Pose<double>>& X, int n_frames) {
  Reference ref{scalar_reference<S>(model, X, n_frames), {}, {}};
  const std::size_t n_pairs = model.pairs.size();
  for (const DistanceResult<double>& r : ref.full) ref.dist.push_back(r.distance);
  ref.mins.assign(n_frames, FrameMinimum{std::numeric_limits<double>::infinity(), -1});
  for (int f = 0; f < n_frames; ++f)
    for (std::size_t k = 0; k < n_pairs; ++k) {
      const double d = ref.dist[f * n_pairs + k];
      if (detail::better(d, static_cast<int>(k), ref.mins[f].distance, ref.mins[f].pair))
        ref.mins[f] = {d, static_cast<int>(k)};
    }
  return ref;
}

// All output modes of the CPU evaluator equal the scalar loop bit for bit.
template <class S>
void check_evaluator(const CollisionModel& model, const std::vector<Pose<double>>& X, int n_frames,
                     const Reference& ref, int threads) {
  SCOPED_TRACE(std::to_string(threads) + " threads");
  const Precision precision = std::is_same_v<S, float> ? Precision::kFloat : Precision::kDouble;
  auto eval = make_evaluator(model, Backend::kCpu, precision, EvaluatorOptions{threads});
  std::vector<DistanceResult<double>> full;
  std::vector<double> dist;
  std::vector<FrameMinimum> mins;
  eval->evaluate(X, n_frames, full);
  eval->evaluate_distances(X, n_frames, dist);
  eval->evaluate_min_per_frame(X, n_frames, mins);
  const long bad_full = first_mismatch(full, ref.full);
  ASSERT_EQ(bad_full, -1) << "full result, " << describe(model, bad_full) << ": scalar d "
                          << ref.full[bad_full].distance << " evaluator d " << full[bad_full].distance;
  const long bad_dist = first_mismatch(dist, ref.dist);
  ASSERT_EQ(bad_dist, -1) << "distance, " << describe(model, bad_dist);
  ASSERT_EQ(mins.size(), ref.mins.size());
  for (int f = 0; f < n_frames; ++f) {
    ASSERT_EQ(mins[f].pair, ref.mins[f].pair) << "frame " << f;
    ASSERT_EQ(std::memcmp(&mins[f].distance, &ref.mins[f].distance, sizeof(double)), 0) << "frame " << f;
  }
}

// Every ISA on one thread, then the default ISA on three (other frame runs,
// so other lane blocks: a block may span two frames).
template <class S>
void check_evaluator_equals_scalar(const CollisionModel& model, const std::vector<Pose<double>>& X, int n_frames) {
  const Reference ref = reference<S>(model, X, n_frames);
  testing::for_each_cpu_isa([&] { check_evaluator<S>(model, X, n_frames, ref, 1); });
  check_evaluator<S>(model, X, n_frames, ref, 3);
}

// Adds lattice geometries (identity X_BG rotation, offsets, radii and half
// extents multiples of 0.25 m, some zero-length capsules and flat boxes) and
// copies of the first geometries on the next body, with every new pair.
void add_degenerate_geometries(CollisionModel& m) {
  const int first_new = static_cast<int>(m.geometries.size());
  for (int i = 0; i < 24; ++i) {
    GeometrySpec g{static_cast<ShapeType>(i % 4), i % m.n_bodies,
                   {Mat3<double>::identity(), {0.25 * (i % 3), 0, 0.25 * ((i / 3) % 2)}}};
    g.radius = 0.25;
    g.half_length = i % 5 == 0 ? 0.0 : 0.25;
    g.half = {0.25, i % 7 == 0 ? 0.0 : 0.25, 0.5};
    m.geometries.push_back(g);
  }
  for (int i = 0; i < 16; ++i) {
    GeometrySpec g = m.geometries[i];
    g.body = (g.body + 1) % m.n_bodies;
    m.geometries.push_back(g);
  }
  const int n = static_cast<int>(m.geometries.size());
  for (int i = 0; i < n; ++i)
    for (int j = std::max(i + 1, first_new); j < n; ++j)
      if (m.geometries[i].body != m.geometries[j].body) m.pairs.push_back(j % 3 == 0 ? std::pair{j, i} : std::pair{i, j});
}

// Frames by kind (f % 4): random; all bodies at one random pose; lattice
// (identity rotations, positions on the 0.25 m grid in [-0.5, 0.5]); random.
std::vector<Pose<double>> degenerate_frames(RandomScene& scene, int n_frames, int n_bodies) {
  std::vector<Pose<double>> X = scene.frames(n_frames, n_bodies);
  for (int f = 0; f < n_frames; ++f) {
    Pose<double>* X_W = X.data() + static_cast<std::size_t>(f) * n_bodies;
    if (f % 4 == 1) {
      for (int b = 1; b < n_bodies; ++b) X_W[b] = X_W[0];
    } else if (f % 4 == 2) {
      for (int b = 0; b < n_bodies; ++b)
        X_W[b] = {Mat3<double>::identity(),
                  {0.25 * scene.integer(-2, 2), 0.25 * scene.integer(-2, 2), 0.25 * scene.integer(-2, 2)}};
    }
  }
  return X;
}

struct DegenerateScene {
  CollisionModel model;
  std::vector<Pose<double>> X;
  int n_frames;
};
DegenerateScene degenerate_scene() {
  RandomScene scene(41);
  DegenerateScene s;
  s.model = scene.model(6, 40);
  add_degenerate_geometries(s.model);
  // At least 100,000 evaluations per pair type (the flat kernels' count).
  s.n_frames = 640;
  s.X = degenerate_frames(scene, s.n_frames, s.model.n_bodies);
  return s;
}

TEST(TrajectoryKernels, BitIdenticalToScalarLoopDouble) {
  const DegenerateScene s = degenerate_scene();
  ASSERT_GT(s.model.pairs.size(), 2000u);
  check_evaluator_equals_scalar<double>(s.model, s.X, s.n_frames);
}
TEST(TrajectoryKernels, BitIdenticalToScalarLoopFloat) {
  const DegenerateScene s = degenerate_scene();
  check_evaluator_equals_scalar<float>(s.model, s.X, s.n_frames);
}

// The scene reaches the degenerate configurations the lane selects must
// get right: exact contact (distance 0), coincident witnesses, both regimes.
TEST(TrajectoryKernels, SceneHasDegenerateConfigurations) {
  const DegenerateScene s = degenerate_scene();
  const std::vector<DistanceResult<double>> ref = scalar_reference<double>(s.model, s.X, s.n_frames);
  std::size_t touching = 0, overlapping = 0, coincident_witnesses = 0;
  for (const DistanceResult<double>& r : ref) {
    touching += r.distance == 0;
    overlapping += r.distance < 0;
    coincident_witnesses += std::memcmp(&r.p_WCa, &r.p_WCb, sizeof(r.p_WCa)) == 0;
  }
  // At least 100,000 evaluations of every pair type (model pairs x frames).
  int per_type[4][4] = {};
  for (const auto& [ga, gb] : s.model.pairs) {
    const int ta = static_cast<int>(s.model.geometries[ga].type), tb = static_cast<int>(s.model.geometries[gb].type);
    ++per_type[std::min(ta, tb)][std::max(ta, tb)];
  }
  for (int ta = 0; ta < 4; ++ta)
    for (int tb = ta; tb < 4; ++tb)
      EXPECT_GE(static_cast<std::size_t>(per_type[ta][tb]) * s.n_frames, 100'000u) << "pair type " << ta << "-" << tb;
  EXPECT_GT(touching, 1000u);
  EXPECT_GT(coincident_witnesses, 1000u);
  EXPECT_GT(overlapping, ref.size() / 10);
  EXPECT_LT(overlapping, ref.size() * 9 / 10);
}

// The comparison cannot pass a 1-ulp difference (or -0 for +0) in any field.
TEST(TrajectoryKernels, ComparisonSeesOneUlp) {
  const DegenerateScene s = degenerate_scene();
  const std::vector<DistanceResult<double>> ref = scalar_reference<double>(s.model, s.X, 8);
  for (const int field : {0, 3, 9}) {
    std::vector<DistanceResult<double>> bumped = ref;
    double* v = &bumped[17].distance + field;
    *v = std::nextafter(*v, std::numeric_limits<double>::infinity());
    EXPECT_EQ(first_mismatch(bumped, ref), 17) << "field " << field;
  }
  std::vector<double> zero{0.0}, minus_zero{-0.0};
  EXPECT_EQ(first_mismatch(zero, minus_zero), 0);
}

// detail::block_runs on hand-made index arrays: each count is how far its
// pattern continues from k, k included.
TEST(TrajectoryKernels, BlockRunsCountThePatterns) {
  const std::vector<int> a{3, 3, 3, 4, 4, 5};
  const std::vector<int> b{0, 1, 2, 0, 1, 7};
  const std::vector<int> slot{10, 11, 20, 21, 22, 23};
  const std::vector<int> swap{0, 0, 1, 0, 0, 0};
  const std::vector<detail::BlockRuns> r = detail::block_runs(a.data(), b.data(), slot.data(), swap.data(), a.size());
  ASSERT_EQ(r.size(), 6u);
  const int same_a[] = {3, 2, 1, 2, 1, 1}, next_b[] = {3, 2, 1, 2, 1, 1}, next_slot[] = {2, 1, 4, 3, 2, 1},
            no_swap[] = {2, 1, 0, 3, 2, 1};
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(r[k].same_a, same_a[k]) << k;
    EXPECT_EQ(r[k].next_b, next_b[k]) << k;
    EXPECT_EQ(r[k].next_slot, next_slot[k]) << k;
    EXPECT_EQ(r[k].no_swap, no_swap[k]) << k;
  }
  // No slot array: the slots are k itself.  Long runs stop at kRunCap.
  const std::size_t n = 300;
  const std::vector<int> zeros(n, 0);
  std::vector<int> iota(n);
  for (std::size_t k = 0; k < n; ++k) iota[k] = static_cast<int>(k);
  const std::vector<detail::BlockRuns> long_runs = detail::block_runs(zeros.data(), iota.data(), nullptr, zeros.data(), n);
  EXPECT_EQ(long_runs[0].same_a, detail::kRunCap);
  EXPECT_EQ(long_runs[0].next_b, detail::kRunCap);
  EXPECT_EQ(long_runs[0].next_slot, detail::kRunCap);
  EXPECT_EQ(long_runs[n - 10].next_slot, 10);
}

// The collision matrix's common pattern, every link geometry against every
// target geometry: lane blocks against one A geometry with consecutive B
// geometries load A as a broadcast and B as consecutive records (capsule
// pairs: two such blocks scheduled together), the others by index.  37
// targets (not a multiple of any lane width) make blocks of both kinds and
// blocks that span two links or two frames; all 16 ordered type pairs (the
// reversed ones are swapped groups); the first targets copy the first link
// geometries, so the frames where all bodies share one pose give touching
// and coincident pairs (the tie-break normals) inside the fast blocks.
TEST(TrajectoryKernels, LinkAgainstTargetsBlocksBitIdentical) {
  constexpr int kTargets = 37;
  for (int ta = 0; ta < 4; ++ta)
    for (int tb = 0; tb < 4; ++tb) {
      SCOPED_TRACE(std::string(detail::shape_name(static_cast<ShapeType>(ta))) + "-" +
                   detail::shape_name(static_cast<ShapeType>(tb)));
      RandomScene scene(51 + 4 * ta + tb);
      CollisionModel m;
      m.n_bodies = 9;
      std::vector<int> links, targets;
      const auto add = [&](int type, int body, const GeometrySpec* copy) {
        GeometrySpec g{static_cast<ShapeType>(type), body, scene.pose(0.3)};
        g.radius = scene.uniform(0.05, 0.2);
        g.half_length = scene.integer(0, 5) == 0 ? 0.0 : 0.15;
        g.half = {scene.uniform(0.05, 0.3), scene.uniform(0.05, 0.3), scene.uniform(0.05, 0.3)};
        if (copy != nullptr && copy->type == g.type) {
          g = *copy;
          g.body = body;
        }
        m.geometries.push_back(g);
        return static_cast<int>(m.geometries.size()) - 1;
      };
      for (int body = 0; body < 8; ++body)
        for (int k = 0; k < 2; ++k) links.push_back(add(ta, body, nullptr));
      for (int k = 0; k < kTargets; ++k) {
        const GeometrySpec link = m.geometries[links[k % 4]];
        targets.push_back(add(tb, 8, k < 4 ? &link : nullptr));
      }
      for (const int a : links)
        for (const int b : targets) m.pairs.push_back({a, b});
      const int n_frames = 48;
      const std::vector<Pose<double>> X = degenerate_frames(scene, n_frames, m.n_bodies);
      check_evaluator_equals_scalar<double>(m, X, n_frames);
      check_evaluator_equals_scalar<float>(m, X, n_frames);
    }
  // The pattern gives fast block pairs at the widest lanes (16 floats): the
  // runs of one link's 37 pairs hold two 16-lane blocks each.
  std::vector<int> a, b, slot, swap;
  for (int l = 0; l < 16; ++l)
    for (int t = 0; t < kTargets; ++t) a.push_back(l), b.push_back(t), slot.push_back(l * kTargets + t), swap.push_back(0);
  const std::vector<detail::BlockRuns> runs = detail::block_runs(a.data(), b.data(), slot.data(), swap.data(), a.size());
  int pairs_of_16 = 0;
  for (std::size_t k = 0; k + 32 <= a.size(); k += 16) pairs_of_16 += runs[k].same_a >= 32 && runs[k].next_b >= 32;
  EXPECT_GT(pairs_of_16, 3);
}

// examples/capture.yaml's collision model (arm links, base, target boxes) at
// random joint states and target poses near the arm.
TEST(TrajectoryKernels, CaptureModelBitIdentical) {
  const Scenario sc = load_scenario(std::string(TRAJLUT_EXAMPLES_DIR) + "/capture.yaml");
  const ScenarioCollision col = sc.collision();
  RandomScene rng(4243);
  RobotData data(sc.robot);
  const Eigen::VectorXd lo = sc.robot.lower_limits(), hi = sc.robot.upper_limits();
  const Eigen::Isometry3d X_W_Base0 = sc.base_pose.isometry();
  const Eigen::Vector3d p_target = (X_W_Base0 * sc.robot.X_BaseRoot()).translation() + Eigen::Vector3d(1.2, 0, 0.4);
  const int n_frames = 2000;
  std::vector<Pose<double>> X(static_cast<std::size_t>(n_frames) * col.model.n_bodies);
  Eigen::VectorXd q(sc.robot.n_joints());
  for (int f = 0; f < n_frames; ++f) {
    for (int j = 0; j < q.size(); ++j) q[j] = rng.uniform(lo[j], hi[j]);
    Eigen::Isometry3d X_WTarget = Eigen::Isometry3d::Identity();
    const Mat3<double> R = rng.rotation();
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) X_WTarget.linear()(i, k) = R.m[i][k];
    X_WTarget.translation() = p_target + Eigen::Vector3d(rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4));
    sc.robot.forward_kinematics(X_W_Base0, q, data);
    sc.fill_collision_poses(data, X_W_Base0, X_WTarget, X.data() + static_cast<std::size_t>(f) * col.model.n_bodies);
  }
  ASSERT_GT(col.model.pairs.size(), 20u);
  check_evaluator_equals_scalar<double>(col.model, X, n_frames);
  check_evaluator_equals_scalar<float>(col.model, X, n_frames);
}

}  // namespace
}  // namespace trajlut::collision
