# trajlut::daemon — plumbing of the long-running programs (daemons and the CLI's
# long-running subcommands): stop signals, and a poll that survives them.
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)

add_library(trajlut_daemon STATIC src/stop_signals.cpp)
add_library(trajlut::daemon ALIAS trajlut_daemon)
target_include_directories(trajlut_daemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(trajlut_daemon PUBLIC PkgConfig::ZMQ Threads::Threads)
