# trajlut-bench-dynamics: microseconds per call of the free-floating base twist
# with its derivatives and of the base integration with sensitivities.
find_package(CLI11 REQUIRED)
add_executable(trajlut-bench-dynamics bench_dynamics.cpp)
target_link_libraries(trajlut-bench-dynamics PRIVATE trajlut::common CLI11::CLI11)
