cmake_minimum_required(VERSION 3.25)
project(trajlut VERSION 0.1.0 LANGUAGES CXX)

# trajlut: lookup tables of optimal reference trajectories, with collision
# constraints batched on NVIDIA GPUs and table cells farmed out over ZeroMQ.
# Folder = target: gpu_collision/ -> trajlut::gpu_collision, common/ -> trajlut::common,
# common/planner/ -> trajlut::planner, common/store/ -> trajlut::store (+ store_writer),
# common/daemon/ -> trajlut::daemon, proto/ -> trajlut::proto, coordinator/ and worker/ ->
# daemons (coordinator/cli/ -> trajlut::cli and `trajlut`), bench/ -> benchmarks, tests/ -> ctest;
# cmake/trajlutInstall.cmake: install() and the exported package (find_package(trajlut)).

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(TRAJLUT_WITH_CUDA "Build the CUDA collision path when nvcc is found" ON)
option(TRAJLUT_BUILD_TESTS "Build the test suite" ON)
option(TRAJLUT_BUILD_BENCH "Build the benchmark programs" ON)

# CUDA is optional: built whenever nvcc is found, for Hopper (sm_90).
set(TRAJLUT_HAVE_CUDA OFF)
if(TRAJLUT_WITH_CUDA)
  include(CheckLanguage)
  if(NOT CMAKE_CUDA_COMPILER AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif()
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES 90)
    endif()
    enable_language(CUDA)
    set(CMAKE_CUDA_STANDARD 17)
    set(CMAKE_CUDA_STANDARD_REQUIRED ON)
    find_package(CUDAToolkit REQUIRED)
    set(TRAJLUT_HAVE_CUDA ON)
  endif()
endif()
message(STATUS "trajlut: CUDA path ${TRAJLUT_HAVE_CUDA}")

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(PkgConfig REQUIRED)

add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wall> $<$<COMPILE_LANGUAGE:CXX>:-Wextra>)

# Before any folder: bench/ registers its smoke runs (label bench-smoke) as tests too.
if(TRAJLUT_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(gpu_collision)
add_subdirectory(common)
# Header-only helpers shared by tests/ and bench/ (trajlut::test_support).
if(TRAJLUT_BUILD_TESTS OR TRAJLUT_BUILD_BENCH)
  add_subdirectory(tests/support)
endif()
add_subdirectory(proto)
add_subdirectory(worker)
add_subdirectory(coordinator)
if(TRAJLUT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
include(cmake/trajlutInstall.cmake)
if(TRAJLUT_BUILD_TESTS)
  add_subdirectory(tests)
endif()
