// Table quality end to end: neighbour-consistent tables built by the real
// trajlut-coordinator and trajlut-worker processes against their cold
// baselines (CellSolver without seeds: the serial baseline's starts), the
// consistency check of the real `trajlut check-table`, and a kill -9 of the
// coordinator while refinements are in flight.
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>

#include <cmath>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "farm_harness.h"
#include "trajlut/test_support/schema_v1.h"
#include "trajlut/common/json.h"
#include "trajlut/common/scenario.h"
#include "trajlut/coordinator/client.h"
#include "trajlut/planner/cell_solver.h"
#include "trajlut/proto/convert.h"
#include "trajlut/store/sqlite.h"

namespace trajlut::farm_test {
namespace {

using namespace std::chrono_literals;

constexpr auto kJobTimeout = 240s;
// The acceptance bar: the table's cost is at most the baseline's x (1 + 1e-3)
// in at least 99% of the cells converged in both.
constexpr double kCostTolerance = 1e-3;
constexpr double kCostShare = 0.99;
// A stored converged cost may only fall; this absorbs nothing but the text
// round trip of a REAL (exact) and is the strictness of "never worse".
constexpr double kNeverWorse = 1e-12;

// The scenario's cells under the job's grid override (the coordinator's
// numbering: scenario.cell_params).
std::vector<std::vector<double>> cells_of(const proto::JobSpec& spec) {
  Scenario sc = parse_scenario(proto::from_proto(spec.scenario()));
  for (int i = 0; i < spec.grid().points_size(); ++i) {
    sc.axes[i].n = spec.grid().points(i);
    if (sc.axes[i].n == 1) sc.axes[i].hi = sc.axes[i].lo;
  }
  std::vector<std::vector<double>> cells;
  for (std::int64_t c = 0; c < sc.n_cells(); ++c) cells.push_back(sc.cell_params(c));
  return cells;
}

struct Stored {
  bool converged = false;
  double cost = 0;
  CellStatus status = CellStatus::kFailed;
};

// The cold baseline: every cell solved alone, cold starts only.
std::vector<Stored> cold_baseline(const proto::JobSpec& spec) {
  auto scenario = std::make_shared<const Scenario>(parse_scenario(proto::from_proto(spec.scenario())));
  planner::SolverConfig config;
  config.use_seeds = false;
  planner::CellSolver solver(scenario, config);
  std::vector<Stored> out;
  for (const auto& params : cells_of(spec)) {
    const CellResult r = solver.solve(params, {});
    out.push_back({r.status == CellStatus::kConverged, r.cost, r.status});
  }
  return out;
}

// Polls the table while the daemons write it and records every change of a
// cell's stored result; counts the changes that made a cell worse.
class CostTracker {
 public:
  explicit CostTracker(std::string db) : db_(std::move(db)) {}
  void poll() {
    try {
      const Db db(db_);
      for (const auto& row : db.rows("SELECT cell_id, status, cost FROM cells WHERE state='done'")) {
        const std::int64_t cell = std::stoll(row[0]);
        const bool converged = row[1] == "converged";
        const double cost = row[2] == "NULL" ? 0 : std::stod(row[2]);
        auto it = last_.find(cell);
        if (it == last_.end()) {
          last_.emplace(cell, Stored{converged, cost});
          continue;
        }
        Stored& prev = it->second;
        if (prev.converged && (!converged || cost > prev.cost * (1 + kNeverWorse))) ++worse_;
        if (converged != prev.converged || cost != prev.cost) ++changes_;
        prev = {converged, cost};
      }
    } catch (const std::exception&) {
      // The file may be mid-creation at the very start: the next poll reads it.
    }
  }
  int worse() const { return worse_; }
  int changes() const { return changes_; }

 private:
  std::string db_;
  std::map<std::int64_t, Stored> last_;
  int worse_ = 0, changes_ = 0;
};

const proto::JobStatus* find_job(const Farm& farm, std::uint64_t id) {
  try {
    static thread_local proto::StatusReply reply;
    reply = farm.status(id);
    for (const auto& j : reply.jobs()) {
      if (j.job_id() == id) return &j;
    }
  } catch (const coordinator::ClientError&) {
    // coordinator restarting
  }
  return nullptr;
}

// `trajlut check-table --json` on the finished table.
Json check_table(const TempDir& dir, const std::string& db, int sample) {
  Process p(cli_bin(), {"check-table", "--db", db, "--sample", std::to_string(sample), "--threads", "2", "--json"},
            dir.file("check-table.log"));
  const int status = p.wait_for(kJobTimeout);
  EXPECT_TRUE(status != -1 && WIFEXITED(status) && WEXITSTATUS(status) == 0) << p.log();
  const std::string log = p.log();
  // The JSON object is the last line that starts with '{' (log lines go before it).
  const auto line = log.rfind("\n{");
  const auto start = line == std::string::npos ? log.find('{') : line + 1;
  if (start == std::string::npos) {
    ADD_FAILURE() << "no JSON from check-table: " << log;
    return Json::object({{"sampled", -1}, {"improvable_pct", 100.0}});
  }
  return Json::parse(log.substr(start));
}

// The table against its baseline; returns the number of common converged cells.
int expect_at_least_baseline(const std::string& db_path, const std::vector<Stored>& baseline) {
  const Db db(db_path);
  int common = 0, within = 0;
  for (const auto& row : db.rows("SELECT cell_id, status, cost FROM cells WHERE job_id=1 ORDER BY cell_id")) {
    const std::size_t c = std::stoul(row[0]);
    const Stored& base = baseline.at(c);
    // No cell that converges cold is infeasible or failed in the table.
    if (base.converged) EXPECT_EQ(row[1], "converged") << "cell " << c;
    if (!base.converged || row[1] != "converged") continue;
    ++common;
    const double cost = std::stod(row[2]);
    if (cost <= base.cost * (1 + kCostTolerance)) {
      ++within;
    } else {
      ADD_FAILURE() << "cell " << c << ": table cost " << cost << " > cold " << base.cost;
    }
  }
  EXPECT_GE(within, kCostShare * common) << within << " of " << common;
  return common;
}

// The refinements the status reports are those the table records.
void expect_sweeps_match_store(const proto::JobStatus& j, const std::string& db_path) {
  const Db db(db_path);
  std::uint64_t improved = 0, queued = 0;
  for (const proto::SweepStatus& s : j.sweeps()) {
    improved += s.improved();
    queued += s.queued();
    EXPECT_EQ(s.done(), s.queued()) << "sweep " << s.sweep();
  }
  EXPECT_EQ(improved, static_cast<std::uint64_t>(db.scalar("SELECT count(*) FROM refinements WHERE outcome='improved'")));
  EXPECT_EQ(queued, static_cast<std::uint64_t>(db.scalar("SELECT count(*) FROM refinements")));
  EXPECT_EQ(db.scalar("SELECT count(*) FROM refinements WHERE state != 'done'"), 0);
  EXPECT_EQ(j.refinements_pending() + j.refinements_leased(), 0u);
}

struct QualityRun {
  std::vector<Stored> baseline;
  int worse = 0, changes = 0;
};

// Builds `spec`'s table with one single-thread worker while this process
// computes the cold baseline beside it, tracking every stored cost.
QualityRun build_and_compare(Farm& farm, const proto::JobSpec& spec) {
  farm.start_coordinator();
  farm.start_worker("w1");
  auto baseline = std::async(std::launch::async, [&spec] { return cold_baseline(spec); });
  const proto::SubmitReply sub = farm.client().submit(spec);
  CostTracker tracker(farm.db);
  const bool done = wait_until([&] {
    tracker.poll();
    const proto::JobStatus* j = find_job(farm, sub.job_id());
    return j && j->state() == "done";
  }, kJobTimeout);
  EXPECT_TRUE(done) << farm.coordinator->log();
  tracker.poll();
  return {baseline.get(), tracker.worse(), tracker.changes()};
}

TEST(FarmQuality, WholeCatchGridIsAtLeastTheColdBaselineAndNeighbourConsistent) {
  TempDir dir;
  Farm farm(dir);
  const proto::JobSpec spec = coordinator::make_job_spec(source_dir() + "/examples/catch.yaml");
  ASSERT_EQ(spec.table(), proto::TABLE_NEIGHBOUR_CONSISTENT);  // the default
  const QualityRun run = build_and_compare(farm, spec);
  ASSERT_EQ(run.baseline.size(), 27u);
  EXPECT_EQ(run.worse, 0);
  const int common = expect_at_least_baseline(farm.db, run.baseline);
  EXPECT_GE(common, 10);  // the catch grid converges in most cells
  const proto::JobStatus* j = find_job(farm, 1);
  ASSERT_NE(j, nullptr);
  expect_sweeps_match_store(*j, farm.db);
  const Json check = check_table(dir, farm.db, 27);
  // Every converged cell of the table is sampled (a cell may converge here and not in the baseline).
  EXPECT_EQ(check["sampled"].get<int>(), Db(farm.db).scalar("SELECT count(*) FROM cells WHERE status='converged'"));
  EXPECT_GE(check["sampled"].get<int>(), common);
  EXPECT_LE(check["improvable_pct"].get<double>(), 1.0) << check.dump();
  RecordProperty("common_converged", common);
  RecordProperty("refinements_improved", run.changes);
}

TEST(FarmQuality, CaptureSubGridIsAtLeastTheColdBaselineAndNeighbourConsistent) {
  TempDir dir;
  Farm farm(dir);
  // 2 points on the three attitude axes, the rates at their lower bound: 8 cells.
  const std::string path = source_dir() + "/examples/capture.yaml";
  std::vector<int> points(load_scenario(path).axes.size(), 1);
  for (int i = 0; i < 3; ++i) points[i] = 2;
  const proto::JobSpec spec = coordinator::make_job_spec(path, points);
  const QualityRun run = build_and_compare(farm, spec);
  EXPECT_EQ(run.worse, 0);
  const int common = expect_at_least_baseline(farm.db, run.baseline);
  const proto::JobStatus* j = find_job(farm, 1);
  ASSERT_NE(j, nullptr);
  expect_sweeps_match_store(*j, farm.db);
  const Json check = check_table(dir, farm.db, 8);
  // Every converged cell of the table is sampled (a cell may converge here and not in the baseline).
  EXPECT_EQ(check["sampled"].get<int>(), Db(farm.db).scalar("SELECT count(*) FROM cells WHERE status='converged'"));
  EXPECT_GE(check["sampled"].get<int>(), common);
  EXPECT_LE(check["improvable_pct"].get<double>(), 1.0) << check.dump();
}

TEST(FarmQuality, Kill9CoordinatorMidRefinementLosesNothingAndNeverStoresWorse) {
  TempDir dir;
  Farm farm(dir);
  farm.start_coordinator();
  const int port = std::stoi(farm.endpoint.substr(farm.endpoint.rfind(':') + 1));
  farm.start_worker("w1");
  farm.start_worker("w2");
  const proto::JobSpec spec = coordinator::make_job_spec(source_dir() + "/examples/catch.yaml");
  const proto::SubmitReply sub = farm.client().submit(spec);
  CostTracker tracker(farm.db);
  // Crash while a refinement is in flight: the workers are stopped first, so
  // the refinement seen in flight is still in flight at the crash.
  bool frozen = false;
  ASSERT_TRUE(wait_until([&] {
    tracker.poll();
    const proto::JobStatus* j = find_job(farm, sub.job_id());
    if (!j || j->refinements_leased() == 0) return false;
    for (auto& w : farm.workers) w->signal(SIGSTOP);
    std::this_thread::sleep_for(50ms);  // what they sent before the stop arrives
    j = find_job(farm, sub.job_id());
    frozen = j && j->refinements_leased() >= 1;
    if (!frozen) {
      for (auto& w : farm.workers) w->signal(SIGCONT);
    }
    return frozen;
  }, kJobTimeout)) << farm.coordinator->log();
  farm.coordinator->signal(SIGKILL);
  ASSERT_NE(farm.coordinator->wait_for(5s), -1);
  tracker.poll();
  {
    const Db db(farm.db);
    EXPECT_GE(db.scalar("SELECT count(*) FROM refinements WHERE state='leased'"), 1);
  }
  farm.start_coordinator({}, port);
  for (auto& w : farm.workers) w->signal(SIGCONT);
  ASSERT_TRUE(wait_until([&] {
    tracker.poll();
    const proto::JobStatus* j = find_job(farm, sub.job_id());
    return j && j->state() == "done";
  }, kJobTimeout)) << farm.coordinator->log();
  tracker.poll();
  EXPECT_EQ(tracker.worse(), 0);
  const Db db(farm.db);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM cells WHERE state = 'done'"), 27);
  const proto::JobStatus* j = find_job(farm, sub.job_id());
  ASSERT_NE(j, nullptr);
  expect_sweeps_match_store(*j, farm.db);
}

// A schema-1 file (a table of the single-pass build, before table modes):
// the coordinator migrates it in place, its job becomes a single-pass job,
// and a new job in it is neighbour-consistent.
TEST(FarmQuality, SchemaOneFileIsMigratedAndItsJobsAreSinglePass) {
  TempDir dir;
  Farm farm(dir);
  farm.db = dir.file("old.sqlite");
  farm.start_coordinator();
  const proto::SubmitReply first = farm.client().submit(small_catch_job());
  farm.coordinator->signal(SIGKILL);
  ASSERT_NE(farm.coordinator->wait_for(5s), -1);
  {
    // Back to schema 1: no table_mode, no refinements, and cells.status without 'feasible'
    // (rebuilt from the released schema 1's definition, rows copied).
    store::Database db(farm.db, SQLITE_OPEN_READWRITE);
    const std::string v1 = test_support::kSchemaV1Sql;
    const std::size_t at = v1.find("CREATE TABLE cells (");
    const std::size_t end = v1.find("CREATE INDEX cells_by_state", at);  // the statement after it
    ASSERT_NE(at, std::string::npos);
    ASSERT_NE(end, std::string::npos);
    // Created under its own name (a renamed table's stored definition would differ from a real one).
    db.exec("BEGIN; ALTER TABLE jobs DROP COLUMN table_mode; DROP TABLE refinements; "
            "CREATE TEMP TABLE kept AS SELECT * FROM cells; DROP TABLE cells; " + v1.substr(at, end - at) +
            " INSERT INTO cells SELECT * FROM kept; DROP TABLE kept; "
            "CREATE INDEX cells_by_state ON cells (job_id, state); PRAGMA user_version=1; COMMIT;");
  }
  farm.start_coordinator();
  const Db db(farm.db);
  EXPECT_EQ(db.scalar("PRAGMA user_version"), 2);
  EXPECT_EQ(db.text("SELECT table_mode FROM jobs WHERE job_id=" + std::to_string(first.job_id())), "single-pass");
  EXPECT_EQ(db.scalar("SELECT count(*) FROM refinements"), 0);
  const proto::JobSpec spec = coordinator::make_job_spec(source_dir() + "/examples/catch.yaml", {2, 1, 1});
  const proto::SubmitReply second = farm.client().submit(spec);
  EXPECT_EQ(db.text("SELECT table_mode FROM jobs WHERE job_id=" + std::to_string(second.job_id())),
            "neighbour-consistent");
  const proto::JobStatus* j = find_job(farm, first.job_id());
  ASSERT_NE(j, nullptr);
  EXPECT_EQ(j->table(), proto::TABLE_SINGLE_PASS);
}

}  // namespace
}  // namespace trajlut::farm_test
