# Each folder under tests/ mirrors a component and has its own CMakeLists.txt.
find_package(GTest REQUIRED)
include(GoogleTest)
foreach(dir gpu_collision collision_batch common planner farm cli)
  add_subdirectory(${dir})
endforeach()
