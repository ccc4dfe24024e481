#!/usr/bin/env bash
# endoguide simulate: JSON fields, VTP, exact vs approx, selectivity, bad input, budget.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"
SPECS=$SRC/assets/endoscopes

"$EG" simulate --help | grep -q -- '--depth' || fail "simulate --help"
cat >"$TMP/bent.json" <<JSON
{"anatomy": {"phantom": "bent", "length_mm": 100, "radius_mm": 10, "sdf_spacing_mm": 1.0},
 "endoscope": {"name": "test", "shaft": {"length_mm": 600, "diameter_mm": 6, "link_length_mm": 15, "min_loop_radius_mm": 40},
               "joint": {"u": 8, "v": 3}},
 "start": {"position_mm": [0, 0, -1], "direction": [0, 0, -1], "x_axis": [1, 0, 0]},
 "model": {"n_prime": 5, "k": 2}}
JSON
"$EG" simulate "$TMP/bent.json" --depth 200 --p 5 --out "$TMP/s.json" --vtp "$TMP/s.vtp" >"$TMP/out" || fail "simulate"
python3 - "$TMP/s.json" <<'PY' || fail "simulate fields"
import json, math, sys
d = json.load(open(sys.argv[1]))
for k in ["depth_mm", "method", "params", "recursive_calls", "elapsed_ms", "stuck", "shapes"]:
    assert k in d, k
assert d["method"] == "approx" and not d["stuck"] and d["depth_mm"] == 200
assert len(d["shapes"]) == 5
e = [s["energy"] for s in d["shapes"]]
assert e == sorted(e)
for s in d["shapes"]:
    for k in ["energy", "bending_energy", "torsion_energy", "min_clearance_mm", "links", "tip"]:
        assert k in s, k
    assert abs(s["energy"] - s["bending_energy"] - s["torsion_energy"]) < 1e-9
    assert s["min_clearance_mm"] >= 0
    assert abs(sum(l["length_mm"] for l in s["links"]) - 200) < 1e-6
    for l in s["links"]:
        assert l["part"] == "shaft" and l["diameter_mm"] == 6
        assert abs(math.hypot(*l["z_axis"]) - 1) < 1e-9 and abs(sum(a * b for a, b in zip(l["z_axis"], l["x_axis"]))) < 1e-9
    last = s["links"][-1]
    tip = [o + last["length_mm"] * z for o, z in zip(last["origin_mm"], last["z_axis"])]
    assert math.dist(tip, s["tip"]["position_mm"]) < 1e-6
    # The tip went around the bend (toward +x).
    assert s["tip"]["position_mm"][0] > 20
PY
grep -q "<VTKFile" "$TMP/s.vtp" || fail "vtp"

# Exact FST: no worse than the approximation.
"$EG" simulate "$TMP/bent.json" --depth 120 --exact --out "$TMP/e.json" >/dev/null || fail "exact"
"$EG" simulate "$TMP/bent.json" --depth 120 --out "$TMP/a.json" >/dev/null || fail "approx"
python3 - "$TMP/e.json" "$TMP/a.json" <<'PY' || fail "exact <= approx"
import json, sys
e, a = (json.load(open(p)) for p in sys.argv[1:3])
assert e["method"] == "exact"
assert e["shapes"][0]["energy"] <= a["shapes"][0]["energy"] + 1e-12
PY

# The shipped GIF-100 in the lung phantom at 300 mm: 12 links, bending section at the tip.
"$EG" simulate "$SRC/assets/scenarios/gif100-lung-phantom.json" --depth 300 --out "$TMP/g.json" >/dev/null || fail "gif100"
python3 - "$TMP/g.json" <<'PY' || fail "gif100 shape"
import json, sys
d = json.load(open(sys.argv[1]))
parts = [l["part"] for l in d["shapes"][0]["links"]]
assert parts[-4:] == ["sleeve1", "bending", "bending", "sleeve2"], parts
assert d["shapes"][0]["links"][-1]["diameter_mm"] == 11 and d["shapes"][0]["links"][0]["diameter_mm"] == 9.5
PY

# Bad input: exit 2, one line naming the field, no output.
expect_input_error "depth beyond" "--depth" "$TMP/x.json" -- simulate "$TMP/bent.json" --depth 700 --out "$TMP/x.json"
expect_input_error "p 0" "--p" "$TMP/x.json" -- simulate "$TMP/bent.json" --depth 100 --p 0 --out "$TMP/x.json"
sed 's/"diameter_mm": 6/"diameter_mm": -6/' "$TMP/bent.json" >"$TMP/neg.json"
expect_input_error "negative diameter" "endoscope.shaft.diameter_mm" "$TMP/x.json" -- simulate "$TMP/neg.json" --depth 100 --out "$TMP/x.json"
sed 's/"min_loop_radius_mm": 40/"min_loop_radius_mm": 5/' "$TMP/bent.json" >"$TMP/flex.json"
expect_input_error "impossible flexibility" "link_length_mm" "$TMP/x.json" -- simulate "$TMP/flex.json" --depth 100 --out "$TMP/x.json"
sed 's/"position_mm": \[0, 0, -1\]/"position_mm": [50, 0, -1]/' "$TMP/bent.json" >"$TMP/out.json"
expect_input_error "start outside" "start.position_mm" "$TMP/x.json" -- simulate "$TMP/out.json" --depth 100 --out "$TMP/x.json"
sed 's/"k": 2}/"k": 2, "p": 0}/' "$TMP/bent.json" >"$TMP/p0.json"
expect_input_error "model.p 0" "model.p" "$TMP/x.json" -- simulate "$TMP/p0.json" --depth 100 --out "$TMP/x.json"
sed 's/"k": 2}/"k": 2, "colour": 1}/' "$TMP/bent.json" >"$TMP/key.json"
expect_input_error "unknown model key" "model.colour" "$TMP/x.json" -- simulate "$TMP/key.json" --depth 100 --out "$TMP/x.json"
sed 's|"endoscope": {|"endoscope": "nope.json", "unused": {|' "$TMP/bent.json" >"$TMP/nospec.json"
expect_input_error "unknown top key" "unused" "$TMP/x.json" -- simulate "$TMP/nospec.json" --depth 100 --out "$TMP/x.json"

# Budget: exit 3 naming it, no output.
sed 's/"k": 2}/"k": 2, "method": "exact", "max_recursive_calls": 100}/' "$TMP/bent.json" >"$TMP/budget.json"
code=0
"$EG" simulate "$TMP/budget.json" --depth 200 --out "$TMP/x.json" 2>"$TMP/err" >/dev/null || code=$?
[ "$code" -eq 3 ] || fail "budget: exit $code"
grep -q max_recursive_calls "$TMP/err" || fail "budget message: $(cat "$TMP/err")"
[ ! -e "$TMP/x.json" ] || fail "budget wrote output"
echo ok
