# Planner tests: B-spline basis, gradients vs finite differences, solved cells
# re-checked on a finer grid, determinism.
add_executable(test_planner
  test_bspline.cpp
  test_gradients.cpp
  test_cells.cpp
)
target_link_libraries(test_planner PRIVATE trajlut::planner GTest::gtest_main)
target_compile_definitions(test_planner PRIVATE TRAJLUT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(test_planner DISCOVERY_TIMEOUT 60)
