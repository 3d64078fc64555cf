#pragma once
// Mesh collision geometry: a triangle mesh (STL, OBJ, DAE, ... read by
// assimp) replaced by conservative primitives the collision batch can check.
//
// Every fit encloses every vertex of the mesh: the OBB and the capsule are
// computed in the mesh's principal axes (PCA of the vertices), the sphere set
// slices the mesh along its longest principal axis into `spheres` slabs and
// encloses each slab's vertices (and the vertices of the triangles crossing
// into it) in one sphere.  A mesh is a closed surface for the volume figures;
// for an open one, mesh_volume is the signed volume of its triangles' cones
// from the origin, only indicative.
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "trajlut/common/geometry.h"

namespace trajlut {

class MeshError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Mesh {
  std::vector<Eigen::Vector3d> vertices;        // in the mesh file's frame, scaled [m]
  std::vector<Eigen::Vector3i> triangles;       // vertex indices
};

enum class MeshFitShape { kCapsule, kBox, kSpheres };

struct MeshFitSettings {
  MeshFitShape shape = MeshFitShape::kCapsule;
  int spheres = 4;  // for kSpheres: number of spheres along the principal axis, >= 1
};

// Reads a mesh from memory; `file_name` gives the format (its extension).
// All meshes of the file are merged, vertices scaled per axis by `scale`.
// Throws MeshError (unreadable, no triangles).
Mesh read_mesh(const std::string& bytes, const std::string& file_name,
               const Eigen::Vector3d& scale = Eigen::Vector3d::Ones());

// Enclosed volume of a closed mesh (divergence theorem) [m^3].
double mesh_volume(const Mesh& mesh);

// The fitted shapes, in the mesh's frame (X_BG relative to it); names
// `name` (capsule, box) or `name`_0 .. _{n-1} (spheres); exact = false.
std::vector<CollisionShape> fit_mesh(const Mesh& mesh, const MeshFitSettings& settings, const std::string& name);

// Volume of one primitive [m^3]; for a sphere set, the sum over its spheres
// (an upper bound of their union).
double shape_volume(const CollisionShape& shape);

// Largest distance by which a vertex lies outside every shape (<= 0 when all
// vertices are inside); shapes and mesh in the same frame.
double max_vertex_excess(const Mesh& mesh, const std::vector<CollisionShape>& shapes);

}  // namespace trajlut
