# tests/cluster: the documented cluster workflows against the real things, as root: a local
# Slurm (munged, slurmctld, slurmd) running deploy/slurm/ worker jobs, and network namespaces
# as separate nodes with CURVE.  Each skips (exit 77) where it cannot run, saying why.
add_test(NAME cluster.slurm
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(cluster.slurm PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 420)
add_test(NAME cluster.netns
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/netns_test.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(cluster.netns PROPERTIES LABELS netns SKIP_RETURN_CODE 77 TIMEOUT 300)
