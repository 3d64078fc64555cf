# Each folder under tests/ mirrors a component and has its own CMakeLists.txt.
find_package(GTest REQUIRED)
include(GoogleTest)
foreach(dir gpu_collision collision_batch common planner farm cli cluster)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
