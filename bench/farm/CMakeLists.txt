# bench/farm: trajlut-bench-farm, the coordinator's sustained dispatch + commit rate with
# simulated DEALER workers speaking the real protocol (results: bench/results/farm-load-h100-xeon.txt).
find_package(CLI11 REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
add_executable(trajlut-bench-farm farm_load.cpp)
target_link_libraries(trajlut-bench-farm PRIVATE
  trajlut::coordinator trajlut::proto PkgConfig::ZMQ CLI11::CLI11 spdlog::spdlog Threads::Threads)
