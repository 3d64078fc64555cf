// trajlut::lookup against tables written with the store's own schema (store_schema.h):
// nearest-neighbour answers vs a brute-force scan, tie-break, query validation, and the
// file checks `trajlut run/query/export` rely on.
#include "trajlut/lookup/lookup_table.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "trajlut/coordinator/store_schema.h"

namespace trajlut::lookup {
namespace {

namespace fs = std::filesystem;

// The fixture grid: a in [-1, 1] x 5 (step 0.5), b in [0, 10] x 3 (step 5), c fixed at 2.
// Cells row-major, last axis fastest: cell = ia * 3 + ib.
struct FixtureAxis {
  const char* name;
  double min, max;
  int points;
};
constexpr FixtureAxis kAxes[] = {{"a", -1, 1, 5}, {"b", 0, 10, 3}, {"c", 2, 2, 1}};
constexpr int kCells = 15;

// Status per cell: converged except these (cell 14 pending: no result yet).
const char* fixture_status(int cell) {
  switch (cell) {
    case 4: return "infeasible";
    case 9: return "failed";
    case 14: return nullptr;
    default: return "converged";
  }
}

std::vector<double> fixture_params(int cell) {
  const int ia = cell / 3;
  const int ib = cell % 3;
  return {-1 + 0.5 * ia, 5.0 * ib, 2.0};
}

void exec(sqlite3* db, const std::string& sql) {
  char* err = nullptr;
  ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err), SQLITE_OK) << (err ? err : "");
}

std::string json(const std::vector<double>& v) {
  std::string s = "[";
  char buf[32];
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%.17g", v[i]);
    s += (i ? "," : "") + std::string(buf);
  }
  return s + "]";
}

class LookupTableTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("trajlut-lookup-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    db_path_ = (dir_ / "table.sqlite").string();
    write_fixture(db_path_, coordinator::kSchemaVersion);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static void write_fixture(const std::string& path, int user_version) {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    // One transaction: a commit per row would fsync 20 times.
    exec(db, "BEGIN");
    exec(db, coordinator::kSchemaSql);
    exec(db, "PRAGMA user_version = " + std::to_string(user_version));
    exec(db,
         "INSERT INTO jobs VALUES (1, 'fixture', 'running', '0', 'fixture.yaml', 'name: x', 3, " +
             std::to_string(kCells) + ", 1000.5, NULL)");
    exec(db, "INSERT INTO job_files VALUES (1, 'robot.urdf', X'3c726f626f742f3e')");
    for (int k = 0; k < 3; ++k) {
      exec(db, "INSERT INTO axes VALUES (1, " + std::to_string(k) + ", '" + kAxes[k].name +
                   "', " + std::to_string(kAxes[k].min) + ", " + std::to_string(kAxes[k].max) +
                   ", " + std::to_string(kAxes[k].points) + ")");
    }
    for (int c = 0; c < kCells; ++c) {
      const std::string params = "'" + json(fixture_params(c)) + "'";
      const char* status = fixture_status(c);
      if (status == nullptr) {
        exec(db, "INSERT INTO cells (job_id, cell_id, params, state) VALUES (1, " +
                     std::to_string(c) + ", " + params + ", 'pending')");
        continue;
      }
      // Distinct, exactly representable values per cell: cost = c + 0.25, T = 1 + c / 8.
      const std::vector<double> coefficients = {0.5 * c, -0.5 * c, 0.125, 1.0 + c, 2.0, 3.0};
      exec(db,
           "INSERT INTO cells (job_id, cell_id, params, state, attempts, losses, status, reason, "
           "cost, max_violation, T, n_joints, n_ctrl, coefficients, n_via, t_via, q_via, "
           "base_pose_via, min_signed_distance, iterations, evaluations, starts, best_start, "
           "wall_s, collision_s, gpu_wait_s, dynamics_s, solver_s, worker, backend, gpu_name, "
           "attempt, n_seeds, stored_at) VALUES (1, " +
               std::to_string(c) + ", " + params + ", 'done', 1, 0, '" + status + "', 'r" +
               std::to_string(c) + "', " + std::to_string(c + 0.25) + ", 0, " +
               std::to_string(1 + c / 8.0) + ", 2, 3, '" + json(coefficients) +
               "', 2, '[0,1]', '[0,0,1,1]', '[]', 0.01, 7, 9, 1, 0, 0.5, 0.1, 0, 0.2, 0.2, "
               "'w', 'cpu', '', 1, 0, 1001)");
    }
    exec(db, "COMMIT");
    sqlite3_close(db);
  }

  fs::path dir_;
  std::string db_path_;
};

// Brute force: grid-step distance over the cells that qualify, ties to the lowest id.
int brute_force_nearest(const std::vector<double>& q, bool converged_only) {
  int best = -1;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int c = 0; c < kCells; ++c) {
    const char* status = fixture_status(c);
    if (status == nullptr) continue;
    if (converged_only && std::string(status) != "converged") continue;
    const std::vector<double> p = fixture_params(c);
    const double da = (q[0] - p[0]) / 0.5;
    const double db = (q[1] - p[1]) / 5.0;
    const double d2 = da * da + db * db;
    if (d2 < best_d2 - 1e-12) {
      best = c;
      best_d2 = d2;
    }
  }
  return best;
}

TEST_F(LookupTableTest, NearestMatchesBruteForceOnRandomQueries) {
  const LookupTable table = LookupTable::open(db_path_);
  EXPECT_EQ(table.n_stored(), 14u);
  EXPECT_EQ(table.n_converged(), 12u);
  std::mt19937 rng(20261214);
  std::uniform_real_distribution<double> ua(-1, 1), ub(0, 10);
  for (int i = 0; i < 500; ++i) {
    const std::vector<double> q = {ua(rng), ub(rng), 2.0};
    for (const bool converged_only : {true, false}) {
      NearestOptions options;
      options.converged_only = converged_only;
      const Match m = table.nearest(q, options);
      ASSERT_EQ(static_cast<int>(m.cell.cell_id), brute_force_nearest(q, converged_only))
          << "query " << q[0] << ", " << q[1];
      const std::vector<double> p = fixture_params(static_cast<int>(m.cell.cell_id));
      // Distance in grid steps, recomputed here; 1e-12: a few roundings of O(1) numbers.
      EXPECT_NEAR(m.distance, std::hypot((q[0] - p[0]) / 0.5, (q[1] - p[1]) / 5.0), 1e-12);
    }
  }
}

TEST_F(LookupTableTest, ReturnsTheStoredRowExactly) {
  const LookupTable table = LookupTable::open(db_path_);
  const Match m = table.nearest({0.01, 9.0, 2.0});  // nearest grid point a=0, b=10: cell 8
  ASSERT_EQ(m.cell.cell_id, 8u);
  EXPECT_EQ(m.cell.result.status, CellStatus::kConverged);
  // Values written with 17 digits round-trip exactly.
  EXPECT_EQ(m.cell.result.cost, 8.25);
  EXPECT_EQ(m.cell.result.T, 2.0);
  EXPECT_EQ(m.cell.result.coefficients, (std::vector<double>{4.0, -4.0, 0.125, 9.0, 2.0, 3.0}));
  EXPECT_EQ(m.cell.params, (std::vector<double>{0.0, 10.0, 2.0}));
  EXPECT_EQ(m.cell.result.reason, "r8");
  EXPECT_EQ(table.job_files().at("robot.urdf"), "<robot/>");
}

TEST_F(LookupTableTest, TiesGoToTheLowestCellId) {
  const LookupTable table = LookupTable::open(db_path_);
  // Midway between a=-1 and a=-0.5 at b=0: cells 0 and 3, both converged.
  EXPECT_EQ(table.nearest({-0.75, 0.0, 2.0}).cell.cell_id, 0u);
  // Centre of cells 0, 1, 3, 4 (4 infeasible): 0 is the lowest of the equidistant ones.
  EXPECT_EQ(table.nearest({-0.75, 2.5, 2.0}).cell.cell_id, 0u);
}

TEST_F(LookupTableTest, SkipsNonConvergedUnlessAsked) {
  const LookupTable table = LookupTable::open(db_path_);
  // Exactly on cell 4 (infeasible): converged-only answers a neighbour at 1 grid step.
  const Match converged = table.nearest({-0.5, 5.0, 2.0});
  EXPECT_NE(converged.cell.cell_id, 4u);
  EXPECT_DOUBLE_EQ(converged.distance, 1.0);
  NearestOptions any;
  any.converged_only = false;
  EXPECT_EQ(table.nearest({-0.5, 5.0, 2.0}, any).cell.cell_id, 4u);
}

TEST_F(LookupTableTest, ParamsFromAssignmentsValidates) {
  const LookupTable table = LookupTable::open(db_path_);
  EXPECT_EQ(table.params_from_assignments({"b=5", "a=0.25"}),
            (std::vector<double>{0.25, 5.0, 2.0}));  // c has one point: may be left out
  const auto expect_bad = [&](const std::vector<std::string>& a, const std::string& needle) {
    try {
      table.params_from_assignments(a);
      ADD_FAILURE() << "accepted " << needle;
    } catch (const LookupError& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_bad({"a=0", "b=1", "zz=3"}, "zz: unknown axis");
  expect_bad({"a=0"}, "missing --param b");
  expect_bad({"a=1.5", "b=1"}, "outside the table's range");
  expect_bad({"a=abc", "b=1"}, "'abc' is not a finite number");
  expect_bad({"a=nan", "b=1"}, "not a finite number");
  expect_bad({"a=0", "a=0", "b=1"}, "given twice");
  expect_bad({"a0"}, "not of the form name=value");
}

TEST_F(LookupTableTest, InspectTableFileKinds) {
  EXPECT_EQ(inspect_table_file(db_path_), TableFile::kCurrent);
  EXPECT_EQ(inspect_table_file((dir_ / "missing.sqlite").string()), TableFile::kMissing);
  const std::string empty = (dir_ / "empty.sqlite").string();
  std::ofstream(empty).close();
  EXPECT_EQ(inspect_table_file(empty), TableFile::kEmpty);

  const std::string text = (dir_ / "notes.txt").string();
  std::ofstream(text) << "these are not the tables you are looking for\n";
  EXPECT_THROW(inspect_table_file(text), LookupError);

  const std::string newer = (dir_ / "newer.sqlite").string();
  write_fixture(newer, coordinator::kSchemaVersion + 1);
  try {
    LookupTable::open(newer);
    ADD_FAILURE() << "opened a newer schema";
  } catch (const LookupError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadDatabase);
    EXPECT_NE(std::string(e.what()).find("schema version"), std::string::npos) << e.what();
  }
  EXPECT_THROW(inspect_table_file(newer), LookupError);
}

TEST(ParseJsonNumbers, StrictFlatArrays) {
  EXPECT_EQ(parse_json_numbers("[]"), std::vector<double>{});
  EXPECT_EQ(parse_json_numbers(" [1, -2.5e-3 ,0.1] "), (std::vector<double>{1, -2.5e-3, 0.1}));
  for (const char* bad : {"", "[", "[1,]", "[1 2]", "[nan]", "[inf]", "[0x10]", "[1]x", "{}",
                          "[[1]]", "[1e999]"}) {
    EXPECT_THROW(parse_json_numbers(bad), std::invalid_argument) << bad;
  }
}

}  // namespace
}  // namespace trajlut::lookup
