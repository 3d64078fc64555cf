# coordinator/cli: the `trajlut` command line tool, and trajlut::lookup, the online-phase
# library (nearest stored trajectory of a table, read-only) that `trajlut query` uses.
find_package(SQLite3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Protobuf REQUIRED)

# trajlut::lookup — small on purpose: SQLite + nanoflann, no ZeroMQ, for planners online.
add_library(trajlut_lookup STATIC lookup_table.cpp)
add_library(trajlut::lookup ALIAS trajlut_lookup)
target_include_directories(trajlut_lookup PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# store_schema.h (the schema version) is a header of the coordinator's include dir.
target_include_directories(trajlut_lookup PRIVATE ${PROJECT_SOURCE_DIR}/coordinator/include)
target_link_libraries(trajlut_lookup PUBLIC trajlut::common PRIVATE SQLite::SQLite3)

set(_trajlut_cli_sources
  main.cpp
  control_commands.cpp
  export_command.cpp
  job_spec.cpp
  keygen_command.cpp
  progress.cpp
  query_command.cpp
  run_command.cpp
  text_format.cpp
  solve_command.cpp)
add_executable(trajlut ${_trajlut_cli_sources})
target_compile_definitions(trajlut PRIVATE TRAJLUT_VERSION="${PROJECT_VERSION}")
target_include_directories(trajlut PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trajlut PRIVATE
  trajlut::lookup trajlut::coordinator trajlut::worker trajlut::planner trajlut::proto trajlut::daemon
  trajlut::common CLI11::CLI11 protobuf::libprotobuf Threads::Threads)
