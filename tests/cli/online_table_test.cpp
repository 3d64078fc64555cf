// trajlut::lookup::OnlineTable against the fixture table (fixture_db.h): nearest and
// k-nearest by grid arithmetic vs a brute-force scan and vs LookupTable, the interpolated
// warm start's values, concurrent queries, and that nothing after open reads the file.
#include "trajlut/store/online_table.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "fixture_db.h"
#include "trajlut/store/lookup_table.h"
#include "trajlut/store/schema.h"

#include "../alloc_counter.h"  // defines operator new: this file only

namespace trajlut::lookup {
namespace {

namespace fs = std::filesystem;

using test::fixture_coefficients;
using test::fixture_params;
using test::fixture_status;
using test::kFixtureCells;

class OnlineTableTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("trajlut-online-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    db_path_ = (dir_ / "table.sqlite").string();
    test::write_fixture_table(db_path_, store::kSchemaSql, store::kSchemaVersion);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
  std::string db_path_;
};

// The fixture's cells that qualify, nearest first, ties (1e-9 steps) to the lowest id.
std::vector<Neighbor> brute_force(const std::vector<double>& q, bool converged_only) {
  std::vector<Neighbor> all;
  for (int c = 0; c < kFixtureCells; ++c) {
    const char* status = fixture_status(c);
    if (status == nullptr || (converged_only && std::string(status) != "converged")) continue;
    const std::vector<double> p = fixture_params(c);
    const double da = (std::clamp(q[0], -1.0, 1.0) - p[0]) / 0.5;
    const double db = (std::clamp(q[1], 0.0, 10.0) - p[1]) / 5.0;
    all.push_back({static_cast<std::uint64_t>(c), std::sqrt(da * da + db * db)});
  }
  std::stable_sort(all.begin(), all.end(), [](const Neighbor& x, const Neighbor& y) {
    return x.distance < y.distance - 1e-9 ||
           (std::abs(x.distance - y.distance) <= 1e-9 && x.cell_id < y.cell_id);
  });
  return all;
}

std::vector<std::vector<double>> random_queries(int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> a(-1, 1), b(0, 10);
  std::vector<std::vector<double>> q;
  for (int i = 0; i < n; ++i) q.push_back({a(rng), b(rng), 2.0});
  // Grid points and half-way ties, where the tie-break decides.
  q.push_back({-0.75, 2.5, 2.0});
  q.push_back({0.25, 7.5, 2.0});
  q.push_back({-1, 0, 2.0});
  return q;
}

TEST_F(OnlineTableTest, LoadsEveryStoredSolution) {
  const auto t = OnlineTable::open(db_path_);
  EXPECT_EQ(t->grid().n_cells(), 15U);
  EXPECT_EQ(t->n_stored(), 14U);
  EXPECT_EQ(t->n_converged(), 12U);
  EXPECT_EQ(t->n_joints(), 2);
  EXPECT_EQ(t->n_ctrl(), 3);
  for (int c = 0; c < kFixtureCells; ++c) {
    const char* status = fixture_status(c);
    EXPECT_EQ(t->stored(c), status != nullptr) << c;
    if (status == nullptr) continue;
    EXPECT_EQ(t->converged(c), std::string(status) == "converged") << c;
    EXPECT_EQ(t->T(c), 1 + c / 8.0) << c;
    const std::vector<double> expected = fixture_coefficients(c);
    EXPECT_EQ(std::vector<double>(t->coefficients(c), t->coefficients(c) + 6), expected) << c;
  }
  EXPECT_EQ(t->job_files().count("robot.urdf"), 1U);
}

TEST_F(OnlineTableTest, KNearestMatchesBruteForce) {
  const auto t = OnlineTable::open(db_path_);
  std::vector<Neighbor> got;
  got.reserve(15);
  for (const bool converged_only : {true, false}) {
    for (const auto& q : random_queries(300)) {
      for (const std::size_t k : {1U, 3U, 15U}) {
        t->k_nearest(q, k, got, converged_only);
        const std::vector<Neighbor> want = brute_force(q, converged_only);
        ASSERT_EQ(got.size(), std::min(k, want.size()));
        for (std::size_t i = 0; i < got.size(); ++i) {
          EXPECT_EQ(got[i].cell_id, want[i].cell_id) << "k " << k << " rank " << i;
          EXPECT_NEAR(got[i].distance, want[i].distance, 1e-12);
        }
      }
    }
  }
}

TEST_F(OnlineTableTest, NearestAgreesWithLookupTable) {
  const auto t = OnlineTable::open(db_path_);
  const LookupTable lookup = LookupTable::open(db_path_);
  for (const auto& q : random_queries(300)) {
    Neighbor n;
    ASSERT_TRUE(t->nearest(q, n));
    const Match m = lookup.nearest(q);
    EXPECT_EQ(n.cell_id, m.cell.cell_id);
    EXPECT_NEAR(n.distance, m.distance, 1e-12);
  }
}

TEST_F(OnlineTableTest, InterpolatesTheEnclosingBoxsConvergedCorners) {
  const auto t = OnlineTable::open(db_path_);
  const InterpolationLimits any{1e9, 1e9};
  Seed s;
  // a = 0.3 (2.6 steps), b = 7 (1.4 steps): corners 7, 8, 10, 11, all converged.  The
  // fixture's values are affine in the cell id c = 3 ia + ib, which multilinear
  // interpolation reproduces: c = 3 * 2.6 + 1.4 = 9.2.
  ASSERT_TRUE(t->interpolated_start({0.3, 7.0, 2.0}, s, any));
  const double c = 9.2;
  EXPECT_NEAR(s.T, 1 + c / 8, 1e-12);
  const std::vector<double> expected = {0.5 * c, -0.5 * c, 0.125, 1 + c, 2, 3};
  ASSERT_EQ(s.coefficients.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_NEAR(s.coefficients[i], expected[i], 1e-12);

  // a = -0.75, b = 2.5: corners 0, 1, 3 converged (weight 1/4 each), 4 infeasible; the
  // weights renormalise over the converged three: c = (0 + 1 + 3) / 3.
  ASSERT_TRUE(t->interpolated_start({-0.75, 2.5, 2.0}, s, any));
  EXPECT_NEAR(s.T, 1 + (4.0 / 3) / 8, 1e-12);
  EXPECT_NEAR(s.coefficients[3], 1 + 4.0 / 3, 1e-12);

  // Corners one a-step apart differ by 3 in coefficient 3: a spread limit below that
  // refuses the box (different local optima), one above accepts it.
  EXPECT_FALSE(t->interpolated_start({0.3, 7.0, 2.0}, s, {1e9, 2.9}));
  EXPECT_TRUE(t->interpolated_start({0.3, 7.0, 2.0}, s, {1e9, 3.1}));
  // T from 1 + 7/8 to 1 + 11/8: ratio 1.27.
  EXPECT_FALSE(t->interpolated_start({0.3, 7.0, 2.0}, s, {1.2, 1e9}));

  // On a grid point the interpolation is that cell's solution.
  ASSERT_TRUE(t->interpolated_start(fixture_params(8), s, any));
  EXPECT_EQ(s.T, 1 + 8 / 8.0);
  EXPECT_EQ(s.coefficients, fixture_coefficients(8));
}

TEST_F(OnlineTableTest, ConcurrentQueriesGiveTheSingleThreadAnswers) {
  const auto t = OnlineTable::open(db_path_);
  const std::vector<std::vector<double>> queries = random_queries(500);
  std::vector<std::uint64_t> want;
  for (const auto& q : queries) {
    Neighbor n;
    t->nearest(q, n);
    want.push_back(n.cell_id);
  }
  std::vector<int> mismatches(4, 0);
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&, i] {
      Seed s;
      std::vector<Neighbor> near;
      for (int rep = 0; rep < 20; ++rep) {
        for (std::size_t j = 0; j < queries.size(); ++j) {
          Neighbor n;
          t->nearest(queries[j], n);
          t->k_nearest(queries[j], 3, near);
          t->interpolated_start(queries[j], s);
          mismatches[i] += n.cell_id != want[j] || near.front().cell_id != want[j];
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(mismatches[i], 0) << "thread " << i;
}

TEST_F(OnlineTableTest, QueriesNeedNoFileAfterOpen) {
  const auto t = OnlineTable::open(db_path_);
  fs::remove_all(dir_);
  Neighbor n;
  ASSERT_TRUE(t->nearest({0.95, 8.0, 2.0}, n));
  EXPECT_EQ(n.cell_id, 13U);  // cell 14 (a = 1, b = 10) has no result
  Seed s;
  EXPECT_TRUE(t->nearest_start({0.95, 8.0, 2.0}, s));
  EXPECT_EQ(s.coefficients, fixture_coefficients(13));
}

TEST_F(OnlineTableTest, QueriesDoNotAllocate) {
  const auto t = OnlineTable::open(db_path_);
  const std::vector<std::vector<double>> queries = random_queries(200);
  std::vector<Neighbor> near;
  near.reserve(4);
  Seed s;
  s.coefficients.resize(6);
  Neighbor n;
  t->nearest(queries[0], n);  // the calling thread's search buffer, reserved once
  int found = 0;
  g_allocs = 0;
  g_count_allocs = true;
  for (const auto& q : queries) {
    found += t->nearest(q, n);
    t->k_nearest(q, 4, near, false);
    found += t->interpolated_start(q, s);
    found += t->nearest_start(q, s);
  }
  g_count_allocs = false;
  EXPECT_EQ(g_allocs, 0);
  EXPECT_GT(found, 0);
}

TEST_F(OnlineTableTest, RejectsBadQueries) {
  const auto t = OnlineTable::open(db_path_);
  Neighbor n;
  EXPECT_THROW(t->nearest({0.0, 1.0}, n), LookupError);
  EXPECT_THROW(t->nearest({0.0, NAN, 2.0}, n), LookupError);
}

}  // namespace
}  // namespace trajlut::lookup
