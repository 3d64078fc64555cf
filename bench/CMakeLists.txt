# Benchmark programs (not tests): each prints a table; results go to bench/results/.
# smoke/: each of them and each benchmark script run at tiny sizes in ctest (label bench-smoke).
foreach(dir collision planner farm node dynamics online smoke)
  add_subdirectory(${dir})
endforeach()
