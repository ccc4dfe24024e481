#!/usr/bin/env bash
# endoguide plan with two targets (issue 14): the staging order (a left
# primary: 4R is N3, 10L N1, so 4R first although listed second; a right
# primary flips it), one registration, a block per target in the PDF text and
# in protocol.json, each target's plan independent of the other's, and the
# scenario errors of "targets".
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

# case FILE SIDE ORDER: the two nodes of assets/scenarios/two-targets-lung-phantom.json,
# small (p 40, 1500 points), listed in ORDER ("hilar first" | "paratracheal first").
case_file() {
  local hilar='{"name": "left hilar node",
     "target": {"center_mm": [333.8, 247.1, 349.5], "semi_axes_mm": [5, 2, 2],
                "axes": [[0.6567, 0.3057, -0.6895], [0.0, 0.9142, 0.4053], [-0.7542, 0.2662, -0.6003]],
                "points": 1500},
     "biopsy_site": {"branch": 1, "offset_mm": 60}}'
  local para='{"name": "right paratracheal node",
     "target": {"center_mm": [266.3, 205.3, 405.4], "semi_axes_mm": [5, 4, 4], "points": 1500},
     "biopsy_site": {"branch": 0, "offset_mm": 200}, "needles": {"k": 2}}'
  local list="$hilar, $para"
  [ "$3" = "paratracheal first" ] && list="$para, $hilar"
  cat >"$1" <<JSON
{"name": "CLI test: two targets",
 "anatomy": {"phantom": "lung", "sdf_spacing_mm": 1.5},
 "endoscope": "$SRC/assets/endoscopes/olympus-gif-100.json",
 "model": {"method": "approx", "n_prime": 6, "k": 2, "p": 40},
 "primary_side": "$2",
 "needles": {"k": 3, "coverage": 0.95},
 "targets": [$list],
 "render": {"size": [160, 160]}}
JSON
}

case_file "$TMP/left.json" left "hilar first"
"$EG" plan "$TMP/left.json" --out "$TMP/a" >"$TMP/stdout" || fail "plan (left primary)"
grep -q "target 2 of 2" "$TMP/stdout" || fail "the summary names no second target"
for f in protocol.json protocol.pdf target-1-scans.csv target-2-scans.csv views/target-1-carina.png \
  views/target-2-needle-1.png views/target-2-overview.png; do
  [ -s "$TMP/a/$f" ] || fail "plan wrote no $f"
done
[ ! -e "$TMP/a/scans.csv" ] || fail "scans.csv with two targets (each has its own)"
pdftotext -layout "$TMP/a/protocol.pdf" "$TMP/a.txt" || fail "pdftotext"
python3 - "$TMP/a/protocol.json" "$TMP/a.txt" left <<'PY' || fail "two targets: JSON / PDF"
import json, sys
j = json.load(open(sys.argv[1])); text = open(sys.argv[2]).read(); side = sys.argv[3]
t = j["targets"]
assert len(t) == 2 and [x["index"] for x in t] == [1, 2]
st = [x["target"]["station"]["iaslc"] for x in t]
expect = ["4R", "10L"] if side == "left" else ["10L", "4R"]
assert st == expect, st
levels = {"left": ["N3", "N1"], "right": ["N3", "N2"]}[side]
assert [x["order"]["n_level"] for x in t] == levels, [x["order"] for x in t]
assert t[0]["order"]["rank"] <= t[1]["order"]["rank"]
assert j["primary_side"] == side and side in j["staging_order"]
# The top level keeps the single-target fields: the first target's.
for k in ["needles", "biopsy_depth_mm", "insertion_depth_mm", "route", "target", "instructions"]:
    assert j[k] == t[0][k], k
assert [len(x["needles"]) for x in t] == ([2, 3] if side == "left" else [3, 2])  # per-target k
# One registration: target 1 touches the carina, target 2 goes back to the rotation site.
assert t[0]["instructions"][0].startswith("Touch the main carina")
i2 = t[1]["instructions"]
assert "registration of target 1 stays" in i2[0] and not any("Touch the main carina" in s for s in i2)
move1 = t[0]["biopsy_depth_mm"] - j["rotation_site_depth_mm"]
assert ("%.0f mm" % abs(move1)) in i2[2], (move1, i2[2])
assert len(t[0]["instructions"]) == len(t[0]["needles"]) + 10
# The sheet: a block per target with its station, needle table and instructions.
blocks = text.split("TBNA protocol · target 2 of 2")
assert len(blocks) >= 2 and "target 1 of 2" in blocks[0], "no second block"
first, second = blocks[0], "".join(blocks[1:])
for block, x in [(first, t[0]), (second, t[1])]:
    assert "station " + x["target"]["station"]["iaslc"] in block
    assert x["name"] in block
    for n in x["needles"]:
        for s in ["%+.0f°" % n["alpha_deg"], "%.0f mm" % n["needle_mm"], "%.1f %%" % (100 * n["probability"])]:
            assert s in block, (x["name"], s)
assert "Order" in first and "registration (steps 1-5) once" in first
assert "Touch the main carina" in first and "Touch the main carina" not in second
assert "no second carina touch" in second
for x in t:
    assert x["files"]["scans"] == "target-%d-scans.csv" % x["index"]
PY
IMAGES=$(pdfimages -list "$TMP/a/protocol.pdf" | tail -n +3 | grep -c image)
EXPECT=$(json_get "$TMP/a/protocol.json" "sum(len(x['needles']) + 2 + 2 * len(x['route']['steps']) for x in d['targets'])")
[ "$IMAGES" -eq "$EXPECT" ] || fail "pdfimages lists $IMAGES images, expected $EXPECT"

# A right primary, the file listing them the other way round: 10L (N3) now first, and each
# target's needles are those it had (a target's plan does not depend on the other's).
case_file "$TMP/right.json" right "paratracheal first"
"$EG" plan "$TMP/right.json" --out "$TMP/b" >/dev/null || fail "plan (right primary)"
pdftotext -layout "$TMP/b/protocol.pdf" "$TMP/b.txt" || fail "pdftotext"
python3 - "$TMP/b/protocol.json" "$TMP/b.txt" right <<'PY' || fail "right primary"
import json, sys
j = json.load(open(sys.argv[1]))
assert [x["target"]["station"]["iaslc"] for x in j["targets"]] == ["10L", "4R"]
assert [x["order"]["n_level"] for x in j["targets"]] == ["N3", "N2"]
PY
python3 - "$TMP/a/protocol.json" "$TMP/b/protocol.json" <<'PY' || fail "a target's needles depend on the order"
import json, sys
a = {x["name"]: x for x in json.load(open(sys.argv[1]))["targets"]}
b = {x["name"]: x for x in json.load(open(sys.argv[2]))["targets"]}
for name in a:
    assert a[name]["needles"] == b[name]["needles"], name
    assert a[name]["biopsy_depth_mm"] == b[name]["biopsy_depth_mm"], name
PY
cmp -s "$TMP/a/target-1-scans.csv" "$TMP/b/target-2-scans.csv" || fail "4R's scans differ with its place"

# Scenario errors: one line naming the field, exit 2, nothing written.
sed 's/"primary_side": "right"/"primary_side": "middle"/' "$TMP/right.json" >"$TMP/bad1.json"
expect_input_error "primary_side" "primary_side" "$TMP/o1" -- plan "$TMP/bad1.json" --out "$TMP/o1"
python3 - "$TMP/right.json" "$TMP/bad2.json" "$TMP/bad3.json" "$TMP/bad4.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
a = dict(j); a["target"] = j["targets"][0]["target"]; json.dump(a, open(sys.argv[2], "w"))
b = dict(j); b["targets"] = []; json.dump(b, open(sys.argv[3], "w"))
c = json.loads(json.dumps(j)); c["targets"][1]["target"]["semi_axes_mm"] = [5, 0, 4]
json.dump(c, open(sys.argv[4], "w"))
PY
expect_input_error "target and targets" "exactly one of 'target', 'targets'" "$TMP/o2" -- \
  plan "$TMP/bad2.json" --out "$TMP/o2"
expect_input_error "empty targets" "field 'targets'" "$TMP/o3" -- plan "$TMP/bad3.json" --out "$TMP/o3"
expect_input_error "a bad target" "targets[1].target.semi_axes_mm" "$TMP/o4" -- \
  plan "$TMP/bad4.json" --out "$TMP/o4"
echo "ok"
