// spec_hash decides whether `trajlut run` resumes an existing job, so two
// different specs must not share a hash through an ambiguous encoding.
#include <gtest/gtest.h>

#include "trajlut/coordinator/job_grid.h"

namespace {

using trajlut::coordinator::spec_hash;

trajlut::proto::JobSpec spec_with(const std::string& yaml, std::vector<int> grid,
                                  std::vector<std::pair<std::string, std::string>> files = {}) {
  trajlut::proto::JobSpec spec;
  spec.mutable_scenario()->set_yaml(yaml);
  for (auto& [path, content] : files) (*spec.mutable_scenario()->mutable_files())[path] = content;
  for (const int n : grid) spec.mutable_grid()->add_points(n);
  return spec;
}

TEST(FarmSpecHash, GridCountsAreSeparated) {
  EXPECT_NE(spec_hash(spec_with("s", {1, 23})), spec_hash(spec_with("s", {12, 3})));
  EXPECT_NE(spec_hash(spec_with("s", {1, 23})), spec_hash(spec_with("s", {123})));
  // Same spec, same hash (the resume lookup depends on it).
  EXPECT_EQ(spec_hash(spec_with("s", {1, 23})), spec_hash(spec_with("s", {1, 23})));
}

TEST(FarmSpecHash, BinaryFileBytesCannotShiftFieldBoundaries) {
  // With a 0xff separator after each field both hashed "a ff x ff b ff ff":
  // one file whose content holds the separator, or two files.
  const std::string ff(1, '\xff');
  EXPECT_NE(spec_hash(spec_with("s", {2}, {{"a", "x" + ff + "b" + ff}})),
            spec_hash(spec_with("s", {2}, {{"a", "x"}, {"b", ""}})));
  EXPECT_NE(spec_hash(spec_with("ab", {2})), spec_hash(spec_with("a", {2}, {{"b", ""}})));
}

// The planner version is part of the hash (a resumed job never mixes two
// planners' results); 0 is the hash of builds that recorded none.
TEST(FarmSpecHash, PlannerVersionEntersTheHash) {
  const auto spec = spec_with("s", {2, 3});
  EXPECT_EQ(spec_hash(spec), spec_hash(spec, trajlut::kPlannerVersion));
  EXPECT_NE(spec_hash(spec, trajlut::kPlannerVersion), spec_hash(spec, trajlut::kPlannerVersion + 1));
  EXPECT_NE(spec_hash(spec, trajlut::kPlannerVersion), spec_hash(spec, 0));
  // Version 0 is the old encoding itself: FNV-1a 64 of the length-prefixed
  // fields alone, with no version field in front.
  EXPECT_NE(spec_hash(spec, 0), spec_hash(spec_with("s", {2, 4}), 0));
  EXPECT_EQ(spec_hash(spec, 0).size(), 16u);
}

// The rays behind the extrapolated seeds: per axis and direction the
// neighbour and the cell beyond it, -1 off the grid (row-major, last axis
// fastest: on a 4 x 3 grid cell (1, 1) is 4, axis 0 has stride 3).
TEST(FarmGrid, RaysPairEachNeighbourWithTheCellBeyondIt) {
  const trajlut::coordinator::Grid grid({4, 3});
  const auto rays = grid.rays(4);
  ASSERT_EQ(rays.size(), 4u);
  EXPECT_EQ(rays[0].near, 1);  // axis 0, -1: (0, 1); nothing at -2
  EXPECT_EQ(rays[0].far, -1);
  EXPECT_EQ(rays[1].near, 7);  // axis 0, +1: (2, 1), then (3, 1)
  EXPECT_EQ(rays[1].far, 10);
  EXPECT_EQ(rays[2].near, 3);  // axis 1, -1: (1, 0); nothing at -2
  EXPECT_EQ(rays[2].far, -1);
  EXPECT_EQ(rays[3].near, 5);  // axis 1, +1: (1, 2); nothing at +2
  EXPECT_EQ(rays[3].far, -1);
  // A corner: only the + directions, both with a cell beyond.
  const auto corner = grid.rays(0);
  ASSERT_EQ(corner.size(), 2u);
  EXPECT_EQ(corner[0].near, 3);
  EXPECT_EQ(corner[0].far, 6);
  EXPECT_EQ(corner[1].near, 1);
  EXPECT_EQ(corner[1].far, 2);
}

}  // namespace
