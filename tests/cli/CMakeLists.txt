# tests/cli: the trajlut::lookup library, the `trajlut` binary run as a child process (bad
# input, end to end), and the deploy/ units through systemd-analyze verify.
find_package(SQLite3 REQUIRED)

add_executable(trajlut_lookup_test lookup_table_test.cpp)
target_include_directories(trajlut_lookup_test PRIVATE ${PROJECT_SOURCE_DIR}/coordinator/include)
target_link_libraries(trajlut_lookup_test PRIVATE trajlut::lookup SQLite::SQLite3 GTest::gtest_main)
gtest_discover_tests(trajlut_lookup_test DISCOVERY_TIMEOUT 60)
