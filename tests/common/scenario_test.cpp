// Scenario loading: both examples load and make sense, the grid and the
// parameter mapping, the collision model (checked with the real CPU batch
// evaluator), shipping as text, and malformed files failing with the field.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "trajlut/common/scenario.h"

namespace trajlut {
namespace {

const std::string kExamples = TRAJLUT_EXAMPLES_DIR;

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Scenario, CaptureExampleLoads) {
  const Scenario sc = load_scenario(kExamples + "/capture.yaml");
  EXPECT_EQ(sc.name, "capture");
  EXPECT_EQ(sc.robot.base_type(), BaseType::kFreeFloating);
  EXPECT_EQ(sc.robot.n_joints(), 7);
  EXPECT_DOUBLE_EQ(sc.robot.base().inertia.mass, 500);
  EXPECT_EQ(sc.axes.size(), 6u);
  EXPECT_EQ(sc.n_cells(), 729);
  EXPECT_EQ(sc.motion.type, MotionType::kTumbling);
  EXPECT_DOUBLE_EQ(sc.target.mass, 250);
  EXPECT_EQ(sc.target.shapes.size(), 4u);
  EXPECT_EQ(sc.target.grasp_feature, "handle");
  EXPECT_EQ(sc.n_via, 40);
  EXPECT_EQ(sc.n_ctrl, 6);
  EXPECT_DOUBLE_EQ(sc.T_min, 4);
  EXPECT_DOUBLE_EQ(sc.T_max, 12);
  EXPECT_GT(sc.weights.base_attitude, 0);
  EXPECT_EQ(sc.robot.frames()[sc.gripper_frame].body, sc.robot.body_of_link("gripper"));
  // Last axis fastest: cell 1 differs from cell 0 in wz only.
  const auto p0 = sc.cell_params(0), p1 = sc.cell_params(1);
  EXPECT_DOUBLE_EQ(p0[5], -0.0698);
  EXPECT_DOUBLE_EQ(p1[5], 0.0);
  for (int k = 0; k < 5; ++k) EXPECT_DOUBLE_EQ(p0[k], p1[k]);
  for (const std::int64_t id : {0, 1, 100, 364, 728}) EXPECT_EQ(sc.cell_id(sc.cell_indices(id)), id);
  EXPECT_EQ(sc.cell_id({2, 2, 2, 2, 2, 2}), 728);
  EXPECT_THROW(sc.cell_params(729), std::out_of_range);
  // Parameters map onto the initial state: rotation vector and body-frame angular velocity.
  const TargetInitialState s = sc.target_initial_state({0.1, 0, 0, 0, 0.05, 0});
  EXPECT_LT(s.q_WB.angularDistance(Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()))), 1e-15);
  EXPECT_LT((s.w_B - Eigen::Vector3d(0, 0.05, 0)).norm(), 1e-15);
  EXPECT_LT((s.p_W - Eigen::Vector3d(1.90, 0, 1.25)).norm(), 1e-15);  // nominal, no position axis
  EXPECT_EQ(sc.params_from_assignments({"wz=0.02", "rx=0", "ry=0", "rz=0", "wx=0", "wy=-0.01"}),
            (std::vector<double>{0, 0, 0, 0, -0.01, 0.02}));
  EXPECT_THROW(sc.params_from_assignments({"wz=0.02"}), std::invalid_argument);
  EXPECT_THROW(sc.params_from_assignments({"wq=1", "rx=0", "ry=0", "rz=0", "wx=0", "wy=0"}), std::invalid_argument);
}

TEST(Scenario, CatchExampleLoads) {
  const Scenario sc = load_scenario(kExamples + "/catch.yaml");
  EXPECT_EQ(sc.robot.base_type(), BaseType::kFixed);
  EXPECT_EQ(sc.motion.type, MotionType::kBallistic);
  EXPECT_EQ(sc.motion.gravity_W, Eigen::Vector3d(0, 0, -9.81));
  EXPECT_EQ(sc.n_cells(), 27);
  EXPECT_EQ(sc.target.shapes[0].type, collision::ShapeType::kSphere);
  const TargetInitialState s = sc.target_initial_state(sc.cell_params(0));
  EXPECT_LT((s.p_W - Eigen::Vector3d(0.95, -0.15, 0.25)).norm(), 1e-15);
  EXPECT_LT((s.v_W - Eigen::Vector3d(-0.8, 0, 4.5)).norm(), 1e-15);
  // The ball is still above the floor at T_max (the scenario's comment: floor at 1.01 s).
  const TargetTrajectory tr(sc.target, sc.motion, sc.target_initial_state(sc.cell_params(13)), sc.T_max);
  EXPECT_GT(tr.state_at(sc.T_max).p_W.z(), 0.05);
}

// The collision model's layout, and the examples' q0 are collision-free with
// the margin (real CPU batch evaluator of trajlut::gpu_collision).
TEST(Scenario, CollisionModelLayoutAndExamplesStartCollisionFree) {
  for (const char* file : {"/capture.yaml", "/catch.yaml"}) {
    const Scenario sc = load_scenario(kExamples + file);
    const ScenarioCollision col = sc.collision();
    const int nb = sc.robot.n_bodies();
    EXPECT_EQ(col.model.n_bodies, nb + 2);
    EXPECT_EQ(col.base_body, nb);
    EXPECT_EQ(col.target_body, nb + 1);
    ASSERT_EQ(col.geometry_names.size(), col.model.geometries.size());
    ASSERT_EQ(col.enforce_until.size(), col.model.pairs.size());
    std::set<std::pair<int, int>> unique;
    int exempt = 0;
    for (std::size_t k = 0; k < col.model.pairs.size(); ++k) {
      const auto [a, b] = col.model.pairs[k];
      EXPECT_NE(col.model.geometries[a].body, col.model.geometries[b].body);
      EXPECT_TRUE(unique.insert({std::min(a, b), std::max(a, b)}).second) << "duplicate pair";
      if (col.enforce_until[k] < 1) {
        ++exempt;
        EXPECT_DOUBLE_EQ(col.enforce_until[k], 0.8);
        EXPECT_EQ(col.geometry_names[a].rfind("gripper/", 0), 0u) << col.geometry_names[a];
      }
    }
    EXPECT_EQ(exempt, 1);  // gripper box vs handle / ball
    const auto evaluator = collision::make_evaluator(col.model, collision::Backend::kCpu, collision::Precision::kDouble);
    RobotData d(sc.robot);
    const Eigen::Isometry3d X_WBase = sc.base_pose.isometry();
    sc.robot.forward_kinematics(X_WBase, sc.q0, d);
    for (std::int64_t cell = 0; cell < sc.n_cells(); cell += 13) {
      const TargetTrajectory tr(sc.target, sc.motion, sc.target_initial_state(sc.cell_params(cell)), sc.T_max);
      std::vector<collision::Pose<double>> poses(col.model.n_bodies);
      sc.fill_collision_poses(d, X_WBase, tr.state_at(0).X_WB(), poses.data());
      std::vector<double> dist;
      evaluator->evaluate_distances(poses, 1, dist);
      for (std::size_t k = 0; k < dist.size(); ++k)
        EXPECT_GT(dist[k], sc.safety_margin) << file << " cell " << cell << ": " << col.geometry_names[col.model.pairs[k].first]
                                             << " vs " << col.geometry_names[col.model.pairs[k].second];
    }
  }
}

TEST(Scenario, SourceShipsAsText) {
  ScenarioSource src = read_scenario_source(kExamples + "/capture.yaml");
  ASSERT_EQ(src.files.count("robots/servicer_iiwa.urdf"), 1u);
  // A remote worker has no files: only the text travels.
  src.path = "/nonexistent/remote/capture.yaml";
  const Scenario sc = parse_scenario(src);
  EXPECT_EQ(sc.n_cells(), 729);
  EXPECT_EQ(sc.robot.n_joints(), 7);
}

// ---- Malformed scenarios ----------------------------------------------------

struct BadCase {
  const char* label;
  std::string from, to;   // text replacement applied to capture.yaml
  std::string field;      // expected ScenarioError::field()
  std::string needle;     // expected in the message
};

class Malformed : public ::testing::TestWithParam<BadCase> {};

TEST_P(Malformed, FailsNamingTheField) {
  const BadCase& c = GetParam();
  ScenarioSource src = read_scenario_source(kExamples + "/capture.yaml");
  const std::size_t at = src.yaml.find(c.from);
  ASSERT_NE(at, std::string::npos) << "test setup: '" << c.from << "' not in capture.yaml";
  src.yaml.replace(at, c.from.size(), c.to);
  try {
    parse_scenario(src);
    FAIL() << c.label << ": parsed without error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.field(), c.field) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.needle), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind(src.path + ": " + c.field + ": ", 0), 0u) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Scenario, Malformed,
    ::testing::Values(
        BadCase{"negative_mass", "  mass: 250", "  mass: -250", "target.mass", "must be > 0"},
        BadCase{"mass_wrong_type", "  mass: 250", "  mass: heavy", "target.mass", "expected a number"},
        BadCase{"inertia_not_pd", "{ixx: 118.75, iyy: 45.63, izz: 127.71}", "{ixx: 118.75, iyy: -45.63, izz: 127.71}",
                "target.inertia", "positive definite"},
        BadCase{"inertia_triangle", "{ixx: 118.75, iyy: 45.63, izz: 127.71}", "{ixx: 10, iyy: 10, izz: 50}",
                "target.inertia", "triangle inequality"},
        BadCase{"missing_T_min", "  T_min: 4\n", "", "problem.T_min", "missing required field"},
        BadCase{"T_min_ge_T_max", "  T_max: 12", "  T_max: 4", "problem.T_max", "T_max must be > T_min"},
        BadCase{"empty_range", "{param: wx, lo: -0.0698, hi: 0.0698, n: 3}", "{param: wx, lo: 0.0698, hi: -0.0698, n: 3}",
                "task_space[3].hi", "empty range"},
        BadCase{"axis_excludes_initial_state", "{param: wx, lo: -0.0698, hi: 0.0698, n: 3}",
                "{param: wx, lo: 0.01, hi: 0.0698, n: 3}", "task_space[3]", "lies outside the axis range"},
        BadCase{"n_zero", "{param: rx, lo: -0.1745, hi: 0.1745, n: 3}", "{param: rx, lo: -0.1745, hi: 0.1745, n: 0}",
                "task_space[0].n", "n must be >= 1"},
        BadCase{"n_not_integer", "{param: rx, lo: -0.1745, hi: 0.1745, n: 3}", "{param: rx, lo: -0.1745, hi: 0.1745, n: 2.5}",
                "task_space[0].n", "expected an integer"},
        BadCase{"unknown_param", "{param: rz,", "{param: spin,", "task_space[2].param", "unknown parameter 'spin'"},
        BadCase{"duplicate_axis", "{param: rz,", "{param: rx,", "task_space[2].param", "appears on two axes"},
        BadCase{"unknown_link", "b: [iiwa_link_7, gripper]}", "b: [iiwa_link_9, gripper]}",
                "collision.pairs[5].b[0]", "unknown collision group 'iiwa_link_9'"},
        BadCase{"unknown_target_shape", "b: target/handle", "b: target/antenna", "collision.exemptions[0].b",
                "unknown target shape 'target/antenna'"},
        BadCase{"exemption_without_pair", "{a: gripper, b: target/handle, after: 0.8}", "{a: iiwa_link_1, b: base, after: 0.8}",
                "collision.exemptions[0]", "which collision.pairs does not check"},
        BadCase{"exemption_fraction", "target/handle, after: 0.8", "target/handle, after: 1.5", "collision.exemptions[0].after",
                "(0, 1]"},
        BadCase{"typo_field", "  safety_margin: 0.02", "  safety_margn: 0.02", "collision.safety_margn", "unknown field"},
        BadCase{"q0_length", "q0: [0.0, -0.51, 0.0, -1.77, 0.0, 0.32, 0.0]", "q0: [0.0, -0.51, 0.0]", "problem.q0",
                "expected 7 values, one per planned joint in this order: iiwa_joint_1, iiwa_joint_2, iiwa_joint_3, "
                "iiwa_joint_4, iiwa_joint_5, iiwa_joint_6, iiwa_joint_7"},
        BadCase{"q0_unknown_joint", "q0: [0.0, -0.51, 0.0, -1.77, 0.0, 0.32, 0.0]",
                "q0: {iiwa_joint_1: 0, iiwa_joint_8: 0}", "problem.q0.iiwa_joint_8", "unknown or locked joint"},
        BadCase{"q0_missing_joint", "q0: [0.0, -0.51, 0.0, -1.77, 0.0, 0.32, 0.0]",
                "q0: {iiwa_joint_1: 0, iiwa_joint_2: -0.51}", "problem.q0.iiwa_joint_3", "missing required field"},
        BadCase{"q0_by_name_limits", "q0: [0.0, -0.51, 0.0, -1.77, 0.0, 0.32, 0.0]",
                "q0: {iiwa_joint_1: 0, iiwa_joint_2: -0.51, iiwa_joint_3: 0, iiwa_joint_4: -2.5, iiwa_joint_5: 0, "
                "iiwa_joint_6: 0.32, iiwa_joint_7: 0}", "problem.q0.iiwa_joint_4", "outside its limits"},
        BadCase{"via_points_huge", "  via_points: 40", "  via_points: 100000", "problem.via_points",
                "must be in [2, 1000] via points"},
        BadCase{"control_points_one", "  control_points: 6", "  control_points: 1", "problem.control_points",
                "must be in [2, 64] free control points per joint (got 1)"},
        BadCase{"T_max_huge", "  T_max: 12", "  T_max: 1e5", "problem.T_max", "must be <= 1000 s"},
        BadCase{"orientation_tolerance", "orientation: 0.035", "orientation: 1.5", "problem.tolerances.orientation",
                "must be < 1.5 rad"},
        BadCase{"starts_huge", "  starts: 4", "  starts: 1000", "solver.starts", "must be in [1, 64] starts per cell"},
        BadCase{"duplicate_key", "  T_max: 12", "  T_max: 12\n  T_min: 3", "problem.T_min", "duplicate key (lines"},
        BadCase{"duplicate_key_nested", "    position: 0.005", "    position: 0.005\n    position: 0.5",
                "problem.tolerances.position", "duplicate key"},
        BadCase{"unknown_base_shape", "b: base}", "b: base/pedestal}", "collision.pairs[1].b",
                "unknown base shape 'base/pedestal' (base shapes: base/bus)"},
        BadCase{"grasp_form", "    velocity: 0.005        # m/s: relative speed at contact\n",
                "    velocity: 0.005\n  grasp: {form: roll_free}\n", "problem.grasp.form", "unknown grasp form 'roll_free'"},
        BadCase{"grasp_position_threshold", "    velocity: 0.005        # m/s: relative speed at contact\n",
                "    velocity: 0.005\n  grasp: {form: position, tolerances: threshold}\n", "problem.grasp.tolerances",
                "a position-only grasp takes slack tolerances"},
        BadCase{"locked_unknown", "  gripper:", "  locked: {iiwa_joint_9: 0}\n  gripper:", "robot.locked",
                "locked joint 'iiwa_joint_9' is not a movable joint"},
        BadCase{"locked_limits", "  gripper:", "  locked: {iiwa_joint_7: 9}\n  gripper:", "robot.locked",
                "outside its limits"},
        BadCase{"q0_limits", "q0: [0.0, -0.51, 0.0, -1.77, 0.0, 0.32, 0.0]", "q0: [0.0, -0.51, 0.0, -2.5, 0.0, 0.32, 0.0]",
                "problem.q0[3]", "outside its limits"},
        BadCase{"via_points", "  via_points: 40", "  via_points: 1", "problem.via_points", "must be in [2, 1000]"},
        BadCase{"base_type", "  type: free_floating", "  type: floating", "base.type", "expected fixed or free_floating"},
        BadCase{"base_mass_missing", "  mass: 500\n", "", "base.mass", "missing required field"},
        BadCase{"motion_type", "motion: {type: tumbling}", "motion: {type: spinning}", "target.motion.type", "unknown motion type"},
        BadCase{"grasp_feature", "feature: handle", "feature: knob", "target.grasp.feature", "unknown target shape 'knob'"},
        BadCase{"shape_size", "size: [1.2, 1.0, 1.0]", "size: [1.2, 0, 1.0]", "target.shapes[0].size", "box size must be > 0"},
        BadCase{"gripper_link", "    link: gripper ", "    link: hand ", "robot.gripper.link", "unknown URDF link 'hand'"},
        BadCase{"missing_urdf_file", "urdf: robots/servicer_iiwa.urdf", "urdf: robots/missing.urdf", "robot.urdf",
                "not in the scenario source"},
        BadCase{"vector_size", "position: [1.90, 0, 1.25]", "position: [1.90, 0]", "target.initial_state.position",
                "expected 3 numbers"},
        BadCase{"yaml_syntax", "name: capture", "name: [capture", "(syntax)", "YAML syntax error"}),
    [](const ::testing::TestParamInfo<BadCase>& info) { return std::string(info.param.label); });

TEST(Scenario, MissingFilesAndBadUrdfAreScenarioErrors) {
  EXPECT_THROW(read_scenario_source("/nonexistent/capture.yaml"), ScenarioError);
  // A URDF that urdfdom rejects, or with an unsupported element, names robot.urdf and the cause.
  ScenarioSource src = read_scenario_source(kExamples + "/capture.yaml");
  std::string& urdf = src.files.at("robots/servicer_iiwa.urdf");
  const std::string from = R"(<geometry><box size="0.08 0.10 0.10"/></geometry>)";
  ASSERT_NE(urdf.find(from), std::string::npos);
  urdf.replace(urdf.find(from), from.size(), R"(<geometry><mesh filename="gripper.stl"/></geometry>)");
  try {
    parse_scenario(src);
    FAIL() << "mesh accepted";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.field(), "robot.urdf");
    EXPECT_NE(std::string(e.what()).find("link 'gripper'"), std::string::npos) << e.what();
  }
  // A YAML whose URDF file is missing on disk.
  const std::string tmp = ::testing::TempDir() + "/trajlut_missing_urdf.yaml";
  {
    std::ofstream out(tmp);
    out << read_text(kExamples + "/capture.yaml");
  }
  try {
    read_scenario_source(tmp);
    FAIL() << "missing URDF accepted";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.field(), "robot.urdf");
    EXPECT_NE(std::string(e.what()).find("cannot read file"), std::string::npos) << e.what();
  }
  std::remove(tmp.c_str());
}

}  // namespace
}  // namespace trajlut

namespace trajlut {
namespace {

const std::string kExamplesDir = TRAJLUT_EXAMPLES_DIR;

ScenarioSource edited_capture(const std::vector<std::pair<std::string, std::string>>& edits) {
  ScenarioSource src = read_scenario_source(kExamplesDir + "/capture.yaml");
  for (const auto& [from, to] : edits) {
    const std::size_t at = src.yaml.find(from);
    if (at == std::string::npos) throw std::logic_error("test setup: '" + from + "' not in capture.yaml");
    src.yaml.replace(at, from.size(), to);
  }
  return src;
}

TEST(Scenario, Q0ByJointNameEqualsTheList) {
  const Scenario by_list = parse_scenario(edited_capture({}));
  const Scenario by_name = parse_scenario(edited_capture(
      {{"q0: [0.0, -0.51, 0.0, -1.77, 0.0, 0.32, 0.0]",
        "q0: {iiwa_joint_7: 0.0, iiwa_joint_6: 0.32, iiwa_joint_5: 0, iiwa_joint_4: -1.77, iiwa_joint_3: 0, "
        "iiwa_joint_2: -0.51, iiwa_joint_1: 0}"}}));
  ASSERT_EQ(by_name.q0.size(), 7);
  EXPECT_EQ((by_name.q0 - by_list.q0).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Scenario, LockedJointsLeaveQAndKeepTheGeometry) {
  const Scenario full = parse_scenario(edited_capture({}));
  const Scenario locked = parse_scenario(edited_capture(
      {{"  gripper:", "  locked: {iiwa_joint_7: 0.4}\n  gripper:"},
       {"q0: [0.0, -0.51, 0.0, -1.77, 0.0, 0.32, 0.0]", "q0: [0.0, -0.51, 0.0, -1.77, 0.0, 0.32]"}}));
  ASSERT_EQ(locked.robot.n_joints(), 6);
  EXPECT_EQ(locked.robot.joint_index("iiwa_joint_7"), -1);
  // The gripper frame with joint 7 locked at 0.4 equals the full arm's at q7 = 0.4 (1e-12 m, rad).
  RobotData d_full(full.robot), d_locked(locked.robot);
  Eigen::VectorXd q = full.q0;
  q[6] = 0.4;
  const Eigen::Isometry3d X_base = full.base_pose.isometry();
  full.robot.forward_kinematics(X_base, q, d_full);
  locked.robot.forward_kinematics(X_base, locked.q0, d_locked);
  const Eigen::Isometry3d a = full.robot.frame_pose(full.gripper_frame, d_full);
  const Eigen::Isometry3d b = locked.robot.frame_pose(locked.gripper_frame, d_locked);
  EXPECT_LT((a.translation() - b.translation()).norm(), 1e-12);
  EXPECT_LT((a.linear() - b.linear()).cwiseAbs().maxCoeff(), 1e-12);
  // Collision geometry count unchanged: the locked link's shapes moved to the parent body.
  EXPECT_EQ(locked.collision().model.geometries.size(), full.collision().model.geometries.size());
}

TEST(Scenario, BaseShapesAddressableByName) {
  const Scenario sc = parse_scenario(edited_capture(
      {{"    - {name: bus, type: box, size: [1.5, 1.5, 1.5]}",
        "    - {name: bus, type: box, size: [1.5, 1.5, 1.5]}\n    - {name: antenna, type: sphere, radius: 0.1, xyz: [0, 0, -3]}"},
       {"b: base}", "b: base/bus}"}}));
  const ScenarioCollision col = sc.collision();
  int with_bus = 0, with_antenna = 0;
  for (const auto& [a, b] : col.model.pairs) {
    for (const int g : {a, b}) {
      with_bus += col.geometry_names[g] == "base/bus";
      with_antenna += col.geometry_names[g] == "base/antenna";
    }
  }
  EXPECT_EQ(with_bus, 7);       // the seven links of that entry against the bus only
  EXPECT_EQ(with_antenna, 0);
}

}  // namespace
}  // namespace trajlut
