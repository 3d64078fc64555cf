#pragma once
// Chaining one (pair, via point) distance gradient into a collision row, in
// blocks of kChainLanes doubles (the planner's inner loop; see
// TrajectoryProblem::evaluate_collision).
//
// d(distance) = n . (dp_B - dp_A) for the witness points moving with their
// bodies.  Per arm body on the pair (side sign -1 for A, +1 for B) the joint
// gradient is
//   g_j += sign * n . (a_j x (w - p_j))   (revolute j moving the body)
//   g_j += sign * n . a_j                 (prismatic j moving the body)
// (the linear rows of RobotModel::point_jacobian along n), then
//   acc(i, j) += (weight g_j) N_i(s_k)    for the <= 4 basis functions nonzero at s_k,
// and for a free-floating base the rigid motion of the whole robot:
//   acc(z) += wg . D_base(:, z)            wg = weight [sum sign n; sum sign (w - p_base) x n].
//
// Every lane does the scalar operations of the formulas above in one fixed
// order: dot products (x0 y0 + x1 y1) + x2 y2, the 6-term base product
// ((wg0 D0 + (wg2 D2 + wg4 D4)) + (wg1 D1 + (wg3 D3 + wg5 D5))), no FMA
// (-ffp-contract=off), so the result does not depend on the ISA the kernel
// runs on (AVX-512, AVX2 or SSE2, chosen at the first call).  Lanes of joints that
// do not move a body, and base columns that are exactly zero, add +0 or -0 to
// an accumulator that starts at +0 and never becomes -0 (x + y is -0 only if
// both are -0), which leaves it unchanged: the same bits as adding nothing.
//
// Accumulator layout ("i-major"): acc[(i - 2) * njp + j] for free control
// point i in [2, n_points) and joint j, njp = n_joints rounded up to
// kChainLanes; the base sensitivity D_base uses the same column order (6 rows
// of ld = n_ctrl * njp), so the columns a via point's base pose depends on
// (control points whose support starts before s_k) are a prefix.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace trajlut::planner {

inline constexpr int kChainLanes = 8;
inline int chain_lanes_pad(int n) { return (n + kChainLanes - 1) / kChainLanes * kChainLanes; }

// An array whose start is 64-byte aligned (one lane block of doubles, one
// cache line), so the kernel's block loads and stores do not straddle two
// cache lines (with std::vector's 16-byte alignment the accumulator's block
// store showed up in the kernel's profile; docs/decisions.md).
// Sized once; a copy keeps its contents (possibly unaligned).
template <class T>
class LaneArray {
 public:
  void assign(std::size_t n, T value) {
    storage_.assign(n + kSlack, value);
    const auto address = reinterpret_cast<std::uintptr_t>(storage_.data());
    offset_ = (kAlign - address % kAlign) % kAlign / sizeof(T);
    size_ = n;
  }
  T* data() { return storage_.data() + offset_; }
  const T* data() const { return storage_.data() + offset_; }
  T& operator[](std::size_t i) { return data()[i]; }
  const T& operator[](std::size_t i) const { return data()[i]; }
  std::size_t size() const { return size_; }

 private:
  static constexpr std::size_t kAlign = 64, kSlack = kAlign / sizeof(T);
  std::vector<T> storage_;
  std::size_t offset_ = 0, size_ = 0;
};

// One side of a pair on an arm body.
struct ChainSide {
  const long long* moves = nullptr;  // njp lane masks: all ones where the joint moves the body, else 0
  double sign = 0;                   // -1 for A, +1 for B
  double w_W[3] = {0, 0, 0};         // witness point on the body
};

struct ChainTerm {
  int njp = 0;                         // joints padded to kChainLanes
  const double* axis_W = nullptr;      // the via point's joint axes, [c * njp + j] (padding lanes 0)
  const double* p_WJ = nullptr;       // the via point's joint origins, same layout
  const long long* revolute = nullptr;  // njp lane masks: all ones for revolute joints
  double n_W[3] = {0, 0, 0};           // unit normal A to B
  int n_sides = 0;                     // sides on arm bodies (0, 1 or 2), in side order A, B
  ChainSide side[2];
  double weight = 0;
  const double* N = nullptr;           // basis values at the via point (n_points)
  int basis_lo = 2, basis_hi = 2;      // free control points nonzero there: [lo, hi)
  // Free-floating base (base_cols > 0): wg and the via point's D_base, 6 rows
  // of ld doubles, i-major columns; base_cols: columns that can be nonzero, a
  // multiple of kChainLanes (a prefix, see above).
  const double* wg = nullptr;
  const double* D_base = nullptr;
  int ld = 0;
  int base_cols = 0;
};

// acc (i-major, n_ctrl * njp doubles) += the term's gradient, on the widest
// ISA this CPU has (chosen at the first call).
void add_chain_term(const ChainTerm& t, double* acc);

// The same on a given ISA (tests: every ISA gives the same bits); throws
// std::invalid_argument when the CPU lacks it.
enum class ChainIsa { kSse2, kAvx2, kAvx512 };
bool chain_isa_supported(ChainIsa isa);
void add_chain_term(ChainIsa isa, const ChainTerm& t, double* acc);

}  // namespace trajlut::planner
