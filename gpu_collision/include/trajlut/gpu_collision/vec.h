#pragma once
// Minimal fixed-size vector and matrix types usable on host and device.
// Eigen is used on the host side elsewhere; these plain aggregates keep the
// device code free of Eigen and give a known memory layout for batches.
#include <cmath>

#include "trajlut/gpu_collision/hd.h"

namespace trajlut::collision {

template <class S>
struct Vec3 {
  S x, y, z;
  TRAJLUT_HD S operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  TRAJLUT_HD S& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
};

template <class S> TRAJLUT_HD Vec3<S> operator+(Vec3<S> a, Vec3<S> b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class S> TRAJLUT_HD Vec3<S> operator-(Vec3<S> a, Vec3<S> b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class S> TRAJLUT_HD Vec3<S> operator-(Vec3<S> a) { return {-a.x, -a.y, -a.z}; }
template <class S> TRAJLUT_HD Vec3<S> operator*(S s, Vec3<S> a) { return {s * a.x, s * a.y, s * a.z}; }
template <class S> TRAJLUT_HD Vec3<S> operator*(Vec3<S> a, S s) { return {s * a.x, s * a.y, s * a.z}; }
template <class S> TRAJLUT_HD S dot(Vec3<S> a, Vec3<S> b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class S> TRAJLUT_HD Vec3<S> cross(Vec3<S> a, Vec3<S> b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class S> TRAJLUT_HD S squared_norm(Vec3<S> a) { return dot(a, a); }
template <class S> TRAJLUT_HD S norm(Vec3<S> a) { return std::sqrt(dot(a, a)); }

// Row-major 3x3 matrix. For a rotation R_WB the columns are B's axes in W.
template <class S>
struct Mat3 {
  S m[3][3];
  TRAJLUT_HD static Mat3 identity() { return {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}}; }
  // By selects, not m[i][j]: one read with a run-time j (box_box.h rebuilds
  // the SAT axis from its id) makes the CUDA compiler keep the whole matrix
  // in local memory (72 bytes a pair in double); same values either way.
  TRAJLUT_HD Vec3<S> col(int j) const {
    return j == 0 ? Vec3<S>{m[0][0], m[1][0], m[2][0]}
                  : (j == 1 ? Vec3<S>{m[0][1], m[1][1], m[2][1]} : Vec3<S>{m[0][2], m[1][2], m[2][2]});
  }
};

template <class S> TRAJLUT_HD Vec3<S> operator*(const Mat3<S>& R, Vec3<S> v) {
  return {R.m[0][0] * v.x + R.m[0][1] * v.y + R.m[0][2] * v.z,
          R.m[1][0] * v.x + R.m[1][1] * v.y + R.m[1][2] * v.z,
          R.m[2][0] * v.x + R.m[2][1] * v.y + R.m[2][2] * v.z};
}
// R^T v: expresses a world vector in the frame whose rotation is R.
template <class S> TRAJLUT_HD Vec3<S> transpose_mul(const Mat3<S>& R, Vec3<S> v) {
  return {R.m[0][0] * v.x + R.m[1][0] * v.y + R.m[2][0] * v.z,
          R.m[0][1] * v.x + R.m[1][1] * v.y + R.m[2][1] * v.z,
          R.m[0][2] * v.x + R.m[1][2] * v.y + R.m[2][2] * v.z};
}
template <class S> TRAJLUT_HD Mat3<S> operator*(const Mat3<S>& A, const Mat3<S>& B) {
  Mat3<S> C{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C.m[i][j] = A.m[i][0] * B.m[0][j] + A.m[i][1] * B.m[1][j] + A.m[i][2] * B.m[2][j];
  return C;
}

// Rigid transform X_AB: pose of frame B in frame A (p_AB is B's origin in A).
template <class S>
struct Pose {
  Mat3<S> R;
  Vec3<S> p;
  TRAJLUT_HD static Pose identity() { return {Mat3<S>::identity(), {0, 0, 0}}; }
  TRAJLUT_HD Vec3<S> operator*(Vec3<S> p_B) const { return R * p_B + p; }
};
template <class S> TRAJLUT_HD Pose<S> operator*(const Pose<S>& X_AB, const Pose<S>& X_BC) {
  return {X_AB.R * X_BC.R, X_AB.R * X_BC.p + X_AB.p};
}

}  // namespace trajlut::collision
