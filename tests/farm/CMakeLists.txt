# Farm tests: real coordinator and worker processes on 127.0.0.1, real SQLite,
# the real planner on a small grid of examples/catch.yaml.
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)

# The harness (farm_harness.h): daemons as child processes, temp dirs, read-only SQLite.
add_library(trajlut_farm_harness STATIC farm_harness.cpp)
target_link_libraries(trajlut_farm_harness PUBLIC
  trajlut::coordinator trajlut::store trajlut::proto trajlut::planner trajlut::common trajlut::test_support
  PkgConfig::ZMQ GTest::gtest)
target_compile_definitions(trajlut_farm_harness PRIVATE
  TRAJLUT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  TRAJLUT_COORDINATOR_BIN="$<TARGET_FILE:trajlut-coordinator>"
  TRAJLUT_WORKER_BIN="$<TARGET_FILE:trajlut-worker>"
  TRAJLUT_CLI_BIN="$<TARGET_FILE:trajlut>")

add_executable(trajlut_farm_tests farm_test.cpp quality_test.cpp wire_test.cpp spec_hash_test.cpp)
target_link_libraries(trajlut_farm_tests PRIVATE trajlut_farm_harness GTest::gtest_main)
add_dependencies(trajlut_farm_tests trajlut-coordinator trajlut-worker trajlut)
gtest_discover_tests(trajlut_farm_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS farm TIMEOUT 300)

# Fault injection: what operators type and peers send never destroys or corrupts a table.
add_executable(trajlut_fault_tests fault_test.cpp)
target_link_libraries(trajlut_fault_tests PRIVATE trajlut_farm_harness GTest::gtest_main)
target_compile_definitions(trajlut_fault_tests PRIVATE TRAJLUT_BIN="$<TARGET_FILE:trajlut>")
add_dependencies(trajlut_fault_tests trajlut trajlut-coordinator trajlut-worker)
gtest_discover_tests(trajlut_fault_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS faults TIMEOUT 180)
