#include <cmath>

#include <gtest/gtest.h>

#include "trajlut/common/mesh_fit.h"
#include "trajlut/common/robot.h"
#include "trajlut/test_support/meshes.h"

namespace trajlut {
namespace {

using test_support::bent_tube_mesh;
using test_support::box_mesh;
using test_support::cylinder_mesh;
using test_support::to_obj;
using test_support::to_stl;

MeshFitSettings fit(MeshFitShape shape, int spheres = 4) {
  MeshFitSettings s;
  s.shape = shape;
  s.spheres = spheres;
  return s;
}

TEST(MeshFit, BoxMeshFitsItsOwnBox) {
  const Mesh mesh = read_mesh(to_stl(box_mesh({0.4, 0.2, 0.1})), "box.stl");
  EXPECT_EQ(mesh.triangles.size(), 12u);
  // assimp reads single-precision vertices: sizes and volumes agree to ~1e-7 relative.
  EXPECT_NEAR(mesh_volume(mesh), 0.008, 1e-9);
  const auto shapes = fit_mesh(mesh, fit(MeshFitShape::kBox), "b");
  ASSERT_EQ(shapes.size(), 1u);
  EXPECT_EQ(shapes[0].type, collision::ShapeType::kObb);
  EXPECT_FALSE(shapes[0].exact);
  EXPECT_LE(max_vertex_excess(mesh, shapes), 0.0);
  // The OBB is the box itself (sizes within 1e-8 m, volume within 1e-6 relative).
  Eigen::Vector3d sorted = shapes[0].half;
  std::sort(sorted.data(), sorted.data() + 3);
  EXPECT_NEAR(sorted[0], 0.05, 1e-8);
  EXPECT_NEAR(sorted[1], 0.10, 1e-8);
  EXPECT_NEAR(sorted[2], 0.20, 1e-8);
  EXPECT_NEAR(shape_volume(shapes[0]) / mesh_volume(mesh), 1.0, 1e-6);
}

TEST(MeshFit, CylinderObjFitsACapsuleAlongItsAxis) {
  const double r = 0.05, L = 0.4;
  const Mesh mesh = read_mesh(to_obj(cylinder_mesh(r, -0.1, -0.1 + L, 48)), "link.obj");
  const auto shapes = fit_mesh(mesh, fit(MeshFitShape::kCapsule), "c");
  ASSERT_EQ(shapes.size(), 1u);
  const CollisionShape& s = shapes[0];
  EXPECT_EQ(s.type, collision::ShapeType::kCapsule);
  EXPECT_LE(max_vertex_excess(mesh, shapes), 0.0);
  // Axis along the mesh's z, centre at the cylinder's middle (1e-7 m: single-precision vertices).
  EXPECT_NEAR(std::abs(s.X_BG.linear().col(2).z()), 1.0, 1e-9);
  EXPECT_NEAR(s.X_BG.translation().z(), 0.1, 1e-7);
  EXPECT_NEAR(s.radius, r, 1e-8);
  // The caps reach the rims: segment = L minus nothing (the rim lies at radius r, reach 0).
  EXPECT_NEAR(2 * s.half_length, L, 1e-6);
  // Fitted against mesh volume: capsule = cylinder + a sphere; mesh = 48-gon prism.
  const double prism = 0.5 * 48 * r * r * std::sin(2 * M_PI / 48) * L;
  EXPECT_NEAR(mesh_volume(mesh), prism, 1e-6 * prism);
  EXPECT_NEAR(shape_volume(s), M_PI * r * r * L + 4.0 / 3.0 * M_PI * r * r * r, 1e-6);
}

TEST(MeshFit, BentTubeSpheresHoldEveryVertex) {
  const Mesh mesh = read_mesh(to_stl(bent_tube_mesh(0.3, 0.04)), "tube.stl");
  for (const int k : {1, 3, 8}) {
    const auto shapes = fit_mesh(mesh, fit(MeshFitShape::kSpheres, k), "t");
    ASSERT_EQ(static_cast<int>(shapes.size()), k);
    EXPECT_EQ(shapes[0].name, "t_0");
    EXPECT_LE(max_vertex_excess(mesh, shapes), 0.0) << k << " spheres";
  }
  // More spheres hug the bend: 8 spheres enclose less than 1 (sum of volumes).
  double v1 = 0, v8 = 0;
  for (const auto& s : fit_mesh(mesh, fit(MeshFitShape::kSpheres, 1), "t")) v1 += shape_volume(s);
  for (const auto& s : fit_mesh(mesh, fit(MeshFitShape::kSpheres, 8), "t")) v8 += shape_volume(s);
  EXPECT_LT(v8, 0.5 * v1);
  // Capsule and box also contain the bent tube.
  EXPECT_LE(max_vertex_excess(mesh, fit_mesh(mesh, fit(MeshFitShape::kCapsule), "t")), 0.0);
  EXPECT_LE(max_vertex_excess(mesh, fit_mesh(mesh, fit(MeshFitShape::kBox), "t")), 0.0);
  // The tube's volume: pi r^2 * (quarter arc of R), to the polygonal approximation (3 %).
  EXPECT_NEAR(mesh_volume(mesh), M_PI * 0.04 * 0.04 * 0.5 * M_PI * 0.3, 0.03 * M_PI * 0.04 * 0.04 * 0.5 * M_PI * 0.3);
}

TEST(MeshFit, UnreadableMeshNamesTheFile) {
  try {
    read_mesh("not a mesh at all", "broken.stl");
    FAIL() << "expected MeshError";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("mesh 'broken.stl'"), std::string::npos) << e.what();
  }
}

TEST(MeshFit, UrdfMeshCollisionIsFittedInTheLinkFrame) {
  const std::string urdf = R"(<robot name="r"><link name="a"/>
    <link name="b"><collision name="shell"><origin xyz="0 0 0.5"/>
      <geometry><mesh filename="meshes/b.stl" scale="2 2 2"/></geometry></collision></link>
    <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" velocity="1" effort="1"/></joint></robot>)";
  EXPECT_EQ(urdf_mesh_files(urdf), std::vector<std::string>{"meshes/b.stl"});
  UrdfMeshes meshes;
  meshes.fit.shape = MeshFitShape::kBox;
  meshes.read = [](const std::string& f) {
    if (f != "meshes/b.stl") throw std::runtime_error("no file " + f);
    return to_stl(box_mesh({0.1, 0.2, 0.3}));
  };
  const RobotModel m = RobotModel::from_urdf(urdf, "r.urdf", Eigen::Isometry3d::Identity(), {}, {}, meshes);
  const RobotBody& b = m.bodies()[1];
  ASSERT_EQ(b.shapes.size(), 1u);
  EXPECT_EQ(b.shapes[0].name, "shell");
  EXPECT_NEAR(b.shapes[0].X_BG.translation().z(), 0.5, 1e-12);
  EXPECT_NEAR(8 * b.shapes[0].half.prod(), 0.048, 1e-7);  // scaled 2x: 0.2 x 0.4 x 0.6
  ASSERT_EQ(m.mesh_fits().size(), 1u);
  EXPECT_EQ(m.mesh_fits()[0].link, "b");
  EXPECT_NEAR(m.mesh_fits()[0].mesh_volume, 0.048, 1e-7);
  EXPECT_LE(m.mesh_fits()[0].max_excess, 0.0);
  // Without a reader, a mesh is refused naming the link and the file.
  try {
    RobotModel::from_urdf(urdf, "r.urdf", Eigen::Isometry3d::Identity(), {});
    FAIL() << "expected RobotModelError";
  } catch (const RobotModelError& e) {
    EXPECT_NE(std::string(e.what()).find("link 'b': collision 'shell' is a mesh ('meshes/b.stl')"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace trajlut
