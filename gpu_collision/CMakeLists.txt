# trajlut::gpu_collision — signed distance between sphere, capsule, OBB, AABB,
# batched.  Device math headers (include/.../pairs/, signed_distance.h) are
# shared by the CPU batch path and the kernels; src/ holds the batch layers:
# CPU path and host API (C++), and with CUDA the kernels + launchers (.cu) and
# the CUDA evaluator.
add_library(trajlut_gpu_collision
  src/model_tables.cpp
  src/batch_cpu.cpp
  src/cpu_kernels.cpp
  src/batch.cpp)
add_library(trajlut::gpu_collision ALIAS trajlut_gpu_collision)
set_target_properties(trajlut_gpu_collision PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(trajlut_gpu_collision
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(trajlut_gpu_collision PUBLIC Threads::Threads)
# sqrt without errno: one sqrtsd instead of a library call on the error path,
# and pure math the optimizer may move; nothing here reads errno.
# (bench/collision sets the same for the flat_cpu instances it compiles.)
target_compile_options(trajlut_gpu_collision PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-fno-math-errno>)
# The vectorized CPU kernels (flat lists and trajectory layout): one object
# library per ISA and precision from src/cpu_kernels_isa.cpp, each with its
# ISA's -m flags and lane width (src/flat_cpu_lanes.h says why not
# target_clones); src/cpu_kernels.cpp picks the best the CPU has at run time.
# -ffp-contract=off: g++ would otherwise contract a*b+c into FMAs in the AVX
# builds; off, every lane stays bit-identical to the scalar pair bodies (and
# so to the GPU double path).  -Wno-psabi: the lane types only pass between
# inlined functions.  x86-64 only (the dispatch reads the CPU's x86 features).
if(NOT CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  message(FATAL_ERROR "trajlut_gpu_collision: the vectorized CPU kernels need x86-64 (got ${CMAKE_SYSTEM_PROCESSOR})")
endif()
set(TRAJLUT_CPU_ISA_FLAGS_avx512 -mavx512f -mavx512dq -mavx512vl -mavx512bw)
set(TRAJLUT_CPU_ISA_BYTES_avx512 64)
set(TRAJLUT_CPU_ISA_FLAGS_avx2 -mavx2)
set(TRAJLUT_CPU_ISA_BYTES_avx2 32)
set(TRAJLUT_CPU_ISA_FLAGS_sse2 "")
set(TRAJLUT_CPU_ISA_BYTES_sse2 16)
foreach(isa avx512 avx2 sse2)
  foreach(scalar double float)
    set(lib trajlut_cpu_kernels_${isa}_${scalar})
    add_library(${lib} OBJECT src/cpu_kernels_isa.cpp)
    set_target_properties(${lib} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    target_include_directories(${lib} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/src)
    target_compile_definitions(${lib} PRIVATE TRAJLUT_CPU_ISA=${isa} TRAJLUT_CPU_SCALAR=${scalar}
                                              TRAJLUT_LANE_BYTES=${TRAJLUT_CPU_ISA_BYTES_${isa}})
    target_compile_options(${lib} PRIVATE ${TRAJLUT_CPU_ISA_FLAGS_${isa}} -ffp-contract=off -fno-math-errno -Wno-psabi)
    target_sources(trajlut_gpu_collision PRIVATE $<TARGET_OBJECTS:${lib}>)
  endforeach()
endforeach()

if(TRAJLUT_HAVE_CUDA)
  target_sources(trajlut_gpu_collision PRIVATE
    src/cuda_support.cpp
    src/batch_cuda.cpp
    src/flat_float.cu
    src/flat_double.cu
    src/trajectory_float.cu
    src/trajectory_double.cu
    src/softmin_rows.cu)
  target_compile_definitions(trajlut_gpu_collision PUBLIC TRAJLUT_HAVE_CUDA=1)
  target_link_libraries(trajlut_gpu_collision PUBLIC CUDA::cudart)
  # numeric_limits<S>::infinity() in the kernels is a host constexpr function;
  # -lineinfo keeps source lines for profiles at no run-time cost.
  target_compile_options(trajlut_gpu_collision PRIVATE
    $<$<COMPILE_LANGUAGE:CUDA>:--expt-relaxed-constexpr -lineinfo>)
  # Double results must equal the CPU double path bit for bit (planner runs
  # on GPU and CPU reach the same optimum): no a*b+c contracted into fused
  # multiply-adds, which the CPU side never emits either (x86-64 baseline has
  # no FMA; its AVX clones build with -ffp-contract=off).  sqrt and division
  # are IEEE-rounded in double on both sides by default.  Float keeps FMA
  # (speed; its GPU-vs-CPU tolerance allows the rounding difference).
  set_source_files_properties(src/flat_double.cu src/trajectory_double.cu src/softmin_rows.cu
                              PROPERTIES COMPILE_OPTIONS --fmad=false)
endif()
