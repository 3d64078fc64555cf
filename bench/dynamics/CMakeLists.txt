# trajlut-bench-dynamics: microseconds per call of the free-floating base twist
# with its derivatives and of the base integration with sensitivities.
add_executable(trajlut-bench-dynamics bench_dynamics.cpp)
target_link_libraries(trajlut-bench-dynamics PRIVATE trajlut::common)
