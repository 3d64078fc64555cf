# trajlut::common — geometry, robot and target models, mesh fitting (assimp), scenario loading, config, logging,
# and JSON text with the one number policy (trajlut/common/json.h).
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)

add_library(trajlut_common STATIC
  src/cell_result.cpp
  src/geometry.cpp
  src/json.cpp
  src/mesh_fit.cpp
  src/robot.cpp
  src/target.cpp
  src/scenario.cpp
)
add_library(trajlut::common ALIAS trajlut_common)
set_target_properties(trajlut_common PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(trajlut_common PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(trajlut_common
  PUBLIC trajlut::gpu_collision Eigen3::Eigen spdlog::spdlog nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp PkgConfig::URDFDOM PkgConfig::ASSIMP)
add_subdirectory(daemon)
add_subdirectory(planner)
add_subdirectory(store)
add_subdirectory(online)
