#pragma once
// Shared helpers of the planner tests: loading the shipped examples; trial
// points around the heuristic guesses; an evaluator that forwards to another
// (the tests' variants of one hook); bit-for-bit comparisons of doubles.
#include <algorithm>
#include <cstddef>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "trajlut/common/scenario.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/planner/initial_guess.h"
#include "trajlut/planner/trajectory_problem.h"

namespace trajlut::planner::test {

// Number of positions where the doubles' bits differ (-0 vs +0 and NaN
// payloads count: the tests ask for the same bits, not equal values).
inline int bit_differences(const double* a, const double* b, std::size_t n) {
  int count = 0;
  for (std::size_t i = 0; i < n; ++i) count += std::memcmp(&a[i], &b[i], sizeof(double)) != 0;
  return count;
}
// The same for two vectors; -1 when their sizes differ.
inline int bit_differences(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() != b.size() ? -1 : bit_differences(a.data(), b.data(), a.size());
}
inline bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

// Path of a file under examples/ (TRAJLUT_SOURCE_DIR is set by CMake).
inline std::string example_path(const std::string& name) {
  return std::string(TRAJLUT_SOURCE_DIR) + "/examples/" + name;
}

inline std::shared_ptr<const Scenario> load_example(const std::string& name) {
  return std::make_shared<const Scenario>(load_scenario(example_path(name)));
}

// The target's motion at the cell whose every parameter lies the fraction f
// across its axis (lo + f (hi - lo)).
inline TargetTrajectory target_at_fraction(const Scenario& sc, double f) {
  std::vector<double> params;
  for (const auto& axis : sc.axes) params.push_back(axis.lo + f * (axis.hi - axis.lo));
  return TargetTrajectory(sc.target, sc.motion, sc.target_initial_state(params), sc.T_max);
}

// n trial points at one cell: heuristic guesses (cycled) with every control
// point moved by up to +-amplitude rad (within the bounds) and T drawn over
// [T_min + 0.2 (T_max - T_min), T_min + 0.8 (T_max - T_min)].
inline std::vector<std::vector<double>> perturbed_guesses(const Scenario& sc, const TargetTrajectory& target,
                                                          const TrajectoryProblem& problem, int n, double amplitude,
                                                          std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-1, 1);
  const auto guesses = heuristic_guesses(sc, target, problem, 3);
  std::vector<std::vector<double>> trials;
  for (int trial = 0; trial < n; ++trial) {
    std::vector<double> x = guesses[trial % guesses.size()];
    for (size_t i = 0; i + 1 < x.size(); ++i) {
      x[i] = std::clamp(x[i] + amplitude * U(rng), problem.lower_bounds()[i], problem.upper_bounds()[i]);
    }
    x.back() = sc.T_min + (0.2 + 0.3 * (U(rng) + 1)) * (sc.T_max - sc.T_min);
    trials.push_back(std::move(x));
  }
  return trials;
}

// Forwards every synchronous call to `inner`; subclasses replace a two-phase hook.
class ForwardingEvaluator : public collision::BatchEvaluator {
 public:
  explicit ForwardingEvaluator(collision::BatchEvaluator& inner) : inner_(inner) {}
  void evaluate(const std::vector<collision::Pose<double>>& X, int n,
                std::vector<collision::DistanceResult<double>>& out) override {
    inner_.evaluate(X, n, out);
  }
  void evaluate_distances(const std::vector<collision::Pose<double>>& X, int n, std::vector<double>& out) override {
    inner_.evaluate_distances(X, n, out);
  }
  void evaluate_min_per_frame(const std::vector<collision::Pose<double>>& X, int n,
                              std::vector<collision::FrameMinimum>& out) override {
    inner_.evaluate_min_per_frame(X, n, out);
  }
  int n_pairs() const override { return inner_.n_pairs(); }
  collision::Backend backend() const override { return inner_.backend(); }
  collision::Precision precision() const override { return inner_.precision(); }
  std::string device_name() const override { return inner_.device_name(); }

 protected:
  collision::BatchEvaluator& inner_;
};

}  // namespace trajlut::planner::test
