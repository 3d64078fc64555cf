# coordinator/cli: the `trajlut` command line tool.  `trajlut query` and `export` read
# tables through trajlut::store's lookup (common/store).
find_package(CLI11 REQUIRED)
find_package(Protobuf REQUIRED)

set(_trajlut_cli_sources
  main.cpp
  control_commands.cpp
  export_command.cpp
  job_spec.cpp
  keygen_command.cpp
  progress.cpp
  query_command.cpp
  run_command.cpp
  signals.cpp
  text_format.cpp
  solve_command.cpp)
add_executable(trajlut ${_trajlut_cli_sources})
target_compile_definitions(trajlut PRIVATE TRAJLUT_VERSION="${PROJECT_VERSION}")
target_include_directories(trajlut PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trajlut PRIVATE
  trajlut::store trajlut::coordinator trajlut::worker trajlut::planner trajlut::proto
  trajlut::common CLI11::CLI11 protobuf::libprotobuf Threads::Threads)
