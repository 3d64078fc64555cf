#include "trajlut/common/mesh_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

namespace trajlut {
namespace {

// Principal axes of the vertices (columns, largest variance first), right-handed.
Eigen::Matrix3d principal_axes(const Mesh& mesh) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& v : mesh.vertices) mean += v;
  mean /= static_cast<double>(mesh.vertices.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& v : mesh.vertices) C += (v - mean) * (v - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  Eigen::Matrix3d R;
  R.col(0) = es.eigenvectors().col(2);
  R.col(1) = es.eigenvectors().col(1);
  R.col(2) = R.col(0).cross(R.col(1)).normalized();
  return R;
}

// Capsules and boxes are built along z: the principal frame with axis 0 -> z.
Eigen::Matrix3d z_along(const Eigen::Matrix3d& R) {
  Eigen::Matrix3d out;
  out.col(0) = R.col(1);
  out.col(1) = R.col(2);
  out.col(2) = R.col(0);
  return out;
}

// Relative inflation of fitted sizes: vertices on the surface stay inside
// despite the rounding of the fit.
constexpr double kInflate = 1e-9;

CollisionShape fit_box(const Mesh& mesh, const Eigen::Matrix3d& R, const std::string& name) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& v : mesh.vertices) {
    const Eigen::Vector3d p = R.transpose() * v;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  CollisionShape s;
  s.name = name;
  s.type = collision::ShapeType::kObb;
  s.X_BG.linear() = R;
  s.X_BG.translation() = R * (0.5 * (lo + hi));
  s.half = 0.5 * (hi - lo) * (1 + kInflate) + Eigen::Vector3d::Constant(kInflate);
  s.exact = false;
  return s;
}

// The capsule along R's z axis enclosing `points`: the radius is the largest
// distance from the axis (through the box centre of the cross-section), the
// segment the shortest one whose end caps still hold every point.
CollisionShape fit_capsule(const std::vector<Eigen::Vector3d>& points, const Eigen::Matrix3d& R,
                           const std::string& name) {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& v : points) {
    const Eigen::Vector3d p = R.transpose() * v;
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  const Eigen::Vector2d c = 0.5 * (lo + hi);
  double radius = 0;
  std::vector<std::pair<double, double>> tr;  // (axial, radial)
  for (const auto& v : points) {
    const Eigen::Vector3d p = R.transpose() * v;
    const double r = (p.head<2>() - c).norm();
    radius = std::max(radius, r);
    tr.emplace_back(p.z(), r);
  }
  double a = std::numeric_limits<double>::infinity(), b = -a;  // segment [a, b] on the axis
  for (const auto& [t, r] : tr) {
    const double reach = std::sqrt(std::max(0.0, radius * radius - r * r));
    a = std::min(a, t + reach);
    b = std::max(b, t - reach);
  }
  if (a > b) {
    // Shorter than wide: one sphere at the middle, grown to hold every point.
    a = b = 0.5 * (a + b);
    for (const auto& [t, r] : tr) radius = std::max(radius, std::hypot(t - a, r));
  }
  CollisionShape s;
  s.name = name;
  s.type = points.size() == 1 || a == b ? collision::ShapeType::kSphere : collision::ShapeType::kCapsule;
  s.X_BG.linear() = R;
  s.X_BG.translation() = R * Eigen::Vector3d(c.x(), c.y(), 0.5 * (a + b));
  s.radius = radius * (1 + kInflate) + kInflate;
  s.half_length = s.type == collision::ShapeType::kCapsule ? 0.5 * (b - a) : 0.0;
  s.exact = false;
  return s;
}

// k spheres over slabs along the principal axis; each sphere holds the
// vertices in its slab and the slab's crossings of every triangle edge.
std::vector<CollisionShape> fit_spheres(const Mesh& mesh, const Eigen::Matrix3d& R, int k, const std::string& name) {
  const Eigen::Vector3d u = R.col(0);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& v : mesh.vertices) {
    lo = std::min(lo, u.dot(v));
    hi = std::max(hi, u.dot(v));
  }
  const double w = (hi - lo) / k;
  std::vector<std::vector<Eigen::Vector3d>> slab(static_cast<std::size_t>(k));
  auto slab_of = [&](double t) { return std::clamp(static_cast<int>(std::floor((t - lo) / w)), 0, k - 1); };
  for (const auto& v : mesh.vertices) slab[static_cast<std::size_t>(w > 0 ? slab_of(u.dot(v)) : 0)].push_back(v);
  // Edges crossing slab boundaries: the crossing points belong to both slabs.
  for (const auto& tri : mesh.triangles) {
    for (int e = 0; e < 3 && w > 0; ++e) {
      const Eigen::Vector3d& p = mesh.vertices[tri[e]];
      const Eigen::Vector3d& q = mesh.vertices[tri[(e + 1) % 3]];
      const double tp = u.dot(p), tq = u.dot(q);
      for (int b = 1; b < k; ++b) {
        const double t = lo + b * w;
        if ((tp - t) * (tq - t) < 0) {
          const Eigen::Vector3d x = p + (q - p) * ((t - tp) / (tq - tp));
          slab[static_cast<std::size_t>(b - 1)].push_back(x);
          slab[static_cast<std::size_t>(b)].push_back(x);
        }
      }
    }
  }
  std::vector<CollisionShape> out;
  for (int i = 0; i < k; ++i) {
    const auto& pts = slab[static_cast<std::size_t>(i)];
    if (pts.empty()) continue;
    Eigen::Vector3d blo = pts.front(), bhi = pts.front();
    for (const auto& p : pts) {
      blo = blo.cwiseMin(p);
      bhi = bhi.cwiseMax(p);
    }
    const Eigen::Vector3d c = 0.5 * (blo + bhi);
    double r = 0;
    for (const auto& p : pts) r = std::max(r, (p - c).norm());
    CollisionShape s;
    s.name = name + "_" + std::to_string(out.size());
    s.type = collision::ShapeType::kSphere;
    s.X_BG.translation() = c;
    s.radius = r * (1 + kInflate) + kInflate;
    s.exact = false;
    out.push_back(s);
  }
  return out;
}

// Signed distance of p (in the shape's parent frame) outside the shape.
double excess(const CollisionShape& s, const Eigen::Vector3d& p_B) {
  const Eigen::Vector3d p = s.X_BG.inverse() * p_B;
  switch (s.type) {
    case collision::ShapeType::kSphere:
      return p.norm() - s.radius;
    case collision::ShapeType::kCapsule: {
      const double z = std::clamp(p.z(), -s.half_length, s.half_length);
      return (p - Eigen::Vector3d(0, 0, z)).norm() - s.radius;
    }
    default: {
      const Eigen::Vector3d d = p.cwiseAbs() - s.half;
      return d.cwiseMax(0.0).norm() + std::min(d.maxCoeff(), 0.0);
    }
  }
}

}  // namespace

Mesh read_mesh(const std::string& bytes, const std::string& file_name, const Eigen::Vector3d& scale) {
  const std::size_t dot = file_name.find_last_of('.');
  const std::string hint = dot == std::string::npos ? "" : file_name.substr(dot + 1);
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFileFromMemory(bytes.data(), bytes.size(),
                                                     aiProcess_Triangulate | aiProcess_JoinIdenticalVertices,
                                                     hint.c_str());
  if (!scene || !scene->mRootNode)
    throw MeshError("mesh '" + file_name + "': cannot read it (" + importer.GetErrorString() + ")");
  Mesh mesh;
  // Node transforms place the meshes of a scene file (DAE); STL and OBJ have identity nodes.
  std::vector<std::pair<const aiNode*, aiMatrix4x4>> stack{{scene->mRootNode, scene->mRootNode->mTransformation}};
  while (!stack.empty()) {
    const auto [node, X] = stack.back();
    stack.pop_back();
    for (unsigned i = 0; i < node->mNumMeshes; ++i) {
      const aiMesh& m = *scene->mMeshes[node->mMeshes[i]];
      const int base = static_cast<int>(mesh.vertices.size());
      for (unsigned v = 0; v < m.mNumVertices; ++v) {
        const aiVector3D p = X * m.mVertices[v];
        mesh.vertices.emplace_back(scale.x() * p.x, scale.y() * p.y, scale.z() * p.z);
      }
      for (unsigned f = 0; f < m.mNumFaces; ++f) {
        const aiFace& face = m.mFaces[f];
        if (face.mNumIndices != 3) continue;  // points and lines carry no volume
        mesh.triangles.emplace_back(base + static_cast<int>(face.mIndices[0]), base + static_cast<int>(face.mIndices[1]),
                                    base + static_cast<int>(face.mIndices[2]));
      }
    }
    for (unsigned c = 0; c < node->mNumChildren; ++c)
      stack.emplace_back(node->mChildren[c], X * node->mChildren[c]->mTransformation);
  }
  if (mesh.triangles.empty()) throw MeshError("mesh '" + file_name + "': no triangles");
  for (const auto& v : mesh.vertices)
    if (!v.allFinite()) throw MeshError("mesh '" + file_name + "': a vertex is not finite");
  return mesh;
}

double mesh_volume(const Mesh& mesh) {
  double v6 = 0;
  for (const auto& t : mesh.triangles)
    v6 += mesh.vertices[t[0]].dot(mesh.vertices[t[1]].cross(mesh.vertices[t[2]]));
  return std::abs(v6) / 6;
}

std::vector<CollisionShape> fit_mesh(const Mesh& mesh, const MeshFitSettings& settings, const std::string& name) {
  if (mesh.vertices.empty()) throw MeshError("mesh for '" + name + "': no vertices");
  const Eigen::Matrix3d R = z_along(principal_axes(mesh));
  switch (settings.shape) {
    case MeshFitShape::kBox:
      return {fit_box(mesh, R, name)};
    case MeshFitShape::kSpheres:
      if (settings.spheres < 1) throw MeshError("mesh for '" + name + "': spheres must be >= 1");
      return fit_spheres(mesh, principal_axes(mesh), settings.spheres, name);
    case MeshFitShape::kCapsule:
    default:
      return {fit_capsule(mesh.vertices, R, name)};
  }
}

double shape_volume(const CollisionShape& s) {
  const double sphere = 4.0 / 3.0 * M_PI * s.radius * s.radius * s.radius;
  switch (s.type) {
    case collision::ShapeType::kSphere:
      return sphere;
    case collision::ShapeType::kCapsule:
      return sphere + M_PI * s.radius * s.radius * 2 * s.half_length;
    default:
      return 8 * s.half.prod();
  }
}

double max_vertex_excess(const Mesh& mesh, const std::vector<CollisionShape>& shapes) {
  double worst = -std::numeric_limits<double>::infinity();
  for (const auto& v : mesh.vertices) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& s : shapes) best = std::min(best, excess(s, v));
    worst = std::max(worst, best);
  }
  return worst;
}

}  // namespace trajlut
