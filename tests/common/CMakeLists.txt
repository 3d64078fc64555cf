# Tests of trajlut::common: robot kinematics and free-floating dynamics, target motion,
# scenario loading and validation (budget ~30 s).
add_executable(trajlut_common_tests
  test_robot.cpp
  test_free_floating.cpp
  test_target.cpp
  test_scenario.cpp
)
target_link_libraries(trajlut_common_tests PRIVATE trajlut::common GTest::gtest_main)
# test_robot.cpp's allocation checks count malloc/calloc/realloc of the statically linked code (Eigen).
target_link_options(trajlut_common_tests PRIVATE -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
target_compile_definitions(trajlut_common_tests PRIVATE
  TRAJLUT_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
gtest_discover_tests(trajlut_common_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS common)
