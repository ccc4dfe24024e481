#!/usr/bin/env bash
# endoguide reach and experiment: fields, children need their parent, the same bytes for
# any thread count, bad input exits 2 without output.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"
SC=$SRC/assets/scenarios/gif100-lung-phantom.json

"$EG" reach --help | grep -q -- '--generations' || fail "reach --help"
"$EG" reach "$SC" --generations 2 --step 4 --threads 1 --quiet --out "$TMP/r1" >/dev/null || fail "reach"
"$EG" reach "$SC" --generations 2 --step 4 --threads 2 --quiet --out "$TMP/r2" >/dev/null || fail "reach threads 2"
cmp -s "$TMP/r1/reach.json" "$TMP/r2/reach.json" || fail "reach.json depends on the thread count"
for f in reach.json branches.csv summary.csv reach-front.png reach-front.svg reach-side.png reach-side.svg; do
  [ -s "$TMP/r1/$f" ] || fail "missing $f"
done
python3 - "$TMP/r1/reach.json" <<'PY' || fail "reach fields"
import json, sys
d = json.load(open(sys.argv[1]))
b = {x["branch"]: x for x in d["branches"]}
assert d["branch_count"] == len(b) == d["reached"] + d["partial"] + d["never"] == 7, d["branch_count"]
assert b[0]["reach"] == "reached" and b[0]["reason"] == "none"
assert b[0]["name"] == "trachea" and d["labels"] == "source" and d["active_bending"] is False
assert sorted(x["name"] for x in d["branches"] if x["generation"] == 1) == ["LMB", "RMB"]
for x in d["branches"]:
    assert x["reach"] in ("reached", "partial", "never")
    assert (x["reach"] == "reached") == (x["reason"] == "none"), x
    assert 0 <= x["reached_fraction"] <= 1
    assert x["branch_start_arc_mm"] <= x["branch_end_arc_mm"]
    if x["reach"] == "reached":
        assert x["end_depth_mm"] > 0
assert sum(s["branches"] for s in d["summary"]) == d["branch_count"]
PY
[ "$(wc -l <"$TMP/r1/branches.csv")" -eq 8 ] || fail "branches.csv rows"
head -1 "$TMP/r1/branches.csv" | grep -q ",lobe_name,name,within,reach," || fail "branches.csv header"
"$EG" reach "$SC" --generations 1 --step 4 --active-bending --quiet --out "$TMP/r3" >/dev/null || fail "reach --active-bending"
[ "$(json_get "$TMP/r3/reach.json" 'd["active_bending"]')" = True ] || fail "active_bending not recorded"
expect_input_error "generations" "--generations" "$TMP/x/reach.json" -- reach "$SC" --generations -1 --out "$TMP/x"
expect_input_error "step" "--step" "$TMP/x/reach.json" -- reach "$SC" --step 0 --out "$TMP/x"
expect_input_error "scenario" "nope.json" "$TMP/x/reach.json" -- reach "$TMP/nope.json" --out "$TMP/x"

"$EG" experiment --help | grep -q complexity || fail "experiment --help"
"$EG" experiment complexity --max-links 8 --out "$TMP/cx" >/dev/null || fail "experiment complexity"
python3 - "$TMP/cx/complexity.json" <<'PY' || fail "complexity fields"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["n"] == list(range(1, 9)) and len(d["fst_calls"]) == 8 and len(d["approx_calls"]) == 8
assert len(d["fst_fit_degree4"]) == 5 and len(d["approx_fit_linear"]) == 2
assert d["text_approx_fit_linear"] == [761.4, 4358]
assert all(c >= 1 for c in d["fst_calls"] + d["approx_calls"])
PY
for f in complexity.csv complexity.png complexity.svg; do [ -s "$TMP/cx/$f" ] || fail "missing $f"; done
expect_input_error "experiment name" "name" "$TMP/y/x.json" -- experiment nosuch --out "$TMP/y"
echo ok
