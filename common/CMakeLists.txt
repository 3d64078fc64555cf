# trajlut::common — geometry, robot and target models, scenario loading, config, logging.
find_package(yaml-cpp REQUIRED)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)

add_library(trajlut_common STATIC
  src/cell_result.cpp
  src/geometry.cpp
  src/json_text.cpp
  src/robot.cpp
  src/target.cpp
  src/scenario.cpp
)
add_library(trajlut::common ALIAS trajlut_common)
set_target_properties(trajlut_common PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(trajlut_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(trajlut_common
  PUBLIC trajlut::gpu_collision Eigen3::Eigen spdlog::spdlog
  PRIVATE yaml-cpp PkgConfig::URDFDOM)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/planner/CMakeLists.txt)
  add_subdirectory(planner)
endif()
add_subdirectory(daemon)
