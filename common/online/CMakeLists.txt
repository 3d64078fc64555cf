# trajlut::online — re-planning at a query point warm-started from an opened table
# (trajlut/online/replanner.h): trajlut::store's OnlineTable plus the planner's CellSolver.
# Its own library so that the store (what reads a table) does not link NLopt.
add_library(trajlut_online STATIC src/replanner.cpp)
add_library(trajlut::online ALIAS trajlut_online)
target_include_directories(trajlut_online PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(trajlut_online PUBLIC trajlut::store trajlut::planner)
