#include "fit_command.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>

#include "exit_codes.h"
#include "trajlut/common/json.h"
#include "trajlut/common/robot.h"

namespace trajlut::cli {
namespace {

namespace fs = std::filesystem;

struct FitOptions {
  std::string urdf;
  std::string shape = "capsule";
  int spheres = 4;
  std::string out;
  std::vector<std::string> locks;  // JOINT=VALUE
};

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CliError(Exit::kNotFound, "cannot read " + path.string());
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

const char* type_name(collision::ShapeType t) {
  switch (t) {
    case collision::ShapeType::kSphere:
      return "sphere";
    case collision::ShapeType::kCapsule:
      return "capsule";
    default:
      return "box";
  }
}

// One primitive in its link's frame, in the scenario's shape notation
// (capsule length = segment between the cap centres; box size = full edges).
Json shape_json(const CollisionShape& s, const Eigen::Isometry3d& X_LG) {
  Json j;
  j["name"] = s.name;
  j["type"] = type_name(s.type);
  if (s.type == collision::ShapeType::kSphere || s.type == collision::ShapeType::kCapsule) j["radius"] = s.radius;
  if (s.type == collision::ShapeType::kCapsule) j["length"] = 2 * s.half_length;
  if (s.type == collision::ShapeType::kObb) j["size"] = {2 * s.half.x(), 2 * s.half.y(), 2 * s.half.z()};
  j["xyz"] = {X_LG.translation().x(), X_LG.translation().y(), X_LG.translation().z()};
  const Eigen::Quaterniond q(X_LG.linear());
  j["quaternion_wxyz"] = {q.w(), q.x(), q.y(), q.z()};
  return j;
}

void run_fit(const FitOptions& o) {
  UrdfMeshes meshes;
  if (o.shape == "capsule") {
    meshes.fit.shape = MeshFitShape::kCapsule;
  } else if (o.shape == "box") {
    meshes.fit.shape = MeshFitShape::kBox;
  } else if (o.shape == "spheres") {
    meshes.fit.shape = MeshFitShape::kSpheres;
  } else {
    throw CliError(Exit::kUsage, "--shape: expected capsule, box or spheres (got '" + o.shape + "')");
  }
  if (o.spheres < 1 || o.spheres > 64) throw CliError(Exit::kUsage, "--spheres: must be in [1, 64]");
  meshes.fit.spheres = o.spheres;
  const fs::path urdf_path(o.urdf);
  const fs::path dir = urdf_path.parent_path();
  meshes.read = [&dir](const std::string& filename) {
    const std::string path = filename.rfind("file://", 0) == 0 ? filename.substr(7) : filename;
    std::ifstream in(fs::path(path).is_absolute() ? fs::path(path) : dir / path, std::ios::binary);
    if (!in)
      throw std::runtime_error("cannot read mesh file '" + filename +
                               "' (paths are relative to the URDF's directory; package:// is not resolved)");
    std::ostringstream os;
    os << in.rdbuf();
    return os.str();
  };
  std::map<std::string, double> locked;
  for (const std::string& l : o.locks) {
    const std::size_t eq = l.find('=');
    std::size_t used = 0;
    double v = 0;
    try {
      v = eq == std::string::npos ? 0 : std::stod(l.substr(eq + 1), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (eq == std::string::npos || used == 0 || used != l.size() - eq - 1)
      throw CliError(Exit::kUsage, "--lock '" + l + "': expected JOINT=VALUE");
    locked[l.substr(0, eq)] = v;
  }
  RobotModel robot;
  try {
    robot = RobotModel::from_urdf(read_text(urdf_path), o.urdf, Eigen::Isometry3d::Identity(), {}, locked, meshes);
  } catch (const RobotModelError& e) {
    throw CliError(Exit::kUsage, e.what());
  }
  Json out;
  out["urdf"] = o.urdf;
  out["fit"] = o.shape;
  if (meshes.fit.shape == MeshFitShape::kSpheres) out["spheres"] = o.spheres;
  out["meshes"] = Json::array();
  std::printf("%-24s %-20s %8s %14s %14s %7s %12s\n", "link", "collision", "vertices", "mesh [m^3]", "fitted [m^3]",
              "ratio", "excess [m]");
  for (const MeshFitRecord& r : robot.mesh_fits()) {
    Json m;
    m["link"] = r.link;
    m["collision"] = r.collision;
    m["file"] = r.file;
    m["vertices"] = r.n_vertices;
    m["mesh_volume"] = r.mesh_volume;
    m["fitted_volume"] = r.fitted_volume;
    m["max_vertex_excess"] = r.max_excess;
    m["shapes"] = Json::array();
    const int body = robot.body_of_link(r.link);
    const Eigen::Isometry3d X_BL = robot.frames()[robot.frame_index(r.link)].X_BF;
    for (const auto& s : robot.bodies()[body].shapes)
      for (const auto& name : r.shapes)
        if (s.name == name) m["shapes"].push_back(shape_json(s, X_BL.inverse() * s.X_BG));
    out["meshes"].push_back(m);
    std::printf("%-24s %-20s %8d %14.6g %14.6g %7.3f %12.3g\n", r.link.c_str(), r.collision.c_str(), r.n_vertices,
                r.mesh_volume, r.fitted_volume, r.mesh_volume > 0 ? r.fitted_volume / r.mesh_volume : 0.0,
                r.max_excess);
  }
  if (robot.mesh_fits().empty()) std::printf("(the URDF has no mesh collisions)\n");
  if (!o.out.empty()) {
    std::ofstream f(o.out);
    f << out.dump(2) << '\n';
    if (!f) throw CliError(Exit::kRuntime, "cannot write " + o.out);
    std::printf("fitted model: %s\n", o.out.c_str());
  }
}

}  // namespace

void add_fit_command(CLI::App& app) {
  auto options = std::make_shared<FitOptions>();
  CLI::App* sub = app.add_subcommand("fit", "Fit collision primitives to a URDF's collision meshes");
  sub->add_option("urdf", options->urdf, "Robot description (URDF); mesh paths relative to its directory")
      ->required();
  sub->add_option("--shape", options->shape, "Fitted primitive: capsule, box or spheres")->capture_default_str();
  sub->add_option("--spheres", options->spheres, "Spheres per mesh (--shape spheres)")->capture_default_str();
  sub->add_option("--out,-o", options->out, "Write the fitted model (JSON, shapes in their link frames)");
  sub->add_option("--lock", options->locks,
                  "JOINT=VALUE: hold a joint (as robot.locked does), e.g. the leader of mimic fingers");
  sub->footer(
      "Prints per mesh: vertices, the mesh's enclosed volume, the fitted primitives' volume, their\n"
      "ratio and the largest vertex distance outside the fit (<= 0: every vertex inside).  A\n"
      "scenario chooses the same fit with robot.mesh_fit: {shape: capsule | box | spheres, spheres: N}.\n\n"
      "Examples:\n"
      "  trajlut fit robots/arm.urdf\n"
      "  trajlut fit robots/arm.urdf --shape spheres --spheres 6 --out arm-fit.json\n"
      "  trajlut fit robots/arm.urdf --lock finger_joint1=0.04\n");
  sub->callback([options] { run_fit(*options); });
}

}  // namespace trajlut::cli
