#pragma once
// Heuristic initial guesses for a cell (after any seeds).
//
// Guess h picks a final time T_h from a fixed sequence of fractions of
// [T_min, T_max], solves inverse kinematics for the grasp pose at T_h (damped
// least squares from q0, base at its initial pose: the drift of a
// free-floating base is ignored for a guess), and joins q0 to that solution
// by a smooth-step in joint space (control points on the smooth-step at their
// Greville abscissae).  When IK does not reach the grasp pose the guess is
// kept anyway (the optimizer starts from the closest configuration found).
// Deterministic: no random numbers.
#include <vector>

#include <Eigen/Core>

#include "trajlut/common/scenario.h"
#include "trajlut/common/target.h"
#include "trajlut/planner/trajectory_problem.h"

namespace trajlut::planner {

// n guesses as decision vectors of `problem` (n <= 0: none).
std::vector<std::vector<double>> heuristic_guesses(const Scenario& scenario, const TargetTrajectory& target,
                                                   const TrajectoryProblem& problem, int n);

// Damped least-squares IK of the gripper frame onto X_WGoal (base at
// X_WBase), within the joint limits.  Returns the final position + angle
// error norm |dp| + |dtheta| [m + rad].
double solve_ik(const Scenario& scenario, const Eigen::Isometry3d& X_WBase, const Eigen::Isometry3d& X_WGoal,
                Eigen::VectorXd& q, int max_iterations = 200);

}  // namespace trajlut::planner
