# trajlut-bench-planner: seconds per cell and their split (collision / dynamics /
# solver / gpu wait), collision-row layouts, GPU-vs-CPU agreement.
find_package(CLI11 REQUIRED)
add_executable(trajlut-bench-planner bench_planner.cpp)
target_link_libraries(trajlut-bench-planner PRIVATE trajlut::planner trajlut::store CLI11::CLI11)
