# coordinator/cli: the `trajlut` command line tool (trajlut_cli + main.cpp).  `trajlut query`
# and `export` read tables through trajlut::store's lookup (common/store).
find_package(CLI11 REQUIRED)
find_package(Protobuf REQUIRED)

# trajlut_cli: the subcommands (everything but main.cpp), one library for the
# `trajlut` executable and the tests of its parts.
add_library(trajlut_cli STATIC
  check_table_command.cpp
  control_commands.cpp
  export_command.cpp
  fit_command.cpp
  job_spec.cpp
  keygen_command.cpp
  progress.cpp
  query_command.cpp
  run_command.cpp
  text_format.cpp
  solve_command.cpp)
add_library(trajlut::cli ALIAS trajlut_cli)
target_include_directories(trajlut_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trajlut_cli
  PUBLIC CLI11::CLI11 trajlut::store trajlut::coordinator trajlut::proto trajlut::daemon trajlut::common
  PRIVATE trajlut::worker trajlut::planner trajlut::online Threads::Threads)

add_executable(trajlut main.cpp)
target_compile_definitions(trajlut PRIVATE TRAJLUT_VERSION="${PROJECT_VERSION}")
target_link_libraries(trajlut PRIVATE trajlut::cli CLI11::CLI11)
