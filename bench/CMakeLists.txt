# Benchmark programs (not tests): each prints a table; results go to bench/results/.
foreach(dir collision planner farm node dynamics)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
