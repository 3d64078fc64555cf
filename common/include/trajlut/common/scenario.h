#pragma once
// A scenario: one problem family "intercept a moving grasp frame" (docs/planner.md),
// loaded from YAML (yaml-cpp) plus the robot's URDF (urdfdom).
//
// The YAML schema is documented field by field in examples/capture.yaml;
// every field is validated on load, and every error is a ScenarioError whose
// message names the file, the field's YAML path (e.g. `target.inertia.ixx`)
// and what was expected.
//
// Shipping to remote workers: a ScenarioSource carries the YAML text and the
// contents of every file it references (the URDF), so parse_scenario() never
// touches the disk and a worker rebuilds exactly the coordinator's Scenario.
//
// Task space: each axis names one component of the target's initial state;
// the other components keep the nominal value (`target.initial_state`).
// Parameter names (SI units):
//   x, y, z     COM position in W [m]
//   vx, vy, vz  COM velocity in W [m/s]
//   rx, ry, rz  initial attitude as a rotation vector, q_WB(0) = exp(r) [rad]
//   wx, wy, wz  initial angular velocity in the BODY frame B [rad/s]
// Cells are numbered row-major over the axes, the LAST axis fastest.
#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "trajlut/common/geometry.h"
#include "trajlut/common/robot.h"
#include "trajlut/common/target.h"
#include "trajlut/gpu_collision/batch.h"

namespace trajlut {

// Bounds refused on load (each error names the field and the bound).  Sizes
// that cost memory per solve: via points (scratch per via point), control
// points (decision variables per joint), T_max (the target motion is
// tabulated up to T_max); starts and evaluations bound the work per cell.
inline constexpr int kMaxViaPoints = 1000;
inline constexpr int kMaxControlPoints = 64;
inline constexpr double kMaxDuration = 1000.0;             // T_max [s]
inline constexpr double kMaxOrientationTolerance = 1.5;    // [rad], below pi/2 (the row is sin(angle))
inline constexpr int kMaxStarts = 64;
inline constexpr int kMaxEvaluations = 1000000;
inline constexpr int kMaxMeshSpheres = 64;                 // robot.mesh_fit.spheres

// Message format: "<file>: <yaml.path>: <what was expected / what is wrong>".
class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(const std::string& file, const std::string& field, const std::string& what);
  const std::string& file() const { return file_; }
  const std::string& field() const { return field_; }

 private:
  std::string file_;
  std::string field_;
};

struct GridAxis {
  std::string name;   // a parameter name (see above)
  double lo = 0, hi = 0;
  int n = 1;          // >= 1; n == 1 requires lo == hi
  // lo + (hi - lo) i / (n - 1); lo for n == 1.  i in [0, n).
  double value(int i) const;
};

struct ScenarioSource {
  std::string path;   // the YAML file's path (used in error messages)
  std::string yaml;   // its text
  // Referenced files, keyed by the path exactly as written in the YAML
  // (relative to the YAML's directory, or absolute): the URDF; and the URDF's
  // collision meshes, keyed "mesh:" + the filename as the URDF writes it
  // (relative to the URDF's directory, absolute, or file://).
  std::map<std::string, std::string> files;
};

// Reads the YAML and every file it references.  Throws ScenarioError (missing
// file, unreadable file, YAML syntax error, missing `robot.urdf`).
ScenarioSource read_scenario_source(const std::string& path);
struct Scenario;
// Parses and validates; throws ScenarioError.
Scenario parse_scenario(const ScenarioSource& source);
// read_scenario_source + parse_scenario.
Scenario load_scenario(const std::string& path);

struct Tolerances {
  double position = 1e-2;     // |p_gripper - p_grasp| at T [m]
  double orientation = 1e-2;  // rotation angle between gripper and grasp frames at T [rad]
  double velocity = 1e-2;     // |v_gripper - v_grasp| at T [m/s]
};

// What the terminal grasp constraint asks of the gripper frame E against the
// grasp frame G (problem.grasp in YAML):
//   full_pose      position, and the full orientation (the angle of R_E R_G^T);
//   approach_axis  position, and E's z axis along G's z axis (the roll about it free);
//   position       position only (any orientation).
// The velocity match applies to every form.  tolerances: threshold: the
// terminal rows are equalities and Tolerances are acceptance thresholds of the
// converged answer; slack: each group (position, orientation, velocity) is one
// inequality |e| <= tolerance, so the optimizer may use the whole tolerance.
enum class GraspForm { kFullPose, kApproachAxis, kPosition };
struct GraspSettings {
  GraspForm form = GraspForm::kFullPose;
  bool slack = false;
};
// The orientation error the grasp form constrains [rad]: the rotation angle
// between the frames (full_pose), the angle between their z axes
// (approach_axis), 0 (position).
double grasp_angle_error(GraspForm form, const Eigen::Matrix3d& R_WE, const Eigen::Matrix3d& R_WG);

struct CostWeights {
  double joint_acceleration = 1.0;  // on integral of |qddot|^2 dt
  double base_attitude = 0.0;       // on |log(q_WBase(T) q_WBase(0)^-1)|^2 [rad^2]; free-floating only
};

struct SolverSettings {
  int max_evaluations = 500;  // per start
  double ftol_rel = 1e-6;
  double xtol_rel = 1e-6;
  int starts = 4;             // initial guesses per cell (seeds first)
};

// The collision model of a scenario plus what the planner needs around it.
//
// Body indexing (the batch's per-frame pose array, n_bodies entries):
//   [0, robot.n_bodies())   arm bodies, same indices as RobotModel::bodies()
//   base_body               the base (= robot.n_bodies())
//   target_body             the target (= robot.n_bodies() + 1)
// A body without shapes still has a slot.  Geometry order: arm bodies in
// order (each body's shapes in order), then base shapes, then target shapes.
struct ScenarioCollision {
  collision::CollisionModel model;
  int base_body = -1;
  int target_body = -1;
  // Per geometry: "<urdf link>/<shape>", "base/<shape>" or "target/<shape>".
  std::vector<std::string> geometry_names;
  // Per pair (same order as model.pairs): the pair is enforced at via time t
  // iff t <= enforce_until * T.  1 for ordinary pairs; an exemption's `after`
  // fraction for exempt pairs (e.g. gripper vs handle: 0.8).
  std::vector<double> enforce_until;
};

// One entry of the collision matrix after resolving group names: every shape
// of group a against every shape of group b.  Group names: a URDF link name,
// `arm` (every arm shape), `base` (every base shape), `base/<shape>`,
// `target` (every target shape) or `target/<shape>`.
struct CollisionPairSpec {
  std::vector<std::string> a, b;
};
struct CollisionExemption {
  std::vector<std::string> a, b;
  double after = 1.0;  // fraction of T after which these pairs are not enforced, in (0, 1]
};

struct Scenario {
  std::string name;
  std::string source_path;

  RobotModel robot;                // includes the base (type, inertia, shapes, mount)
  BasePose base_pose;              // X_WBase at t = 0 (constant for a fixed base)
  int gripper_frame = -1;          // index into robot.frames()

  TargetModel target;
  MotionModel motion;
  TargetInitialState nominal_initial;  // before the axes override components
  std::vector<GridAxis> axes;

  // Collision matrix as written (resolved by collision()).
  double safety_margin = 0;        // required signed distance [m], >= 0
  std::vector<CollisionPairSpec> collision_pairs;
  std::vector<CollisionExemption> collision_exemptions;

  // The optimal-control problem.
  Eigen::VectorXd q0;              // initial joint configuration (qdot(0) = 0), within limits
  int n_via = 40;                  // via points on [0, T], including t = 0 and t = T
  int n_ctrl = 6;                  // free spline control points per joint
  double T_min = 1, T_max = 10;    // 0 < T_min < T_max
  Tolerances tolerances;
  GraspSettings grasp;
  CostWeights weights;
  SolverSettings solver;

  // ---- Task-space grid ------------------------------------------------------
  std::int64_t n_cells() const;
  // Values for one cell, one per axis in axis order.  Throws std::out_of_range.
  std::vector<double> cell_params(std::int64_t cell_id) const;
  // Grid indices -> cell id (row-major, last axis fastest).  Throws std::out_of_range.
  std::int64_t cell_id(const std::vector<int>& indices) const;
  std::vector<int> cell_indices(std::int64_t cell_id) const;
  // The nominal initial state with the axes' components replaced by params
  // (one value per axis; any values, not only grid points).  Throws
  // std::invalid_argument for a wrong count.
  TargetInitialState target_initial_state(const std::vector<double>& params) const;
  // Parameters from `name=value` pairs (the CLI's --param), in axis order;
  // every axis must be given exactly once.  Throws std::invalid_argument.
  std::vector<double> params_from_assignments(const std::vector<std::string>& assignments) const;

  // ---- Collision ------------------------------------------------------------
  // Builds the collision model (bodies, geometries, pairs) from the matrix.
  // Pairs are de-duplicated ((A,B) == (B,A)); pairs of two geometries on the
  // same body are never produced.
  ScenarioCollision collision() const;
  // Writes the batch's per-frame body poses: arm bodies from `data` (after
  // forward_kinematics), then the base, then the target.  out must hold
  // robot.n_bodies() + 2 poses.
  void fill_collision_poses(const RobotData& data, const Eigen::Isometry3d& X_WBase,
                            const Eigen::Isometry3d& X_WTarget,
                            collision::Pose<double>* out) const;
};

}  // namespace trajlut
