# bench/node: table throughput on one node: the serial baseline written as a table
# (trajlut-node-serial), the table-agreement tool (trajlut-compare-tables) and the one-command
# benchmark script run-node-bench.sh that drives them with the farm's daemons.
find_package(SQLite3 REQUIRED)
find_package(CLI11 REQUIRED)

add_executable(trajlut-compare-tables compare_tables.cpp)
target_link_libraries(trajlut-compare-tables PRIVATE trajlut::common SQLite::SQLite3 CLI11::CLI11)

add_executable(trajlut-node-serial serial_table.cpp)
# store_schema.h (the schema SQL the coordinator executes) is a header of the coordinator's include dir.
target_include_directories(trajlut-node-serial PRIVATE ${PROJECT_SOURCE_DIR}/coordinator/include)
target_link_libraries(trajlut-node-serial PRIVATE trajlut::planner trajlut::gpu_collision SQLite::SQLite3 CLI11::CLI11)
