#pragma once
// A small trajlut table written with the store's own schema (trajlut/store/schema.h),
// for tests that need a valid table without running a farm.
//
// Grid: a in [-1, 1] x 5 (step 0.5), b in [0, 10] x 3 (step 5), c fixed at 2 (1 point);
// 15 cells, row-major with the last axis fastest: cell = ia * 3 + ib.  Cell 4 is infeasible,
// 9 failed, 14 pending (no result); the rest converged.  Per cell: cost = c + 0.25,
// T = 1 + c / 8, coefficients {c/2, -c/2, 1/8, 1 + c, 2, 3} (2 joints x 3), all exact in
// binary so text round trips compare with ==.
#include <string>
#include <vector>

#include "trajlut/common/json.h"
#include "trajlut/store/sqlite.h"

namespace trajlut::test {

inline constexpr int kFixtureCells = 15;

inline const char* fixture_status(int cell) {
  switch (cell) {
    case 4: return "infeasible";
    case 9: return "failed";
    case 14: return nullptr;
    default: return "converged";
  }
}

inline std::vector<double> fixture_params(int cell) {
  return {-1 + 0.5 * (cell / 3), 5.0 * (cell % 3), 2.0};
}

inline std::vector<double> fixture_coefficients(int cell) {
  return {0.5 * cell, -0.5 * cell, 0.125, 1.0 + cell, 2.0, 3.0};
}

// Writes the fixture table to path (which must not exist) with PRAGMA user_version.
inline void write_fixture_table(const std::string& path, const char* schema_sql, int user_version) {
  const store::Database db(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  // One transaction: a commit per row would fsync 20 times.
  db.exec("BEGIN");
  db.exec(schema_sql);
  db.exec("PRAGMA user_version = " + std::to_string(user_version));
  db.exec("INSERT INTO jobs (job_id, name, state, spec_hash, scenario_name, scenario_yaml, n_axes, n_cells, "
          "created_at, finished_at) VALUES (1, 'fixture', 'running', '0', 'fixture.yaml', 'name: x', 3, 15, 1000.5, "
          "NULL)");
  db.exec("INSERT INTO job_files VALUES (1, 'robot.urdf', X'3c726f626f742f3e')");
  db.exec("INSERT INTO axes VALUES (1, 0, 'a', -1, 1, 5), (1, 1, 'b', 0, 10, 3), "
               "(1, 2, 'c', 2, 2, 1)");
  for (int c = 0; c < kFixtureCells; ++c) {
    const std::string params = "'" + json_array(fixture_params(c)) + "'";
    const char* status = fixture_status(c);
    if (status == nullptr) {
      db.exec("INSERT INTO cells (job_id, cell_id, params, state) VALUES (1, " +
                       std::to_string(c) + ", " + params + ", 'pending')");
      continue;
    }
    db.exec(
             "INSERT INTO cells (job_id, cell_id, params, state, attempts, losses, status, "
             "reason, cost, max_violation, T, n_joints, n_ctrl, coefficients, n_via, t_via, "
             "q_via, base_pose_via, min_signed_distance, iterations, evaluations, starts, "
             "best_start, wall_s, collision_s, gpu_wait_s, dynamics_s, solver_s, worker, "
             "backend, gpu_name, attempt, n_seeds, stored_at) VALUES (1, " +
                 std::to_string(c) + ", " + params + ", 'done', 1, 0, '" + status + "', 'r" +
                 std::to_string(c) + "', " + std::to_string(c + 0.25) + ", 0, " +
                 std::to_string(1 + c / 8.0) + ", 2, 3, '" +
                 json_array(fixture_coefficients(c)) +
                 "', 2, '[0,1]', '[0,0,1,1]', '[]', 0.01, 7, 9, 1, 0, 0.5, 0.1, 0, 0.2, 0.2, "
                 "'w', 'cpu', '', 1, 0, 1001)");
  }
  db.exec("COMMIT");
}

}  // namespace trajlut::test
