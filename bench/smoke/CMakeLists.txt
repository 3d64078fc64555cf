# bench-smoke: every benchmark program and script run in ctest at tiny sizes (seconds each), so
# that none stops working unseen.  Each passes when it exits 0 and prints its table (the lines
# matched by run-and-match.sh); those that need a GPU are skipped (exit 77) where there is none.
# No speed is asserted: the figures themselves come from the full runs (docs/performance.md).
#   ctest --test-dir build -L bench-smoke
if(NOT TRAJLUT_BUILD_TESTS)
  return()
endif()

set(_match ${CMAKE_CURRENT_SOURCE_DIR}/run-and-match.sh)
set(_out ${CMAKE_CURRENT_BINARY_DIR}/out)
set(_bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})

# trajlut_bench_smoke(NAME [EXIT N] [TIMEOUT S] MATCH PATTERN... COMMAND ARG...
#                     [FIXTURES_SETUP F] [FIXTURES_REQUIRED F] [RESOURCE_LOCK R]): a bench-smoke
# test run from the source root (the examples/ paths), its outputs under _out; it passes when
# COMMAND exits N (default 0) and prints a line matching each PATTERN.
function(trajlut_bench_smoke name)
  cmake_parse_arguments(S "" "EXIT;TIMEOUT;FIXTURES_SETUP;FIXTURES_REQUIRED;RESOURCE_LOCK" "MATCH;COMMAND" ${ARGN})
  if(NOT DEFINED S_EXIT)
    set(S_EXIT 0)
  endif()
  if(NOT DEFINED S_TIMEOUT)
    set(S_TIMEOUT 120)
  endif()
  add_test(NAME bench_smoke.${name} COMMAND bash ${_match} --exit ${S_EXIT} ${S_MATCH} -- ${S_COMMAND}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(bench_smoke.${name} PROPERTIES LABELS bench-smoke TIMEOUT ${S_TIMEOUT} SKIP_RETURN_CODE 77
                       FIXTURES_REQUIRED "bench_smoke_out;${S_FIXTURES_REQUIRED}")
  if(S_FIXTURES_SETUP)
    set_tests_properties(bench_smoke.${name} PROPERTIES FIXTURES_SETUP ${S_FIXTURES_SETUP})
  endif()
  if(S_RESOURCE_LOCK)
    set_tests_properties(bench_smoke.${name} PROPERTIES RESOURCE_LOCK ${S_RESOURCE_LOCK})
  endif()
endfunction()

# A fresh output folder for every run (trajlut-node-serial refuses a table that exists).
add_test(NAME bench_smoke.out COMMAND bash -c "rm -rf '${_out}' && mkdir -p '${_out}'")
set_tests_properties(bench_smoke.out PROPERTIES LABELS bench-smoke FIXTURES_SETUP bench_smoke_out)

# --- programs ---------------------------------------------------------------------------------
trajlut_bench_smoke(collision
  MATCH "^section +pair +prec +variant +pairs/s" "^cpu1 +capsule-capsule +double +flat, full result"
        "^trajcpu +capsule-capsule +float +traj, min per frame"
  COMMAND $<TARGET_FILE:trajlut-bench-collision> --only capsule-capsule --cpu-pairs 2000 --fcl-pairs 500
          --gpu-pairs 2000 --frames 64 --traj-frames 4 --budget-s 0.002)

trajlut_bench_smoke(dynamics
  MATCH "^call +us/call" "^integrate_base_with_sensitivity +[0-9.]+$"
  COMMAND $<TARGET_FILE:trajlut-bench-dynamics> examples/capture.yaml --repeats 2)

trajlut_bench_smoke(planner_cells
  MATCH "^ +cell +status +cost" "^ +0 (converged|feasible|infeasible) " "^# summary examples/catch.yaml baseline: 1 cells"
  COMMAND $<TARGET_FILE:trajlut-bench-planner> cells examples/catch.yaml --cells 1 --starts 1)

trajlut_bench_smoke(planner_eval
  MATCH "^ +cell +status +\\|" "^# mean over 1 cells: grad [0-9.]+ us"
  COMMAND $<TARGET_FILE:trajlut-bench-planner> eval examples/catch.yaml --cells 1 --repeats 2)

trajlut_bench_smoke(farm
  MATCH "^ +workers +slots +cells +wall_s +cells/s" "^ +2 +1 +8 .* yes$"
  COMMAND $<TARGET_FILE:trajlut-bench-farm> --scenario examples/catch.yaml --cells 8 --run 2x1
          --client-threads 1 --heartbeat-ms 200 --db-dir ${CMAKE_CURRENT_BINARY_DIR})

# Simulated workers of another planner version: the coordinator refuses them and the run ends
# at once with the reason (exit 1), instead of registering again forever.
trajlut_bench_smoke(farm_refused
  EXIT 1 MATCH "sim-[0-9]+ refused by the coordinator: .*planner version 1"
  COMMAND $<TARGET_FILE:trajlut-bench-farm> --scenario examples/catch.yaml --cells 8 --run 2x1
          --planner-version 1 --db-dir ${CMAKE_CURRENT_BINARY_DIR})

trajlut_bench_smoke(node_serial
  MATCH "^ +cell +status +cost" "^# 2 cells solved in"
  COMMAND $<TARGET_FILE:trajlut-node-serial> examples/catch.yaml --db ${_out}/serial.sqlite --cells 2 --starts 1
  FIXTURES_SETUP bench_smoke_serial_table)
# The table against itself: every common cell the same optimum, bit for bit.
trajlut_bench_smoke(compare_tables
  MATCH "^throughput ratio B/A: 1.00x" "^bit-identical results .*: 2 of 2 common cells"
  COMMAND $<TARGET_FILE:trajlut-compare-tables> ${_out}/serial.sqlite ${_out}/serial.sqlite --summary
  FIXTURES_REQUIRED bench_smoke_serial_table)

if(TRAJLUT_HAVE_CUDA)
  trajlut_bench_smoke(gpu_check
    MATCH "^device: " "^RESULT: PASS"
    COMMAND $<TARGET_FILE:trajlut-gpu-check> --pairs 1000 --frames 2000 --scenario examples/catch.yaml)
  trajlut_bench_smoke(gpu_call
    MATCH "^# trajlut-bench-gpu-call on " "^RESULT: every plan bit-identical"
    COMMAND $<TARGET_FILE:trajlut-bench-gpu-call> --scenario examples/catch.yaml --calls 10)
endif()

# --- scripts (the programs from the build's bin folder) ----------------------------------------
# The scripts write their refined grids beside the scenario (examples/.*.yaml): one at a time.
trajlut_bench_smoke(run_node_bench
  MATCH "^== trajlut node benchmark: table throughput on one node ==" "^full system 1x2: .*ended: done"
        "^throughput ratio B/A: "
  COMMAND bash bench/node/run-node-bench.sh --smoke --bin ${_bin} --out ${_out}/node
  RESOURCE_LOCK examples_refined)
trajlut_bench_smoke(run_agreement
  MATCH "^== GPU vs CPU collision, same cold starts, same cells ==" "^bit-identical results "
  COMMAND bash bench/node/run-agreement.sh --bin ${_bin} --out ${_out}/agreement --scenario examples/catch.yaml
          --points 2 --cells 2 --threads 1 --cap 20
  RESOURCE_LOCK examples_refined)
trajlut_bench_smoke(farm_gpu
  MATCH "^states: " "^integrity: ok"
  COMMAND bash tests/farm/gpu-run.sh --bin ${_bin} --out ${_out}/farm-gpu)
# The suite at tiny sizes (--smoke; needs a GPU), and its usage everywhere.
trajlut_bench_smoke(run_gpu_suite TIMEOUT 300
  MATCH "^== bench/run-gpu-suite.sh --smoke " "^done: every step exited 0"
  COMMAND bash bench/run-gpu-suite.sh --smoke --bin ${_bin} --out ${_out}/gpu-suite
  RESOURCE_LOCK examples_refined)
trajlut_bench_smoke(run_gpu_suite_help
  MATCH "^#   bench/run-gpu-suite.sh \\[--bin DIR\\] \\[--out DIR\\] \\[--smoke\\] \\[STEP\\.\\.\\.\\]" "^#   node "
  COMMAND bash bench/run-gpu-suite.sh --help)

# The online benchmark on a 2-point catch table built here (8 cells).
trajlut_bench_smoke(online_table
  MATCH "job 1 'catch'"
  COMMAND $<TARGET_FILE:trajlut> run examples/catch.yaml --db ${_out}/online-catch.sqlite --grid-points 2 --threads 2
  FIXTURES_SETUP bench_smoke_online_table)
trajlut_bench_smoke(online
  MATCH "^  online " "^  cold-4 " "^  cold-1 " "nearest converged cell lookup: median"
  COMMAND $<TARGET_FILE:trajlut-bench-online> --db ${_out}/online-catch.sqlite --points 3 --lookup-reps 10
  FIXTURES_REQUIRED bench_smoke_online_table)
