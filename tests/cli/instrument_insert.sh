#!/usr/bin/env bash
# endoguide insert: steps, stuck detection, last reachable depth, bad input.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

"$EG" insert --help | grep -q -- '--step' || fail "insert --help"
cat >"$TMP/bent.json" <<JSON
{"anatomy": {"phantom": "bent", "length_mm": 100, "radius_mm": 10, "sdf_spacing_mm": 1.0},
 "endoscope": {"name": "test", "shaft": {"length_mm": 600, "diameter_mm": 6, "link_length_mm": 15, "min_loop_radius_mm": 40},
               "joint": {"u": 8, "v": 3}},
 "start": {"position_mm": [0, 0, -1], "direction": [0, 0, -1], "x_axis": [1, 0, 0]},
 "insertion": {"from_mm": 100, "to_mm": 400, "step_mm": 5}}
JSON
"$EG" insert "$TMP/bent.json" --out "$TMP/run" >"$TMP/out" || fail "insert"
python3 - "$TMP/run/insertion.json" <<'PY' || fail "insertion fields"
import json, sys
d = json.load(open(sys.argv[1]))
for k in ["steps", "last_reachable_mm", "total_ms"]:
    assert k in d, k
s = d["steps"]
for x in s:
    for k in ["depth_mm", "energy", "recursive_calls", "elapsed_ms", "stuck", "tip"]:
        assert k in x, k
# The bent tube (100 + 94 + 100 mm and a round end) stops the scope before 400 mm.
assert d["stuck"] and s[-1]["stuck"] and not any(x["stuck"] for x in s[:-1])
assert 250 <= d["last_reachable_mm"] < 310, d["last_reachable_mm"]
assert d["last_reachable_mm"] == s[-2]["depth_mm"]
assert [x["depth_mm"] for x in s] == [100 + 5 * i for i in range(len(s))]
PY
# Options override the scenario's range.
"$EG" insert "$TMP/bent.json" --from 150 --to 170 --step 10 --out "$TMP/run2" >/dev/null || fail "insert options"
[ "$(json_get "$TMP/run2/insertion.json" "len(d['steps'])")" = 3 ] || fail "3 steps"

expect_input_error "to beyond" "--to" "$TMP/run3/insertion.json" -- insert "$TMP/bent.json" --to 900 --out "$TMP/run3"
expect_input_error "step 0" "--step" "$TMP/run3/insertion.json" -- insert "$TMP/bent.json" --step 0 --out "$TMP/run3"
expect_input_error "from 0" "--from" "$TMP/run3/insertion.json" -- insert "$TMP/bent.json" --from 0 --out "$TMP/run3"
echo ok
