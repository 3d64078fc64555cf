# gpu_collision math tests: named configurations, properties (symmetry,
# rigid invariance, zero-length capsule, AABB = OBB, gradients, float vs
# double), brute-force references, and FCL / ODE as independent references
# (test-only dependencies, found through pkg-config).
pkg_check_modules(FCL REQUIRED IMPORTED_TARGET fcl)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)

add_executable(trajlut_collision_math_tests
  named_configurations_test.cpp
  properties_test.cpp
  brute_force_test.cpp
  fast_path_test.cpp
  sat_cross_axis_test.cpp
  sat_axis_choice_test.cpp
  segment_segment_test.cpp
)
target_link_libraries(trajlut_collision_math_tests PRIVATE trajlut::gpu_collision GTest::gtest_main)
gtest_discover_tests(trajlut_collision_math_tests DISCOVERY_TIMEOUT 60)

# Device compile check: every pair, float and double, in a __global__ kernel,
# so a CUDA build proves the pair headers are valid device code
# (TRAJLUT_HAVE_CUDA comes with trajlut::gpu_collision).
if(TRAJLUT_HAVE_CUDA)
  add_library(trajlut_gpu_collision_device_check OBJECT device_compile_check.cu)
  target_link_libraries(trajlut_gpu_collision_device_check PRIVATE trajlut::gpu_collision)
endif()

# FCL and ODE as independent references.  FCL's pkg-config file adds
# -std=c++11 to its cflags, which would override C++17: use its include
# directories and libraries only.
add_executable(trajlut_collision_reference_tests
  fcl_reference_test.cpp
  ode_reference_test.cpp
)
target_include_directories(trajlut_collision_reference_tests SYSTEM PRIVATE ${FCL_INCLUDE_DIRS})
target_link_libraries(trajlut_collision_reference_tests PRIVATE trajlut::gpu_collision ${FCL_LINK_LIBRARIES}
                      PkgConfig::ODE GTest::gtest_main)
gtest_discover_tests(trajlut_collision_reference_tests DISCOVERY_TIMEOUT 60)
