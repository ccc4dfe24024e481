#!/usr/bin/env bash
# Killed runs leave nothing half-written (README, Guarantees): plan,
# insert --video, flythrough and segment, each SIGKILLed 20 times at random
# moments of a run into the same folder. After each kill the folder holds
# only complete files (the same bytes as an uninterrupted run; JSON files
# parse; movies too are byte-identical) and at most temp files of killed
# runs (".<name>.tmp<pid>[.ext]", kept until a later run writes there); the
# rerun succeeds, gives the same files and removes every temp. KILLS
# (default 20) sets the kills per command, COMMANDS (default all) which.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"
KILLS=${KILLS:-20}
RANDOM=12  # reproducible kill moments

output_commands 500


# compare REF DIR PIDS: DIR's files are complete (REF's bytes; JSON parses) or temps of PIDS.
compare() {
  local ref=$1 dir=$2 pids=$3 f rel
  [ -d "$dir" ] || return 0
  while IFS= read -r -d '' f; do
    rel=${f#"$dir"/}
    # A killed run's temp (a folder's too); it stays until a later run writes here.
    if [[ $rel =~ (^|/)\.[^/]+\.tmp([0-9]+)(\.[^/.]*)?(/|$) ]] &&
      [[ " $pids " == *" ${BASH_REMATCH[2]} "* ]]; then
      temps=$((temps + 1))
      continue
    fi
    if [ -d "$f" ]; then  # an empty folder of the output's
      [ -d "$ref/$rel" ] || fail "$dir: folder $rel is not an output of a complete run"
      continue
    fi
    [ -f "$ref/$rel" ] || fail "$dir: $rel is not an output of a complete run"
    if [[ $rel == *.json ]]; then
      python3 -c "import json,sys; json.load(open(sys.argv[1]))" "$f" 2>/dev/null ||
        fail "$dir: $rel is not complete JSON"
    else
      cmp -s "$ref/$rel" "$f" || fail "$dir: $rel differs from a complete run's (half-written?)"
    fi
    complete=$((complete + 1))
  done < <(find "$dir" -mindepth 1 \( -type f -o -type d -empty \) -print0)
}

for name in ${COMMANDS:-plan insert flythrough segment}; do
  start=$(date +%s%N)
  # shellcheck disable=SC2086
  "$EG" ${CMD[$name]} "$TMP/ref-$name" >/dev/null 2>&1 || fail "$name: reference run"
  ms=$((($(date +%s%N) - start) / 1000000))
  out="$TMP/kill-$name" temps=0 complete=0 killed=""
  for ((i = 0; i < KILLS; ++i)); do
    # shellcheck disable=SC2086
    "$EG" ${CMD[$name]} "$out" >/dev/null 2>&1 &
    pid=$!
    sleep "$(awk -v r=$RANDOM -v ms=$ms 'BEGIN { printf "%.3f", r / 32768 * ms / 1000 }')"
    kill -KILL $pid 2>/dev/null
    wait $pid 2>/dev/null
    killed="$killed $pid"
    compare "$TMP/ref-$name" "$out" "$killed"
  done
  # shellcheck disable=SC2086
  "$EG" ${CMD[$name]} "$out" >/dev/null 2>&1 || fail "$name: the rerun after kills"
  kills_temps=$temps kills_complete=$complete
  compare "$TMP/ref-$name" "$out" none
  left=$(cd "$out" && find . -name '.*.tmp*')
  [ -z "$left" ] || fail "$name: the rerun left temps: $left"
  [ "$(cd "$out" && find . -type f | sort)" = "$(cd "$TMP/ref-$name" && find . -type f | sort)" ] ||
    fail "$name: the rerun's files differ from a complete run's"
  echo "$name: $KILLS kills within a ${ms} ms run: $kills_complete complete files and" \
    "$kills_temps temps of killed runs seen, nothing else; rerun ok"
done
echo "kill safety: ok"
