#!/usr/bin/env bash
# run_fuzz.sh replay|run HARNESS CORPUS_DIR [SECONDS]
#  replay: every input of the corpus once (a crash, leak, timeout or
#          uncaught exception fails);
#  run:    fuzz for SECONDS (at most FUZZ_RUNS inputs, seed FUZZ_SEED; the
#          ctests set FUZZ_RUNS_DEFAULT per harness, tests/fuzz/CMakeLists.txt) from
#          the corpus (new inputs go to a scratch folder, never into the
#          source tree); prints executions and edges.
# Limits: 30 s per input (a hang), 2 GB of memory, 512 MB per allocation.
set -euo pipefail
mode=$1 bin=$2 corpus=$3 seconds=${4:-20}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
export TMPDIR=$scratch  # the harnesses' own files
limits=(-timeout=30 -rss_limit_mb=2048 -malloc_limit_mb=512 -artifact_prefix="$scratch/")
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:fast_unwind_on_malloc=0}  # full leak stacks: lsan.supp matches by function
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$(dirname "$0")/lsan.supp:print_suppressions=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
case $mode in
replay)
  mapfile -t inputs < <(find "$corpus" -type f | sort)
  [ ${#inputs[@]} -gt 0 ] || { echo "empty corpus $corpus" >&2; exit 1; }
  "$bin" "${limits[@]}" "${inputs[@]}" 2>"$scratch/log" || { tail -40 "$scratch/log"; exit 1; }
  echo "$(basename "$bin"): ${#inputs[@]} corpus inputs replayed"
  ;;
run)
  mkdir "$scratch/new"
  status=0
  # A fixed seed and at most FUZZ_RUNS inputs: CI repeats the run that was
  # seen clean here (a time limit alone lets a faster machine go further).
  "$bin" "${limits[@]}" -max_total_time="$seconds" -seed="${FUZZ_SEED:-1}" -runs="${FUZZ_RUNS:-${FUZZ_RUNS_DEFAULT:-1500}}" \
    -print_final_stats=1 "$scratch/new" "$corpus" \
    2>"$scratch/log" || status=$?
  grep -E "^#[0-9]+.*(DONE|INITED)|stat::number_of_executed_units|cov:" "$scratch/log" | tail -3
  if [ "$status" -ne 0 ]; then
    tail -60 "$scratch/log"
    for f in "$scratch"/crash-* "$scratch"/leak-* "$scratch"/timeout-* "$scratch"/oom-*; do
      [ -e "$f" ] && { echo "input: $f"; base64 -w0 "$f" | head -c 4000; echo; }
    done
    exit 1
  fi
  ;;
*) echo "usage: run_fuzz.sh replay|run HARNESS CORPUS [SECONDS]" >&2; exit 2 ;;
esac
