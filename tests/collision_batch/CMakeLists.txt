# Batch layer on the CPU (the CUDA path is checked by bench/collision's trajlut-gpu-check on a GPU).
add_executable(trajlut_collision_batch_tests batch_cpu_test.cpp flat_kernels_test.cpp frame_row_layout_test.cpp
  cuda_call_plan_test.cpp)
target_link_libraries(trajlut_collision_batch_tests PRIVATE trajlut::gpu_collision trajlut::test_support GTest::gtest_main)
gtest_discover_tests(trajlut_collision_batch_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS collision_batch)

# The vectorized trajectory kernels against the scalar loop (bit for bit),
# incl. examples/capture.yaml's collision model (hence trajlut::common); the
# kernels' header (trajlut/gpu_collision/trajectory_cpu.h) for the static
# checks that they exist.
# frame_row_emulation_test: the CUDA frame-row kernel's source run as host
# code (needs the CUDA headers, so only where CUDA is configured).
# batch_two_phase_test: begin_evaluate / finish against evaluate() on the
# capture and catch models (hence also here).
add_executable(trajlut_collision_trajectory_tests trajectory_kernels_test.cpp batch_two_phase_test.cpp)
if(TRAJLUT_HAVE_CUDA)
  target_sources(trajlut_collision_trajectory_tests PRIVATE frame_row_emulation_test.cpp)
endif()
target_link_libraries(trajlut_collision_trajectory_tests PRIVATE trajlut::gpu_collision trajlut::common trajlut::test_support
  GTest::gtest_main)
target_compile_definitions(trajlut_collision_trajectory_tests PRIVATE TRAJLUT_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
gtest_discover_tests(trajlut_collision_trajectory_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS collision_batch)
