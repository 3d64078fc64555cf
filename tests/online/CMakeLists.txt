# tests/online: trajlut::online's Replanner on a real table of examples/catch.yaml (2-point
# grid, 8 cells) computed by the `trajlut` binary.
add_executable(trajlut_online_tests replanner_test.cpp)
target_compile_definitions(trajlut_online_tests PRIVATE
  TRAJLUT_BIN="$<TARGET_FILE:trajlut>" TRAJLUT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(trajlut_online_tests PRIVATE trajlut::online GTest::gtest_main)
add_dependencies(trajlut_online_tests trajlut)
gtest_discover_tests(trajlut_online_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 180)
