# Planner tests: B-spline basis, gradients vs finite differences, the collision rows' chaining
# kernel vs the scalar chaining, the overlapped collision call vs the sequential one, solved cells
# re-checked on a finer grid, determinism, allocation-free evaluation, the soft-min rows computed
# on the GPU vs the CPU's (bit for bit; skipped without a GPU), the preconditioned variables.
add_executable(test_planner
  test_bspline.cpp
  test_gradients.cpp
  test_chaining.cpp
  test_cells.cpp
  test_no_alloc.cpp
  test_overlap.cpp
  test_device_rows.cpp
  test_preconditioned.cpp
)
target_link_libraries(test_planner PRIVATE trajlut::planner GTest::gtest_main)
# test_no_alloc.cpp counts malloc/calloc/realloc calls of the statically linked libraries (Eigen).
target_link_options(test_planner PRIVATE -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
target_compile_definitions(test_planner PRIVATE TRAJLUT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# test_chaining.cpp's scalar reference (Eigen expressions, SSE2 reduction order) must round like the
# kernel it checks: no FMA contraction here either.
target_compile_options(test_planner PRIVATE -ffp-contract=off)
gtest_discover_tests(test_planner DISCOVERY_TIMEOUT 60)
