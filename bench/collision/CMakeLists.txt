# Collision benchmarks and the GPU-vs-CPU check (programs, not tests).
find_package(CLI11 REQUIRED)
pkg_check_modules(FCL IMPORTED_TARGET fcl)

add_executable(trajlut-bench-collision bench_collision.cpp)
target_link_libraries(trajlut-bench-collision PRIVATE trajlut::gpu_collision trajlut::test_support CLI11::CLI11)
# flat_cpu is instantiated here: the same flags as the library's CPU path.
target_compile_options(trajlut-bench-collision PRIVATE -fno-math-errno)
if(FCL_FOUND)
  target_link_libraries(trajlut-bench-collision PRIVATE PkgConfig::FCL)
  target_compile_definitions(trajlut-bench-collision PRIVATE TRAJLUT_BENCH_HAVE_FCL=1)
endif()

if(TRAJLUT_HAVE_CUDA)
  add_executable(trajlut-gpu-check gpu_vs_cpu.cpp)
  # trajlut::common: the scenario loader and kinematics for the check on a real collision model.
  target_link_libraries(trajlut-gpu-check PRIVATE trajlut::gpu_collision trajlut::common trajlut::test_support
    CLI11::CLI11)
  target_compile_options(trajlut-gpu-check PRIVATE -fno-math-errno)
  # Where a planner-sized CUDA call's time goes, per call plan (batch_cuda.h).
  add_executable(trajlut-bench-gpu-call gpu_call.cpp)
  target_link_libraries(trajlut-bench-gpu-call PRIVATE trajlut::gpu_collision trajlut::common trajlut::test_support
    CLI11::CLI11)
endif()
