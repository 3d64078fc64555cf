#pragma once
// Triangle meshes made by the tests, written as ASCII STL or OBJ text:
// boxes, closed cylinders along z and a bent tube (a torus quarter), all
// closed and outward-oriented, so their enclosed volume is known.
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace trajlut::test_support {

struct TriangleSoup {
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> f;
  int add(const Eigen::Vector3d& p) {
    v.push_back(p);
    return static_cast<int>(v.size()) - 1;
  }
};

// Box of full size `size`, centred on the origin.
inline TriangleSoup box_mesh(const Eigen::Vector3d& size) {
  TriangleSoup m;
  const Eigen::Vector3d h = 0.5 * size;
  for (int i = 0; i < 8; ++i) m.add({(i & 1 ? 1 : -1) * h.x(), (i & 2 ? 1 : -1) * h.y(), (i & 4 ? 1 : -1) * h.z()});
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    m.f.emplace_back(f[0], f[1], f[2]);
    m.f.emplace_back(f[0], f[2], f[3]);
  }
  return m;
}

// Closed cylinder of radius r from z = z0 to z = z1, n sides.
inline TriangleSoup cylinder_mesh(double r, double z0, double z1, int n = 32) {
  TriangleSoup m;
  const int c0 = m.add({0, 0, z0}), c1 = m.add({0, 0, z1});
  std::vector<int> lo, hi;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    lo.push_back(m.add({r * std::cos(a), r * std::sin(a), z0}));
    hi.push_back(m.add({r * std::cos(a), r * std::sin(a), z1}));
  }
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    m.f.emplace_back(c0, lo[j], lo[i]);
    m.f.emplace_back(c1, hi[i], hi[j]);
    m.f.emplace_back(lo[i], lo[j], hi[j]);
    m.f.emplace_back(lo[i], hi[j], hi[i]);
  }
  return m;
}

// A tube of radius r bent along a quarter circle of radius R in the xz plane
// (from (R, 0, 0) to (0, 0, R)), capped at both ends.
inline TriangleSoup bent_tube_mesh(double R, double r, int n_along = 16, int n_around = 16) {
  TriangleSoup m;
  std::vector<std::vector<int>> ring(static_cast<std::size_t>(n_along) + 1);
  for (int k = 0; k <= n_along; ++k) {
    const double t = 0.5 * M_PI * k / n_along;
    const Eigen::Vector3d c(R * std::cos(t), 0, R * std::sin(t));
    const Eigen::Vector3d radial(std::cos(t), 0, std::sin(t)), y(0, 1, 0);
    for (int i = 0; i < n_around; ++i) {
      const double a = 2 * M_PI * i / n_around;
      ring[k].push_back(m.add(c + r * (std::cos(a) * radial + std::sin(a) * y)));
    }
  }
  for (int k = 0; k < n_along; ++k)
    for (int i = 0; i < n_around; ++i) {
      const int j = (i + 1) % n_around;
      m.f.emplace_back(ring[k][i], ring[k + 1][i], ring[k + 1][j]);
      m.f.emplace_back(ring[k][i], ring[k + 1][j], ring[k][j]);
    }
  const int c0 = m.add({R, 0, 0}), c1 = m.add({0, 0, R});
  for (int i = 0; i < n_around; ++i) {
    const int j = (i + 1) % n_around;
    m.f.emplace_back(c0, ring[0][i], ring[0][j]);
    m.f.emplace_back(c1, ring[n_along][j], ring[n_along][i]);
  }
  return m;
}

inline std::string to_stl(const TriangleSoup& m, const std::string& name = "mesh") {
  std::ostringstream os;
  os.precision(17);
  os << "solid " << name << "\n";
  for (const auto& f : m.f) {
    const Eigen::Vector3d n = (m.v[f[1]] - m.v[f[0]]).cross(m.v[f[2]] - m.v[f[0]]).normalized();
    os << " facet normal " << n.x() << " " << n.y() << " " << n.z() << "\n  outer loop\n";
    for (int k = 0; k < 3; ++k) os << "   vertex " << m.v[f[k]].x() << " " << m.v[f[k]].y() << " " << m.v[f[k]].z() << "\n";
    os << "  endloop\n endfacet\n";
  }
  os << "endsolid " << name << "\n";
  return os.str();
}

inline std::string to_obj(const TriangleSoup& m) {
  std::ostringstream os;
  os.precision(17);
  for (const auto& p : m.v) os << "v " << p.x() << " " << p.y() << " " << p.z() << "\n";
  for (const auto& f : m.f) os << "f " << f[0] + 1 << " " << f[1] + 1 << " " << f[2] + 1 << "\n";
  return os.str();
}

}  // namespace trajlut::test_support
