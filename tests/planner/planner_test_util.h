#pragma once
// Shared helpers of the planner tests: loading the shipped examples.
#include <memory>
#include <string>

#include "trajlut/common/scenario.h"

namespace trajlut::planner::test {

// Path of a file under examples/ (TRAJLUT_SOURCE_DIR is set by CMake).
inline std::string example_path(const std::string& name) {
  return std::string(TRAJLUT_SOURCE_DIR) + "/examples/" + name;
}

inline std::shared_ptr<const Scenario> load_example(const std::string& name) {
  return std::make_shared<const Scenario>(load_scenario(example_path(name)));
}

}  // namespace trajlut::planner::test
