// The collision rows' chaining kernel (collision_chain.h) against the scalar
// chaining it replaced (with the rows' own exp and target rate,
// softmin_rows.h), bit for bit: per term on random inputs (prismatic joints,
// several lane blocks, zero base columns) on every ISA the CPU has (SSE2,
// AVX2, AVX-512), and every collision row of both shipped examples in both
// layouts, rebuilt here from the problem's public results with the scalar
// code (Eigen expressions as the planner wrote them before the kernel, SSE2
// build), and value-only evaluations (distances from the batch's
// distances-only mode) against evaluations with gradient.  Tolerance 0: the
// kernel keeps every operation and its order, so any difference is a bug
// (and would change the optimizer's path).  Correctness of the rows
// themselves is test_gradients'.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "planner_test_util.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/planner/collision_chain.h"
#include "trajlut/planner/initial_guess.h"
#include "trajlut/planner/trajectory_problem.h"

namespace trajlut::planner {
namespace {

using test::bit_differences;

// The scalar chaining of one term into a joint-major row (the planner's code
// before the kernel, with RobotModel's former add_point_jacobian_along inlined).
struct ScalarSide {
  std::vector<int> joints;  // joints moving the body, ascending
  double sign;
  Eigen::Vector3d w;
};
void scalar_term(const Eigen::Matrix3Xd& axis_W, const Eigen::Matrix3Xd& p_WJ, const std::vector<bool>& revolute,
                 const Eigen::Vector3d& n, const std::vector<ScalarSide>& sides, double weight, const double* N,
                 int lo, int hi, int nc, const Vector6d* g_base, const Matrix6Xd* D, double* row) {
  const int nj = static_cast<int>(revolute.size());
  Eigen::VectorXd gq = Eigen::VectorXd::Zero(nj);
  for (const ScalarSide& s : sides) {
    for (const int j : s.joints) {
      const Eigen::Vector3d a = axis_W.col(j);
      gq[j] += s.sign * (revolute[j] ? n.dot(a.cross(s.w - p_WJ.col(j))) : n.dot(a));
    }
  }
  if (!sides.empty()) {
    for (int j = 0; j < nj; ++j) {
      const double gj = weight * gq[j];
      if (gj == 0.0) continue;
      for (int i = lo; i < hi; ++i) row[j * nc + i - 2] += gj * N[i];
    }
  }
  if (g_base) {
    const Vector6d wg = weight * *g_base;
    Eigen::Map<Eigen::RowVectorXd>(row, D->cols()).noalias() += wg.transpose() * *D;
  }
}

// Every ISA this CPU has against the scalar chaining (and so against each other).
class PlannerChainingIsa : public ::testing::TestWithParam<ChainIsa> {};

TEST_P(PlannerChainingIsa, KernelMatchesTheScalarTermBitForBit) {
  const ChainIsa isa = GetParam();
  if (!chain_isa_supported(isa)) GTEST_SKIP() << "this CPU lacks the ISA";
  std::mt19937 rng(20261215);
  std::uniform_real_distribution<double> U(-1, 1);
  int terms = 0;
  for (const int nj : {3, 7, 8, 9, 13}) {  // one lane block, padding, exactly one block, two blocks
    for (int trial = 0; trial < 200; ++trial) {
      const int nc = 3 + trial % 5, np = nc + 2, nz = nj * nc;
      const int njp = chain_lanes_pad(nj), ld = nc * njp;
      // One via point: axes (unit), origins, joint types.
      Eigen::Matrix3Xd axis(3, nj), origin(3, nj);
      std::vector<bool> revolute(nj);
      std::vector<double> axis_l(3 * njp, 0.0), origin_l(3 * njp, 0.0);
      std::vector<long long> rev_l(njp, 0);
      for (int j = 0; j < nj; ++j) {
        axis.col(j) = Eigen::Vector3d(U(rng), U(rng), U(rng)).normalized();
        origin.col(j) = Eigen::Vector3d(U(rng), U(rng), U(rng));
        revolute[j] = U(rng) > -0.5;  // a quarter prismatic
        rev_l[j] = revolute[j] ? -1 : 0;
        for (int c = 0; c < 3; ++c) {
          axis_l[c * njp + j] = axis(c, j);
          origin_l[c * njp + j] = origin(c, j);
        }
      }
      // Basis values of one span (4 nonzero, possibly cut at the ends).
      std::vector<double> N(np, 0.0);
      const int lo = 2 + trial % (np - 2), hi = std::min(np, lo + 4);
      for (int i = lo; i < hi; ++i) N[i] = (U(rng) + 1) / 2;
      // Base sensitivity: control points after i_end do not move the base (exact zeros).
      const int i_end = 2 + (trial / 3) % (nc + 1);
      Matrix6Xd D = Matrix6Xd::Zero(6, nz);
      std::vector<double> D_l(6 * ld, 0.0);
      for (int j = 0; j < nj; ++j) {
        for (int i = 2; i < i_end; ++i) {
          for (int c = 0; c < 6; ++c) {
            D(c, j * nc + i - 2) = U(rng);
            D_l[c * ld + (i - 2) * njp + j] = D(c, j * nc + i - 2);
          }
        }
      }
      std::vector<double> row(nz, 0.0), acc(ld, 0.0);
      // Several terms into one row, as a soft-min row collects its via points.
      for (int term = 0; term < 4; ++term, ++terms) {
        const Eigen::Vector3d n = Eigen::Vector3d(U(rng), U(rng), U(rng)).normalized();
        const int n_sides = (trial + term) % 3;
        std::vector<ScalarSide> sides;
        ChainTerm t;
        t.njp = njp;
        t.axis_W = axis_l.data();
        t.p_WJ = origin_l.data();
        t.revolute = rev_l.data();
        for (int c = 0; c < 3; ++c) t.n_W[c] = n[c];
        std::vector<std::vector<long long>> moves(2, std::vector<long long>(njp, 0));
        for (int s = 0; s < n_sides; ++s) {
          ScalarSide side{{}, s == 0 && n_sides == 2 ? -1.0 : 1.0, Eigen::Vector3d(U(rng), U(rng), U(rng))};
          const int depth = 1 + static_cast<int>((U(rng) + 1) / 2 * (nj - 1));  // joints 0 .. depth-1 move it
          for (int j = 0; j < depth; ++j) {
            side.joints.push_back(j);
            moves[s][j] = -1;
          }
          t.side[s].moves = moves[s].data();
          t.side[s].sign = side.sign;
          for (int c = 0; c < 3; ++c) t.side[s].w_W[c] = side.w[c];
          sides.push_back(side);
        }
        t.n_sides = n_sides;
        t.weight = -(U(rng) + 1) / 2;
        t.N = N.data();
        t.basis_lo = lo;
        t.basis_hi = hi;
        const bool with_base = term % 2 == 0;
        Vector6d g_base;
        for (int c = 0; c < 6; ++c) g_base[c] = U(rng);
        const Vector6d wg = t.weight * g_base;
        if (with_base) {
          t.wg = wg.data();
          t.D_base = D_l.data();
          t.ld = ld;
          t.base_cols = (i_end - 2) * njp;
        }
        scalar_term(axis, origin, revolute, n, sides, t.weight, N.data(), lo, hi, nc, with_base ? &g_base : nullptr,
                    with_base ? &D : nullptr, row.data());
        add_chain_term(isa, t, acc.data());
      }
      std::vector<double> from_acc(nz);
      for (int j = 0; j < nj; ++j) {
        for (int i = 2; i < np; ++i) from_acc[j * nc + i - 2] = acc[(i - 2) * njp + j];
      }
      ASSERT_EQ(bit_differences(from_acc.data(), row.data(), nz), 0) << "nj " << nj << " trial " << trial;
    }
  }
  std::printf("%d random terms: kernel and scalar chaining bit-identical\n", terms);
}
INSTANTIATE_TEST_SUITE_P(, PlannerChainingIsa, ::testing::Values(ChainIsa::kSse2, ChainIsa::kAvx2, ChainIsa::kAvx512),
                         [](const ::testing::TestParamInfo<ChainIsa>& info) {
                           return info.param == ChainIsa::kSse2 ? "Sse2" : info.param == ChainIsa::kAvx2 ? "Avx2" : "Avx512";
                         });

// Every collision row (values and gradients) of TrajectoryProblem::evaluate
// against the scalar chaining rebuilt from the problem's public results.
void check_rows(const std::string& file, CollisionLayout layout) {
  const auto sc = test::load_example(file);
  const ScenarioCollision col = sc->collision();
  auto evaluator = collision::make_evaluator(col.model, collision::Backend::kCpu, collision::Precision::kDouble);
  ProblemOptions options;
  options.layout = layout;
  TrajectoryProblem problem(*sc, col, *evaluator, options);
  std::vector<double> params;
  for (const auto& axis : sc->axes) params.push_back(axis.lo + 0.3 * (axis.hi - axis.lo));
  const TargetTrajectory target(sc->target, sc->motion, sc->target_initial_state(params), sc->T_max);
  problem.set_target(&target);
  const auto guesses = heuristic_guesses(*sc, target, problem, 3);

  const RobotModel& robot = sc->robot;
  const int nv = problem.n_via(), nj = problem.n_joints(), nc = problem.n_ctrl(), np = nc + 2, nz = nj * nc;
  const int n_x = problem.n_x(), n_pairs = static_cast<int>(col.model.pairs.size()), nb = col.model.n_bodies;
  const int n_arm = robot.n_bodies(), row0 = problem.n_velocity_rows();
  const bool free_base = robot.base_type() == BaseType::kFreeFloating;
  const double margin = sc->safety_margin, beta = options.softmin_beta;
  std::vector<double> N(static_cast<size_t>(nv) * np), dN(np), ddN(np);
  std::vector<int> lo(nv, np), hi(nv, 2);
  for (int k = 0; k < nv; ++k) {
    problem.basis().evaluate(problem.s_via()[k], &N[static_cast<size_t>(k) * np], dN.data(), ddN.data());
    for (int i = 2; i < np; ++i) {
      if (N[static_cast<size_t>(k) * np + i] == 0.0) continue;
      lo[k] = std::min(lo[k], i);
      hi[k] = i + 1;
    }
  }
  std::vector<bool> revolute(nj);
  for (int j = 0; j < nj; ++j) revolute[j] = robot.joints()[j].type == JointType::kRevolute;

  std::mt19937 rng(20261215);
  std::uniform_real_distribution<double> U(-1, 1);
  Evaluation e = problem.make_evaluation(), value_only = problem.make_evaluation();
  long long terms = 0;
  for (int trial = 0; trial < 6; ++trial) {
    std::vector<double> x = guesses[trial % guesses.size()];
    for (int i = 0; i + 1 < n_x; ++i) {
      x[i] = std::clamp(x[i] + 0.15 * U(rng), problem.lower_bounds()[i], problem.upper_bounds()[i]);
    }
    x.back() = sc->T_min + (0.2 + 0.3 * (U(rng) + 1)) * (sc->T_max - sc->T_min);
    // Value only first (the batch's distances-only mode), then with gradient
    // (full results): the values must agree bit for bit, or a line search
    // would see another function than the gradient steps.
    problem.evaluate(x.data(), false, value_only);
    problem.timers().reset();
    problem.evaluate(x.data(), true, e);
    terms += problem.timers().distance_gradients;
    EXPECT_EQ(bit_differences(&value_only.cost, &e.cost, 1), 0) << file << " trial " << trial;
    EXPECT_EQ(bit_differences(value_only.ineq.data(), e.ineq.data(), problem.n_ineq()), 0) << file << " trial " << trial;
    EXPECT_EQ(bit_differences(value_only.eq.data(), e.eq.data(), problem.n_eq()), 0) << file << " trial " << trial;
    const double T = x.back();

    // The batch's inputs and results, as the problem built them.
    std::vector<RobotData> data(nv, RobotData(robot));
    std::vector<TargetState> ts(nv);
    std::vector<collision::Pose<double>> poses(static_cast<size_t>(nv) * nb);
    std::vector<collision::DistanceResult<double>> results;
    std::vector<Matrix6Xd> D(nv);
    for (int k = 0; k < nv; ++k) {
      const Eigen::Isometry3d X_WBase = problem.base_via()[k].isometry();
      robot.forward_kinematics(X_WBase, problem.q_via()[k], data[k]);
      target.state_at(problem.s_via()[k] * T, ts[k]);
      sc->fill_collision_poses(data[k], X_WBase, ts[k].X_WB(), &poses[static_cast<size_t>(k) * nb]);
      if (free_base) problem.base_sensitivity(k, D[k]);
    }
    evaluator->evaluate(poses, nv, results);

    std::vector<double> ref_ineq(problem.n_collision_rows()), ref_jac(static_cast<size_t>(problem.n_collision_rows()) * n_x, 0.0);
    auto add_gradient = [&](int k, int p, double weight, double* row) {
      const auto& r = results[static_cast<size_t>(k) * n_pairs + p];
      const Eigen::Vector3d n(r.n_AB_W.x, r.n_AB_W.y, r.n_AB_W.z);
      const Eigen::Vector3d p_base = problem.base_via()[k].p_W;
      Vector6d g_base = Vector6d::Zero();
      bool base_moves = false;
      std::vector<ScalarSide> sides;
      const int geoms[2] = {col.model.pairs[p].first, col.model.pairs[p].second};
      for (int side = 0; side < 2; ++side) {
        const double sign = side == 0 ? -1.0 : 1.0;
        const auto& wc = side == 0 ? r.p_WCa : r.p_WCb;
        const Eigen::Vector3d w(wc.x, wc.y, wc.z);
        const int body = col.model.geometries[geoms[side]].body;
        if (body < n_arm) sides.push_back({robot.supporting_joints(body), sign, w});
        if (body < n_arm || body == col.base_body) {
          g_base.head<3>() += sign * n;
          g_base.tail<3>() += sign * (w - p_base).cross(n);
          base_moves = true;
        } else if (body == col.target_body) {
          row[nz] += sign * weight *
                     collision::softmin_target_rate(n.data(), w.data(), ts[k].p_W.data(), ts[k].v_W.data(),
                                                    ts[k].w_W.data()) *
                     problem.s_via()[k];
        }
      }
      scalar_term(data[k].axis_W, data[k].p_WJ, revolute, n, sides, weight, &N[static_cast<size_t>(k) * np], lo[k],
                  hi[k], nc, free_base && base_moves ? &g_base : nullptr, &D[k], row);
    };
    auto enforced = [&](int k, int p) { return problem.s_via()[k] <= col.enforce_until[p] + 1e-12; };
    int c = 0;
    if (layout == CollisionLayout::kPerViaPoint) {
      for (int k = 1; k < nv; ++k) {
        for (int p = 0; p < n_pairs; ++p) {
          if (!enforced(k, p)) continue;
          ref_ineq[c] = margin - results[static_cast<size_t>(k) * n_pairs + p].distance;
          add_gradient(k, p, -1.0, &ref_jac[static_cast<size_t>(c) * n_x]);
          ++c;
        }
      }
    } else {
      std::vector<double> soft_e(nv);
      for (int p = 0; p < n_pairs; ++p) {
        double m = std::numeric_limits<double>::infinity();
        int k_min = -1;
        for (int k = 1; k < nv; ++k) {
          if (!enforced(k, p)) continue;
          const double d = results[static_cast<size_t>(k) * n_pairs + p].distance;
          if (d < m) {
            m = d;
            k_min = k;
          }
        }
        if (k_min < 0) continue;
        // The first minimum's term first, then every other enforced via in order,
        // each exp computed: the planner skips the terms below e^-37, and these
        // bits say that skipping them changes nothing.
        soft_e[k_min] = collision::softmin_exp(0.0);
        double sum = soft_e[k_min];
        for (int k = 1; k < nv; ++k) {
          if (!enforced(k, p) || k == k_min) continue;
          soft_e[k] = collision::softmin_exp(-beta * (results[static_cast<size_t>(k) * n_pairs + p].distance - m));
          sum += soft_e[k];
        }
        ref_ineq[c] = margin - (m - std::log(sum) / beta);
        for (int k = 1; k < nv; ++k) {
          if (!enforced(k, p)) continue;
          const double w = soft_e[k] / sum;
          if (w < 1e-12) continue;
          add_gradient(k, p, -w, &ref_jac[static_cast<size_t>(c) * n_x]);
        }
        ++c;
      }
    }
    ASSERT_EQ(c, problem.n_collision_rows());
    EXPECT_EQ(bit_differences(&e.ineq[row0], ref_ineq.data(), c), 0) << file << " trial " << trial << ": values";
    EXPECT_EQ(bit_differences(&e.ineq_jac[static_cast<size_t>(row0) * n_x], ref_jac.data(), c * n_x), 0)
        << file << " trial " << trial << ": gradients";
  }
  std::printf("%s %s: %d collision rows x 6 evaluations (%lld distance gradients) bit-identical to the scalar chaining\n",
              file.c_str(), layout == CollisionLayout::kPerViaPoint ? "per via point" : "soft-min",
              problem.n_collision_rows(), terms);
}

TEST(PlannerChaining, CaptureRowsMatchTheScalarChainingBitForBit) {
  check_rows("capture.yaml", CollisionLayout::kSoftMinPerPair);
  check_rows("capture.yaml", CollisionLayout::kPerViaPoint);
}
TEST(PlannerChaining, CatchRowsMatchTheScalarChainingBitForBit) {
  check_rows("catch.yaml", CollisionLayout::kSoftMinPerPair);
  check_rows("catch.yaml", CollisionLayout::kPerViaPoint);
}

}  // namespace
}  // namespace trajlut::planner
