# Farm tests: real coordinator and worker processes on 127.0.0.1, real SQLite,
# the real planner on a small grid of examples/catch.yaml.
find_package(SQLite3 REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)

add_executable(test_farm test_farm.cpp test_wire.cpp test_spec_hash.cpp farm_harness.cpp)
# test_spec_hash.cpp tests the coordinator's private job_grid.h (spec_hash).
target_include_directories(test_farm PRIVATE ${PROJECT_SOURCE_DIR}/coordinator/src)
target_link_libraries(test_farm PRIVATE
  trajlut::coordinator trajlut::proto trajlut::planner trajlut::common
  PkgConfig::ZMQ SQLite::SQLite3 GTest::gtest_main)
target_compile_definitions(test_farm PRIVATE
  TRAJLUT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  TRAJLUT_COORDINATOR_BIN="$<TARGET_FILE:trajlut-coordinator>"
  TRAJLUT_WORKER_BIN="$<TARGET_FILE:trajlut-worker>")
add_dependencies(test_farm trajlut-coordinator trajlut-worker)
gtest_discover_tests(test_farm DISCOVERY_TIMEOUT 60 PROPERTIES LABELS farm TIMEOUT 300)
