# trajlut::planner — one table cell as an optimal-control problem, solved by
# NLopt SLSQP with multi-start (common/planner/).
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)

add_library(trajlut_planner STATIC
  src/bspline.cpp
  src/smooth_problem.cpp
  src/slsqp.cpp
  src/trajectory_problem.cpp
  src/initial_guess.cpp
  src/cell_solver.cpp
  src/trajectory_check.cpp
)
add_library(trajlut::planner ALIAS trajlut_planner)
target_include_directories(trajlut_planner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(trajlut_planner PUBLIC trajlut::common PRIVATE PkgConfig::NLOPT)
