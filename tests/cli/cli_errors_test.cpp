// Bad invocations and bad input, through the real `trajlut` binary: each one exits with
// its documented non-zero code, names the problem on stderr, and leaves the database file
// byte-for-byte as it was (or absent, if it did not exist).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "child_process.h"
#include "fixture_db.h"
#include "trajlut/store/schema.h"

namespace trajlut::test {
namespace {

namespace fs = std::filesystem;

const std::string kTrajlut = TRAJLUT_BIN;
const std::string kSource = TRAJLUT_SOURCE_DIR;

class CliErrorsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("trajlut-cli-errors-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    table_ = path("table.sqlite");
    write_fixture_table(table_, store::kSchemaSql, store::kSchemaVersion);
    // Scenario variants live beside a copy of the robots/ folder, so relative URDF paths
    // resolve exactly as they do for examples/capture.yaml.
    fs::copy(kSource + "/examples/robots", dir_ / "robots", fs::copy_options::recursive);
    capture_ = read_file(kSource + "/examples/capture.yaml");
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // capture.yaml with one regex substitution (which must match), written to dir_/name.
  std::string scenario_variant(const std::string& name, const std::string& pattern,
                               const std::string& replacement) {
    const std::string text = std::regex_replace(capture_, std::regex(pattern), replacement);
    EXPECT_NE(text, capture_) << "pattern " << pattern << " did not match capture.yaml";
    std::ofstream(path(name)) << text;
    return path(name);
  }

  // Runs trajlut, checks exit code and an expected piece of the message on stderr, and
  // that `db` (if given) is unchanged.
  void expect_failure(const std::vector<std::string>& args, int exit_code,
                      const std::string& message, const std::string& db = "") {
    const bool existed = !db.empty() && fs::exists(db);
    const std::string before = existed ? read_file(db) : "";
    std::vector<std::string> argv = {kTrajlut};
    argv.insert(argv.end(), args.begin(), args.end());
    const ChildResult r = run_child(argv, dir_.string());
    std::string cmd;
    for (const auto& a : args) cmd += " " + a;
    EXPECT_EQ(r.exit_code, exit_code) << "trajlut" << cmd << "\nstderr: " << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos)
        << "trajlut" << cmd << "\nexpected on stderr: " << message << "\nstderr: " << r.err;
    if (!db.empty()) {
      if (existed) {
        EXPECT_EQ(read_file(db), before) << "trajlut" << cmd << " modified " << db;
      } else {
        EXPECT_FALSE(fs::exists(db)) << "trajlut" << cmd << " created " << db;
      }
      // No journal or WAL left behind either: nothing was opened for writing.
      EXPECT_FALSE(fs::exists(db + "-journal")) << cmd;
      EXPECT_FALSE(fs::exists(db + "-wal")) << cmd;
    }
  }

  fs::path dir_;
  std::string table_;
  std::string capture_;
};

// ---- invocation -------------------------------------------------------------------------

TEST_F(CliErrorsTest, UnknownSubcommand) {
  expect_failure({"frobnicate", "--db", table_}, 2, "unknown subcommand 'frobnicate'", table_);
}

TEST_F(CliErrorsTest, NoSubcommand) { expect_failure({}, 2, "subcommand"); }

TEST_F(CliErrorsTest, UnknownOption) {
  expect_failure({"query", "--db", table_, "--frob"}, 2, "--frob", table_);
}

TEST_F(CliErrorsTest, MissingRequiredDb) {
  expect_failure({"run", kSource + "/examples/capture.yaml"}, 2, "--db is required");
}

TEST_F(CliErrorsTest, ExportUnknownFormat) {
  expect_failure({"export", "--db", table_, "--format", "xml"}, 2, "xml", table_);
}

// ---- job / scenario files ---------------------------------------------------------------

TEST_F(CliErrorsTest, RunMissingScenarioFile) {
  expect_failure({"run", path("nope.yaml"), "--db", table_}, 3, "nope.yaml: no such scenario file",
                 table_);
}

TEST_F(CliErrorsTest, RunBadYamlSyntaxLeavesNewDbUncreated) {
  const std::string bad = scenario_variant("bad_syntax.yaml", "name: capture", "name: [capture");
  const std::string fresh = path("fresh.sqlite");
  expect_failure({"run", bad, "--db", fresh}, 2, "bad_syntax.yaml", fresh);
}

TEST_F(CliErrorsTest, RunWrongFieldTypeNamesTheField) {
  const std::string bad =
      scenario_variant("wrong_type.yaml", "via_points: 40", "via_points: forty");
  expect_failure({"run", bad, "--db", table_}, 2, "via_points", table_);
}

// Settings every solve would fail on are refused before any cell runs (formerly exit 0 with
// every cell failed in the table).
TEST_F(CliErrorsTest, RunUnsolvableSettingsNameTheFieldAndItsBounds) {
  expect_failure({"run", scenario_variant("ctrl.yaml", "control_points: 6", "control_points: 1"), "--db", table_}, 2,
                 "problem.control_points: must be in [2, 64]", table_);
  expect_failure({"run", scenario_variant("tmax.yaml", "T_max: 12", "T_max: 1e7"), "--db", table_}, 2,
                 "problem.T_max: must be <= 1000 s", table_);
  expect_failure({"run", scenario_variant("dup.yaml", "  T_max: 12", "  T_max: 12\n  T_max: 13"), "--db", table_}, 2,
                 "problem.T_max: duplicate key", table_);
}

TEST_F(CliErrorsTest, RunUnknownFieldNamesTheField) {
  const std::string bad =
      scenario_variant("typo.yaml", "safety_margin: 0.02", "safety_margn: 0.02");
  expect_failure({"run", bad, "--db", table_}, 2, "safety_margn", table_);
}

TEST_F(CliErrorsTest, RunMissingUrdf) {
  const std::string bad = scenario_variant("no_urdf.yaml", "robots/servicer_iiwa.urdf",
                                           "robots/missing.urdf");
  expect_failure({"run", bad, "--db", table_}, 2, "missing.urdf", table_);
}

TEST_F(CliErrorsTest, RunGridPointsForWrongAxisCount) {
  expect_failure({"run", kSource + "/examples/capture.yaml", "--db", table_, "--grid-points",
                  "2,2"},
                 2, "2 counts for 6 axes", table_);
}

TEST_F(CliErrorsTest, SubmitBadJobFileIsRejectedBeforeConnecting) {
  const std::string bad =
      scenario_variant("bad_submit.yaml", "via_points: 40", "via_points: forty");
  // Port 1 on loopback has no coordinator: the failure must be the file's, not the socket's.
  expect_failure({"submit", bad, "--endpoint", "tcp://127.0.0.1:1", "--timeout", "0.5"}, 2,
                 "via_points");
}

// ---- databases --------------------------------------------------------------------------

TEST_F(CliErrorsTest, RunOnATextFileIsNotATable) {
  const std::string notes = path("notes.sqlite");
  std::ofstream(notes) << "not a database\n";
  expect_failure({"run", kSource + "/examples/capture.yaml", "--db", notes}, 4,
                 "not an SQLite database", notes);
}

TEST_F(CliErrorsTest, RunOnAForeignSqliteDatabase) {
  const std::string foreign = path("foreign.sqlite");
  store::Database(foreign, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE)
      .exec("CREATE TABLE customers (id INTEGER PRIMARY KEY, name TEXT)");
  expect_failure({"run", kSource + "/examples/capture.yaml", "--db", foreign}, 4,
                 "not a trajlut table", foreign);
}

TEST_F(CliErrorsTest, RunOnANewerSchemaVersion) {
  const std::string newer = path("newer.sqlite");
  write_fixture_table(newer, store::kSchemaSql, store::kSchemaVersion + 1);
  expect_failure({"run", kSource + "/examples/capture.yaml", "--db", newer}, 4,
                 "schema version " + std::to_string(store::kSchemaVersion + 1), newer);
}

TEST_F(CliErrorsTest, QueryWrongSchemaVersion) {
  const std::string newer = path("newer.sqlite");
  write_fixture_table(newer, store::kSchemaSql, store::kSchemaVersion + 1);
  expect_failure({"query", "--db", newer, "--param", "a=0", "--param", "b=0"}, 4,
                 "schema version", newer);
}

TEST_F(CliErrorsTest, QueryMissingDb) {
  const std::string missing = path("missing.sqlite");
  expect_failure({"query", "--db", missing, "--param", "a=0"}, 3, "no such database file",
                 missing);
}

TEST_F(CliErrorsTest, ExportMissingDb) {
  const std::string missing = path("missing.sqlite");
  expect_failure({"export", "--db", missing, "--format", "csv"}, 3, "no such database file",
                 missing);
}

// ---- export outputs: never a database, never an existing file without --force ----------

TEST_F(CliErrorsTest, ExportOutIsTheDatabase) {
  expect_failure({"export", "--db", table_, "--format", "csv", "--out", table_}, 2,
                 "is the database being exported", table_);
  expect_failure({"export", "--db", table_, "--format", "json", "--out", table_, "--force"}, 2,
                 "is the database being exported", table_);
}

TEST_F(CliErrorsTest, ExportOutIsTheDatabaseUnderAnotherName) {
  fs::create_directories(dir_ / "sub");
  expect_failure({"export", "--db", table_, "--format", "csv", "--out", path("sub/../table.sqlite")},
                 2, "is the database being exported", table_);
  const std::string link = path("link.sqlite");
  fs::create_hard_link(table_, link);
  expect_failure({"export", "--db", link, "--format", "csv", "--out", table_}, 2,
                 "is the database being exported", table_);
}

TEST_F(CliErrorsTest, ExportOutIsAnotherSqliteFileEvenWithForce) {
  const std::string other = path("other.sqlite");
  write_fixture_table(other, store::kSchemaSql, store::kSchemaVersion);
  expect_failure({"export", "--db", table_, "--format", "csv", "--out", other, "--force"}, 2,
                 "is an SQLite database; export never replaces one", other);
  EXPECT_EQ(read_file(other).substr(0, 15), "SQLite format 3");
}

TEST_F(CliErrorsTest, ExportOutIsADatabasesWalFile) {
  const std::string other = path("other.sqlite");
  write_fixture_table(other, store::kSchemaSql, store::kSchemaVersion);
  const std::string wal = other + "-wal";
  std::ofstream(wal) << "wal bytes";
  expect_failure({"export", "--db", table_, "--format", "csv", "--out", wal, "--force"}, 2,
                 "belongs to the SQLite database", table_);
  EXPECT_EQ(read_file(wal), "wal bytes");
}

TEST_F(CliErrorsTest, ExportOutExistingFileNeedsForce) {
  const std::string notes = path("notes.csv");
  std::ofstream(notes) << "keep me\n";
  expect_failure({"export", "--db", table_, "--format", "csv", "--out", notes}, 2,
                 "exists; pass --force to replace it", table_);
  EXPECT_EQ(read_file(notes), "keep me\n");
  const ChildResult r = run_child(
      {kTrajlut, "export", "--db", table_, "--format", "csv", "--out", notes, "--force"},
      dir_.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_file(notes).rfind("job_id,cell_id,a,b,c,state", 0), 0u) << read_file(notes);
}

// ---- query parameters -------------------------------------------------------------------

TEST_F(CliErrorsTest, QueryUnknownAxis) {
  expect_failure({"query", "--db", table_, "--param", "a=0", "--param", "b=0", "--param",
                  "wx=0.1"},
                 2, "wx: unknown axis (this table's axes: a, b, c)", table_);
}

TEST_F(CliErrorsTest, QueryValueOutOfRange) {
  expect_failure({"query", "--db", table_, "--param", "a=1.5", "--param", "b=0"}, 2,
                 "outside the table's range", table_);
}

TEST_F(CliErrorsTest, QueryValueNotANumber) {
  expect_failure({"query", "--db", table_, "--param", "a=zero", "--param", "b=0"}, 2,
                 "'zero' is not a finite number", table_);
}

TEST_F(CliErrorsTest, QueryMissingAxis) {
  expect_failure({"query", "--db", table_, "--param", "a=0"}, 2, "missing --param b", table_);
}

TEST_F(CliErrorsTest, QueryUnknownJob) {
  expect_failure({"query", "--db", table_, "--job", "7", "--param", "a=0", "--param", "b=0"}, 3,
                 "no job 7", table_);
}

// ---- job ids: positive integers only (no wrap-around of -1, no 0 for "the default job") --

TEST_F(CliErrorsTest, NegativeJobIdIsRefusedBeforeConnecting) {
  expect_failure({"cancel", "-1", "--endpoint", "tcp://127.0.0.1:1", "--timeout", "0.3"}, 2,
                 "job id '-1': expected a positive integer");
  expect_failure({"status", "--job", "-7", "--endpoint", "tcp://127.0.0.1:1", "--timeout", "0.3"},
                 2, "job id '-7': expected a positive integer");
}

TEST_F(CliErrorsTest, JobZeroIsNotTheDefaultJob) {
  expect_failure({"export", "--db", table_, "--format", "csv", "--job", "0"}, 2,
                 "job id '0': expected a positive integer", table_);
  expect_failure({"query", "--db", table_, "--job", "0", "--param", "a=0", "--param", "b=0"}, 2,
                 "job id '0': expected a positive integer", table_);
  expect_failure({"cancel", "0", "--endpoint", "tcp://127.0.0.1:1", "--timeout", "0.3"}, 2,
                 "job id '0'");
}

// ---- coordinator ------------------------------------------------------------------------

TEST_F(CliErrorsTest, StatusWithoutCoordinatorTimesOut) {
  // Nothing listens on loopback port 1: the request times out (exit 5), it does not hang.
  expect_failure({"status", "--endpoint", "tcp://127.0.0.1:1", "--timeout", "0.3"}, 5,
                 "tcp://127.0.0.1:1");
}

// ---- the disk fails under `run` -----------------------------------------------------------

TEST_F(CliErrorsTest, RunOnAFullDiskFailsNamingTheTableAndTheTableSurvives) {
  const std::string db = path("full.sqlite");
  const std::string run = kTrajlut + " run " + kSource +
                          "/examples/catch.yaml --db " + db + " --cpu --threads 1 --grid-points 2";
  // A file-size limit of 70 KiB (SIGXFSZ ignored: writes past it fail with EFBIG) is room
  // for the job but not for all its results: the coordinator's commit fails mid-run.
  const ChildResult full =
      run_child({"/bin/bash", "-c", "trap '' XFSZ; ulimit -f 70; exec " + run}, dir_.string());
  EXPECT_EQ(full.exit_code, 1) << full.err;
  EXPECT_NE(full.err.find("trajlut: error: sqlite: database '" + db + "'"), std::string::npos)
      << full.err;
  EXPECT_EQ(full.err.find("no reply from the coordinator"), std::string::npos) << full.err;
  {
    const store::Database check(db, SQLITE_OPEN_READONLY);
    store::Statement s(check.get(), "PRAGMA integrity_check");
    ASSERT_TRUE(s.step());
    EXPECT_EQ(s.text(0), "ok");
  }
  // With room again the same command resumes and completes the table.
  const ChildResult resumed = run_child({"/bin/bash", "-c", "exec " + run}, dir_.string());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  const store::Database check(db, SQLITE_OPEN_READONLY);
  store::Statement s(check.get(), "SELECT count(*) FROM cells WHERE state='done'");
  ASSERT_TRUE(s.step());
  EXPECT_EQ(s.int64(0), 8);
}

// ---- the good path of the same fixture, so the checks above cannot pass vacuously -------

TEST_F(CliErrorsTest, QueryOnTheFixtureSucceeds) {
  const std::string before = read_file(table_);
  const ChildResult r = run_child(
      {kTrajlut, "query", "--db", table_, "--param", "a=0.1", "--param", "b=4", "--json"},
      dir_.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // a=0.1 -> nearest a=0 (index 2), b=4 -> nearest b=5 (index 1): cell 7, converged.
  EXPECT_NE(r.out.find("\"cell_id\":7,"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"cost\":7.25,"), std::string::npos) << r.out;
  EXPECT_EQ(read_file(table_), before);
}

}  // namespace
}  // namespace trajlut::test
