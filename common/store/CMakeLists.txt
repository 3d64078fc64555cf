# common/store: the table store, what every reader and writer of a trajlut table shares.
#  trajlut::store — the SQLite schema (trajlut/store/schema.h), the one SQLite wrapper
#    (sqlite.h), the spec-hash FNV-1a (fnv.h), the lookup (lookup_table.h) and the online
#    table in memory (online_table.h, grid.h), namespace trajlut::lookup.  Small on
#    purpose: SQLite only, no ZeroMQ, no NLopt, so a robot's software can link it.
#  trajlut::store_writer — the coordinator's read-write Store (store.h), which stores
#    results as the wire's messages carry them and so links trajlut::proto, and the
#    one-writer lock it takes first (writer_lock.h).
find_package(SQLite3 REQUIRED)

add_library(trajlut_store STATIC src/sqlite.cpp src/fnv.cpp src/lookup_table.cpp
  src/grid.cpp src/online_table.cpp)
add_library(trajlut::store ALIAS trajlut_store)
set_target_properties(trajlut_store PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(trajlut_store PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(trajlut_store PUBLIC trajlut::common SQLite::SQLite3)

add_library(trajlut_store_writer STATIC src/store.cpp src/writer_lock.cpp)
add_library(trajlut::store_writer ALIAS trajlut_store_writer)
target_link_libraries(trajlut_store_writer PUBLIC trajlut::store trajlut::proto)
