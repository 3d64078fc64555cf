#pragma once
// The SQLite schema of version 1 (PRAGMA user_version = 1) as it was released:
// what the migration tests build an old table from, so that they meet the real
// old file and not today's schema edited back.
namespace trajlut::test_support {

inline constexpr const char* kSchemaV1Sql = R"sql(
CREATE TABLE jobs (
  job_id        INTEGER PRIMARY KEY,          -- 1, 2, ...
  name          TEXT NOT NULL,
  state         TEXT NOT NULL CHECK (state IN ('running', 'done', 'cancelled')),
  spec_hash     TEXT NOT NULL,                -- FNV-1a 64 of planner version, scenario text, files, grid (hex)
  scenario_name TEXT NOT NULL,
  scenario_yaml TEXT NOT NULL,                -- the scenario exactly as submitted
  n_axes        INTEGER NOT NULL,
  n_cells       INTEGER NOT NULL,
  created_at    REAL NOT NULL,
  finished_at   REAL                          -- NULL until done or cancelled
);
CREATE TABLE job_files (                      -- files the scenario refers to (URDFs, ...)
  job_id  INTEGER NOT NULL REFERENCES jobs(job_id),
  path    TEXT NOT NULL,                      -- as written in the scenario
  content BLOB NOT NULL,
  PRIMARY KEY (job_id, path)
);
CREATE TABLE axes (                           -- the table's task-space axes
  job_id     INTEGER NOT NULL REFERENCES jobs(job_id),
  axis_index INTEGER NOT NULL,                -- 0-based, order of cells.params
  name       TEXT NOT NULL,
  min        REAL NOT NULL,
  max        REAL NOT NULL,
  points     INTEGER NOT NULL,
  PRIMARY KEY (job_id, axis_index)
);
CREATE TABLE cells (
  job_id    INTEGER NOT NULL REFERENCES jobs(job_id),
  cell_id   INTEGER NOT NULL,                 -- 0 .. n_cells-1, the scenario's cell numbering
  params    TEXT NOT NULL,                    -- JSON array, one value per axis
  state     TEXT NOT NULL CHECK (state IN ('pending', 'leased', 'done', 'failed')),
  attempts  INTEGER NOT NULL DEFAULT 0,       -- times issued to a worker
  losses    INTEGER NOT NULL DEFAULT 0,       -- workers lost while holding it
  -- state 'done': the solver's result (status may still be infeasible/failed);
  -- state 'failed': abandoned after max worker losses (status 'failed', reason says so).
  status        TEXT CHECK (status IN ('converged', 'infeasible', 'failed')),
  reason        TEXT,
  cost          REAL,
  max_violation REAL,
  T             REAL,                         -- final time [s]
  n_joints      INTEGER,
  n_ctrl        INTEGER,
  coefficients  TEXT,                         -- JSON, n_joints*n_ctrl, joint-major
  n_via         INTEGER,
  t_via         TEXT,                         -- JSON, n_via
  q_via         TEXT,                         -- JSON, n_via*n_joints, via-point-major
  base_pose_via TEXT,                         -- JSON, n_via*7 (x y z qw qx qy qz), '[]' for a fixed base
  min_signed_distance REAL,
  iterations    INTEGER,
  evaluations   INTEGER,
  starts        INTEGER,
  best_start    INTEGER,
  wall_s        REAL,
  collision_s   REAL,
  gpu_wait_s    REAL,
  dynamics_s    REAL,
  solver_s      REAL,
  worker        TEXT,                         -- worker_name of the solving worker
  backend       TEXT,                         -- 'cuda' or 'cpu'
  gpu_name      TEXT,
  attempt       INTEGER,                      -- which issue produced the stored result
  n_seeds       INTEGER,                      -- neighbour seeds sent with that issue
  stored_at     REAL,
  PRIMARY KEY (job_id, cell_id)
) WITHOUT ROWID;
CREATE INDEX cells_by_state ON cells (job_id, state);
)sql";

}  // namespace trajlut::test_support
