// spec_hash decides whether `trajlut run` resumes an existing job, so two
// different specs must not share a hash through an ambiguous encoding.
#include <gtest/gtest.h>

#include "job_grid.h"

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

}  // namespace
