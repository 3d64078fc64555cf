# Planner tests: B-spline basis, gradients vs finite differences, the collision rows' chaining
# kernel vs the scalar chaining, the overlapped collision call vs the sequential one, solved cells
# re-checked on a finer grid, a mesh-described arm's catch and capture cells, determinism, allocation-free evaluation, the soft-min rows computed
# on the GPU vs the CPU's (bit for bit; skipped without a GPU), the preconditioned variables.
add_executable(trajlut_planner_tests
  bspline_test.cpp
  gradients_test.cpp
  chaining_test.cpp
  cells_test.cpp
  no_alloc_test.cpp
  overlap_test.cpp
  device_rows_test.cpp
  preconditioned_test.cpp
  truth_test.cpp
  mesh_arm_test.cpp
)
target_link_libraries(trajlut_planner_tests PRIVATE trajlut::planner trajlut::test_support GTest::gtest_main)
# no_alloc_test.cpp counts malloc/calloc/realloc calls of the statically linked libraries (Eigen).
target_link_options(trajlut_planner_tests PRIVATE -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
target_compile_definitions(trajlut_planner_tests PRIVATE TRAJLUT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# chaining_test.cpp's scalar reference (Eigen expressions, SSE2 reduction order) must round like the
# kernel it checks: no FMA contraction here either.
target_compile_options(trajlut_planner_tests PRIVATE -ffp-contract=off)
gtest_discover_tests(trajlut_planner_tests DISCOVERY_TIMEOUT 60)
