# trajlut::worker — the worker library (DEALER session, heartbeats, solver
# threads running planner::CellSolver) and the trajlut-worker daemon.
find_package(CLI11 REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

add_library(trajlut_worker STATIC src/worker.cpp)
add_library(trajlut::worker ALIAS trajlut_worker)
target_include_directories(trajlut_worker PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(trajlut_worker
  PUBLIC trajlut::common
  PRIVATE trajlut::proto trajlut::daemon trajlut::planner trajlut::gpu_collision PkgConfig::ZMQ PkgConfig::SYSTEMD
          spdlog::spdlog Threads::Threads)

add_executable(trajlut-worker src/main.cpp)
target_link_libraries(trajlut-worker PRIVATE trajlut::worker trajlut::proto trajlut::daemon CLI11::CLI11 spdlog::spdlog)
