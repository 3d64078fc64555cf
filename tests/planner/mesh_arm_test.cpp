// A 6-DOF arm with mesh collision geometry, written by the test (test_support/mesh_arm.h):
// it loads, its meshes are fitted with every vertex inside, and it solves a catch cell
// (fixed base, ballistic ball) and a capture cell (free-floating base, tumbling box).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include <unistd.h>

#include "trajlut/common/scenario.h"
#include "trajlut/planner/cell_solver.h"
#include "trajlut/planner/trajectory_check.h"
#include "trajlut/test_support/mesh_arm.h"

namespace trajlut::planner {
namespace {

namespace fs = std::filesystem;

// The arm written into a fresh directory, removed when the test ends.
struct ArmDir {
  ArmDir()
      : path(fs::temp_directory_path() /
             ("trajlut_mesh_arm_" + std::to_string(::getpid()) + "_" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name())) {
    fs::remove_all(path);
    test_support::write_mesh_arm(path);
  }
  ~ArmDir() { fs::remove_all(path); }
  ArmDir(const ArmDir&) = delete;
  ArmDir& operator=(const ArmDir&) = delete;
  operator const fs::path&() const { return path; }
  fs::path path;
};

std::string vec(const Eigen::Vector3d& v) {
  std::ostringstream os;
  os.precision(17);
  os << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return os.str();
}

// rpy with rotation_from_rpy(r, p, y) == R.
Eigen::Vector3d rpy_of(const Eigen::Matrix3d& R) {
  const Eigen::Vector3d ypr = R.eulerAngles(2, 1, 0);
  return {ypr[2], ypr[1], ypr[0]};
}

const char* const kQ0 = "{shoulder_pan_joint: 0, shoulder_lift_joint: -1.0, elbow_joint: 1.2, wrist_1_joint: -0.2, "
                        "wrist_2_joint: 0.3, wrist_3_joint: 0}";
const Eigen::Matrix<double, 6, 1> kGoalOffset = (Eigen::Matrix<double, 6, 1>() << 0.3, 0.2, -0.3, 0.2, 0.2, 0.4).finished();

std::string robot_block(const char* fit) {
  return std::string("robot:\n  urdf: arm.urdf\n  locked: {finger_left_joint: 0.02}\n  mesh_fit: ") + fit +
         "\n  gripper: {link: tool0, xyz: [0, 0, 0.1]}\n";
}

std::string catch_yaml(const Eigen::Vector3d& p0, const Eigen::Vector3d& v0, const Eigen::Vector3d& grasp_rpy) {
  return "name: mesh_arm_catch\n" + robot_block("{shape: capsule}") +
         "base:\n  type: fixed\n  mount: {xyz: [0, 0, 0.3]}\n  shapes:\n"
         "    - {name: pedestal, type: box, size: [0.2, 0.2, 0.3], xyz: [0, 0, 0.15]}\n"
         "    - {name: floor, type: box, size: [3, 3, 0.1], xyz: [0, 0, -0.05]}\n"
         "target:\n  name: ball\n  mass: 0.1\n  inertia: {ixx: 6.4e-5, iyy: 6.4e-5, izz: 6.4e-5}\n"
         "  shapes: [{name: ball, type: sphere, radius: 0.04}]\n"
         "  grasp: {rpy: " + vec(grasp_rpy) + ", feature: ball}\n"
         "  motion: {type: ballistic, gravity: [0, 0, -9.81]}\n"
         "  initial_state: {position: " + vec(p0) + ", velocity: " + vec(v0) + "}\n"
         "task_space:\n  - {param: x, lo: " + std::to_string(p0.x()) + ", hi: " + std::to_string(p0.x()) + ", n: 1}\n"
         "collision:\n  safety_margin: 0.005\n  pairs:\n"
         "    - {a: [forearm_link, wrist_1_link, wrist_2_link, wrist_3_link], b: target}\n"
         "    - {a: [upper_arm_link, forearm_link, wrist_1_link, wrist_2_link, wrist_3_link], b: base/floor}\n"
         "  exemptions:\n    - {a: wrist_3_link, b: target/ball, after: 0.8}\n"
         "problem:\n  q0: " + kQ0 + "\n  via_points: 12\n  control_points: 4\n  T_min: 0.4\n  T_max: 1.0\n"
         "  tolerances: {position: 0.01, orientation: 0.5, velocity: 0.05}\n  weights: {joint_acceleration: 1.0}\n"
         "solver: {max_evaluations: 300, ftol_rel: 1.0e-6, xtol_rel: 1.0e-6, starts: 2}\n";
}

std::string capture_yaml(const Eigen::Vector3d& com, const Eigen::Vector3d& grasp_xyz, const Eigen::Vector3d& grasp_rpy) {
  return "name: mesh_arm_capture\n" + robot_block("{shape: spheres, spheres: 3}") +
         "base:\n  type: free_floating\n  mount: {xyz: [0, 0, 0.5]}\n  mass: 300\n"
         "  inertia: {ixx: 50, iyy: 50, izz: 50}\n  shapes: [{name: bus, type: box, size: [1, 1, 1]}]\n"
         "target:\n  name: box\n  mass: 50\n  inertia: {ixx: 1.3, iyy: 1.3, izz: 1.3}\n"
         "  shapes: [{name: body, type: box, size: [0.4, 0.4, 0.4]}]\n"
         "  grasp: {xyz: " + vec(grasp_xyz) + ", rpy: " + vec(grasp_rpy) + "}\n"
         "  motion: {type: tumbling}\n"
         "  initial_state: {position: " + vec(com) + ", angular_velocity: [0.01, 0.02, 0]}\n"
         "task_space:\n  - {param: wz, lo: 0, hi: 0, n: 1}\n"
         "collision:\n  safety_margin: 0.01\n  pairs:\n"
         "    - {a: [forearm_link, wrist_1_link, wrist_2_link, wrist_3_link], b: target}\n"
         "problem:\n  q0: " + kQ0 + "\n  via_points: 12\n  control_points: 4\n  T_min: 2\n  T_max: 6\n"
         "  tolerances: {position: 0.01, orientation: 0.05, velocity: 0.01}\n  weights: {joint_acceleration: 1.0}\n"
         "solver: {max_evaluations: 300, ftol_rel: 1.0e-6, xtol_rel: 1.0e-6, starts: 2}\n";
}

Scenario load(const fs::path& dir, const std::string& name, const std::string& yaml) {
  test_support::write_text(dir / name, yaml);
  return load_scenario((dir / name).string());
}

// The gripper frame at q0 + kGoalOffset (base at its initial pose).
Eigen::Isometry3d goal_pose(const Scenario& sc) {
  RobotData d(sc.robot);
  const Eigen::VectorXd q = sc.q0 + kGoalOffset;
  sc.robot.forward_kinematics(sc.base_pose.isometry(), q, d);
  return sc.robot.frame_pose(sc.gripper_frame, d);
}

TEST(MeshArm, LoadsWithEveryVertexInsideItsFit) {
  const ArmDir dir;
  const Scenario sc = load(dir, "probe.yaml", catch_yaml({1, 0, 0}, {0, 0, 0}, {0, 0, 0}));
  EXPECT_EQ(sc.robot.n_joints(), 6);  // the fingers are locked (one by robot.locked, one by its mimic)
  EXPECT_TRUE(sc.robot.joints()[5].continuous);
  ASSERT_EQ(sc.robot.mesh_fits().size(), 7u);
  for (const MeshFitRecord& r : sc.robot.mesh_fits()) {
    EXPECT_LE(r.max_excess, 0.0) << r.link;
    EXPECT_GT(r.fitted_volume, r.mesh_volume) << r.link;
    // A capsule around a cylinder of radius >= half its length stays within 2x its volume.
    EXPECT_LT(r.fitted_volume, 2.0 * r.mesh_volume) << r.link;
  }
  // The millimetre forearm mesh, scaled: 45 mm radius, 310 mm long.
  const auto& fa = sc.robot.mesh_fits()[3];
  ASSERT_EQ(fa.link, "forearm_link");
  EXPECT_NEAR(fa.mesh_volume, M_PI * 0.045 * 0.045 * 0.31, 0.01 * M_PI * 0.045 * 0.045 * 0.31);
}

TEST(MeshArm, SolvesACatchCell) {
  const ArmDir dir;
  const Scenario probe = load(dir, "probe.yaml", catch_yaml({1, 0, 0}, {0, 0, 0}, {0, 0, 0}));
  const Eigen::Isometry3d X_goal = goal_pose(probe);
  ASSERT_GT(X_goal.translation().z(), 0.3) << "test setup: the goal is near the floor";
  // The ball reaches the goal at t* = 0.7 s moving 0.3 m/s against the approach axis.
  const double t_star = 0.7;
  const Eigen::Vector3d g(0, 0, -9.81);
  const Eigen::Vector3d v_star = -0.3 * X_goal.linear().col(2);
  const Eigen::Vector3d v0 = v_star - g * t_star;
  const Eigen::Vector3d p0 = X_goal.translation() - v0 * t_star - 0.5 * g * t_star * t_star;
  auto sc = std::make_shared<const Scenario>(load(dir, "catch.yaml", catch_yaml(p0, v0, rpy_of(X_goal.linear()))));
  CellSolver solver(sc, SolverConfig{});
  const CellResult r = solver.solve(sc->cell_params(0), {});
  std::printf("catch: %s cost %.4g T %.3f reason %s\n", to_string(r.status), r.cost, r.T, r.reason.c_str());
  EXPECT_EQ(r.status, CellStatus::kConverged) << r.reason;
  EXPECT_EQ(static_cast<int>(r.coefficients.size()), 6 * 4);
}

TEST(MeshArm, SolvesACaptureCell) {
  const ArmDir dir;
  const Scenario probe = load(dir, "probe.yaml", capture_yaml({3, 0, 0}, {0, 0, 0}, {0, 0, 0}));
  const Eigen::Isometry3d X_goal = goal_pose(probe);
  // The box's centre 0.35 m beyond the goal along the approach axis; B parallel to W at t = 0.
  const Eigen::Vector3d com = X_goal.translation() + 0.35 * X_goal.linear().col(2);
  auto sc = std::make_shared<const Scenario>(
      load(dir, "capture.yaml", capture_yaml(com, X_goal.translation() - com, rpy_of(X_goal.linear()))));
  CellSolver solver(sc, SolverConfig{});
  const CellResult r = solver.solve(sc->cell_params(0), {});
  std::printf("capture: %s cost %.4g T %.3f reason %s\n", to_string(r.status), r.cost, r.T, r.reason.c_str());
  EXPECT_EQ(r.status, CellStatus::kConverged) << r.reason;
  EXPECT_FALSE(r.base_pose_via.empty());
}

// The catch with each grasp form and tolerance mode: every one converges, and the
// re-checked answer meets the constrained part (position, approach axis) within tolerance.
TEST(MeshArm, CatchSolvesWithEachGraspForm) {
  const ArmDir dir;
  const Scenario probe = load(dir, "probe.yaml", catch_yaml({1, 0, 0}, {0, 0, 0}, {0, 0, 0}));
  const Eigen::Isometry3d X_goal = goal_pose(probe);
  const double t_star = 0.7;
  const Eigen::Vector3d g(0, 0, -9.81);
  const Eigen::Vector3d v0 = -0.3 * X_goal.linear().col(2) - g * t_star;
  const Eigen::Vector3d p0 = X_goal.translation() - v0 * t_star - 0.5 * g * t_star * t_star;
  // The grasp frame rolled 1 rad about the approach axis: a full-pose grasp would have to roll too.
  const Eigen::Matrix3d R_G = X_goal.linear() * Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (const std::string form : {"full_pose", "approach_axis", "position"}) {
    for (const std::string mode : {"threshold", "slack"}) {
      if (form == "position" && mode == "threshold") continue;  // refused on load (scenario_test)
      std::string yaml = catch_yaml(p0, v0, rpy_of(R_G));
      const std::string tol = "  tolerances: {position: 0.01, orientation: 0.5, velocity: 0.05}\n";
      yaml.insert(yaml.find(tol) + tol.size(), "  grasp: {form: " + form + ", tolerances: " + mode + "}\n");
      auto sc = std::make_shared<const Scenario>(load(dir, "grasp.yaml", yaml));
      CellSolver solver(sc, SolverConfig{});
      const CellResult r = solver.solve(sc->cell_params(0), {});
      std::printf("catch %s %s: %s cost %.4g T %.3f\n", form.c_str(), mode.c_str(), to_string(r.status), r.cost, r.T);
      // A feasible grasp trajectory: converged, or feasible where SLSQP's evaluation cap came first
      // (an approach-axis threshold grasp may end so; its terminal errors are checked below either way).
      const bool solved = r.status == CellStatus::kConverged || r.status == CellStatus::kFeasible;
      EXPECT_TRUE(solved) << form << " " << mode << ": " << to_string(r.status) << ", " << r.reason;
      if (!solved) continue;
      const TrajectoryCheck c = check_trajectory(*sc, sc->cell_params(0), r, 4);
      EXPECT_LE(c.terminal_position_error, 0.01 * (1 + 1e-6)) << form << " " << mode;
      EXPECT_LE(c.terminal_angle_error, 0.5 * (1 + 1e-6)) << form << " " << mode;
      if (form == "position") {
        EXPECT_EQ(c.terminal_angle_error, 0.0);
      }
    }
  }
}

TEST(MeshArm, AnAlwaysOverlappingPairIsReportedAsTheCollision) {
  const ArmDir dir;
  const Scenario probe = load(dir, "probe.yaml", catch_yaml({1, 0, 0}, {0, 0, 0}, {0, 0, 0}));
  const Eigen::Isometry3d X_goal = goal_pose(probe);
  const double t_star = 0.7;
  const Eigen::Vector3d g(0, 0, -9.81);
  const Eigen::Vector3d v0 = -0.3 * X_goal.linear().col(2) - g * t_star;
  const Eigen::Vector3d p0 = X_goal.translation() - v0 * t_star - 0.5 * g * t_star * t_star;
  std::string yaml = catch_yaml(p0, v0, rpy_of(X_goal.linear()));
  // A base shape around the whole arm, paired with the forearm: overlapping at every via point.
  const auto add = [&yaml](const std::string& after, const std::string& text) {
    yaml.insert(yaml.find(after) + after.size(), text);
  };
  add("xyz: [0, 0, -0.05]}\n", "    - {name: cage, type: sphere, radius: 3.0}\n");
  add("  pairs:\n", "    - {a: forearm_link, b: base/cage}\n");
  auto sc = std::make_shared<const Scenario>(load(dir, "overlap.yaml", yaml));
  CellSolver solver(sc, SolverConfig{});
  const CellResult r = solver.solve(sc->cell_params(0), {});
  EXPECT_EQ(r.status, CellStatus::kInfeasible) << r.reason;
  EXPECT_NE(r.reason.find("worst: collision forearm_link/forearm_shell vs base/cage"), std::string::npos) << r.reason;
}

}  // namespace
}  // namespace trajlut::planner
