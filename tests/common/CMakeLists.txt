# Tests of trajlut::common: robot kinematics and free-floating dynamics, target motion,
# mesh reading and fitting, scenario loading and validation (budget ~30 s).
add_executable(trajlut_common_tests
  robot_test.cpp
  free_floating_test.cpp
  target_test.cpp
  scenario_test.cpp
  mesh_fit_test.cpp
)
target_link_libraries(trajlut_common_tests PRIVATE trajlut::common trajlut::test_support GTest::gtest_main)
# robot_test.cpp's allocation checks count malloc/calloc/realloc of the statically linked code (Eigen).
target_link_options(trajlut_common_tests PRIVATE -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
target_compile_definitions(trajlut_common_tests PRIVATE
  TRAJLUT_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
gtest_discover_tests(trajlut_common_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS common)
