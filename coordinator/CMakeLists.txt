# trajlut::coordinator — the coordinator library (ROUTER, scheduler, control
# client, on the table store of common/store) and the trajlut-coordinator daemon.
# cli/ is the `trajlut` command line, built on this library.
find_package(CLI11 REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

add_library(trajlut_coordinator STATIC
  src/coordinator.cpp
  src/control.cpp
  src/group_commit.cpp
  src/scheduler.cpp
  src/result_check.cpp
  src/seed_policy.cpp
  src/worker_registry.cpp
  src/zap_handler.cpp
  src/client.cpp
  src/job_grid.cpp)
add_library(trajlut::coordinator ALIAS trajlut_coordinator)
target_include_directories(trajlut_coordinator
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(trajlut_coordinator
  PUBLIC trajlut::proto trajlut::common trajlut::store_writer
  PRIVATE trajlut::daemon PkgConfig::ZMQ PkgConfig::SYSTEMD spdlog::spdlog Threads::Threads)

add_executable(trajlut-coordinator src/main.cpp)
target_link_libraries(trajlut-coordinator PRIVATE trajlut::coordinator trajlut::proto trajlut::daemon CLI11::CLI11 spdlog::spdlog)

add_subdirectory(cli)
