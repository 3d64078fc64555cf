# shellcheck shell=bash
# Helpers of the cluster tests (sourced, bash): a coordinator's status through
# `trajlut status --json`, waits on conditions, table checks through sqlite3.
# Callers set TRAJLUT (the CLI) and STATUS_ARGS (endpoint and CURVE options of `trajlut status`);
# a command prefix in STATUS_RUN (e.g. `ip netns exec NS`) runs the CLI elsewhere.

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

# status_json: the coordinator's STATUS_REPLY as JSON (uint64 fields are strings).
status_json() {
  ${STATUS_RUN:-} "$TRAJLUT" status --json --timeout 5 "${STATUS_ARGS[@]}"
}

# counter NAME: a counter of the status reply as a number (absent: 0).
counter() {
  status_json | jq -r --arg n "$1" '(.counters[$n] // "0") | tonumber'
}

# job_field JOB NAME: a field of one job's status.
job_field() {
  status_json | jq -r --argjson j "$1" --arg n "$2" '.jobs[] | select((.job_id | tonumber) == $j) | .[$n] // "0"'
}

# worker_pid NAME: the pid of the connected worker NAME (empty if none).
worker_pid() {
  status_json | jq -r --arg n "$1" '[.workers[] | select(.worker_name == $n) | .pid][0] // empty'
}

# registered NAME: a worker NAME is connected.
registered() {
  [[ -n $(worker_pid "$1") ]]
}

# in_flight NAME: "job/cell/attempt" of each cell the worker NAME holds, one a line.
in_flight() {
  status_json | jq -r --arg n "$1" \
    '.workers[] | select(.worker_name == $n) | (.in_flight // [])[] |
     "\(.job_id // "0")/\(.cell_id // "0")/\(.attempt // "0")"'
}

# wait_until SECONDS WHAT COMMAND...: polls COMMAND every 0.2 s; a failure after SECONDS
# (a bound for a loaded machine, not a timing assertion).
wait_until() {
  local limit=$1 what=$2
  shift 2
  local end=$((SECONDS + limit))
  until "$@" 2> /dev/null; do
    ((SECONDS < end)) || fail "not within ${limit} s: $what"
    sleep 0.2
  done
}

# freeze_holding NAME: SIGSTOPs the worker NAME while it holds cells (it cannot finish them
# any more), retrying when its cells changed meanwhile; prints the cells it holds.
freeze_holding() {
  local name=$1 pid held now
  local end=$((SECONDS + 120))
  while ((SECONDS < end)); do
    pid=$(worker_pid "$name")
    held=$(in_flight "$name")
    if [[ -n "$pid" && -n "$held" ]]; then
      kill -STOP "$pid"
      sleep 0.3  # anything it sent before the stop reaches the coordinator
      now=$(in_flight "$name")
      if [[ "$now" == "$held" ]]; then
        echo "$held"
        return 0
      fi
      kill -CONT "$pid"
    fi
    sleep 0.1
  done
  fail "worker $name never held a cell long enough to be stopped"
}

# job_done JOB: the job's state is done.
job_done() {
  [[ $(job_field "$1" state) == "done" ]]
}

# check_table DB JOB N: one row per cell, every cell in a final state with a status, no cell
# given up (failed = abandoned after worker losses), and an intact SQLite file.
check_table() {
  local db=$1 job=$2 n=$3
  local q="sqlite3 -batch -noheader $db"
  [[ $($q "SELECT count(*) FROM cells WHERE job_id=$job") == "$n" ]] || fail "$db: not $n rows"
  [[ $($q "SELECT count(DISTINCT cell_id) FROM cells WHERE job_id=$job") == "$n" ]] ||
    fail "$db: not $n distinct cells"
  [[ $($q "SELECT count(*) FROM cells WHERE job_id=$job AND state='done' AND status IS NOT NULL") == "$n" ]] ||
    fail "$db: not every cell done: $($q "SELECT state, count(*) FROM cells WHERE job_id=$job GROUP BY state")"
  [[ $($q "PRAGMA integrity_check") == ok ]] || fail "$db: integrity_check: $($q 'PRAGMA integrity_check')"
}

# results DB JOB: every cell's stored result, one line a cell (numbers to 17 digits).
results() {
  sqlite3 -batch -noheader -separator ' ' "$1" \
    "SELECT cell_id, status, printf('%.17g', cost), printf('%.17g', T),
            printf('%.17g', max_violation), coefficients
     FROM cells WHERE job_id=$2 ORDER BY cell_id"
}
