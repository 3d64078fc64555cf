#pragma once
// The coordinator's read-write SQLite store (schema: trajlut/store/schema.h).
// Used only by the coordinator's event-loop thread: one connection, one writer.
// WAL, synchronous=FULL, every write inside BEGIN IMMEDIATE ... COMMIT, and a
// result is committed before it is acknowledged.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "trajlut/common/cell_result.h"
#include "trajlut/proto/messages.pb.h"
#include "trajlut/store/sqlite.h"
#include "trajlut/store/writer_lock.h"

namespace trajlut::store {

enum class CellState : std::uint8_t { kPending, kLeased, kDone, kFailed };
const char* to_string(CellState s);

struct AxisRow {
  std::string name;
  double min = 0, max = 0;
  int points = 1;
};

struct NewJob {
  std::string name;
  std::string spec_hash;
  std::string table_mode = "neighbour-consistent";  // or "single-pass"

  proto::ScenarioSource scenario;
  std::vector<AxisRow> axes;
  std::vector<std::vector<double>> cell_params;  // one entry per cell
};

struct CellRow {
  std::int64_t cell_id = 0;
  CellState state = CellState::kPending;
  int attempts = 0;
  int losses = 0;
  std::vector<double> params;
  int status = -1;  // proto::CellStatus of a stored result, -1 if none
  double cost = 0;  // of a stored result
};

// A row of the refinements table; (job, cell, seed_cell, seed_cost) is its key.
struct RefinementRow {
  std::int64_t cell_id = 0, seed_cell = 0;
  double seed_cost = 0;
  int sweep = 1;
  std::string state = "pending";  // pending, leased, done
  int attempts = 0, losses = 0;
  std::string outcome;  // improved, kept, skipped, abandoned ("" until done)
};

struct JobRow {
  std::int64_t job_id = 0;
  std::string name, state, spec_hash;
  std::string table_mode = "neighbour-consistent";  // or "single-pass"

  proto::ScenarioSource scenario;
  std::vector<AxisRow> axes;
  std::int64_t n_cells = 0;
  double created_at = 0, finished_at = 0;
};

struct ResultMeta {
  std::string worker, backend, gpu_name;
  int n_seeds = 0;
};

class Store {
 public:
  // Takes the writer lock, then opens or creates; throws std::runtime_error naming the
  // file and the problem (another coordinator holding it included).
  explicit Store(const std::string& path);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  // RAII BEGIN IMMEDIATE; rolls back unless commit() was called.  The
  // coordinator opens one per poll iteration (group commit) and sends the
  // acknowledgements of everything in it only after commit().
  class Transaction {
   public:
    explicit Transaction(Store& store);
    ~Transaction();
    void commit();

   private:
    Store& store_;
    bool done_ = false;
  };

  // Cells and refinements left 'leased' by a previous run go back to 'pending'; returns how many.
  int reset_leased();
  std::vector<JobRow> load_jobs();
  std::vector<CellRow> load_cells(std::int64_t job_id);
  std::vector<RefinementRow> load_refinements(std::int64_t job_id);
  std::optional<std::int64_t> find_running_job(const std::string& spec_hash);
  // One transaction: the job, its files, axes and every cell (pending).
  std::int64_t create_job(const NewJob& job, double now);
  // A large job is created across several transactions: begin_job writes the job, its
  // files and axes with n_cells 0 (its own transaction), insert_cells its cells in batches
  // and finish_job sets n_cells (both in the caller's transaction).  A job left with
  // n_cells 0 by a crash is removed, with its rows, when the store is next opened.
  std::int64_t begin_job(const NewJob& job, double now);
  void insert_cells(std::int64_t job, std::int64_t first_cell,
                    const std::vector<std::vector<double>>& params);
  void finish_job(std::int64_t job, std::int64_t n_cells);

  // The following expect the caller's Transaction.
  void mark_leased(std::int64_t job, std::int64_t cell, int attempt);
  void return_to_pending(std::int64_t job, std::int64_t cell);
  // Increments losses; at max_losses marks the cell failed (status 'failed',
  // reason given) and returns true.
  bool record_loss(std::int64_t job, std::int64_t cell, int max_losses, const std::string& reason,
                   double now);
  // Stores the result iff the cell is leased with this attempt; returns whether it did.
  bool store_result(std::int64_t job, std::int64_t cell, int attempt, const proto::CellResult& r,
                    const ResultMeta& meta, double now);
  void set_job_state(std::int64_t job, const std::string& state, double finished_at);

  // Refinements (the caller's Transaction).  add_refinement: a no-op for a key
  // already queued (idempotent).
  void add_refinement(std::int64_t job, const RefinementRow& r);
  // Issues a refinement: the refinement is leased and the cell's attempts
  // become `attempt` (its state stays 'done'), so no attempt number repeats.
  void lease_refinement(std::int64_t job, const RefinementRow& r, int attempt);
  // A leased refinement back to pending; lost: counts a loss (at max_losses it
  // ends 'abandoned' and this returns true).
  bool release_refinement(std::int64_t job, const RefinementRow& r, bool lost, int max_losses);
  // solved: the result of its solve (its work is recorded), nullptr when skipped.
  void finish_refinement(std::int64_t job, const RefinementRow& r, const std::string& outcome,
                         const proto::CellResult* solved);
  // Replaces the stored result of a done cell issued as `attempt` iff the new
  // result is converged and the stored one is not, or costs less than the
  // stored cost x (1 - improvement); returns whether it did.
  bool replace_result(std::int64_t job, std::int64_t cell, int attempt, const proto::CellResult& r,
                      const ResultMeta& meta, double now, double improvement);

  // Splines (T, coefficients) of the converged cells among `cells`, in that order.
  std::vector<std::pair<std::int64_t, trajlut::Seed>> converged_splines(
      std::int64_t job, const std::vector<std::int64_t>& cells);

  const std::string& path() const { return path_; }

 private:
  // The hot-path statements, prepared once (SQLITE_PREPARE_PERSISTENT) and
  // reset/rebound on each use; finalized before the connection closes.
  struct Cached;
  Cached& hot();
  // The job row, its files and axes (caller's transaction); returns the job id.
  std::int64_t insert_job(const NewJob& job, std::int64_t n_cells, double now);
  void remove_unfinished_jobs();

  WriterLock lock_;  // first in, last out: held while SQLite has the file open
  Database db_;
  std::string path_;
  std::unique_ptr<Cached> hot_;
};

}  // namespace trajlut::store
