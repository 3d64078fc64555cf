// trajlut::online::Replanner on a table of examples/catch.yaml computed by `trajlut run`:
// which start answers where, the answer's validity, the deadline's best-so-far contract, and
// one table shared by Replanners on several threads.
#include "trajlut/online/replanner.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

namespace trajlut::online {
namespace {

namespace fs = std::filesystem;
using lookup::OnlineTable;
using lookup::StartKind;

class ReplannerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / ("trajlut-replanner-" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    const std::string db = (*dir_ / "catch.sqlite").string();
    const std::string cmd = std::string(TRAJLUT_BIN) + " run " + TRAJLUT_SOURCE_DIR +
                            "/examples/catch.yaml --db " + db + " --grid-points 2 --threads 2 >/dev/null 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    table_ = new std::shared_ptr<const OnlineTable>(OnlineTable::open(db));
  }
  static void TearDownTestSuite() {
    delete table_;
    fs::remove_all(*dir_);
    delete dir_;
  }
  static const std::shared_ptr<const OnlineTable>& table() { return *table_; }

  // A converged cell's grid point, and the centre of the grid.
  static std::uint64_t converged_cell() {
    for (std::uint64_t c = 0; c < table()->grid().n_cells(); ++c) {
      if (table()->converged(c)) return c;
    }
    return 0;
  }
  static std::vector<double> cell_point(std::uint64_t c) {
    std::vector<double> p(table()->grid().dim());
    table()->grid().cell_params(c, p.data());
    return p;
  }

  static fs::path* dir_;
  static std::shared_ptr<const OnlineTable>* table_;
};
fs::path* ReplannerTest::dir_ = nullptr;
std::shared_ptr<const OnlineTable>* ReplannerTest::table_ = nullptr;

TEST_F(ReplannerTest, OnAConvergedGridPointTheInterpolatedStartIsThatCell) {
  ASSERT_GT(table()->n_converged(), 0U);
  const std::uint64_t c = converged_cell();
  Replanner replanner(table());
  const Answer a = replanner.replan(cell_point(c));
  ASSERT_EQ(a.result.status, CellStatus::kConverged) << a.result.reason;
  EXPECT_EQ(a.start, StartKind::kInterpolated);
  EXPECT_EQ(a.starts_run, 1);
  EXPECT_FALSE(a.deadline_reached);
  // Seeded with its own optimum, SLSQP stays there: the same cost within 1%.
  EXPECT_NEAR(a.result.cost, table()->cost(c), 0.01 * std::abs(table()->cost(c)));
  EXPECT_EQ(a.result.coefficients.size(),
            static_cast<std::size_t>(table()->n_joints()) * table()->n_ctrl());
}

TEST_F(ReplannerTest, AnswersOffTheGridWithinTheScenarioTolerances) {
  Replanner replanner(table());
  // The grid's centre (y 0, vx -0.6, vz 4.7): every corner of the box encloses it.
  const Answer a = replanner.replan({0.0, -0.6, 4.7});
  ASSERT_NE(a.result.status, CellStatus::kFailed) << a.result.reason;
  EXPECT_GE(a.starts_run, 1);
  if (a.result.status == CellStatus::kConverged) {
    EXPECT_LE(a.result.max_violation, 0.05);
    EXPECT_GT(a.result.T, 0);
  }
}

TEST_F(ReplannerTest, ADeadlineBeforeAnyStartGivesFailedDeadline) {
  Replanner replanner(table());
  Budget budget;
  budget.deadline_s = 1e-12;  // passes while the starts are being built
  const Answer a = replanner.replan({0.0, -0.6, 4.7}, budget);
  EXPECT_EQ(a.result.status, CellStatus::kFailed);
  EXPECT_EQ(a.result.reason, "deadline");
  EXPECT_EQ(a.starts_run, 0);
  EXPECT_TRUE(a.deadline_reached);
}

TEST_F(ReplannerTest, ReplannersOnThreadsShareOneTable) {
  const std::vector<double> p = cell_point(converged_cell());
  Replanner reference(table());
  const Answer want = reference.replan(p);
  ASSERT_EQ(want.result.status, CellStatus::kConverged);
  std::vector<double> costs(2, 0);
  std::vector<std::thread> threads;
  for (int i = 0; i < 2; ++i) {
    threads.emplace_back([&, i] {
      Replanner replanner(table());
      costs[i] = replanner.replan(p).result.cost;
    });
  }
  for (auto& t : threads) t.join();
  // The same start and the same deterministic solver: the same bits.
  for (const double c : costs) EXPECT_EQ(c, want.result.cost);
}

TEST_F(ReplannerTest, RejectsAWrongParameterCount) {
  Replanner replanner(table());
  EXPECT_THROW(replanner.replan({0.0, -0.6}), lookup::LookupError);
}

}  // namespace
}  // namespace trajlut::online
