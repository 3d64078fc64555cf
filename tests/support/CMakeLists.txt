# trajlut::test_support: header-only helpers shared by tests/ and bench/ (seeded random
# primitives and collision models, a scenario's collision model at random states).
add_library(trajlut_test_support INTERFACE)
add_library(trajlut::test_support ALIAS trajlut_test_support)
target_include_directories(trajlut_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(trajlut_test_support INTERFACE trajlut::gpu_collision trajlut::common)
