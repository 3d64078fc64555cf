#pragma once
// The SQLite table store: THE documented, stable schema (also in
// proto/PROTOCOL.md, "Store").  Readers (`trajlut query`, `trajlut export`,
// sqlite3, Python) open the file read-only; the coordinator is the only writer.
//
// Versioned with PRAGMA user_version = kSchemaVersion.  A file with user_version
// 0 and no tables is initialised; a newer version is refused; older versions
// are migrated in place inside one transaction.
//
// Conventions:
//  - Arrays are JSON text ('[0.1,0.2]', each number the shortest text that
//    parses back to the same double: trajlut/common/json.h): readable with
//    sqlite3's json_each() or Python's json.loads().
//  - Times are Unix seconds (REAL).
//  - cells has exactly one row per grid cell of a job, created when the job is
//    submitted; the result columns are NULL until a result is stored.
namespace trajlut::store {

// 1: first schema.  2: cells.status admits 'feasible'; jobs.table_mode; the refinements table.
inline constexpr int kSchemaVersion = 2;
// PRAGMA application_id: 'TLUT', so a foreign SQLite file is recognised and refused.
inline constexpr int kApplicationId = 0x544C5554;

// Schema 1's tables (with schema 2's jobs.table_mode); a new file gets these and kRefinementsSql.
inline constexpr const char* kSchemaSql = R"sql(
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
  finished_at   REAL,                         -- NULL until done or cancelled
  table_mode    TEXT NOT NULL DEFAULT 'neighbour-consistent'
                CHECK (table_mode IN ('neighbour-consistent', 'single-pass'))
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
  -- 'converged': feasible on the continuous trajectory at a stationary point; 'feasible': the
  -- same but stopped before one (evaluation cap): usable, cost may improve (docs/schema.md).
  status        TEXT CHECK (status IN ('converged', 'feasible', 'infeasible', 'failed')),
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

// Schema 2: jobs.table_mode and the refinements of neighbour-consistent tables.
// A refinement re-solves a stored cell from one converged neighbour's
// solution; its result replaces the cell's row only if it is better.
inline constexpr const char* kRefinementsSql = R"sql(
CREATE TABLE refinements (
  job_id    INTEGER NOT NULL REFERENCES jobs(job_id),
  cell_id   INTEGER NOT NULL,                 -- the cell re-solved
  seed_cell INTEGER NOT NULL,                 -- the neighbour whose solution is the one start
  seed_cost REAL NOT NULL,                    -- that solution's cost when queued
  sweep     INTEGER NOT NULL,                 -- 1: queued by a first-pass result; k+1: by an improvement of sweep k
  state     TEXT NOT NULL CHECK (state IN ('pending', 'leased', 'done')),
  attempts  INTEGER NOT NULL DEFAULT 0,       -- times issued to a worker
  losses    INTEGER NOT NULL DEFAULT 0,       -- workers lost while holding it
  outcome   TEXT CHECK (outcome IN ('improved', 'kept', 'skipped', 'abandoned')),
  -- the solve's work (NULL unless solved: outcome improved or kept)
  starts      INTEGER,
  iterations  INTEGER,
  evaluations INTEGER,
  wall_s      REAL,
  PRIMARY KEY (job_id, cell_id, seed_cell, seed_cost)
) WITHOUT ROWID;
)sql";

}  // namespace trajlut::store
