# Benchmark programs (not tests): each prints a table; results go to bench/results/.
foreach(dir collision planner farm node dynamics)
  add_subdirectory(${dir})
endforeach()
