# Each folder under tests/ mirrors a component and has its own CMakeLists.txt (tests/support,
# the helpers shared with bench/, is added by the top-level CMakeLists.txt).
find_package(GTest REQUIRED)
include(GoogleTest)
foreach(dir gpu_collision collision_batch common planner farm cli online cluster)
  add_subdirectory(${dir})
endforeach()

# downstream/: a project outside the tree, built against `cmake --install` of
# this build (find_package(trajlut), trajlut::store) and run on a table the
# installed `trajlut run` writes.  Needs the whole tree built (it installs it).
add_test(NAME downstream.find_package
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK=${CMAKE_CURRENT_BINARY_DIR}/downstream -DGENERATOR=${CMAKE_GENERATOR}
          -DCXX_COMPILER=${CMAKE_CXX_COMPILER} -DBUILD_TYPE=$<CONFIG>
          -P ${CMAKE_CURRENT_SOURCE_DIR}/downstream/downstream_test.cmake)
set_tests_properties(downstream.find_package PROPERTIES TIMEOUT 180)
