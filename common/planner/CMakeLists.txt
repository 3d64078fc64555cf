# trajlut::planner — one table cell as an optimal-control problem, solved by
# NLopt SLSQP with multi-start (common/planner/).
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)

add_library(trajlut_planner STATIC
  src/bspline.cpp
  src/smooth_problem.cpp
  src/slsqp.cpp
  src/preconditioned_problem.cpp
  src/trajectory_problem.cpp
  src/collision_chain.cpp
  src/initial_guess.cpp
  src/cell_solver.cpp
  src/trajectory_check.cpp
  src/result_io.cpp
)
add_library(trajlut::planner ALIAS trajlut_planner)
target_include_directories(trajlut_planner PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(trajlut_planner PUBLIC trajlut::common PRIVATE PkgConfig::NLOPT)
# No FMA contraction: collision_chain.cpp's AVX-512/AVX2 clones must give the
# bits of its SSE2 clone (and of the scalar formulas), see collision_chain.h.
target_compile_options(trajlut_planner PRIVATE -ffp-contract=off)
# -Wno-psabi: its 64-byte vectors are only passed between always-inline helpers.
set_source_files_properties(src/collision_chain.cpp PROPERTIES COMPILE_OPTIONS -Wno-psabi)

