// End to end through the real `trajlut` binary on examples/catch.yaml with a tiny grid:
// run completes, a re-run recomputes nothing, an interrupted run resumes, and export and
// query return exactly what SQLite holds.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "child_process.h"

namespace trajlut::test {
namespace {

namespace fs = std::filesystem;
using google::protobuf::Struct;
using google::protobuf::Value;

const std::string kTrajlut = TRAJLUT_BIN;
const std::string kCoordinator = TRAJLUT_COORDINATOR_BIN;
const std::string kCatch = std::string(TRAJLUT_SOURCE_DIR) + "/examples/catch.yaml";

// One row of `cells` as SQLite holds it, read independently of trajlut::lookup.
struct Row {
  std::string state, status;
  int attempts = 0;
  double cost = 0, T = 0, max_violation = 0, stored_at = 0;
  std::vector<double> params, coefficients;
};

std::vector<double> numbers_from_json(const std::string& text) {
  Value v;
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(text, &v).ok()) << text;
  std::vector<double> out;
  for (const Value& x : v.list_value().values()) out.push_back(x.number_value());
  return out;
}

std::map<long long, Row> read_rows(const std::string& db_path) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_busy_timeout(db, 5000);
  sqlite3_stmt* s = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db,
                               "SELECT cell_id, state, IFNULL(status, ''), attempts, "
                               "IFNULL(cost, 0), IFNULL(T, 0), IFNULL(max_violation, 0), "
                               "IFNULL(stored_at, 0), params, IFNULL(coefficients, '[]') "
                               "FROM cells ORDER BY cell_id",
                               -1, &s, nullptr),
            SQLITE_OK);
  std::map<long long, Row> rows;
  while (sqlite3_step(s) == SQLITE_ROW) {
    Row r;
    r.state = reinterpret_cast<const char*>(sqlite3_column_text(s, 1));
    r.status = reinterpret_cast<const char*>(sqlite3_column_text(s, 2));
    r.attempts = sqlite3_column_int(s, 3);
    r.cost = sqlite3_column_double(s, 4);
    r.T = sqlite3_column_double(s, 5);
    r.max_violation = sqlite3_column_double(s, 6);
    r.stored_at = sqlite3_column_double(s, 7);
    r.params = numbers_from_json(reinterpret_cast<const char*>(sqlite3_column_text(s, 8)));
    r.coefficients = numbers_from_json(reinterpret_cast<const char*>(sqlite3_column_text(s, 9)));
    rows[sqlite3_column_int64(s, 0)] = r;
  }
  sqlite3_finalize(s);
  sqlite3_close(db);
  return rows;
}

int stored_count(const std::map<long long, Row>& rows) {
  int n = 0;
  for (const auto& [id, r] : rows) n += (r.state == "done" || r.state == "failed") ? 1 : 0;
  return n;
}

// RFC 4180 CSV (quoted fields may hold commas and doubled quotes).
std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1);
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      rows.back().push_back(field);
      field.clear();
    } else if (c == '\n') {
      rows.back().push_back(field);
      field.clear();
      rows.emplace_back();
    } else {
      field += c;
    }
  }
  if (rows.back().empty()) rows.pop_back();
  return rows;
}

Struct parse_json_object(const std::string& text) {
  Struct s;
  const auto status = google::protobuf::util::JsonStringToMessage(text, &s);
  EXPECT_TRUE(status.ok()) << status.ToString() << "\n" << text.substr(0, 400);
  return s;
}

std::string format_param(const std::string& name, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s=%.17g", name.c_str(), v);
  return buf;
}

class CliEndToEnd : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("trajlut-cli-e2e-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    db_ = (dir_ / "catch.sqlite").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  ChildResult trajlut(std::vector<std::string> args) {
    args.insert(args.begin(), kTrajlut);
    return run_child(args, dir_.string());
  }

  std::vector<std::string> run_args(const std::string& grid) const {
    // Two solver threads: the test machine budget (2 cores).
    return {"run", kCatch, "--db", db_, "--grid-points", grid, "--threads", "2",
            "--log-interval", "0"};
  }

  fs::path dir_;
  std::string db_;
};

TEST_F(CliEndToEnd, RunResumeExportQuery) {
  // 2 x 2 x 1 grid over (y, vx, vz): 4 cells.
  const ChildResult first = trajlut(run_args("2,2,1"));
  ASSERT_EQ(first.exit_code, 0) << first.err;
  EXPECT_NE(first.out.find("computed now 4, already stored 0"), std::string::npos) << first.out;
  // Not a terminal: plain progress lines, the last one complete.
  EXPECT_NE(first.err.find("progress: 4/4 cells (100.0%)"), std::string::npos) << first.err;
  // The backend is said, never chosen silently: one worker per GPU, or (on a
  // machine or build without CUDA, as on the CI machine) the CPU fallback by name.
  const bool said_gpu = first.err.find("CUDA collision: worker 0 on GPU 0") != std::string::npos;
  const bool said_cpu = first.err.find("no usable CUDA device: 1 CPU worker(s) x 2 solver thread(s), CPU collision") !=
                        std::string::npos;
  EXPECT_TRUE(said_gpu != said_cpu) << first.err;

  const std::map<long long, Row> rows = read_rows(db_);
  ASSERT_EQ(rows.size(), 4u);
  for (const auto& [id, r] : rows) {
    EXPECT_EQ(r.state, "done") << "cell " << id;
    EXPECT_EQ(r.attempts, 1) << "cell " << id;
    EXPECT_FALSE(r.coefficients.empty()) << "cell " << id;
    EXPECT_GT(r.T, 0) << "cell " << id;
  }

  // Re-run on the same table: nothing recomputed, rows byte-identical in their results.
  const ChildResult again = trajlut(run_args("2,2,1"));
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("computed now 0, already stored 4"), std::string::npos) << again.out;
  const std::map<long long, Row> after = read_rows(db_);
  ASSERT_EQ(after.size(), rows.size());
  for (const auto& [id, r] : rows) {
    EXPECT_EQ(after.at(id).stored_at, r.stored_at) << "cell " << id << " was re-stored";
    EXPECT_EQ(after.at(id).attempts, r.attempts) << "cell " << id << " was re-issued";
    EXPECT_EQ(after.at(id).cost, r.cost) << "cell " << id;
  }

  // export csv: one row per cell, numbers equal to SQLite's (17 digits round-trip exactly).
  const std::string csv_path = (dir_ / "catch.csv").string();
  const ChildResult csv = trajlut({"export", "--db", db_, "--format", "csv", "--out", csv_path});
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  const auto table = parse_csv(read_file(csv_path));
  ASSERT_EQ(table.size(), 1 + rows.size());
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < table[0].size(); ++i) col[table[0][i]] = i;
  for (const char* name : {"cell_id", "y", "vx", "vz", "status", "cost", "T", "coefficients"}) {
    ASSERT_TRUE(col.count(name)) << "no CSV column " << name;
  }
  for (std::size_t i = 1; i < table.size(); ++i) {
    const auto& f = table[i];
    ASSERT_EQ(f.size(), table[0].size()) << "CSV row " << i;
    const Row& r = rows.at(std::stoll(f[col["cell_id"]]));
    EXPECT_EQ(f[col["status"]], r.status);
    EXPECT_EQ(std::strtod(f[col["cost"]].c_str(), nullptr), r.cost);
    EXPECT_EQ(std::strtod(f[col["T"]].c_str(), nullptr), r.T);
    EXPECT_EQ(std::strtod(f[col["y"]].c_str(), nullptr), r.params[0]);
    EXPECT_EQ(std::strtod(f[col["vx"]].c_str(), nullptr), r.params[1]);
    EXPECT_EQ(numbers_from_json(f[col["coefficients"]]), r.coefficients);
  }

  // export json: the same numbers through a real JSON parser.
  const ChildResult json = trajlut({"export", "--db", db_, "--format", "json"});
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const Struct doc = parse_json_object(json.out);
  const auto& cells = doc.fields().at("cells").list_value().values();
  ASSERT_EQ(static_cast<std::size_t>(cells.size()), rows.size());
  for (const Value& c : cells) {
    const auto& f = c.struct_value().fields();
    const Row& r = rows.at(static_cast<long long>(f.at("cell_id").number_value()));
    EXPECT_EQ(f.at("cost").number_value(), r.cost);
    EXPECT_EQ(f.at("max_violation").number_value(), r.max_violation);
    std::vector<double> coefficients;
    for (const Value& x : f.at("coefficients").list_value().values()) {
      coefficients.push_back(x.number_value());
    }
    EXPECT_EQ(coefficients, r.coefficients);
  }
  EXPECT_EQ(doc.fields().at("job").struct_value().fields().at("axes").list_value().values_size(), 3);

  // query at each cell's own parameters returns that cell (distance 0) and its numbers.
  const std::string db_bytes = read_file(db_);
  for (const auto& [id, r] : rows) {
    const ChildResult q = trajlut({"query", "--db", db_, "--any-status", "--json", "--param",
                                   format_param("y", r.params[0]), "--param",
                                   format_param("vx", r.params[1])});
    ASSERT_EQ(q.exit_code, 0) << q.err;
    const Struct answer = parse_json_object(q.out);
    const auto& cell = answer.fields().at("cell").struct_value().fields();
    EXPECT_EQ(static_cast<long long>(cell.at("cell_id").number_value()), id);
    EXPECT_EQ(answer.fields().at("distance_grid_steps").number_value(), 0.0);
    EXPECT_EQ(cell.at("cost").number_value(), r.cost);
    EXPECT_EQ(cell.at("T").number_value(), r.T);
  }
  EXPECT_EQ(read_file(db_), db_bytes) << "query modified the table";

  // --reoptimize: the planner runs at a point between cells, warm-started from the nearest
  // stored trajectory, with the scenario rebuilt from the table alone; nothing is written.
  const Row& r0 = rows.at(0);
  const ChildResult re = trajlut({"query", "--db", db_, "--any-status", "--json", "--reoptimize",
                                  "--backend", "cpu", "--param", format_param("y", r0.params[0] + 0.05),
                                  "--param", format_param("vx", r0.params[1])});
  ASSERT_EQ(re.exit_code, 0) << re.err;
  const Struct answer = parse_json_object(re.out);
  const auto& reopt = answer.fields().at("reoptimized").struct_value().fields();
  EXPECT_GT(reopt.at("T").number_value(), 0);
  EXPECT_EQ(reopt.at("coefficients").list_value().values_size(),
            static_cast<int>(r0.coefficients.size()));
  EXPECT_EQ(answer.fields().at("reoptimize_backend").string_value(), "cpu");
  EXPECT_EQ(read_file(db_), db_bytes) << "query --reoptimize modified the table";
}

// submit / status / cancel against a trajlut-coordinator daemon (no workers: the job stays
// pending, which is what status should then say).
TEST_F(CliEndToEnd, SubmitStatusCancelAgainstTheDaemon) {
  const std::string daemon_db = (dir_ / "farm.sqlite").string();
  const fs::path daemon_dir = dir_ / "daemon";
  fs::create_directories(daemon_dir);
  const pid_t daemon = start_child({kCoordinator, "--endpoint", "tcp://127.0.0.1:*", "--db",
                                    daemon_db, "--log-level", "warn"},
                                   daemon_dir.string());
  // The daemon prints "endpoint <resolved>" once bound.
  std::string endpoint;
  for (int i = 0; i < 200 && endpoint.empty(); ++i) {
    const std::string out = read_file((daemon_dir / "child.stdout").string());
    const std::size_t at = out.find("endpoint ");
    const std::size_t eol = out.find('\n', at);
    if (at != std::string::npos && eol != std::string::npos) endpoint = out.substr(at + 9, eol - at - 9);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_FALSE(endpoint.empty()) << "trajlut-coordinator did not report its endpoint";

  const ChildResult submitted =
      trajlut({"submit", kCatch, "--grid-points", "2,1,3", "--name", "tiny", "--endpoint", endpoint});
  ASSERT_EQ(submitted.exit_code, 0) << submitted.err;
  EXPECT_NE(submitted.out.find("job 1 submitted: 6 cells"), std::string::npos) << submitted.out;
  const ChildResult again = trajlut(
      {"submit", kCatch, "--grid-points", "2,1,3", "--resume", "--endpoint", endpoint});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("job 1 resumed: 6 cells"), std::string::npos) << again.out;

  const ChildResult status = trajlut({"status", "--json", "--endpoint", endpoint});
  ASSERT_EQ(status.exit_code, 0) << status.err;
  const Struct reply = parse_json_object(status.out);
  const auto& jobs = reply.fields().at("jobs").list_value().values();
  ASSERT_EQ(jobs.size(), 1);
  const auto& job = jobs[0].struct_value().fields();
  EXPECT_EQ(job.at("name").string_value(), "tiny");
  EXPECT_EQ(job.at("state").string_value(), "running");
  // uint64 fields are JSON strings in proto3's JSON mapping.
  EXPECT_EQ(job.at("n_cells").string_value(), "6");
  EXPECT_EQ(job.at("pending").string_value(), "6");
  EXPECT_EQ(job.at("axes").list_value().values_size(), 3);

  const ChildResult table = trajlut({"status", "--endpoint", endpoint});
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("tiny"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("0/6 (0.0%)"), std::string::npos) << table.out;

  const ChildResult cancelled = trajlut({"cancel", "1", "--endpoint", endpoint});
  ASSERT_EQ(cancelled.exit_code, 0) << cancelled.err;
  EXPECT_NE(cancelled.out.find("job 1: cancelled"), std::string::npos) << cancelled.out;
  const ChildResult missing = trajlut({"cancel", "99", "--endpoint", endpoint});
  EXPECT_EQ(missing.exit_code, 3) << missing.err;

  ::kill(daemon, SIGTERM);
  const ChildResult stopped = finish_child(daemon, daemon_dir.string());
  EXPECT_EQ(stopped.exit_code, 0) << stopped.err;
}

// --seeded-starts reaches the embedded workers of a single-pass table (the budget it bounds):
// on the whole catch grid (27 cells, some
// infeasible, whose seeds all fail) no seeded cell runs more than 2 starts and the
// infeasible seeded ones run exactly 2 (the default would run 3 seeds + 1 heuristic),
// while cells without seeds keep the scenario's 4 cold starts.
TEST_F(CliEndToEnd, RunSeededStartsBoundsSeededCells) {
  // One solver thread: cells are handed out and finished one at a time, so which
  // cells have seeds (converged neighbours) is the same on every run.
  const std::vector<std::string> args = {"run", kCatch, "--db", db_, "--grid-points", "3", "--threads", "1",
                                         "--log-interval", "0", "--cpu", "--seeded-starts", "2",
                                         "--table", "single-pass"};
  const ChildResult r = trajlut(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db_.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT n_seeds, status, starts FROM cells WHERE state = 'done'", -1, &s, nullptr),
            SQLITE_OK);
  int cells = 0, seeded_infeasible = 0;
  while (sqlite3_step(s) == SQLITE_ROW) {
    ++cells;
    const int n_seeds = sqlite3_column_int(s, 0), starts = sqlite3_column_int(s, 2);
    const std::string status = reinterpret_cast<const char*>(sqlite3_column_text(s, 1));
    if (n_seeds == 0) {
      EXPECT_EQ(starts, 4);
    } else {
      EXPECT_LE(starts, 2);
      if (status == "infeasible") {
        EXPECT_EQ(starts, 2);
        ++seeded_infeasible;
      }
    }
  }
  sqlite3_finalize(s);
  sqlite3_close(db);
  EXPECT_EQ(cells, 27);
  // The grid has infeasible cells next to converged ones: the bound is exercised.
  EXPECT_GT(seeded_infeasible, 0);
}

TEST_F(CliEndToEnd, InterruptedRunResumesWithoutRecomputing) {
  // 3 x 2 x 1 = 6 cells, one solver thread so the run is still going when interrupted.
  // A single-pass table: its committed rows are final, so "kept as is" is exact (a
  // neighbour-consistent table may replace a row by a better one).
  std::vector<std::string> args = {kTrajlut, "run", kCatch, "--db", db_, "--grid-points", "3,2,1",
                                   "--threads", "1", "--log-interval", "0", "--table", "single-pass"};
  const pid_t pid = start_child(args, dir_.string());
  // Interrupt once at least one cell is committed (the table exists and has a result).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  int stored_before_interrupt = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (fs::exists(db_)) {
      sqlite3* db = nullptr;
      if (sqlite3_open_v2(db_.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
        sqlite3_busy_timeout(db, 1000);
        sqlite3_stmt* s = nullptr;
        if (sqlite3_prepare_v2(db, "SELECT COUNT(*) FROM cells WHERE state = 'done'", -1, &s,
                               nullptr) == SQLITE_OK &&
            sqlite3_step(s) == SQLITE_ROW) {
          stored_before_interrupt = sqlite3_column_int(s, 0);
        }
        sqlite3_finalize(s);
      }
      sqlite3_close(db);
    }
    if (stored_before_interrupt > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_GT(stored_before_interrupt, 0) << "no cell stored within 60 s";
  ::kill(pid, SIGINT);
  const ChildResult interrupted = finish_child(pid, dir_.string());
  const std::map<long long, Row> partial = read_rows(db_);
  const int stored = stored_count(partial);
  if (stored == 6) {
    // Every cell landed before the signal took effect: then the run must have succeeded.
    GTEST_SKIP() << "the run finished before SIGINT arrived; nothing left to resume";
  }
  ASSERT_EQ(interrupted.exit_code, 130) << interrupted.err;
  EXPECT_NE(interrupted.err.find("run the same command again to resume"), std::string::npos)
      << interrupted.err;

  args.erase(args.begin());
  const ChildResult resumed = trajlut(args);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.out.find("computed now " + std::to_string(6 - stored) + ", already stored " +
                             std::to_string(stored)),
            std::string::npos)
      << resumed.out;
  const std::map<long long, Row> complete = read_rows(db_);
  EXPECT_EQ(stored_count(complete), 6);
  for (const auto& [id, r] : partial) {
    if (r.state != "done") continue;
    // Committed before the interrupt: kept as is, not solved again.
    EXPECT_EQ(complete.at(id).stored_at, r.stored_at) << "cell " << id;
    EXPECT_EQ(complete.at(id).attempts, r.attempts) << "cell " << id;
  }
}

}  // namespace
}  // namespace trajlut::test
