# trajlut::coordinator — the coordinator library (ROUTER, scheduler, SQLite
# store, control client) and the trajlut-coordinator daemon.  cli/ is the
# `trajlut` command line, built on this library.
find_package(SQLite3 REQUIRED)
find_package(CLI11 REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

add_library(trajlut_coordinator STATIC
  src/coordinator.cpp
  src/control.cpp
  src/group_commit.cpp
  src/scheduler.cpp
  src/seed_policy.cpp
  src/worker_registry.cpp
  src/zap_handler.cpp
  src/client.cpp
  src/store.cpp
  src/job_grid.cpp
  src/sqlite_util.cpp)
add_library(trajlut::coordinator ALIAS trajlut_coordinator)
target_include_directories(trajlut_coordinator
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(trajlut_coordinator
  PUBLIC trajlut::proto trajlut::common
  PRIVATE trajlut::daemon PkgConfig::ZMQ PkgConfig::SYSTEMD SQLite::SQLite3 spdlog::spdlog Threads::Threads)

add_executable(trajlut-coordinator src/main.cpp)
target_link_libraries(trajlut-coordinator PRIVATE trajlut::coordinator trajlut::proto trajlut::daemon CLI11::CLI11 spdlog::spdlog)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cli/CMakeLists.txt)
  add_subdirectory(cli)
endif()
