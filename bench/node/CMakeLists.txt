# bench/node: table throughput on one node (docs/performance.md): the serial baseline written as a table
# (trajlut-node-serial), the table-agreement tool (trajlut-compare-tables) and the one-command
# benchmark script run-node-bench.sh that drives them with the farm's daemons.
find_package(CLI11 REQUIRED)

add_executable(trajlut-compare-tables compare_tables.cpp)
target_link_libraries(trajlut-compare-tables PRIVATE trajlut::store CLI11::CLI11)

add_executable(trajlut-node-serial serial_table.cpp)
target_link_libraries(trajlut-node-serial PRIVATE trajlut::store trajlut::planner trajlut::gpu_collision CLI11::CLI11)
