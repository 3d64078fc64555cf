# Batch layer on the CPU (the CUDA path is checked by bench/collision's trajlut-gpu-check on a GPU).
add_executable(trajlut_collision_batch_tests batch_cpu_test.cpp flat_kernels_test.cpp)
target_link_libraries(trajlut_collision_batch_tests PRIVATE trajlut::gpu_collision GTest::gtest_main)
gtest_discover_tests(trajlut_collision_batch_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS collision_batch)
