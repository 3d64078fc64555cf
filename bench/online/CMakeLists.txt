# trajlut-bench-online: the online phase (trajlut::online's Replanner on an opened table)
# against cold 4-start and 1-start solves at random off-grid points, and the nearest-cell
# lookup time, all in-process.
find_package(CLI11 REQUIRED)
add_executable(trajlut-bench-online bench_online.cpp)
target_link_libraries(trajlut-bench-online PRIVATE trajlut::online trajlut::planner trajlut::store CLI11::CLI11)
