#pragma once
// What solving one table cell produces, and what seeds it.
//
// CONTRACT between the planner (common/planner) and the farm (proto, coordinator,
// worker, store).  Owner: planner.  The farm serializes these fields; adding a
// field needs a matching change in proto/ and the SQLite schema.
#include <cstdint>
#include <string>
#include <vector>

namespace trajlut {

// Which planner a stored result comes from.  Bump it with any change that
// can change a cell's result for the same scenario, grid and seeds (the
// solver's variables, its stopping rules, the starts it runs; not a faster
// way to the same iterates).  A job's cells all come from one planner
// version: workers of another version are refused (READY), and resuming a
// job started by another version starts a new job instead (spec_hash).
//   1: SLSQP in the spline coefficients (its spec_hash names no version)
//   2: SLSQP in preconditioned coefficients (PreconditionedProblem)
//   3: every kept result re-checked on a 10x finer grid (refined when the
//      margin fails between via points); a run stopped before a stationary
//      point is kFeasible, not kConverged
inline constexpr int kPlannerVersion = 3;

// kConverged: feasible on the continuous trajectory (constraints at the via
//   points, the collision margin on a grid 10x finer) at a stationary point of
//   the solver (NLopt stopped on ftol/xtol or success).
// kFeasible: feasible as kConverged, but the solver stopped before a
//   stationary point (its evaluation cap, a time limit, a forced stop): a
//   usable trajectory whose cost may still improve.
// kInfeasible: no start reached a feasible trajectory; kFailed: no answer.
enum class CellStatus : int { kConverged = 0, kInfeasible = 1, kFailed = 2, kFeasible = 3 };
const char* to_string(CellStatus s);

// A previously solved trajectory offered as an initial guess (e.g. a solved
// neighbouring cell).  Same layout as CellResult's spline fields.
struct Seed {
  double T = 0;
  std::vector<double> coefficients;  // joint-major: coefficients[j * n_ctrl + i]
};

struct TimeSplit {
  double wall_s = 0;       // whole solve, all starts
  double collision_s = 0;  // signed distances and their gradients (incl. waiting for the GPU)
  double gpu_wait_s = 0;   // part of collision_s spent waiting on the device/batcher
                           // (planner: the whole CUDA evaluate() call: copies, kernel, sync)
  double dynamics_s = 0;   // kinematics, base and target propagation, Jacobians
  double solver_s = 0;     // wall - collision - dynamics: NLopt itself, plus the initial
                           // guesses (IK) and result assembly
};

struct CellResult {
  CellStatus status = CellStatus::kFailed;
  std::string reason;        // NLopt return code / why infeasible or failed
  double cost = 0;
  double max_violation = 0;  // worst constraint violation of the kept solution (>= 0)
  double T = 0;              // final time [s]
  int n_joints = 0;
  int n_ctrl = 0;                     // free spline control points per joint
  std::vector<double> coefficients;   // n_joints * n_ctrl, joint-major
  int n_via = 0;
  std::vector<double> t_via;          // n_via sample times
  std::vector<double> q_via;          // n_via * n_joints, via-point-major
  std::vector<double> base_pose_via;  // n_via * 7: x y z qw qx qy qz (world), empty for fixed base
  double min_signed_distance = 0;     // over all enforced pairs on a grid 10x finer than the via
                                      // points (via points and t = 0 included; exempt pairs near T
                                      // excluded): the continuous trajectory's clearance
  int iterations = 0;                 // SLSQP iterations (gradient evaluations), summed over starts
  int evaluations = 0;                // distinct points evaluated, summed over starts
  int starts = 0;                     // initial guesses tried
  int best_start = -1;                // which one was kept (seeds come first)
  TimeSplit time;
};

}  // namespace trajlut
