# tests/cli: the lookup of trajlut::store, the `trajlut` binary run as a child process (bad
# input, end to end), and the deploy/ units through systemd-analyze verify.
find_package(Protobuf REQUIRED)

add_executable(trajlut_lookup_tests lookup_table_test.cpp)
target_link_libraries(trajlut_lookup_tests PRIVATE trajlut::store GTest::gtest_main)
gtest_discover_tests(trajlut_lookup_tests DISCOVERY_TIMEOUT 60)

# The online table in memory (trajlut/store/online_table.h) on the same fixture table.
add_executable(trajlut_online_table_tests online_table_test.cpp)
target_link_libraries(trajlut_online_table_tests PRIVATE trajlut::store GTest::gtest_main Threads::Threads)
target_link_options(trajlut_online_table_tests PRIVATE -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
gtest_discover_tests(trajlut_online_table_tests DISCOVERY_TIMEOUT 60)

# The real binary as a child process: bad input (exit codes, messages, database bytes).
add_executable(trajlut_cli_errors_tests cli_errors_test.cpp)
target_compile_definitions(trajlut_cli_errors_tests PRIVATE
  TRAJLUT_BIN="$<TARGET_FILE:trajlut>" TRAJLUT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(trajlut_cli_errors_tests PRIVATE trajlut::store GTest::gtest_main)
add_dependencies(trajlut_cli_errors_tests trajlut)
gtest_discover_tests(trajlut_cli_errors_tests DISCOVERY_TIMEOUT 60)

# A finished table in a read-only directory queried by an unprivileged user (nobody).
add_test(NAME cli.readonly_table
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readonly_table_test.sh $<TARGET_FILE:trajlut> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.readonly_table PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)

# The help texts' and README's query/solve examples, run as written on the shipped examples.
add_test(NAME cli.examples
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/examples_test.sh $<TARGET_FILE_DIR:trajlut> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.examples PROPERTIES TIMEOUT 600)

# deploy/: install.sh, units (systemd-analyze verify), worker instances, Slurm, CURVE keys.
add_test(NAME cli.deploy
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy_test.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(cli.deploy PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)

# End to end on examples/catch.yaml with a 4- and a 6-cell grid (~25 s on 2 cores);
# submit/status/cancel run against a trajlut-coordinator daemon.
add_executable(trajlut_cli_e2e_tests cli_e2e_test.cpp)
target_compile_definitions(trajlut_cli_e2e_tests PRIVATE
  TRAJLUT_BIN="$<TARGET_FILE:trajlut>" TRAJLUT_COORDINATOR_BIN="$<TARGET_FILE:trajlut-coordinator>"
  TRAJLUT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(trajlut_cli_e2e_tests PRIVATE
  trajlut::store protobuf::libprotobuf GTest::gtest_main)
add_dependencies(trajlut_cli_e2e_tests trajlut trajlut-coordinator)
gtest_discover_tests(trajlut_cli_e2e_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 180)

# Progress arithmetic of `trajlut run` (the CLI's library, trajlut::cli).
add_executable(trajlut_cli_progress_tests progress_test.cpp)
target_link_libraries(trajlut_cli_progress_tests PRIVATE trajlut::cli GTest::gtest_main)
gtest_discover_tests(trajlut_cli_progress_tests DISCOVERY_TIMEOUT 60)

# `trajlut fit` on a mesh-described arm written by the test.
add_executable(trajlut_cli_fit_tests fit_command_test.cpp)
target_compile_definitions(trajlut_cli_fit_tests PRIVATE TRAJLUT_BIN="$<TARGET_FILE:trajlut>")
target_link_libraries(trajlut_cli_fit_tests PRIVATE trajlut::test_support GTest::gtest_main)
add_dependencies(trajlut_cli_fit_tests trajlut)
gtest_discover_tests(trajlut_cli_fit_tests DISCOVERY_TIMEOUT 60)
