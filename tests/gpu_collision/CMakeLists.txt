# gpu_collision math tests: named configurations, properties (symmetry,
# rigid invariance, zero-length capsule, AABB = OBB, gradients, float vs
# double), brute-force references, and FCL / ODE as independent references
# (test-only dependencies, found through pkg-config).
pkg_check_modules(FCL REQUIRED IMPORTED_TARGET fcl)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)

add_executable(test_gpu_collision_math
  named_configurations_test.cc
  properties_test.cc
  brute_force_test.cc
  fast_path_test.cc
  sat_cross_axis_test.cc
  sat_axis_choice_test.cc
  segment_segment_test.cc
)
target_link_libraries(test_gpu_collision_math PRIVATE trajlut::gpu_collision GTest::gtest_main)
gtest_discover_tests(test_gpu_collision_math DISCOVERY_TIMEOUT 60)

# Device compile check: every pair, float and double, in a __global__ kernel,
# so a CUDA build proves the pair headers are valid device code.
if(TRAJLUT_HAVE_CUDA)
  add_library(trajlut_gpu_collision_device_check OBJECT device_compile_check.cu)
  target_link_libraries(trajlut_gpu_collision_device_check PRIVATE trajlut::gpu_collision)
  target_compile_definitions(trajlut_gpu_collision_device_check PRIVATE TRAJLUT_HAVE_CUDA=1)
endif()

# FCL and ODE as independent references.  FCL's pkg-config file adds
# -std=c++11 to its cflags, which would override C++17: use its include
# directories and libraries only.
add_executable(test_gpu_collision_references
  fcl_reference_test.cc
  ode_reference_test.cc
)
target_include_directories(test_gpu_collision_references SYSTEM PRIVATE ${FCL_INCLUDE_DIRS})
target_link_libraries(test_gpu_collision_references PRIVATE trajlut::gpu_collision ${FCL_LINK_LIBRARIES}
                      PkgConfig::ODE GTest::gtest_main)
gtest_discover_tests(test_gpu_collision_references DISCOVERY_TIMEOUT 60)
