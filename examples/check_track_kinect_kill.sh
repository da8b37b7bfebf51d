#!/usr/bin/env bash
# The kill test (issue 23): track_kinect on a long synthetic run, stopped part way by SIGTERM
# and by SIGKILL. Every JSON line must be whole and parse; after SIGTERM the summary and the
# report are written too. Usage: check_track_kinect_kill.sh TRACK_KINECT DIR CMAKE CHECK_SCRIPT
set -euo pipefail
exe=$1 dir=$2 cmake=$3 check=$4
rm -rf "$dir"
mkdir -p "$dir"

# Starts a run long enough to be killed in any build, waits for its first three lines, then
# sends signal $1; sets `rc` to the exit status.
run_and_signal() {
  local sig=$1
  "$exe" --synthetic gestures --frames 3000 --json "$dir/$sig.jsonl" --report "$dir/report_$sig" \
    --quiet > "$dir/$sig.out" 2> "$dir/$sig.err" &
  local pid=$! waited=0
  until [[ -f "$dir/$sig.jsonl" ]] && (($(wc -l < "$dir/$sig.jsonl") >= 3)); do
    if ! kill -0 "$pid" 2> /dev/null || ((waited > 3000)); then
      echo "check_track_kinect_kill: the run ended or stalled before frame 3" >&2
      cat "$dir/$sig.err" >&2
      exit 1
    fi
    sleep 0.1
    waited=$((waited + 1))
  done
  kill -s "$sig" "$pid"
  rc=0
  wait "$pid" || rc=$?
}

run_and_signal TERM
if ((rc != 0)); then
  echo "check_track_kinect_kill: SIGTERM should stop the run cleanly (exit 0), got $rc" >&2
  cat "$dir/TERM.err" >&2
  exit 1
fi
grep -q "summary: synthetic 'gestures'" "$dir/TERM.out"
[[ -f "$dir/report_TERM/index.html" && -f "$dir/report_TERM/rmse.svg" ]] || {
  echo "check_track_kinect_kill: no report after SIGTERM" >&2
  exit 1
}
"$cmake" -DFILE="$dir/TERM.jsonl" -P "$check"

run_and_signal KILL
if ((rc != 137)); then
  echo "check_track_kinect_kill: expected the SIGKILL status 137, got $rc" >&2
  exit 1
fi
"$cmake" -DFILE="$dir/KILL.jsonl" -P "$check"
echo "check_track_kinect_kill: SIGTERM and SIGKILL left whole JSON lines"
