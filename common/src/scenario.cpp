#include "trajlut/common/scenario.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <Eigen/Eigenvalues>

#include <yaml-cpp/yaml.h>

namespace trajlut {
namespace {

// Every YAML access goes through a Field: it knows its YAML path and the
// file, so each error names both.
class Field {
 public:
  Field(const std::string& file, const YAML::Node& node, std::string path)
      : file_(&file), node_(node), path_(std::move(path)) {}

  const std::string& path() const { return path_; }
  const YAML::Node& node() const { return node_; }
  bool defined() const { return node_.IsDefined() && !node_.IsNull(); }

  [[noreturn]] void fail(const std::string& what) const {
    std::string where = what;
    if (node_.IsDefined() && node_.Mark().line >= 0)
      where += " (line " + std::to_string(node_.Mark().line + 1) + ")";
    throw ScenarioError(*file_, path_, where);
  }

  Field child(const std::string& key) const {
    if (!node_.IsMap()) fail("expected a map");
    return Field(*file_, node_[key], path_.empty() ? key : path_ + "." + key);
  }
  // The error for a missing field names the field itself (its full path),
  // with the line of the enclosing map.
  Field required(const std::string& key) const {
    Field f = child(key);
    if (!f.defined()) {
      std::string what = "missing required field";
      if (node_.Mark().line >= 0) what += " (in the map at line " + std::to_string(node_.Mark().line + 1) + ")";
      throw ScenarioError(*file_, f.path(), what);
    }
    return f;
  }
  Field item(std::size_t i) const { return Field(*file_, node_[i], path_ + "[" + std::to_string(i) + "]"); }

  // Rejects keys outside `allowed` (catches typos, which would otherwise be silently ignored).
  void only_keys(std::initializer_list<const char*> allowed) const {
    if (!node_.IsMap()) fail("expected a map");
    for (const auto& kv : node_) {
      const std::string key = kv.first.as<std::string>();
      if (std::none_of(allowed.begin(), allowed.end(), [&key](const char* a) { return key == a; })) {
        std::string list;
        for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        Field(*file_, kv.first, path_.empty() ? key : path_ + "." + key)
            .fail("unknown field '" + key + "' (expected one of: " + list + ")");
      }
    }
  }

  double as_double() const {
    if (!node_.IsScalar()) fail("expected a number");
    try {
      const double v = node_.as<double>();
      if (!std::isfinite(v)) fail("expected a finite number");
      return v;
    } catch (const YAML::Exception&) {
      fail("expected a number, got '" + node_.Scalar() + "'");
    }
  }
  int as_int() const {
    if (!node_.IsScalar()) fail("expected an integer");
    try {
      return node_.as<int>();
    } catch (const YAML::Exception&) {
      fail("expected an integer, got '" + node_.Scalar() + "'");
    }
  }
  std::string as_string() const {
    if (!node_.IsScalar()) fail("expected a string");
    return node_.Scalar();
  }
  std::vector<double> as_doubles(int expected_size = -1) const {
    if (!node_.IsSequence()) fail("expected a list of numbers");
    if (expected_size >= 0 && static_cast<int>(node_.size()) != expected_size)
      fail("expected " + std::to_string(expected_size) + " numbers, got " + std::to_string(node_.size()));
    std::vector<double> out;
    for (std::size_t i = 0; i < node_.size(); ++i) out.push_back(item(i).as_double());
    return out;
  }
  Eigen::Vector3d as_vec3() const {
    const auto v = as_doubles(3);
    return {v[0], v[1], v[2]};
  }
  // A string or a list of strings.
  std::vector<std::string> as_names() const {
    if (node_.IsScalar()) return {node_.Scalar()};
    if (!node_.IsSequence() || node_.size() == 0) fail("expected a name or a non-empty list of names");
    std::vector<std::string> out;
    for (std::size_t i = 0; i < node_.size(); ++i) out.push_back(item(i).as_string());
    return out;
  }

  double positive(const std::string& key) const {
    const Field f = required(key);
    const double v = f.as_double();
    if (!(v > 0)) f.fail("must be > 0 (got " + f.node().Scalar() + ")");
    return v;
  }
  double non_negative(const std::string& key) const {
    const Field f = required(key);
    const double v = f.as_double();
    if (!(v >= 0)) f.fail("must be >= 0 (got " + f.node().Scalar() + ")");
    return v;
  }
  double optional_double(const std::string& key, double fallback) const {
    const Field f = child(key);
    return f.defined() ? f.as_double() : fallback;
  }

 private:
  const std::string* file_;
  YAML::Node node_;
  std::string path_;
};

// The fields xyz and rpy of a map, both optional (identity); the caller checks the map's keys.
Eigen::Isometry3d pose_fields(const Field& f) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const Field xyz = f.child("xyz");
  const Field rpy = f.child("rpy");
  if (xyz.defined()) X.translation() = xyz.as_vec3();
  if (rpy.defined()) {
    const Eigen::Vector3d r = rpy.as_vec3();
    X.linear() = rotation_from_rpy(r.x(), r.y(), r.z());
  }
  return X;
}

// {xyz: [..], rpy: [..]}, both optional (identity).
Eigen::Isometry3d parse_pose(const Field& f) {
  if (!f.defined()) return Eigen::Isometry3d::Identity();
  f.only_keys({"xyz", "rpy"});
  return pose_fields(f);
}

// Inertia {ixx, iyy, izz, ixy?, ixz?, iyz?} about the COM: positive definite
// and physically realisable (principal moments obey the triangle inequality).
Eigen::Matrix3d parse_inertia(const Field& f) {
  f.only_keys({"ixx", "iyy", "izz", "ixy", "ixz", "iyz"});
  const double ixx = f.required("ixx").as_double(), iyy = f.required("iyy").as_double(),
               izz = f.required("izz").as_double();
  const double ixy = f.optional_double("ixy", 0), ixz = f.optional_double("ixz", 0), iyz = f.optional_double("iyz", 0);
  Eigen::Matrix3d I;
  I << ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz;
  const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I).eigenvalues();  // ascending
  if (!(ev[0] > 0)) {
    std::ostringstream os;
    os << "inertia must be positive definite (eigenvalues " << ev.transpose() << ")";
    f.fail(os.str());
  }
  // 1e-9 relative: tolerates rounding in a thin plate's exactly-degenerate case (ev0 + ev1 == ev2).
  if (ev[0] + ev[1] < ev[2] * (1 - 1e-9)) {
    std::ostringstream os;
    os << "inertia is not physically realisable: principal moments " << ev.transpose()
       << " violate the triangle inequality";
    f.fail(os.str());
  }
  return I;
}

// - {name, type: sphere|box|capsule|cylinder, radius, length, size, xyz, rpy}
CollisionShape parse_shape(const Field& f, const std::string& default_name) {
  f.only_keys({"name", "type", "radius", "length", "size", "xyz", "rpy"});
  CollisionShape s;
  const Field name = f.child("name");
  s.name = name.defined() ? name.as_string() : default_name;
  if (s.name.empty() || s.name.find('/') != std::string::npos) name.fail("shape name must be non-empty and contain no '/'");
  const Field type = f.required("type");
  const std::string t = type.as_string();
  s.X_BG = pose_fields(f);
  auto forbid = [&f, &t](const char* key) {
    if (f.child(key).defined()) f.child(key).fail("not a field of a " + t);
  };
  if (t == "sphere") {
    s.type = collision::ShapeType::kSphere;
    s.radius = f.positive("radius");
    forbid("length");
    forbid("size");
  } else if (t == "box") {
    s.type = collision::ShapeType::kObb;
    const Field size = f.required("size");
    const Eigen::Vector3d d = size.as_vec3();
    if (!(d.minCoeff() > 0)) size.fail("box size must be > 0 in every axis");
    s.half = 0.5 * d;
    forbid("radius");
    forbid("length");
  } else if (t == "capsule" || t == "cylinder") {
    // capsule: segment length between the cap centres along z; cylinder: the
    // enclosing capsule (same radius, segment = the cylinder's length).
    s.type = collision::ShapeType::kCapsule;
    s.radius = f.positive("radius");
    s.half_length = 0.5 * f.non_negative("length");
    s.exact = t == "capsule";
    forbid("size");
  } else {
    type.fail("unknown shape type '" + t + "' (expected sphere, box, capsule or cylinder)");
  }
  return s;
}

std::vector<CollisionShape> parse_shapes(const Field& f, const std::string& prefix) {
  std::vector<CollisionShape> out;
  if (!f.defined()) return out;
  if (!f.node().IsSequence()) f.fail("expected a list of shapes");
  for (std::size_t i = 0; i < f.node().size(); ++i) {
    const Field item = f.item(i);
    CollisionShape s = parse_shape(item, prefix + "#" + std::to_string(i));
    for (const auto& o : out)
      if (o.name == s.name) item.child("name").fail("duplicate shape name '" + s.name + "'");
    out.push_back(s);
  }
  return out;
}

const std::vector<std::string>& parameter_names() {
  static const std::vector<std::string> names = {"x",  "y",  "z",  "vx", "vy", "vz",
                                                 "rx", "ry", "rz", "wx", "wy", "wz"};
  return names;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// Components of the initial state as the 12 named parameters.
std::vector<double> state_to_params(const TargetInitialState& s) {
  const Eigen::Vector3d r = rotation_vector_from_quaternion(s.q_WB);
  return {s.p_W.x(), s.p_W.y(), s.p_W.z(), s.v_W.x(), s.v_W.y(), s.v_W.z(),
          r.x(),     r.y(),     r.z(),     s.w_B.x(), s.w_B.y(), s.w_B.z()};
}
TargetInitialState params_to_state(const std::vector<double>& p) {
  TargetInitialState s;
  s.p_W = {p[0], p[1], p[2]};
  s.v_W = {p[3], p[4], p[5]};
  s.q_WB = quaternion_from_rotation_vector({p[6], p[7], p[8]});
  s.w_B = {p[9], p[10], p[11]};
  return s;
}

// Geometry layout of a scenario's collision model (see ScenarioCollision).
struct GeometryTable {
  std::vector<int> body;               // per geometry
  std::vector<std::string> name;       // per geometry
  std::vector<const CollisionShape*> shape;
  std::vector<std::string> robot_link; // per geometry: URDF link ("" for base/target)
  int base_body = -1, target_body = -1;
};

GeometryTable geometry_table(const Scenario& sc) {
  GeometryTable g;
  const RobotModel& robot = sc.robot;
  for (int k = 0; k < robot.n_bodies(); ++k) {
    const RobotBody& b = robot.bodies()[k];
    for (std::size_t i = 0; i < b.shapes.size(); ++i) {
      const std::string& link = b.links[b.link_of_shape[i]];
      g.body.push_back(k);
      g.name.push_back(link + "/" + b.shapes[i].name);
      g.shape.push_back(&b.shapes[i]);
      g.robot_link.push_back(link);
    }
  }
  g.base_body = robot.n_bodies();
  g.target_body = robot.n_bodies() + 1;
  for (const auto& s : robot.base().shapes) {
    g.body.push_back(g.base_body);
    g.name.push_back("base/" + s.name);
    g.shape.push_back(&s);
    g.robot_link.push_back("");
  }
  for (const auto& s : sc.target.shapes) {
    g.body.push_back(g.target_body);
    g.name.push_back("target/" + s.name);
    g.shape.push_back(&s);
    g.robot_link.push_back("");
  }
  return g;
}

// Group name -> geometry indices; empty string in `error` when resolved.
std::vector<int> resolve_group(const Scenario& sc, const GeometryTable& g, const std::string& group,
                               std::string& error) {
  std::vector<int> out;
  error.clear();
  const int n = static_cast<int>(g.body.size());
  if (group == "arm") {
    for (int i = 0; i < n; ++i)
      if (g.body[i] < g.base_body) out.push_back(i);
    if (out.empty()) error = "the arm has no collision shapes";
  } else if (group == "base") {
    for (int i = 0; i < n; ++i)
      if (g.body[i] == g.base_body) out.push_back(i);
    if (out.empty()) error = "the base has no collision shapes (base.shapes)";
  } else if (group == "target") {
    for (int i = 0; i < n; ++i)
      if (g.body[i] == g.target_body) out.push_back(i);
    if (out.empty()) error = "the target has no collision shapes (target.shapes)";
  } else if (group.rfind("target/", 0) == 0 || group.rfind("base/", 0) == 0) {
    const bool target = group[0] == 't';
    for (int i = 0; i < n; ++i)
      if (g.name[i] == group) out.push_back(i);
    if (out.empty()) {
      std::vector<std::string> names;
      for (const auto& s : target ? sc.target.shapes : sc.robot.base().shapes)
        names.push_back((target ? "target/" : "base/") + s.name);
      error = std::string("unknown ") + (target ? "target" : "base") + " shape '" + group + "' (" +
              (target ? "target" : "base") + " shapes: " + (names.empty() ? std::string("none") : join(names)) + ")";
    }
  } else {
    if (sc.robot.body_of_link(group) < 0) {
      error = "unknown collision group '" + group +
              "' (expected a URDF link, arm, base, base/<shape>, target or target/<shape>)";
    } else {
      for (int i = 0; i < n; ++i)
        if (g.robot_link[i] == group) out.push_back(i);
      if (out.empty()) error = "URDF link '" + group + "' has no collision shapes";
    }
  }
  return out;
}

using PairSet = std::vector<std::pair<int, int>>;  // ordered (lo, hi), insertion order kept

void add_pairs(const std::vector<int>& A, const std::vector<int>& B, const GeometryTable& g, PairSet& pairs,
               std::set<std::pair<int, int>>& seen) {
  for (const int a : A)
    for (const int b : B) {
      // Same-body pairs have a constant distance: no constraint to enforce.
      if (g.body[a] == g.body[b]) continue;
      const std::pair<int, int> key{std::min(a, b), std::max(a, b)};
      if (seen.insert(key).second) pairs.push_back(key);
    }
}

std::string read_file(const std::string& path, const std::string& yaml_path, const std::string& field) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(yaml_path, field, "cannot read file '" + path + "'");
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

std::string resolve_relative(const std::string& yaml_path, const std::string& ref) {
  if (!ref.empty() && ref[0] == '/') return ref;
  const std::size_t slash = yaml_path.find_last_of('/');
  return slash == std::string::npos ? ref : yaml_path.substr(0, slash + 1) + ref;
}

// yaml-cpp keeps both entries of a repeated key and node[key] finds the
// first: a repeated key is refused, naming its path and both lines.
void refuse_duplicate_keys(const std::string& file, const YAML::Node& node, const std::string& path) {
  if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i)
      refuse_duplicate_keys(file, node[i], path + "[" + std::to_string(i) + "]");
  } else if (node.IsMap()) {
    std::map<std::string, int> line_of;
    for (const auto& kv : node) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("(non-scalar key)");
      const std::string sub = path.empty() ? key : path + "." + key;
      const int line = kv.first.Mark().line + 1;
      const auto [it, fresh] = line_of.emplace(key, line);
      if (!fresh)
        throw ScenarioError(file, sub,
                            "duplicate key (lines " + std::to_string(it->second) + " and " + std::to_string(line) + ")");
      refuse_duplicate_keys(file, kv.second, sub);
    }
  }
}

// A URDF mesh filename as a path: file:// stripped (package:// is kept, and
// does not resolve: ROS package paths are not searched).
std::string mesh_path(const std::string& filename) {
  return filename.rfind("file://", 0) == 0 ? filename.substr(7) : filename;
}
// The source's key of a mesh file (the URDF's own key is its YAML path, without this prefix).
std::string mesh_file_key(const std::string& filename) { return "mesh:" + filename; }

// robot.mesh_fit: {shape: capsule | box | spheres, spheres: N}.
MeshFitSettings parse_mesh_fit(const Field& f) {
  MeshFitSettings out;
  if (!f.defined()) return out;
  f.only_keys({"shape", "spheres"});
  const Field shape = f.required("shape");
  const std::string t = shape.as_string();
  if (t == "capsule") {
    out.shape = MeshFitShape::kCapsule;
  } else if (t == "box") {
    out.shape = MeshFitShape::kBox;
  } else if (t == "spheres") {
    out.shape = MeshFitShape::kSpheres;
  } else {
    shape.fail("unknown mesh fit '" + t + "' (expected capsule, box or spheres)");
  }
  const Field n = f.child("spheres");
  if (n.defined()) {
    if (out.shape != MeshFitShape::kSpheres) n.fail("only a spheres fit has a sphere count");
    out.spheres = n.as_int();
    if (out.spheres < 1 || out.spheres > kMaxMeshSpheres)
      n.fail("must be in [1, " + std::to_string(kMaxMeshSpheres) + "] spheres per mesh");
  }
  return out;
}

YAML::Node parse_yaml(const std::string& file, const std::string& text) {
  try {
    const YAML::Node root = YAML::Load(text);
    if (!root.IsMap()) throw ScenarioError(file, "(top level)", "expected a YAML map");
    refuse_duplicate_keys(file, root, "");
    return root;
  } catch (const YAML::ParserException& e) {
    throw ScenarioError(file, "(syntax)", std::string("YAML syntax error: ") + e.what());
  }
}

// The base block; X_BaseRoot: the robot's mount on the base.
BaseModel parse_base(const Field& base, Scenario& sc, Eigen::Isometry3d& X_BaseRoot) {
  base.only_keys({"type", "pose", "mount", "mass", "com", "inertia", "shapes"});
  BaseModel bm;
  const Field btype = base.required("type");
  const std::string bt = btype.as_string();
  if (bt == "fixed") {
    bm.type = BaseType::kFixed;
  } else if (bt == "free_floating") {
    bm.type = BaseType::kFreeFloating;
  } else {
    btype.fail("unknown base type '" + bt + "' (expected fixed or free_floating)");
  }
  if (bm.type == BaseType::kFreeFloating || base.child("mass").defined()) bm.inertia.mass = base.positive("mass");
  if (base.child("com").defined()) bm.inertia.p_BBcm = base.child("com").as_vec3();
  if (bm.type == BaseType::kFreeFloating || base.child("inertia").defined())
    bm.inertia.I_com = parse_inertia(base.required("inertia"));
  bm.shapes = parse_shapes(base.child("shapes"), "base");
  sc.base_pose = BasePose::from_isometry(parse_pose(base.child("pose")));
  X_BaseRoot = parse_pose(base.child("mount"));
  return bm;
}

// The robot block: the URDF (from the source's files) and the gripper frame.
void parse_robot(const Field& robot, const ScenarioSource& source, const Eigen::Isometry3d& X_BaseRoot,
                 const BaseModel& bm, Scenario& sc) {
  robot.only_keys({"urdf", "gripper", "locked", "mesh_fit"});
  const Field urdf = robot.required("urdf");
  const std::string urdf_ref = urdf.as_string();
  const auto file_it = source.files.find(urdf_ref);
  if (file_it == source.files.end()) urdf.fail("file '" + urdf_ref + "' is not in the scenario source");
  std::map<std::string, double> locked;
  const Field lf = robot.child("locked");
  if (lf.defined()) {
    if (!lf.node().IsMap()) lf.fail("expected a map {joint name: value}");
    for (const auto& kv : lf.node()) {
      const std::string name = kv.first.as<std::string>();
      locked[name] = lf.child(name).as_double();
    }
  }
  UrdfMeshes meshes;
  meshes.fit = parse_mesh_fit(robot.child("mesh_fit"));
  meshes.read = [&source](const std::string& filename) -> std::string {
    const auto it = source.files.find(mesh_file_key(filename));
    if (it == source.files.end())
      throw std::runtime_error("cannot read mesh file '" + filename +
                               "' (paths are relative to the URDF's directory; package:// is not resolved)");
    return it->second;
  };
  try {
    sc.robot =
        RobotModel::from_urdf(file_it->second, resolve_relative(source.path, urdf_ref), X_BaseRoot, bm, locked, meshes);
  } catch (const RobotModelError& e) {
    (std::string(e.what()).find("locked joint '") != std::string::npos ? lf : urdf).fail(e.what());
  }
  const Field gripper = robot.required("gripper");
  gripper.only_keys({"link", "xyz", "rpy"});
  const Field glink = gripper.required("link");
  const std::string gl = glink.as_string();
  if (sc.robot.frame_index(gl) < 0) glink.fail("unknown URDF link '" + gl + "'");
  const Eigen::Isometry3d X_LG = pose_fields(gripper);
  if (sc.robot.frame_index("trajlut_gripper") >= 0) glink.fail("the URDF may not define a link named trajlut_gripper");
  sc.gripper_frame = sc.robot.add_frame("trajlut_gripper", gl, X_LG);
  if (sc.robot.frames()[sc.gripper_frame].body == 0)
    glink.fail("gripper link '" + gl + "' does not move with any joint");
}

void parse_motion(const Field& motion, Scenario& sc) {
  motion.only_keys({"type", "gravity"});
  const Field mtype = motion.required("type");
  const std::string mt = mtype.as_string();
  if (mt == "tumbling") {
    sc.motion.type = MotionType::kTumbling;
    if (motion.child("gravity").defined()) motion.child("gravity").fail("a tumbling target has no gravity (use type: ballistic)");
  } else if (mt == "ballistic") {
    sc.motion.type = MotionType::kBallistic;
    sc.motion.gravity_W = motion.required("gravity").as_vec3();
  } else {
    mtype.fail("unknown motion type '" + mt + "' (expected tumbling or ballistic)");
  }
}

void parse_initial_state(const Field& init, Scenario& sc) {
  init.only_keys({"position", "rotation_vector", "velocity", "angular_velocity"});
  sc.nominal_initial.p_W = init.required("position").as_vec3();
  sc.nominal_initial.q_WB = quaternion_from_rotation_vector(
      init.child("rotation_vector").defined() ? init.child("rotation_vector").as_vec3() : Eigen::Vector3d::Zero());
  sc.nominal_initial.v_W = init.child("velocity").defined() ? init.child("velocity").as_vec3() : Eigen::Vector3d::Zero();
  sc.nominal_initial.w_B =
      init.child("angular_velocity").defined() ? init.child("angular_velocity").as_vec3() : Eigen::Vector3d::Zero();
}

// The target block: body, grasp frame, motion and nominal initial state.
void parse_target(const Field& target, Scenario& sc) {
  target.only_keys({"name", "mass", "inertia", "shapes", "grasp", "motion", "initial_state"});
  sc.target.name = target.child("name").defined() ? target.child("name").as_string() : "target";
  sc.target.mass = target.positive("mass");
  sc.target.I_B = parse_inertia(target.required("inertia"));
  sc.target.shapes = parse_shapes(target.required("shapes"), "target");
  if (sc.target.shapes.empty()) target.required("shapes").fail("the target needs at least one collision shape");
  const Field grasp = target.required("grasp");
  grasp.only_keys({"xyz", "rpy", "feature"});
  sc.target.X_BG = pose_fields(grasp);
  if (grasp.child("feature").defined()) {
    const Field feat = grasp.child("feature");
    sc.target.grasp_feature = feat.as_string();
    if (sc.target.shape_index(sc.target.grasp_feature) < 0)
      feat.fail("unknown target shape '" + sc.target.grasp_feature + "'");
  }
  parse_motion(target.required("motion"), sc);
  parse_initial_state(target.required("initial_state"), sc);
}

// One task-space axis; `axes`: the axes before it, `cells`: their product of sizes (updated).
GridAxis parse_axis(const Field& ax, const std::vector<GridAxis>& axes, std::int64_t& cells) {
  ax.only_keys({"param", "lo", "hi", "n"});
  GridAxis a;
  const Field pname = ax.required("param");
  a.name = pname.as_string();
  const auto& names = parameter_names();
  if (std::find(names.begin(), names.end(), a.name) == names.end())
    pname.fail("unknown parameter '" + a.name + "' (expected one of: " + join(names) + ")");
  for (const auto& other : axes)
    if (other.name == a.name) pname.fail("parameter '" + a.name + "' appears on two axes");
  a.lo = ax.required("lo").as_double();
  a.hi = ax.required("hi").as_double();
  const Field nf = ax.required("n");
  a.n = nf.as_int();
  if (a.n < 1) nf.fail("n must be >= 1 (got " + std::to_string(a.n) + ")");
  if (a.hi < a.lo) ax.child("hi").fail("empty range: hi < lo");
  if (a.n > 1 && !(a.hi > a.lo)) ax.child("hi").fail("n > 1 needs hi > lo (a zero-width range repeats one cell)");
  if (a.n == 1 && a.hi != a.lo) nf.fail("n == 1 needs lo == hi (one grid point at lo)");
  // 1e12 cells: far beyond any table; keeps n_cells() within int64 with margin.
  if (static_cast<double>(cells) * a.n > 1e12) nf.fail("the grid has more than 1e12 cells");
  cells *= a.n;
  return a;
}

std::string format_number(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

void parse_task_space(const Field& ts, Scenario& sc) {
  if (!ts.node().IsSequence() || ts.node().size() == 0) ts.fail("expected a non-empty list of axes");
  std::int64_t cells = 1;
  // An axis replaces its component of target.initial_state in every cell, so the initial
  // state's value there is the nominal point and must lie on the axis: one outside its range is
  // a conflict the user did not mean (the value would never be used), refused here.
  const std::vector<double> nominal = state_to_params(sc.nominal_initial);
  const auto& names = parameter_names();
  for (std::size_t i = 0; i < ts.node().size(); ++i) {
    sc.axes.push_back(parse_axis(ts.item(i), sc.axes, cells));
    const GridAxis& a = sc.axes.back();
    const double v = nominal[static_cast<std::size_t>(std::find(names.begin(), names.end(), a.name) - names.begin())];
    // 1e-6 relative: the axis bounds and the initial state are often written with different
    // numbers of decimals (an n = 1 axis pinned at a value printed to 6 digits).
    const double slack = 1e-6 * std::max({1.0, std::abs(a.lo), std::abs(a.hi)});
    if (v < a.lo - slack || v > a.hi + slack) {
      ts.item(i).fail("axis '" + a.name + "' replaces target.initial_state's " + a.name + " = " + format_number(v) +
                      " in every cell, and that value lies outside the axis range [" + format_number(a.lo) + ", " +
                      format_number(a.hi) + "]: put it inside the range (it is the nominal point) or drop the axis");
    }
  }
}

// An integer field in [lowest, highest]; `what` names its unit in the message.
int int_in_range(const Field& parent, const std::string& key, int lowest, int highest, const std::string& what) {
  const Field f = parent.required(key);
  const int v = f.as_int();
  if (v < lowest || v > highest)
    f.fail("must be in [" + std::to_string(lowest) + ", " + std::to_string(highest) + "] " + what + " (got " +
           std::to_string(v) + ")");
  return v;
}

// q0: a list in joint order, or a map {joint name: value} naming every planned joint.
void parse_q0(const Field& q0, Scenario& sc) {
  const RobotModel& robot = sc.robot;
  const int n = robot.n_joints();
  std::vector<std::string> names;
  for (const auto& jt : robot.joints()) names.push_back(jt.name);
  sc.q0 = Eigen::VectorXd::Zero(n);
  std::vector<Field> value_field;
  if (q0.node().IsMap()) {
    for (const auto& kv : q0.node()) {
      const std::string name = kv.first.as<std::string>();
      if (robot.joint_index(name) < 0)
        q0.child(name).fail("unknown or locked joint '" + name + "' (planned joints: " + join(names) + ")");
    }
    for (int j = 0; j < n; ++j) {
      value_field.push_back(q0.required(names[j]));
      sc.q0[j] = value_field.back().as_double();
    }
  } else {
    if (!q0.node().IsSequence() || static_cast<int>(q0.node().size()) != n)
      q0.fail("expected " + std::to_string(n) + " values, one per planned joint in this order: " + join(names) +
              " (or a map {joint: value})" +
              (q0.node().IsSequence() ? ", got " + std::to_string(q0.node().size()) : std::string()));
    for (int j = 0; j < n; ++j) {
      value_field.push_back(q0.item(static_cast<std::size_t>(j)));
      sc.q0[j] = value_field.back().as_double();
    }
  }
  for (int j = 0; j < n; ++j) {
    const RobotJoint& jt = robot.joints()[j];
    if (sc.q0[j] < jt.lower || sc.q0[j] > jt.upper) {
      std::ostringstream os;
      os << "joint '" << jt.name << "' value " << sc.q0[j] << " is outside its limits [" << jt.lower << ", "
         << jt.upper << "]";
      value_field[j].fail(os.str());
    }
  }
}

// The problem block: start configuration, spline size, duration range, tolerances, weights.
void parse_problem(const Field& pr, const BaseModel& bm, Scenario& sc) {
  pr.only_keys({"q0", "via_points", "control_points", "T_min", "T_max", "tolerances", "grasp", "weights"});
  parse_q0(pr.required("q0"), sc);
  sc.n_via = int_in_range(pr, "via_points", 2, kMaxViaPoints, "via points (t = 0 and t = T included)");
  // The cubic B-spline has control_points + 2 points and needs at least 4.
  sc.n_ctrl = int_in_range(pr, "control_points", 2, kMaxControlPoints, "free control points per joint");
  sc.T_min = pr.positive("T_min");
  sc.T_max = pr.positive("T_max");
  if (!(sc.T_min < sc.T_max)) pr.child("T_max").fail("T_max must be > T_min");
  // The target's motion is tabulated up to T_max at a fixed step: memory grows with T_max.
  if (sc.T_max > kMaxDuration)
    pr.child("T_max").fail("must be <= " + format_number(kMaxDuration) + " s (the target motion is tabulated up to T_max)");
  const Field tol = pr.required("tolerances");
  tol.only_keys({"position", "orientation", "velocity"});
  sc.tolerances.position = tol.positive("position");
  sc.tolerances.orientation = tol.positive("orientation");
  // The orientation row is sin(angle): monotonic only below pi/2.
  if (!(sc.tolerances.orientation < kMaxOrientationTolerance))
    tol.child("orientation").fail("must be < " + format_number(kMaxOrientationTolerance) + " rad");
  sc.tolerances.velocity = tol.positive("velocity");
  const Field grasp = pr.child("grasp");
  if (grasp.defined()) {
    grasp.only_keys({"form", "tolerances"});
    const Field form = grasp.child("form");
    if (form.defined()) {
      const std::string f = form.as_string();
      if (f == "full_pose") {
        sc.grasp.form = GraspForm::kFullPose;
      } else if (f == "approach_axis") {
        sc.grasp.form = GraspForm::kApproachAxis;
      } else if (f == "position") {
        sc.grasp.form = GraspForm::kPosition;
      } else {
        form.fail("unknown grasp form '" + f + "' (expected full_pose, approach_axis or position)");
      }
    }
    // A position-only grasp has no orientation rows to hold as equalities: slack by default.
    sc.grasp.slack = sc.grasp.form == GraspForm::kPosition;
    const Field mode = grasp.child("tolerances");
    if (mode.defined()) {
      const std::string m = mode.as_string();
      if (m != "threshold" && m != "slack") mode.fail("expected threshold or slack (got '" + m + "')");
      if (m == "threshold" && sc.grasp.form == GraspForm::kPosition)
        mode.fail("a position-only grasp takes slack tolerances (its orientation rows would be empty equalities)");
      sc.grasp.slack = m == "slack";
    }
  }
  const Field w = pr.required("weights");
  w.only_keys({"joint_acceleration", "base_attitude"});
  sc.weights.joint_acceleration = w.non_negative("joint_acceleration");
  if (w.child("base_attitude").defined()) {
    sc.weights.base_attitude = w.non_negative("base_attitude");
    if (bm.type == BaseType::kFixed && sc.weights.base_attitude != 0)
      w.child("base_attitude").fail("a fixed base has no attitude disturbance: leave it out or set 0");
  }
}

void parse_solver(const Field& so, Scenario& sc) {
  so.only_keys({"max_evaluations", "ftol_rel", "xtol_rel", "starts"});
  sc.solver.max_evaluations = int_in_range(so, "max_evaluations", 1, kMaxEvaluations, "evaluations per start");
  sc.solver.ftol_rel = so.non_negative("ftol_rel");
  sc.solver.xtol_rel = so.non_negative("xtol_rel");
  sc.solver.starts = int_in_range(so, "starts", 1, kMaxStarts, "starts per cell");
}

// A collision entry's group names (a or b) and their geometry indices.
std::pair<std::vector<std::string>, std::vector<int>> resolve_groups(const Field& f, const Scenario& sc,
                                                                     const GeometryTable& g) {
  const auto names = f.as_names();
  std::vector<int> out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    std::string err;
    const auto ids = resolve_group(sc, g, names[i], err);
    if (!err.empty()) (f.node().IsSequence() ? f.item(i) : f).fail(err);
    out.insert(out.end(), ids.begin(), ids.end());
  }
  return std::make_pair(names, out);
}

// The collision block: margin, the checked pairs and their exemptions (each
// exemption on pairs that collision.pairs checks).
void parse_collision(const Field& col, Scenario& sc) {
  col.only_keys({"safety_margin", "pairs", "exemptions"});
  sc.safety_margin = col.non_negative("safety_margin");
  const GeometryTable g = geometry_table(sc);
  PairSet pairs;
  std::set<std::pair<int, int>> seen;
  const Field cp = col.required("pairs");
  if (!cp.node().IsSequence() || cp.node().size() == 0) cp.fail("expected a non-empty list of {a, b} entries");
  for (std::size_t i = 0; i < cp.node().size(); ++i) {
    const Field e = cp.item(i);
    e.only_keys({"a", "b"});
    const auto A = resolve_groups(e.required("a"), sc, g);
    const auto B = resolve_groups(e.required("b"), sc, g);
    std::set<std::pair<int, int>> local;
    PairSet local_pairs;
    add_pairs(A.second, B.second, g, local_pairs, local);
    if (local_pairs.empty()) e.fail("every geometry pair of this entry lies on a single body: nothing to check");
    add_pairs(A.second, B.second, g, pairs, seen);
    sc.collision_pairs.push_back({A.first, B.first});
  }
  const Field ex = col.child("exemptions");
  if (!ex.defined()) return;
  if (!ex.node().IsSequence()) ex.fail("expected a list of {a, b, after} entries");
  for (std::size_t i = 0; i < ex.node().size(); ++i) {
    const Field e = ex.item(i);
    e.only_keys({"a", "b", "after"});
    const auto A = resolve_groups(e.required("a"), sc, g);
    const auto B = resolve_groups(e.required("b"), sc, g);
    const Field after = e.required("after");
    const double frac = after.as_double();
    if (!(frac > 0 && frac <= 1)) after.fail("must be in (0, 1] (fraction of T)");
    PairSet ep;
    std::set<std::pair<int, int>> es;
    add_pairs(A.second, B.second, g, ep, es);
    if (ep.empty()) e.fail("every geometry pair of this exemption lies on a single body");
    for (const auto& p : ep)
      if (!seen.count(p))
        e.fail("exempts " + g.name[p.first] + " vs " + g.name[p.second] + ", which collision.pairs does not check");
    sc.collision_exemptions.push_back({A.first, B.first, frac});
  }
}

}  // namespace

Scenario parse_scenario(const ScenarioSource& source) {
  const std::string& file = source.path;
  const YAML::Node root = parse_yaml(file, source.yaml);
  const Field top(file, root, "");
  top.only_keys({"name", "robot", "base", "target", "task_space", "collision", "problem", "solver"});
  Scenario sc;
  sc.source_path = file;
  sc.name = top.required("name").as_string();
  Eigen::Isometry3d X_BaseRoot = Eigen::Isometry3d::Identity();
  const BaseModel bm = parse_base(top.required("base"), sc, X_BaseRoot);
  parse_robot(top.required("robot"), source, X_BaseRoot, bm, sc);
  parse_target(top.required("target"), sc);
  parse_task_space(top.required("task_space"), sc);
  parse_problem(top.required("problem"), bm, sc);
  parse_solver(top.required("solver"), sc);
  parse_collision(top.required("collision"), sc);
  return sc;
}


double grasp_angle_error(GraspForm form, const Eigen::Matrix3d& R_WE, const Eigen::Matrix3d& R_WG) {
  switch (form) {
    case GraspForm::kPosition:
      return 0;
    case GraspForm::kApproachAxis: {
      const Eigen::Vector3d z_E = R_WE.col(2), z_G = R_WG.col(2);
      return std::atan2(z_E.cross(z_G).norm(), z_E.dot(z_G));
    }
    case GraspForm::kFullPose:
    default:
      return rotation_vector_from_quaternion(Eigen::Quaterniond(R_WE.transpose() * R_WG)).norm();
  }
}

ScenarioError::ScenarioError(const std::string& file, const std::string& field, const std::string& what)
    : std::runtime_error(file + ": " + field + ": " + what), file_(file), field_(field) {}

double GridAxis::value(int i) const {
  if (i < 0 || i >= n) throw std::out_of_range("GridAxis " + name + ": index " + std::to_string(i));
  return n == 1 ? lo : lo + (hi - lo) * static_cast<double>(i) / (n - 1);
}

ScenarioSource read_scenario_source(const std::string& path) {
  ScenarioSource src;
  src.path = path;
  src.yaml = read_file(path, path, "(file)");
  const YAML::Node root = parse_yaml(path, src.yaml);
  const Field top(src.path, root, "");
  const Field urdf = top.required("robot").required("urdf");
  const std::string ref = urdf.as_string();
  src.files[ref] = read_file(resolve_relative(path, ref), path, urdf.path());
  // Meshes travel too, keyed by the filename as the URDF writes it; one that
  // cannot be read is left out and reported, naming its link, by the parse.
  const std::string urdf_path = resolve_relative(path, ref);
  for (const std::string& mesh : urdf_mesh_files(src.files[ref])) {
    std::ifstream in(resolve_relative(urdf_path, mesh_path(mesh)), std::ios::binary);
    if (!in) continue;
    std::ostringstream os;
    os << in.rdbuf();
    src.files[mesh_file_key(mesh)] = os.str();
  }
  return src;
}

Scenario load_scenario(const std::string& path) { return parse_scenario(read_scenario_source(path)); }

std::int64_t Scenario::n_cells() const {
  std::int64_t n = 1;
  for (const auto& a : axes) n *= a.n;
  return n;
}

std::vector<int> Scenario::cell_indices(std::int64_t id) const {
  if (id < 0 || id >= n_cells()) throw std::out_of_range("cell id " + std::to_string(id) + " outside [0, n_cells)");
  std::vector<int> idx(axes.size());
  for (std::size_t k = axes.size(); k-- > 0;) {
    idx[k] = static_cast<int>(id % axes[k].n);
    id /= axes[k].n;
  }
  return idx;
}

std::vector<double> Scenario::cell_params(std::int64_t id) const {
  const auto idx = cell_indices(id);
  std::vector<double> p(axes.size());
  for (std::size_t k = 0; k < axes.size(); ++k) p[k] = axes[k].value(idx[k]);
  return p;
}

std::int64_t Scenario::cell_id(const std::vector<int>& indices) const {
  if (indices.size() != axes.size())
    throw std::out_of_range("cell_id: " + std::to_string(indices.size()) + " indices for " +
                            std::to_string(axes.size()) + " axes");
  std::int64_t id = 0;
  for (std::size_t k = 0; k < axes.size(); ++k) {
    if (indices[k] < 0 || indices[k] >= axes[k].n)
      throw std::out_of_range("cell_id: index " + std::to_string(indices[k]) + " outside axis " + axes[k].name);
    id = id * axes[k].n + indices[k];
  }
  return id;
}

TargetInitialState Scenario::target_initial_state(const std::vector<double>& params) const {
  if (params.size() != axes.size())
    throw std::invalid_argument("target_initial_state: " + std::to_string(params.size()) + " values for " +
                                std::to_string(axes.size()) + " axes");
  std::vector<double> full = state_to_params(nominal_initial);
  const auto& names = parameter_names();
  for (std::size_t k = 0; k < axes.size(); ++k) {
    const auto it = std::find(names.begin(), names.end(), axes[k].name);
    full[static_cast<std::size_t>(it - names.begin())] = params[k];
  }
  TargetInitialState s = params_to_state(full);
  // Keep the nominal attitude exactly unless an r-axis overrides it (the
  // log/exp round trip is exact only to ~1e-16).
  bool attitude_axis = false;
  for (const auto& a : axes) attitude_axis |= a.name[0] == 'r';
  if (!attitude_axis) s.q_WB = nominal_initial.q_WB;
  return s;
}

std::vector<double> Scenario::params_from_assignments(const std::vector<std::string>& assignments) const {
  std::vector<double> p(axes.size());
  std::vector<bool> given(axes.size(), false);
  for (const auto& s : assignments) {
    const std::size_t eq = s.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("parameter '" + s + "': expected name=value");
    const std::string name = s.substr(0, eq);
    std::size_t k = 0;
    while (k < axes.size() && axes[k].name != name) ++k;
    if (k == axes.size()) {
      std::vector<std::string> names;
      for (const auto& a : axes) names.push_back(a.name);
      throw std::invalid_argument("parameter '" + name + "' is not an axis of this scenario (axes: " + join(names) + ")");
    }
    if (given[k]) throw std::invalid_argument("parameter '" + name + "' given twice");
    const std::string value = s.substr(eq + 1);
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != value.size() || !std::isfinite(v))
      throw std::invalid_argument("parameter '" + name + "': '" + value + "' is not a number");
    p[k] = v;
    given[k] = true;
  }
  for (std::size_t k = 0; k < axes.size(); ++k)
    if (!given[k]) throw std::invalid_argument("parameter '" + axes[k].name + "' is missing");
  return p;
}

ScenarioCollision Scenario::collision() const {
  const GeometryTable g = geometry_table(*this);
  ScenarioCollision out;
  out.base_body = g.base_body;
  out.target_body = g.target_body;
  out.model.n_bodies = robot.n_bodies() + 2;
  out.geometry_names = g.name;
  for (std::size_t i = 0; i < g.body.size(); ++i) {
    const CollisionShape& s = *g.shape[i];
    collision::GeometrySpec spec{};
    spec.type = s.type;
    spec.body = g.body[i];
    spec.X_BG = to_collision_pose(s.X_BG);
    spec.radius = s.radius;
    spec.half_length = s.half_length;
    spec.half = {s.half.x(), s.half.y(), s.half.z()};
    out.model.geometries.push_back(spec);
  }
  // Resolution cannot fail here: parse_scenario validated every name.
  auto resolve = [&](const std::vector<std::string>& names) {
    std::vector<int> ids;
    for (const auto& n : names) {
      std::string err;
      const auto r = resolve_group(*this, g, n, err);
      if (!err.empty()) throw std::logic_error("Scenario::collision: " + err);
      ids.insert(ids.end(), r.begin(), r.end());
    }
    return ids;
  };
  PairSet pairs;
  std::set<std::pair<int, int>> seen;
  for (const auto& p : collision_pairs) add_pairs(resolve(p.a), resolve(p.b), g, pairs, seen);
  out.model.pairs = pairs;
  out.enforce_until.assign(pairs.size(), 1.0);
  for (const auto& e : collision_exemptions) {
    PairSet ep;
    std::set<std::pair<int, int>> es;
    add_pairs(resolve(e.a), resolve(e.b), g, ep, es);
    for (const auto& p : ep) {
      const auto it = std::find(pairs.begin(), pairs.end(), p);
      if (it == pairs.end()) throw std::logic_error("Scenario::collision: exemption without a pair");
      double& until = out.enforce_until[static_cast<std::size_t>(it - pairs.begin())];
      until = std::min(until, e.after);  // two exemptions on one pair: the earlier one wins
    }
  }
  return out;
}

void Scenario::fill_collision_poses(const RobotData& data, const Eigen::Isometry3d& X_WBase,
                                    const Eigen::Isometry3d& X_WTarget, collision::Pose<double>* out) const {
  const int nb = robot.n_bodies();
  if (static_cast<int>(data.X_WB.size()) != nb) throw std::invalid_argument("fill_collision_poses: data size");
  for (int k = 0; k < nb; ++k) out[k] = to_collision_pose(data.X_WB[k]);
  out[nb] = to_collision_pose(X_WBase);
  out[nb + 1] = to_collision_pose(X_WTarget);
}

}  // namespace trajlut
