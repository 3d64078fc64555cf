#pragma once
// The robot: an arm parsed from URDF (urdfdom), mounted on a base that is
// either fixed in the world or free-floating (a servicer spacecraft).
//
// Model / Data split (as in Pinocchio): RobotModel is the constant description,
// RobotData holds every buffer the computations need, sized once by its
// constructor.  forward_kinematics, point_jacobian, system_inertia, the base
// twist functions and (under the conditions they state) the base integrators
// never allocate, so the planner can call them inside NLopt callbacks with one
// RobotData per solver thread.  Argument sizes are checked
// at entry (std::invalid_argument).
//
// Frames
//   W     world (inertial).
//   Base  the base's body frame; its pose X_WBase is the free-floating state
//         (constant for a fixed base).  Base twists are taken at Base's origin.
//   B_k   body k of the arm.  URDF links joined by fixed joints are folded into
//         one body; the body frame is the frame of the folded group's top link
//         (the child link of the body's movable joint).  Body 0 is the root
//         body (the URDF root link and everything fixed to it); it is rigidly
//         attached to the base at X_BaseRoot (the mount).  Bodies are in
//         topological order: bodies[k].parent < k.
//   J     a movable joint's frame, = the child link frame at q = 0.  URDF:
//         X_PC(q) = X_PJ * Rot(axis_J, q) (revolute) or * Trans(axis_J q).
//
// Joint order (= the order of q): body order, i.e. depth-first from the root,
// siblings in urdfdom's child order (alphabetical by joint name).  For a
// serial chain this is simply base to tip.
//
// URDF mapping
//   revolute, prismatic: movable joints; position limits and a velocity limit
//     (> 0) are required.  continuous: a revolute joint with an unbounded
//     angle (lower = -inf, upper = +inf; the angle is not wrapped, so a
//     trajectory may turn it past +-pi); a velocity limit is required.
//     fixed: folded.  Locked joints (from_urdf's `locked`: name -> value) are
//     folded like fixed joints at that value and are not part of q.  mimic:
//     a joint that mimics a locked joint is locked at multiplier * value +
//     offset; one that mimics a planned joint is rejected (lock its leader).
//     floating, planar: rejected (RobotModelError naming the joint).
//   <inertial>: mass, origin (COM) and inertia; folded links are merged into
//     their body (parallel-axis theorem).  A link without <inertial> is massless.
//   <collision>: sphere -> sphere; box -> OBB; cylinder (radius r, length L,
//     axis z) -> the capsule that ENCLOSES it: radius r, half_length L/2 (the
//     hemispherical caps stick out by r beyond each flat face), exact = false.
//     Capsule convention: a cylinder whose <collision name="..."> starts with
//     "capsule" IS a capsule: radius r, segment length L between the two cap
//     centres (so the tip-to-tip length is L + 2r), exact = true.  mesh
//     (with its scale): read through UrdfMeshes::read and replaced by the
//     fitted primitives of UrdfMeshes::fit (mesh_fit.h; exact = false; a
//     sphere set's spheres are named "<collision>_<k>"); without a reader,
//     rejected naming the link.  A collision without a name is named
//     "<link>#<k>" (k = its index within the link).
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "trajlut/common/geometry.h"
#include "trajlut/common/mesh_fit.h"

namespace trajlut {

// Bad robot description (URDF parse error, unsupported element, bad value).
// The message names the source (file) and the link/joint.
class RobotModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class JointType { kRevolute, kPrismatic };
enum class BaseType { kFixed, kFreeFloating };

// Mass properties of one rigid body in its own frame B.
struct RigidInertia {
  double mass = 0;                                   // [kg]
  Eigen::Vector3d p_BBcm = Eigen::Vector3d::Zero(); // centre of mass in B [m]
  Eigen::Matrix3d I_com = Eigen::Matrix3d::Zero();   // about the COM, B's axes [kg m^2]
};

struct RobotBody {
  std::string name;   // the URDF link that begins this body
  int parent = -1;    // parent body; -1 for the root body
  int joint = -1;     // the movable joint that moves this body (index into q); -1 for the root
  // Root: X_BaseRoot (the mount).  Others: joint frame J in the parent body frame
  // (any fixed joints between the two movable joints are folded in).
  Eigen::Isometry3d X_PJ = Eigen::Isometry3d::Identity();
  RigidInertia inertia;                  // merged over the folded links
  std::vector<CollisionShape> shapes;    // merged over the folded links, in B
  std::vector<std::string> links;        // URDF links folded into this body (first = name)
  std::vector<int> link_of_shape;        // per shape: index into `links` it came from
};

struct RobotJoint {
  std::string name;
  JointType type = JointType::kRevolute;
  int body = -1;                        // the child body it moves
  Eigen::Vector3d axis_J = Eigen::Vector3d::UnitZ();  // unit axis in J (normalised on load)
  double lower = 0, upper = 0;          // position limits [rad | m], lower <= upper; +-inf if continuous
  bool continuous = false;              // URDF continuous: revolute without position limits
  double velocity_limit = 0;            // |qdot| limit [rad/s | m/s], > 0
};

// A named frame rigidly attached to a body: every URDF link gets one (folded
// links included), and add_frame() adds more (e.g. the gripper's TCP).
struct RobotFrame {
  std::string name;
  int body = -1;
  Eigen::Isometry3d X_BF = Eigen::Isometry3d::Identity();
};

// The base the arm is mounted on.  Free-floating: inertia.mass > 0 and I_com
// positive definite (checked by from_urdf).  Fixed: inertia unused.
struct BaseModel {
  BaseType type = BaseType::kFixed;
  RigidInertia inertia;                 // of the base alone, in Base
  std::vector<CollisionShape> shapes;   // in Base
};

// Base pose: position of Base's origin in W and orientation q_WBase.
struct BasePose {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WBase = Eigen::Quaterniond::Identity();
  Eigen::Isometry3d isometry() const;
  static BasePose from_isometry(const Eigen::Isometry3d& X_WBase);
};

// How from_urdf treats <mesh> collisions.  read: the file's bytes for the
// filename exactly as the URDF writes it (throws on failure); empty: meshes
// are refused.
struct UrdfMeshes {
  std::function<std::string(const std::string& filename)> read;
  MeshFitSettings fit;
};

// One fitted mesh collision, for reports (`trajlut fit`).
struct MeshFitRecord {
  std::string link, collision, file;
  int n_vertices = 0;
  double mesh_volume = 0;    // enclosed by the mesh [m^3]
  double fitted_volume = 0;  // of the primitives (sphere sets: the sum) [m^3]
  double max_excess = 0;     // largest vertex distance outside the fit [m]; <= 0: all inside
  std::vector<std::string> shapes;  // the primitives' names in the link's body
};

class RobotModel;

// Workspace of integrate_base / integrate_base_with_sensitivity (inside
// RobotData).  Sized for the model and for m decision variables by RobotData's
// constructor (n_sensitivity); a sensitivity call with another m re-sizes it
// once (that call allocates, later calls with the same m do not).
struct BaseIntegrationScratch {
  void resize(int n_joints, int m);
  int m = 0;
  Eigen::VectorXd q, qdot;                       // joint state at a stage time
  Eigen::MatrixXd dq_dz, dqdot_dz;               // n_joints x m, filled by the trajectory
  Matrix6Xd nu_dq, nu_dqdot;                     // 6 x n_joints: base twist derivatives
  Eigen::MatrixXd U_a, U_mid, U_b;               // 6 x m: d nu/dz at a step's start, middle, end
  Eigen::MatrixXd S, S_stage, K1, K2, K3, K4;    // 7 x m: pose sensitivity, RK4 stage and slopes
};

// Scratch and results of the computations below; create one per thread.
// n_sensitivity: the number of decision variables integrate_base_with_sensitivity
// will be called with (0 if unknown or unused; see BaseIntegrationScratch).
struct RobotData {
  explicit RobotData(const RobotModel& model, int n_sensitivity = 0);

  // forward_kinematics results.
  Eigen::Isometry3d X_WBase = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Isometry3d> X_WB;  // per body
  Matrix3Xd axis_W;                      // per joint: unit joint axis in W
  Matrix3Xd p_WJ;                       // per joint: joint origin in W

  // system_inertia results (world axes, reference point = Base origin):
  // H = [H_b H_bm; H_bm^T H_m].  H_m is the arm's joint-space inertia.
  Matrix6d H_b = Matrix6d::Zero();
  Matrix6Xd H_bm;
  Eigen::MatrixXd H_m;
  // Per body: its spatial inertia at the Base origin, world axes: maps a twist
  // [v at the Base origin; w] of the body to its momentum [P; L about the Base origin].
  std::vector<Matrix6d> M_B;

  // base_twist_local (S_J, M_sub) and base_twist_local_derivatives (V_B,
  // h_sub) results, base at the identity (so W = Base), Base origin as reference:
  Matrix6Xd V_B;                 // per body: twist [v at the Base origin; w]
  Matrix6Xd S_J;                 // per joint: the unit twist its motion gives its child body
  std::vector<Matrix6d> M_sub;   // per body: spatial inertia of the subtree rooted at it
  Matrix6Xd h_sub;               // per body: momentum of that subtree

  // Scratch (not part of the interface).
  Matrix6Xd J_scratch;
  Eigen::LDLT<Matrix6d> H_b_ldlt;
  BaseIntegrationScratch integration;
};

// Callable describing a joint trajectory: fills q(t) and qdot(t) (n_joints each).
using JointTrajectoryFn =
    std::function<void(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qdot)>;
// The same plus the derivatives with respect to m decision variables z:
// dq_dz and dqdot_dz are n_joints x m (already sized by the caller of the callable).
using JointTrajectorySensitivityFn =
    std::function<void(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qdot,
                       Eigen::Ref<Eigen::MatrixXd> dq_dz, Eigen::Ref<Eigen::MatrixXd> dqdot_dz)>;

class RobotModel {
 public:
  // Parses URDF text (urdf::parseURDF; urdfdom's messages go into the
  // error, not to stderr).  source_name (usually the file path) appears in
  // error messages.  X_BaseRoot: pose of the URDF root link in the base frame
  // (the arm's mount).  locked: movable joints held at a value (within its
  // limits) and left out of q.  Throws RobotModelError.
  static RobotModel from_urdf(const std::string& urdf_text, const std::string& source_name,
                              const Eigen::Isometry3d& X_BaseRoot, BaseModel base,
                              const std::map<std::string, double>& locked = {},
                              const UrdfMeshes& meshes = {});

  int n_joints() const { return static_cast<int>(joints_.size()); }
  int n_bodies() const { return static_cast<int>(bodies_.size()); }
  const std::vector<RobotBody>& bodies() const { return bodies_; }
  const std::vector<RobotJoint>& joints() const { return joints_; }
  const std::vector<RobotFrame>& frames() const { return frames_; }
  const BaseModel& base() const { return base_; }
  BaseType base_type() const { return base_.type; }
  const Eigen::Isometry3d& X_BaseRoot() const { return bodies_.front().X_PJ; }
  const std::string& name() const { return name_; }
  // The mesh collisions from_urdf fitted, in URDF order.
  const std::vector<MeshFitRecord>& mesh_fits() const { return mesh_fits_; }

  // Index lookups; -1 when absent.
  int body_index(const std::string& name) const;   // body named by its first link
  int joint_index(const std::string& name) const;
  int frame_index(const std::string& name) const;  // any URDF link or added frame
  // Body that carries a URDF link (folded links included); -1 when absent.
  int body_of_link(const std::string& link) const;

  // Adds a frame (pose X_ParentNew in an existing frame Parent); returns its index.
  // Throws RobotModelError for an unknown parent or a duplicate name.  Call
  // while building (before the model is shared).
  int add_frame(const std::string& name, const std::string& parent_frame,
                const Eigen::Isometry3d& X_ParentNew);

  Eigen::VectorXd lower_limits() const;
  Eigen::VectorXd upper_limits() const;
  Eigen::VectorXd velocity_limits() const;
  // Arm (all bodies, root included) plus base.
  double total_mass() const;

  // ---- Kinematics (allocation-free) --------------------------------------
  // Fills data.X_WBase, data.X_WB, data.axis_W, data.p_WJ.
  void forward_kinematics(const Eigen::Isometry3d& X_WBase,
                          const Eigen::Ref<const Eigen::VectorXd>& q, RobotData& data) const;
  // Pose of a frame in W (after forward_kinematics).
  Eigen::Isometry3d frame_pose(int frame, const RobotData& data) const;
  // Geometric Jacobian of the point p_W rigidly attached to `body`, with the
  // base held still: rows [linear velocity of the point; angular velocity of
  // the body], both in W; 6 x n_joints; columns of joints that do not move the
  // body are zero.  J must be 6 x n_joints (e.g. a block of a bigger matrix).
  void point_jacobian(int body, const Eigen::Vector3d& p_W, const RobotData& data,
                      Eigen::Ref<Matrix6Xd> J) const;
  // The joints between the root and `body` (those that move it, the nonzero
  // columns of its point_jacobian), ascending.
  const std::vector<int>& supporting_joints(int body) const;
  // Maps the base twist [v_Base; w_Base] (W, at Base's origin p_WBase) to the
  // twist of a point p_W fixed to any body of the system: [I, -[p-p_b]x; 0, I].
  // Full point twist on a free-floating base: base_point_jacobian * base twist
  // + point_jacobian * qdot.
  static Matrix6d base_point_jacobian(const Eigen::Vector3d& p_W, const Eigen::Vector3d& p_WBase);

  // ---- Free-floating dynamics ---------------------------------------------
  // System inertia at the last forward_kinematics (fills data.H_b, H_bm, H_m).
  // The root body's mass counts as part of the base.  Kinetic energy =
  // 1/2 [nu_b; qdot]^T H [nu_b; qdot] with nu_b = [v_Base; w_Base] in W.
  void system_inertia(RobotData& data) const;

  // Base twist under zero total momentum, nu = -H_b^-1 H_bm qdot, expressed in
  // the BASE frame: it depends on q and qdot only (not on the base pose).
  // Runs forward_kinematics at the identity base pose (overwrites data's
  // kinematics) and fills data.H_b, H_bm (by composite inertias: H_bm's
  // column j = M_sub S_j, equal to system_inertia's up to round-off), M_B,
  // S_J and M_sub, but not H_m.  Zero for a fixed base.
  Vector6d base_twist_local(const Eigen::Ref<const Eigen::VectorXd>& q,
                            const Eigen::Ref<const Eigen::VectorXd>& qdot, RobotData& data) const;
  // The same twist in W: [R_WBase v; R_WBase w], at Base's origin.
  Vector6d base_twist(const Eigen::Isometry3d& X_WBase, const Eigen::Ref<const Eigen::VectorXd>& q,
                      const Eigen::Ref<const Eigen::VectorXd>& qdot, RobotData& data) const;
  // Derivatives of base_twist_local, both analytic, 6 x n_joints, zero for a
  // fixed base: d_dqdot = -H_b^-1 H_bm; d_dq from differentiating zero momentum
  // H_b nu + H_bm qdot = 0 with the spatial algebra (see robot.cpp).  Returns
  // the twist itself; data ends holding what base_twist_local fills at q
  // (base at the identity) plus V_B and h_sub.
  Vector6d base_twist_local_derivatives(const Eigen::Ref<const Eigen::VectorXd>& q,
                                        const Eigen::Ref<const Eigen::VectorXd>& qdot, RobotData& data,
                                        Eigen::Ref<Matrix6Xd> d_dq, Eigen::Ref<Matrix6Xd> d_dqdot) const;

  // Total momentum [P; L] in W, L about W's origin, for base twist nu_W (in W,
  // at Base's origin).  For tests: zero along a trajectory integrated by
  // integrate_base.
  Vector6d momentum(const Eigen::Isometry3d& X_WBase, const Vector6d& nu_W,
                    const Eigen::Ref<const Eigen::VectorXd>& q,
                    const Eigen::Ref<const Eigen::VectorXd>& qdot, RobotData& data) const;
  // Centre of mass of the whole system (base + arm) in W.
  Eigen::Vector3d center_of_mass(const Eigen::Isometry3d& X_WBase,
                                 const Eigen::Ref<const Eigen::VectorXd>& q, RobotData& data) const;

 private:
  std::string name_;
  std::vector<RobotBody> bodies_;
  std::vector<RobotJoint> joints_;
  std::vector<RobotFrame> frames_;
  BaseModel base_;
  std::vector<MeshFitRecord> mesh_fits_;
  // supports_[k]: joints between the root and body k (those that move it), ascending.
  std::vector<std::vector<int>> supports_;
};

// The mesh files a URDF's <collision> elements name, as written, each once
// (empty when the text does not parse: from_urdf reports that).
std::vector<std::string> urdf_mesh_files(const std::string& urdf_text);

// ---- Base pose integration -------------------------------------------------
// Integrates the free-floating base pose along a joint trajectory, from
// `initial` at t_via[0], with classical RK4 on (p_W, q_WBase):
//   p_dot = R_WBase v_local,  q_dot = 1/2 q (x) (0, w_local)
// where [v_local; w_local] = base_twist_local(q(t), qdot(t)); `substeps` equal
// RK4 steps per via interval (>= 1), the quaternion renormalised after each
// step.  out[k] is the pose at t_via[k] (out resized to t_via.size();
// out[0] = initial).  t_via must be non-decreasing.  A fixed base stays at
// `initial`.  Throws std::invalid_argument for bad sizes.
void integrate_base(const RobotModel& model, RobotData& data, const BasePose& initial,
                    const JointTrajectoryFn& trajectory, const std::vector<double>& t_via,
                    int substeps, std::vector<BasePose>& out);

// The same, also propagating the sensitivity of the base pose to m decision
// variables z (forward sensitivity of the ODE with the same RK4 steps, exact
// for the discretised integrator):
// d_out[k] is 7 x m, rows d[p_x p_y p_z qw qx qy qz]/dz at t_via[k]
// (d_out[0] = 0).  The via times are treated as fixed: if they depend on a
// variable (e.g. t_k = s_k T), add d(pose)/dt * dt_k/dz yourself, using
// base_pose_rate below.  Allocation-free when data was sized for m (see
// BaseIntegrationScratch) and out, d_out already hold t_via.size() entries of
// the right sizes (the previous call's); integrate_base likewise when out does.
void integrate_base_with_sensitivity(const RobotModel& model, RobotData& data,
                                     const BasePose& initial,
                                     const JointTrajectorySensitivityFn& trajectory, int m,
                                     const std::vector<double>& t_via, int substeps,
                                     std::vector<BasePose>& out,
                                     std::vector<Eigen::MatrixXd>& d_out);

// The same, for trajectories whose dq/dz is structured (a spline's few
// nonzero basis functions per joint): `trajectory` gives q(t), qdot(t), and
// `chain` maps the base twist's derivatives at t (6 x n_joints each) to
// U = d(nu)/dz = nu_dq dq/dz + nu_dqdot dqdot/dz (6 x m, presized), so the
// integrator never forms the mostly-zero n_joints x m matrices.  Same results
// as the overload above when chain computes that product.
using TwistSensitivityChainFn = std::function<void(double t, const Matrix6Xd& nu_dq, const Matrix6Xd& nu_dqdot,
                                                   Eigen::Ref<Eigen::MatrixXd> U)>;
void integrate_base_with_sensitivity(const RobotModel& model, RobotData& data, const BasePose& initial,
                                     const JointTrajectoryFn& trajectory, const TwistSensitivityChainFn& chain,
                                     int m, const std::vector<double>& t_via, int substeps,
                                     std::vector<BasePose>& out, std::vector<Eigen::MatrixXd>& d_out);

// d/dt of [p; qw qx qy qz] for base twist nu_local (in the base frame).
Eigen::Matrix<double, 7, 1> base_pose_rate(const BasePose& pose, const Vector6d& nu_local);

}  // namespace trajlut
