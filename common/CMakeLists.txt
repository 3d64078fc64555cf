# trajlut::common — geometry, robot and target models, scenario loading, config, logging.
add_library(trajlut_common INTERFACE)
add_library(trajlut::common ALIAS trajlut_common)
target_include_directories(trajlut_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(trajlut_common INTERFACE trajlut::gpu_collision Eigen3::Eigen spdlog::spdlog)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/planner/CMakeLists.txt)
  add_subdirectory(planner)
endif()
