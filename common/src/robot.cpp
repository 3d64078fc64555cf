#include "trajlut/common/robot.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>

#include <Eigen/Eigenvalues>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

namespace trajlut {
namespace {

Eigen::Isometry3d to_isometry(const urdf::Pose& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  Eigen::Quaterniond q(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z);
  X.linear() = q.normalized().toRotationMatrix();
  return X;
}

// Adds `part` (given in the body frame) to `total` (parallel-axis theorem).
void merge_inertia(RigidInertia& total, const RigidInertia& part) {
  const double m = total.mass + part.mass;
  if (m <= 0) return;  // both massless: nothing to merge, and no division by zero
  const Eigen::Vector3d c = (total.mass * total.p_BBcm + part.mass * part.p_BBcm) / m;
  auto shifted = [&c](const RigidInertia& r) -> Eigen::Matrix3d {
    const Eigen::Vector3d d = r.p_BBcm - c;
    return r.I_com + r.mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
  };
  const Eigen::Matrix3d I = shifted(total) + shifted(part);
  total.mass = m;
  total.p_BBcm = c;
  total.I_com = I;
}

// The motion of a movable joint: X_JC(q).
Eigen::Isometry3d joint_motion(const RobotJoint& joint, double q) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (joint.type == JointType::kRevolute) {
    X.linear() = Eigen::AngleAxisd(q, joint.axis_J).toRotationMatrix();
  } else {
    X.translation() = q * joint.axis_J;
  }
  return X;
}

// Collects urdfdom's console_bridge messages while it parses, so a parse
// error becomes one line of RobotModelError instead of text on stderr.
// console_bridge's handler is process-wide: parses are serialised.
class CapturedUrdfLog : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_WARN) return;
    std::string line = text;
    while (!line.empty() && (line.back() == '\n' || line.back() == ' ')) line.pop_back();
    for (char& c : line)
      if (c == '\n') c = ' ';
    if (!line.empty()) messages += (messages.empty() ? "" : "; ") + line;
  }
  std::string messages;
};

urdf::ModelInterfaceSharedPtr parse_urdf_quietly(const std::string& urdf_text, std::string& messages) {
  static std::mutex mutex;
  const std::lock_guard<std::mutex> lock(mutex);
  CapturedUrdfLog log;
  console_bridge::useOutputHandler(&log);
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(urdf_text);
  } catch (...) {
    console_bridge::restorePreviousOutputHandler();
    throw;
  }
  console_bridge::restorePreviousOutputHandler();
  messages = log.messages;
  return model;
}

struct Builder {
  std::string source;
  const std::map<std::string, double>* locked = nullptr;
  const UrdfMeshes* meshes = nullptr;
  std::vector<MeshFitRecord> mesh_fits;
  std::vector<RobotBody> bodies;
  std::vector<RobotJoint> joints;
  std::vector<RobotFrame> frames;

  [[noreturn]] void fail(const std::string& what) const { throw RobotModelError(source + ": " + what); }

  void add_link(const urdf::Link& link, int body, const Eigen::Isometry3d& X_BL) {
    frames.push_back({link.name, body, X_BL});
    RobotBody& b = bodies[body];
    b.links.push_back(link.name);
    const int link_slot = static_cast<int>(b.links.size()) - 1;
    if (link.inertial) add_inertial(link, b, X_BL);
    for (std::size_t k = 0; k < link.collision_array.size(); ++k) {
      for (const CollisionShape& s : collision_shapes(link, k, X_BL)) {
        for (const auto& other : b.shapes)
          if (other.name == s.name) fail("link '" + link.name + "': duplicate collision name '" + s.name + "' in body '" + b.name + "'");
        b.shapes.push_back(s);
        b.link_of_shape.push_back(link_slot);
      }
    }
  }

  // The link's inertial, merged into its body's inertia.
  void add_inertial(const urdf::Link& link, RobotBody& b, const Eigen::Isometry3d& X_BL) const {
    const urdf::Inertial& in = *link.inertial;
    if (!(in.mass >= 0) || !std::isfinite(in.mass))
      fail("link '" + link.name + "': inertial mass must be >= 0 (got " + std::to_string(in.mass) + ")");
    Eigen::Matrix3d I_I;
    I_I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    if (!I_I.allFinite()) fail("link '" + link.name + "': inertia is not finite");
    // Physically valid inertia: positive semi-definite (a point mass has I = 0).
    // -1e-12 kg m^2 absorbs the rounding of printed URDF values.
    const double min_eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I_I).eigenvalues().minCoeff();
    if (min_eig < -1e-12)
      fail("link '" + link.name + "': inertia is not positive semi-definite (smallest eigenvalue " +
           std::to_string(min_eig) + ")");
    const Eigen::Isometry3d X_BI = X_BL * to_isometry(in.origin);
    RigidInertia part;
    part.mass = in.mass;
    part.p_BBcm = X_BI.translation();
    part.I_com = X_BI.linear() * I_I * X_BI.linear().transpose();
    merge_inertia(b.inertia, part);
  }

  // A mesh collision: its fitted primitives, in the body frame.
  std::vector<CollisionShape> mesh_shapes(const urdf::Link& link, const urdf::Mesh& g, const std::string& name,
                                          const Eigen::Isometry3d& X_BM) {
    if (!meshes->read)
      fail("link '" + link.name + "': collision '" + name + "' is a mesh ('" + g.filename +
           "') and no mesh files were supplied");
    std::string bytes;
    try {
      bytes = meshes->read(g.filename);
    } catch (const std::exception& e) {
      fail("link '" + link.name + "': collision '" + name + "': " + e.what());
    }
    try {
      const Mesh mesh = read_mesh(bytes, g.filename, Eigen::Vector3d(g.scale.x, g.scale.y, g.scale.z));
      std::vector<CollisionShape> shapes = fit_mesh(mesh, meshes->fit, name);
      MeshFitRecord rec{link.name, name, g.filename, static_cast<int>(mesh.vertices.size()), mesh_volume(mesh), 0,
                        max_vertex_excess(mesh, shapes), {}};
      for (CollisionShape& sh : shapes) {
        rec.fitted_volume += shape_volume(sh);
        rec.shapes.push_back(sh.name);
        sh.X_BG = X_BM * sh.X_BG;
      }
      mesh_fits.push_back(rec);
      return shapes;
    } catch (const MeshError& e) {
      fail("link '" + link.name + "': collision '" + name + "': " + e.what());
    }
  }

  // Collision k of the link as shapes in the body frame (one, or a mesh's fit).
  std::vector<CollisionShape> collision_shapes(const urdf::Link& link, std::size_t k, const Eigen::Isometry3d& X_BL) {
    const urdf::Collision& col = *link.collision_array[k];
    if (!col.geometry) fail("link '" + link.name + "': collision without geometry");
    CollisionShape s;
    s.name = col.name.empty() ? link.name + "#" + std::to_string(k) : col.name;
    s.X_BG = X_BL * to_isometry(col.origin);
    switch (col.geometry->type) {
      case urdf::Geometry::MESH:
        return mesh_shapes(link, static_cast<const urdf::Mesh&>(*col.geometry), s.name, s.X_BG);
      case urdf::Geometry::SPHERE: {
        const auto& g = static_cast<const urdf::Sphere&>(*col.geometry);
        s.type = collision::ShapeType::kSphere;
        s.radius = g.radius;
        break;
      }
      case urdf::Geometry::BOX: {
        const auto& g = static_cast<const urdf::Box&>(*col.geometry);
        s.type = collision::ShapeType::kObb;
        s.half = 0.5 * Eigen::Vector3d(g.dim.x, g.dim.y, g.dim.z);
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& g = static_cast<const urdf::Cylinder&>(*col.geometry);
        s.type = collision::ShapeType::kCapsule;
        s.radius = g.radius;
        s.half_length = 0.5 * g.length;
        // Named "capsule...": the capsule itself.  Otherwise the capsule
        // enclosing the cylinder (same radius and segment; caps overhang by r).
        s.exact = col.name.rfind("capsule", 0) == 0;
        break;
      }
      default:
        fail("link '" + link.name + "': collision '" + s.name + "' has an unknown geometry type");
    }
    if (!(s.radius >= 0) || !(s.half_length >= 0) || !(s.half.minCoeff() >= 0) ||
        !std::isfinite(s.radius + s.half_length + s.half.sum()))
      fail("link '" + link.name + "': collision '" + s.name + "' has a negative or non-finite size");
    return {s};
  }

  void visit(const urdf::Link& link, int body, const Eigen::Isometry3d& X_BL) {
    add_link(link, body, X_BL);
    for (std::size_t c = 0; c < link.child_joints.size(); ++c) {
      const urdf::Joint& j = *link.child_joints[c];
      const urdf::Link& child = *link.child_links[c];
      if (child.name != j.child_link_name) fail("internal: urdfdom child order mismatch at joint '" + j.name + "'");
      const Eigen::Isometry3d X_BJ = X_BL * to_isometry(j.parent_to_joint_origin_transform);
      if (j.type == urdf::Joint::FIXED) {
        visit(child, body, X_BJ);
        continue;
      }
      if (j.type != urdf::Joint::REVOLUTE && j.type != urdf::Joint::PRISMATIC && j.type != urdf::Joint::CONTINUOUS)
        fail("joint '" + j.name + "': only revolute, continuous, prismatic and fixed joints are supported");
      RobotJoint rj;
      rj.name = j.name;
      rj.type = j.type == urdf::Joint::PRISMATIC ? JointType::kPrismatic : JointType::kRevolute;
      rj.continuous = j.type == urdf::Joint::CONTINUOUS;
      const Eigen::Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
      if (!(axis.norm() > 1e-9)) fail("joint '" + j.name + "': axis is zero");
      rj.axis_J = axis.normalized();
      const std::optional<double> lock = locked_value(j);
      if (lock) {
        // A locked joint is a fixed joint at its locked value.
        visit(child, body, X_BJ * joint_motion(rj, *lock));
        continue;
      }
      if (j.mimic)
        fail("joint '" + j.name + "' mimics joint '" + j.mimic->joint_name +
             "', which is planned; lock '" + j.mimic->joint_name + "' (robot.locked) to fix both");
      if (!j.limits) fail("joint '" + j.name + "': <limit> is required (velocity; lower and upper unless continuous)");
      if (rj.continuous) {
        rj.lower = -std::numeric_limits<double>::infinity();
        rj.upper = std::numeric_limits<double>::infinity();
      } else {
        rj.lower = j.limits->lower;
        rj.upper = j.limits->upper;
        if (!(rj.lower <= rj.upper) || !std::isfinite(rj.lower) || !std::isfinite(rj.upper))
          fail("joint '" + j.name + "': limits need finite lower <= upper");
      }
      rj.velocity_limit = j.limits->velocity;
      if (!(rj.velocity_limit > 0) || !std::isfinite(rj.velocity_limit))
        fail("joint '" + j.name + "': velocity limit must be > 0");
      const int new_body = static_cast<int>(bodies.size());
      rj.body = new_body;
      RobotBody nb;
      nb.name = child.name;
      nb.parent = body;
      nb.joint = static_cast<int>(joints.size());
      nb.X_PJ = X_BJ;
      bodies.push_back(nb);
      joints.push_back(rj);
      visit(child, new_body, Eigen::Isometry3d::Identity());
    }
  }

  // The value a joint is held at: its entry in `locked`, or for a mimic joint
  // whose leader is locked, multiplier * leader + offset.  Empty: planned.
  std::optional<double> locked_value(const urdf::Joint& j) const {
    const auto it = locked->find(j.name);
    if (it != locked->end()) {
      if (j.mimic) fail("joint '" + j.name + "' mimics '" + j.mimic->joint_name + "': lock '" + j.mimic->joint_name + "' instead");
      return it->second;
    }
    if (j.mimic) {
      const auto lead = locked->find(j.mimic->joint_name);
      if (lead != locked->end()) return j.mimic->multiplier * lead->second + j.mimic->offset;
    }
    return std::nullopt;
  }
};

// Spatial algebra at one reference point, in the order of the base twist:
// twists [v at the point; w], momenta [P; L about the point].
//
// Spatial inertia of a rigid body (mass m, COM at c from the point, I_W about
// the COM in the same axes): [P; L] = M [v; w] with P = m (v + w x c),
// L = c x P + I_W w.
Matrix6d spatial_inertia(double m, const Eigen::Vector3d& c, const Eigen::Matrix3d& I_W) {
  const Eigen::Matrix3d S = skew(c);
  Matrix6d M;
  M.block<3, 3>(0, 0) = m * Eigen::Matrix3d::Identity();
  M.block<3, 3>(0, 3) = -(m * S);
  M.block<3, 3>(3, 0) = m * S;
  M.block<3, 3>(3, 3) = I_W - m * S * S;
  return M;
}
// Rate of change of a twist b carried by a body moving with twist a
// (Featherstone's a x b, in [linear; angular] order).
Vector6d cross_motion(const Vector6d& a, const Vector6d& b) {
  Vector6d r;
  r.head<3>() = a.tail<3>().cross(b.head<3>()) + a.head<3>().cross(b.tail<3>());
  r.tail<3>() = a.tail<3>().cross(b.tail<3>());
  return r;
}
// Rate of change of a momentum h carried by a body moving with twist a
// (Featherstone's a x* h).
Vector6d cross_force(const Vector6d& a, const Vector6d& h) {
  Vector6d r;
  r.head<3>() = a.tail<3>().cross(h.head<3>());
  r.tail<3>() = a.tail<3>().cross(h.tail<3>()) + a.head<3>().cross(h.head<3>());
  return r;
}

void check_size(const char* what, Eigen::Index got, Eigen::Index want) {
  if (got != want) {
    std::ostringstream os;
    os << what << ": size " << got << ", expected " << want;
    throw std::invalid_argument(os.str());
  }
}

}  // namespace

Eigen::Isometry3d BasePose::isometry() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q_WBase.normalized().toRotationMatrix();
  X.translation() = p_W;
  return X;
}

BasePose BasePose::from_isometry(const Eigen::Isometry3d& X_WBase) {
  BasePose p;
  p.p_W = X_WBase.translation();
  p.q_WBase = Eigen::Quaterniond(X_WBase.linear()).normalized();
  return p;
}

void BaseIntegrationScratch::resize(int n_joints, int m_new) {
  if (m_new < 0) throw std::invalid_argument("BaseIntegrationScratch: m < 0");
  m = m_new;
  q = Eigen::VectorXd::Zero(n_joints);
  qdot = Eigen::VectorXd::Zero(n_joints);
  dq_dz = Eigen::MatrixXd::Zero(n_joints, m);
  dqdot_dz = Eigen::MatrixXd::Zero(n_joints, m);
  nu_dq = Matrix6Xd::Zero(6, n_joints);
  nu_dqdot = Matrix6Xd::Zero(6, n_joints);
  for (Eigen::MatrixXd* U : {&U_a, &U_mid, &U_b}) *U = Eigen::MatrixXd::Zero(6, m);
  for (Eigen::MatrixXd* K : {&S, &S_stage, &K1, &K2, &K3, &K4}) *K = Eigen::MatrixXd::Zero(7, m);
}

RobotData::RobotData(const RobotModel& model, int n_sensitivity)
    : X_WB(model.n_bodies(), Eigen::Isometry3d::Identity()),
      axis_W(Matrix3Xd::Zero(3, model.n_joints())),
      p_WJ(Matrix3Xd::Zero(3, model.n_joints())),
      H_bm(Matrix6Xd::Zero(6, model.n_joints())),
      H_m(Eigen::MatrixXd::Zero(model.n_joints(), model.n_joints())),
      M_B(model.n_bodies(), Matrix6d::Zero()),
      V_B(Matrix6Xd::Zero(6, model.n_bodies())),
      S_J(Matrix6Xd::Zero(6, model.n_joints())),
      M_sub(model.n_bodies(), Matrix6d::Zero()),
      h_sub(Matrix6Xd::Zero(6, model.n_bodies())),
      J_scratch(Matrix6Xd::Zero(6, model.n_joints())) {
  integration.resize(model.n_joints(), n_sensitivity);
}

std::vector<std::string> urdf_mesh_files(const std::string& urdf_text) {
  std::string messages;
  const urdf::ModelInterfaceSharedPtr model = parse_urdf_quietly(urdf_text, messages);
  std::vector<std::string> out;
  if (!model) return out;
  for (const auto& [name, link] : model->links_) {
    for (const auto& col : link->collision_array) {
      if (!col->geometry || col->geometry->type != urdf::Geometry::MESH) continue;
      const std::string& f = static_cast<const urdf::Mesh&>(*col->geometry).filename;
      if (std::find(out.begin(), out.end(), f) == out.end()) out.push_back(f);
    }
  }
  return out;
}

RobotModel RobotModel::from_urdf(const std::string& urdf_text, const std::string& source_name,
                                 const Eigen::Isometry3d& X_BaseRoot, BaseModel base,
                                 const std::map<std::string, double>& locked, const UrdfMeshes& meshes) {
  std::string urdf_messages;
  const urdf::ModelInterfaceSharedPtr urdf_model = parse_urdf_quietly(urdf_text, urdf_messages);
  if (!urdf_model)
    throw RobotModelError(source_name + ": not a valid URDF (urdfdom: " +
                          (urdf_messages.empty() ? std::string("could not parse it") : urdf_messages) + ")");
  const urdf::LinkConstSharedPtr root = urdf_model->getRoot();
  if (!root) throw RobotModelError(source_name + ": URDF has no root link");
  for (const auto& [name, value] : locked) {
    const urdf::JointConstSharedPtr j = urdf_model->getJoint(name);
    if (!j || j->type == urdf::Joint::FIXED)
      throw RobotModelError(source_name + ": locked joint '" + name + "' is not a movable joint of the URDF");
    if (!std::isfinite(value)) throw RobotModelError(source_name + ": locked joint '" + name + "': value must be finite");
    if (j->type != urdf::Joint::CONTINUOUS && j->limits && (value < j->limits->lower || value > j->limits->upper)) {
      std::ostringstream os;
      os << source_name << ": locked joint '" << name << "' value " << value << " is outside its limits ["
         << j->limits->lower << ", " << j->limits->upper << "]";
      throw RobotModelError(os.str());
    }
  }

  Builder b;
  b.source = source_name;
  b.locked = &locked;
  b.meshes = &meshes;
  RobotBody root_body;
  root_body.name = root->name;
  root_body.X_PJ = X_BaseRoot;
  b.bodies.push_back(root_body);
  b.visit(*root, 0, Eigen::Isometry3d::Identity());
  if (b.joints.empty()) throw RobotModelError(source_name + ": URDF has no revolute or prismatic joint");

  if (base.type == BaseType::kFreeFloating) {
    if (!(base.inertia.mass > 0)) throw RobotModelError(source_name + ": free-floating base needs mass > 0");
    const double min_eig =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(base.inertia.I_com).eigenvalues().minCoeff();
    if (!(min_eig > 0))
      throw RobotModelError(source_name + ": free-floating base inertia must be positive definite");
  }

  RobotModel m;
  m.name_ = urdf_model->getName();
  m.bodies_ = std::move(b.bodies);
  m.joints_ = std::move(b.joints);
  m.frames_ = std::move(b.frames);
  m.mesh_fits_ = std::move(b.mesh_fits);
  m.base_ = std::move(base);
  m.supports_.resize(m.bodies_.size());
  for (std::size_t k = 1; k < m.bodies_.size(); ++k) {
    m.supports_[k] = m.supports_[m.bodies_[k].parent];
    m.supports_[k].push_back(m.bodies_[k].joint);
  }
  return m;
}

int RobotModel::body_index(const std::string& name) const {
  for (int k = 0; k < n_bodies(); ++k)
    if (bodies_[k].name == name) return k;
  return -1;
}
int RobotModel::joint_index(const std::string& name) const {
  for (int j = 0; j < n_joints(); ++j)
    if (joints_[j].name == name) return j;
  return -1;
}
int RobotModel::frame_index(const std::string& name) const {
  for (std::size_t f = 0; f < frames_.size(); ++f)
    if (frames_[f].name == name) return static_cast<int>(f);
  return -1;
}
int RobotModel::body_of_link(const std::string& link) const {
  for (int k = 0; k < n_bodies(); ++k)
    for (const auto& l : bodies_[k].links)
      if (l == link) return k;
  return -1;
}

int RobotModel::add_frame(const std::string& name, const std::string& parent_frame,
                          const Eigen::Isometry3d& X_ParentNew) {
  const int parent = frame_index(parent_frame);
  if (parent < 0) throw RobotModelError("add_frame '" + name + "': unknown parent frame '" + parent_frame + "'");
  if (frame_index(name) >= 0) throw RobotModelError("add_frame: frame '" + name + "' already exists");
  frames_.push_back({name, frames_[parent].body, frames_[parent].X_BF * X_ParentNew});
  return static_cast<int>(frames_.size()) - 1;
}

Eigen::VectorXd RobotModel::lower_limits() const {
  Eigen::VectorXd v(n_joints());
  for (int j = 0; j < n_joints(); ++j) v[j] = joints_[j].lower;
  return v;
}
Eigen::VectorXd RobotModel::upper_limits() const {
  Eigen::VectorXd v(n_joints());
  for (int j = 0; j < n_joints(); ++j) v[j] = joints_[j].upper;
  return v;
}
Eigen::VectorXd RobotModel::velocity_limits() const {
  Eigen::VectorXd v(n_joints());
  for (int j = 0; j < n_joints(); ++j) v[j] = joints_[j].velocity_limit;
  return v;
}
double RobotModel::total_mass() const {
  double m = base_.inertia.mass;
  for (const auto& b : bodies_) m += b.inertia.mass;
  return m;
}

void RobotModel::forward_kinematics(const Eigen::Isometry3d& X_WBase,
                                    const Eigen::Ref<const Eigen::VectorXd>& q, RobotData& data) const {
  check_size("forward_kinematics q", q.size(), n_joints());
  check_size("forward_kinematics data", static_cast<Eigen::Index>(data.X_WB.size()), n_bodies());
  data.X_WBase = X_WBase;
  data.X_WB[0] = X_WBase * bodies_[0].X_PJ;
  for (int k = 1; k < n_bodies(); ++k) {
    const RobotBody& b = bodies_[k];
    const RobotJoint& j = joints_[b.joint];
    const Eigen::Isometry3d X_WJ = data.X_WB[b.parent] * b.X_PJ;
    data.X_WB[k] = X_WJ * joint_motion(j, q[b.joint]);
    // Both motions leave the axis fixed in J, so J's axis in W is the child's.
    data.axis_W.col(b.joint) = X_WJ.linear() * j.axis_J;
    data.p_WJ.col(b.joint) = X_WJ.translation();
  }
}

Eigen::Isometry3d RobotModel::frame_pose(int frame, const RobotData& data) const {
  if (frame < 0 || frame >= static_cast<int>(frames_.size()))
    throw std::out_of_range("frame_pose: frame index " + std::to_string(frame));
  return data.X_WB[frames_[frame].body] * frames_[frame].X_BF;
}

void RobotModel::point_jacobian(int body, const Eigen::Vector3d& p_W, const RobotData& data,
                                Eigen::Ref<Matrix6Xd> J) const {
  if (body < 0 || body >= n_bodies()) throw std::out_of_range("point_jacobian: body " + std::to_string(body));
  check_size("point_jacobian J cols", J.cols(), n_joints());
  J.setZero();
  for (const int j : supports_[body]) {
    const Eigen::Vector3d a = data.axis_W.col(j);
    if (joints_[j].type == JointType::kRevolute) {
      J.block<3, 1>(0, j) = a.cross(p_W - data.p_WJ.col(j));
      J.block<3, 1>(3, j) = a;
    } else {
      J.block<3, 1>(0, j) = a;
    }
  }
}

const std::vector<int>& RobotModel::supporting_joints(int body) const {
  if (body < 0 || body >= n_bodies()) throw std::out_of_range("supporting_joints: body " + std::to_string(body));
  return supports_[body];
}

Matrix6d RobotModel::base_point_jacobian(const Eigen::Vector3d& p_W, const Eigen::Vector3d& p_WBase) {
  Matrix6d A = Matrix6d::Identity();
  A.block<3, 3>(0, 3) = -skew(p_W - p_WBase);
  return A;
}

namespace {

// data.M_B (every body's spatial inertia at the Base origin) and
// data.H_b = the base's + the sum of M_B, after forward_kinematics.
void body_inertias(const RobotModel& model, RobotData& data) {
  const Eigen::Vector3d p_b = data.X_WBase.translation();
  const RigidInertia& base = model.base().inertia;
  const Eigen::Matrix3d R_b = data.X_WBase.linear();
  data.H_b = spatial_inertia(base.mass, data.X_WBase * base.p_BBcm - p_b, R_b * base.I_com * R_b.transpose());
  for (int k = 0; k < model.n_bodies(); ++k) {
    const RigidInertia& in = model.bodies()[k].inertia;
    if (in.mass <= 0 && in.I_com.isZero(0)) {  // massless link: contributes nothing
      data.M_B[k].setZero();
      continue;
    }
    const Eigen::Matrix3d R = data.X_WB[k].linear();
    data.M_B[k] = spatial_inertia(in.mass, data.X_WB[k] * in.p_BBcm - p_b, R * in.I_com * R.transpose());
    data.H_b += data.M_B[k];
  }
}

// What the base twist needs, without H_m: body_inertias, then per joint j
// (child body k) its unit twist S_j (data.S_J), the subtree inertia M_sub(k)
// and H_bm's column j = M_sub(k) S_j, the subtree's momentum when joint j
// alone moves at unit rate (composite-rigid-body form of system_inertia's
// Jacobian sum; equal up to round-off).
void base_inertia(const RobotModel& model, RobotData& data) {
  body_inertias(model, data);
  const Eigen::Vector3d p_b = data.X_WBase.translation();
  const auto& bodies = model.bodies();
  for (int k = 1; k < model.n_bodies(); ++k) {
    const int j = bodies[k].joint;
    const Eigen::Vector3d a = data.axis_W.col(j);
    if (model.joints()[j].type == JointType::kRevolute) {
      // A point at the Base origin turning about the axis through p_WJ: v = (p_WJ - p_b) x a.
      data.S_J.col(j) << (data.p_WJ.col(j) - p_b).cross(a), a;
    } else {
      data.S_J.col(j) << a, Eigen::Vector3d::Zero();
    }
    data.M_sub[k] = data.M_B[k];
  }
  // Children come after their parents: accumulate the subtrees leaves first.
  for (int k = model.n_bodies() - 1; k >= 1; --k) {
    const int p = bodies[k].parent;
    if (p >= 1) data.M_sub[p] += data.M_sub[k];  // the root's subtree (the whole arm) is not needed
  }
  for (int k = 1; k < model.n_bodies(); ++k) {
    const int j = bodies[k].joint;
    data.H_bm.col(j) = data.M_sub[k] * data.S_J.col(j);
  }
}

}  // namespace

void RobotModel::system_inertia(RobotData& data) const {
  const Eigen::Vector3d p_b = data.X_WBase.translation();
  data.H_bm.setZero();
  data.H_m.setZero();
  body_inertias(*this, data);
  for (int k = 1; k < n_bodies(); ++k) {  // the root body is rigid with the base: no joint columns
    const RigidInertia& in = bodies_[k].inertia;
    if (in.mass <= 0 && in.I_com.isZero(0)) continue;  // massless link: contributes nothing
    const Eigen::Matrix3d R = data.X_WB[k].linear();
    const Eigen::Vector3d c_W = data.X_WB[k] * in.p_BBcm;
    const Eigen::Matrix3d I_W = R * in.I_com * R.transpose();
    point_jacobian(k, c_W, data, data.J_scratch);
    const auto Jv = data.J_scratch.topRows<3>();
    const auto Jw = data.J_scratch.bottomRows<3>();
    const Eigen::Matrix3d S = skew(c_W - p_b);
    data.H_bm.topRows<3>().noalias() += in.mass * Jv;
    data.H_bm.bottomRows<3>().noalias() += in.mass * S * Jv;
    data.H_bm.bottomRows<3>().noalias() += I_W * Jw;
    data.H_m.noalias() += in.mass * Jv.transpose() * Jv;
    // Column by column: Jw^T I_W Jw as one expression would evaluate Jw^T I_W
    // into a heap temporary.
    for (int c = 0; c < n_joints(); ++c) {
      const Eigen::Vector3d IJ = I_W * Jw.col(c);
      data.H_m.col(c).noalias() += Jw.transpose() * IJ;
    }
  }
}

Vector6d RobotModel::base_twist_local(const Eigen::Ref<const Eigen::VectorXd>& q,
                                      const Eigen::Ref<const Eigen::VectorXd>& qdot, RobotData& data) const {
  check_size("base_twist qdot", qdot.size(), n_joints());
  if (base_.type == BaseType::kFixed) return Vector6d::Zero();
  forward_kinematics(Eigen::Isometry3d::Identity(), q, data);
  base_inertia(*this, data);
  data.H_b_ldlt.compute(data.H_b);
  // H_b is positive definite (base mass > 0 and inertia SPD are checked on
  // load), so the LDLT solve is well posed.
  Vector6d rhs = -(data.H_bm * qdot);
  return data.H_b_ldlt.solve(rhs);
}

Vector6d RobotModel::base_twist(const Eigen::Isometry3d& X_WBase, const Eigen::Ref<const Eigen::VectorXd>& q,
                                const Eigen::Ref<const Eigen::VectorXd>& qdot, RobotData& data) const {
  const Vector6d nu = base_twist_local(q, qdot, data);
  Vector6d out;
  out.head<3>() = X_WBase.linear() * nu.head<3>();
  out.tail<3>() = X_WBase.linear() * nu.tail<3>();
  return out;
}

Vector6d RobotModel::base_twist_local_derivatives(const Eigen::Ref<const Eigen::VectorXd>& q,
                                                  const Eigen::Ref<const Eigen::VectorXd>& qdot,
                                                  RobotData& data, Eigen::Ref<Matrix6Xd> d_dq,
                                                  Eigen::Ref<Matrix6Xd> d_dqdot) const {
  check_size("base_twist_local_derivatives q", q.size(), n_joints());
  check_size("base_twist_local_derivatives d_dq", d_dq.cols(), n_joints());
  check_size("base_twist_local_derivatives d_dqdot", d_dqdot.cols(), n_joints());
  if (base_.type == BaseType::kFixed) {
    d_dq.setZero();
    d_dqdot.setZero();
    return Vector6d::Zero();
  }
  const Vector6d nu = base_twist_local(q, qdot, data);
  d_dqdot = data.H_bm;
  data.H_b_ldlt.solveInPlace(d_dqdot);
  d_dqdot = -d_dqdot;

  // d/dq.  Total momentum about the Base origin, h = sum_i M_i V_i over all
  // bodies (base and root included), is H_b nu + H_bm qdot = 0.  Differentiate
  // at fixed nu and qdot: turning joint j by dq moves the bodies of its
  // subtree rigidly with the twist S_j dq, so (Featherstone's rates of carried
  // quantities) dM_i = (S_j x* M_i - M_i S_j x) dq and
  // dV_i = S_j x (V_i - V_p) dq, p = the parent body of joint j (the twists
  // of joints below j turn with the subtree; S_j x S_j = 0).  Summing over the
  // subtree, the M_i S_j x V_i terms cancel:
  //   dh/dq_j = S_j x* h_sub(j) - M_sub(j) (S_j x V_p),
  // with h_sub, M_sub the subtree's momentum and inertia; S_j itself does not
  // depend on q_j.  Then H_b dnu/dq_j = -dh/dq_j.  O(n_bodies) after the
  // nominal twist, instead of 2 n_joints more twist evaluations.
  // S_J and M_sub come from base_twist_local (base_inertia).
  data.V_B.col(0) = nu;  // the root body is rigid with the base
  for (int k = 1; k < n_bodies(); ++k) {
    const RobotBody& b = bodies_[k];
    data.V_B.col(k) = data.V_B.col(b.parent) + data.S_J.col(b.joint) * qdot[b.joint];
    data.h_sub.col(k) = data.M_B[k] * data.V_B.col(k);
  }
  for (int k = n_bodies() - 1; k >= 1; --k) {
    const int p = bodies_[k].parent;
    if (p >= 1) data.h_sub.col(p) += data.h_sub.col(k);
  }
  for (int k = 1; k < n_bodies(); ++k) {
    const RobotBody& b = bodies_[k];
    const Vector6d S_j = data.S_J.col(b.joint);
    d_dq.col(b.joint) = cross_force(S_j, data.h_sub.col(k)) -
                        data.M_sub[k] * cross_motion(S_j, data.V_B.col(b.parent));
  }
  data.H_b_ldlt.solveInPlace(d_dq);
  d_dq = -d_dq;
  return nu;
}

Vector6d RobotModel::momentum(const Eigen::Isometry3d& X_WBase, const Vector6d& nu_W,
                              const Eigen::Ref<const Eigen::VectorXd>& q,
                              const Eigen::Ref<const Eigen::VectorXd>& qdot, RobotData& data) const {
  check_size("momentum qdot", qdot.size(), n_joints());
  forward_kinematics(X_WBase, q, data);
  system_inertia(data);
  // Rows of H_b, H_bm give [P; L about the base origin].
  Vector6d h = data.H_b * nu_W + data.H_bm * qdot;
  h.tail<3>() += X_WBase.translation().cross(h.head<3>());
  return h;
}

Eigen::Vector3d RobotModel::center_of_mass(const Eigen::Isometry3d& X_WBase,
                                           const Eigen::Ref<const Eigen::VectorXd>& q, RobotData& data) const {
  forward_kinematics(X_WBase, q, data);
  Eigen::Vector3d sum = base_.inertia.mass * (X_WBase * base_.inertia.p_BBcm);
  double m = base_.inertia.mass;
  for (int k = 0; k < n_bodies(); ++k) {
    sum += bodies_[k].inertia.mass * (data.X_WB[k] * bodies_[k].inertia.p_BBcm);
    m += bodies_[k].inertia.mass;
  }
  if (!(m > 0)) throw std::logic_error("center_of_mass: the system has no mass");
  return sum / m;
}

namespace {

using Vector7d = Eigen::Matrix<double, 7, 1>;

// q4 = (qw, qx, qy, qz).  q (x) (0, w) = L(w) q4.
Eigen::Matrix4d quat_rate_matrix(const Eigen::Vector3d& w) {
  Eigen::Matrix4d L;
  L << 0, -w.x(), -w.y(), -w.z(),
       w.x(), 0, w.z(), -w.y(),
       w.y(), -w.z(), 0, w.x(),
       w.z(), w.y(), -w.x(), 0;
  return L;
}

Eigen::Matrix3d rotation_of(const Eigen::Vector4d& q4) {
  // The RK4 stages leave the unit sphere by O((h w)^2); the rotation uses the
  // normalised quaternion (|q4| ~ 1, never near zero).
  return Eigen::Quaterniond(q4[0], q4[1], q4[2], q4[3]).normalized().toRotationMatrix();
}

// State (p, q4) and, optionally, its sensitivity S (7 x m).
struct BaseOde {
  // d/dt of (p, q4) for base-frame twist nu.
  static Vector7d rate(const Vector7d& x, const Vector6d& nu) {
    Vector7d d;
    const Eigen::Vector4d q4 = x.tail<4>();
    d.head<3>() = rotation_of(q4) * nu.head<3>();
    d.tail<4>() = 0.5 * quat_rate_matrix(nu.tail<3>()) * q4;
    return d;
  }
  // K = d/dt of S = f_x S + f_nu U, U = dnu/dz (6 x m); K is presized (7 x m).
  static void sens_rate(const Vector7d& x, const Vector6d& nu, const Eigen::MatrixXd& S,
                        const Eigen::MatrixXd& U, Eigen::MatrixXd& K) {
    const Eigen::Vector4d q4 = x.tail<4>();
    const double n = q4.norm();
    const Eigen::Vector4d qh = q4 / n;
    const double w0 = qh[0];
    const Eigen::Vector3d u = qh.tail<3>();
    const Eigen::Vector3d v = nu.head<3>();
    // d(R(qh) v)/d qh for R v = v + 2 w0 u x v + 2 u x (u x v), valid on the unit sphere
    // (the projection N below keeps only tangent directions).
    Eigen::Matrix<double, 3, 4> D;
    D.col(0) = 2 * u.cross(v);
    D.rightCols<3>() = -2 * w0 * skew(v) +
                       2 * (u.dot(v) * Eigen::Matrix3d::Identity() + u * v.transpose() - 2 * v * u.transpose());
    const Eigen::Matrix4d N = (Eigen::Matrix4d::Identity() - qh * qh.transpose()) / n;
    // f_x = [0 DN; 0 L/2] (the rate does not depend on p), f_nu = [R 0; 0 F]:
    // only the nonzero blocks are multiplied.
    const Eigen::Matrix<double, 3, 4> DN = D * N;
    const Eigen::Matrix4d L_half = 0.5 * quat_rate_matrix(nu.tail<3>());
    const Eigen::Matrix3d R = rotation_of(q4);
    // d(L(w) q4)/dw = [-qv^T; qw I + [qv]x] (unnormalised q4, as in rate()).
    Eigen::Matrix<double, 4, 3> F;
    F.row(0) = -0.5 * q4.tail<3>().transpose();
    F.bottomRows<3>() = 0.5 * (q4[0] * Eigen::Matrix3d::Identity() + skew(q4.tail<3>()));
    K.topRows<3>().noalias() = DN * S.bottomRows<4>();
    K.topRows<3>().noalias() += R * U.topRows<3>();
    K.bottomRows<4>().noalias() = L_half * S.bottomRows<4>();
    K.bottomRows<4>().noalias() += F * U.bottomRows<3>();
  }
};

// twist_at(t, U): nu at t and, if U != nullptr, dnu/dz into *U (6 x m).  A
// template parameter rather than a std::function, whose captures could allocate.
// w: the sensitivity workspace, sized for m (nullptr for the plain integration).
template <class TwistAt>
void integrate_core(const BasePose& initial, const TwistAt& twist_at, BaseIntegrationScratch* w,
                    const std::vector<double>& t_via, int substeps, std::vector<BasePose>& out,
                    std::vector<Eigen::MatrixXd>* d_out) {
  if (substeps < 1) throw std::invalid_argument("integrate_base: substeps must be >= 1");
  if (t_via.empty()) throw std::invalid_argument("integrate_base: t_via is empty");
  for (std::size_t k = 1; k < t_via.size(); ++k)
    if (!(t_via[k] >= t_via[k - 1])) throw std::invalid_argument("integrate_base: t_via must be non-decreasing");
  const bool sens = w != nullptr;
  out.resize(t_via.size());
  if (sens) {
    d_out->resize(t_via.size());
    for (Eigen::MatrixXd& D : *d_out) D.resize(7, w->m);  // no-op when already 7 x m
    (*d_out)[0].setZero();
    w->S.setZero();
  }
  Vector7d x;
  const Eigen::Quaterniond q0 = initial.q_WBase.normalized();
  x << initial.p_W, q0.w(), q0.x(), q0.y(), q0.z();
  out[0] = initial;
  out[0].q_WBase = q0;
  Vector6d nu_a = twist_at(t_via[0], sens ? &w->U_a : nullptr);
  for (std::size_t k = 0; k + 1 < t_via.size(); ++k) {
    const double h = (t_via[k + 1] - t_via[k]) / substeps;
    for (int s = 0; s < substeps; ++s) {
      const double t = t_via[k] + s * h;
      // nu depends on t only (not on the base state): the two middle RK4
      // stages share one evaluation and each step's end starts the next.
      const Vector6d nu_mid = twist_at(t + 0.5 * h, sens ? &w->U_mid : nullptr);
      const Vector6d nu_b = twist_at(s + 1 == substeps ? t_via[k + 1] : t + h, sens ? &w->U_b : nullptr);
      const Vector7d k1 = BaseOde::rate(x, nu_a);
      const Vector7d x2 = x + 0.5 * h * k1;
      const Vector7d k2 = BaseOde::rate(x2, nu_mid);
      const Vector7d x3 = x + 0.5 * h * k2;
      const Vector7d k3 = BaseOde::rate(x3, nu_mid);
      const Vector7d x4 = x + h * k3;
      const Vector7d k4 = BaseOde::rate(x4, nu_b);
      if (sens) {
        BaseOde::sens_rate(x, nu_a, w->S, w->U_a, w->K1);
        w->S_stage = w->S + 0.5 * h * w->K1;
        BaseOde::sens_rate(x2, nu_mid, w->S_stage, w->U_mid, w->K2);
        w->S_stage = w->S + 0.5 * h * w->K2;
        BaseOde::sens_rate(x3, nu_mid, w->S_stage, w->U_mid, w->K3);
        w->S_stage = w->S + h * w->K3;
        BaseOde::sens_rate(x4, nu_b, w->S_stage, w->U_b, w->K4);
        w->S += (h / 6) * (w->K1 + 2 * w->K2 + 2 * w->K3 + w->K4);
      }
      x += (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4);
      // Renormalise the quaternion (and project its sensitivity the same way,
      // so S stays the exact derivative of the discrete map).
      const Eigen::Vector4d q4 = x.tail<4>();
      const double n = q4.norm();
      const Eigen::Vector4d qh = q4 / n;
      if (sens) {
        const Eigen::Matrix4d P = (Eigen::Matrix4d::Identity() - qh * qh.transpose()) / n;
        // Through S_stage: the product must not alias S.
        w->S_stage.bottomRows<4>().noalias() = P * w->S.bottomRows<4>();
        w->S.bottomRows<4>() = w->S_stage.bottomRows<4>();
      }
      x.tail<4>() = qh;
      nu_a = nu_b;
      if (sens) w->U_a.swap(w->U_b);  // U_b is overwritten by the next step's end
    }
    out[k + 1].p_W = x.head<3>();
    out[k + 1].q_WBase = Eigen::Quaterniond(x[3], x[4], x[5], x[6]);
    if (sens) (*d_out)[k + 1] = w->S;
  }
}

}  // namespace

Eigen::Matrix<double, 7, 1> base_pose_rate(const BasePose& pose, const Vector6d& nu_local) {
  Vector7d x;
  const Eigen::Quaterniond q = pose.q_WBase.normalized();
  x << pose.p_W, q.w(), q.x(), q.y(), q.z();
  return BaseOde::rate(x, nu_local);
}

void integrate_base(const RobotModel& model, RobotData& data, const BasePose& initial,
                    const JointTrajectoryFn& trajectory, const std::vector<double>& t_via, int substeps,
                    std::vector<BasePose>& out) {
  BaseIntegrationScratch& w = data.integration;
  check_size("integrate_base data", w.q.size(), model.n_joints());
  const bool fixed = model.base_type() == BaseType::kFixed;
  const auto twist_at = [&](double t, Eigen::MatrixXd*) -> Vector6d {
    if (fixed) return Vector6d::Zero();
    trajectory(t, w.q, w.qdot);
    return model.base_twist_local(w.q, w.qdot, data);
  };
  integrate_core(initial, twist_at, nullptr, t_via, substeps, out, nullptr);
}

namespace {
// The set-up both sensitivity integrators share: m checked, the workspace sized for m.
BaseIntegrationScratch& sensitivity_scratch(const RobotModel& model, RobotData& data, int m) {
  if (m < 0) throw std::invalid_argument("integrate_base_with_sensitivity: m < 0");
  BaseIntegrationScratch& w = data.integration;
  check_size("integrate_base_with_sensitivity data", w.q.size(), model.n_joints());
  if (w.m != m) w.resize(model.n_joints(), m);  // allocates once per new m (see robot.h)
  return w;
}
}  // namespace

void integrate_base_with_sensitivity(const RobotModel& model, RobotData& data, const BasePose& initial,
                                     const JointTrajectorySensitivityFn& trajectory, int m,
                                     const std::vector<double>& t_via, int substeps, std::vector<BasePose>& out,
                                     std::vector<Eigen::MatrixXd>& d_out) {
  BaseIntegrationScratch& w = sensitivity_scratch(model, data, m);
  const bool fixed = model.base_type() == BaseType::kFixed;
  const auto twist_at = [&](double t, Eigen::MatrixXd* U) -> Vector6d {
    if (fixed) {
      U->setZero();
      return Vector6d::Zero();
    }
    trajectory(t, w.q, w.qdot, w.dq_dz, w.dqdot_dz);
    const Vector6d nu = model.base_twist_local_derivatives(w.q, w.qdot, data, w.nu_dq, w.nu_dqdot);
    U->noalias() = w.nu_dq * w.dq_dz;
    U->noalias() += w.nu_dqdot * w.dqdot_dz;
    return nu;
  };
  integrate_core(initial, twist_at, &w, t_via, substeps, out, &d_out);
}

void integrate_base_with_sensitivity(const RobotModel& model, RobotData& data, const BasePose& initial,
                                     const JointTrajectoryFn& trajectory, const TwistSensitivityChainFn& chain,
                                     int m, const std::vector<double>& t_via, int substeps,
                                     std::vector<BasePose>& out, std::vector<Eigen::MatrixXd>& d_out) {
  BaseIntegrationScratch& w = sensitivity_scratch(model, data, m);
  const bool fixed = model.base_type() == BaseType::kFixed;
  const auto twist_at = [&](double t, Eigen::MatrixXd* U) -> Vector6d {
    if (fixed) {
      U->setZero();
      return Vector6d::Zero();
    }
    trajectory(t, w.q, w.qdot);
    const Vector6d nu = model.base_twist_local_derivatives(w.q, w.qdot, data, w.nu_dq, w.nu_dqdot);
    chain(t, w.nu_dq, w.nu_dqdot, *U);
    return nu;
  };
  integrate_core(initial, twist_at, &w, t_via, substeps, out, &d_out);
}

}  // namespace trajlut
