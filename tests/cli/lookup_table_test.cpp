// trajlut::lookup against tables written with the store's own schema (trajlut/store/schema.h):
// nearest-neighbour answers vs a brute-force scan, tie-break, query validation, and the
// file checks `trajlut run/query/export` rely on.
#include "trajlut/store/lookup_table.h"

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

#include "fixture_db.h"
#include "trajlut/common/json.h"
#include "trajlut/store/schema.h"

namespace trajlut::lookup {
namespace {

namespace fs = std::filesystem;

using test::fixture_params;
using test::fixture_status;
using test::kFixtureCells;
constexpr int kCells = kFixtureCells;

class LookupTableTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("trajlut-lookup-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    db_path_ = (dir_ / "table.sqlite").string();
    write_fixture(db_path_, store::kSchemaVersion);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static void write_fixture(const std::string& path, int user_version) {
    test::write_fixture_table(path, store::kSchemaSql, user_version);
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
  write_fixture(newer, store::kSchemaVersion + 1);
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
