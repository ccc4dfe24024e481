#!/usr/bin/env bash
# endoguide inspect on the real tree, a scaled tree, a scenario; bad input.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"
TREE=$SRC/assets/anatomies/schmidt2004-human-bronchial-tree.csv

"$EG" --help | grep -q inspect || fail "--help lists no inspect"
"$EG" --version | grep -q '^endoguide ' || fail "--version"
"$EG" inspect --help | grep -q -- '--json' || fail "inspect --help"

"$EG" inspect "$TREE" --json "$TMP/tree.json" --centerline "$TMP/c.csv" >"$TMP/out" || fail "inspect tree"
[ "$(json_get "$TMP/tree.json" "d['branches']")" = 3597 ] || fail "branches"
[ "$(json_get "$TMP/tree.json" "d['generations']")" = 17 ] || fail "generations"
json_get "$TMP/tree.json" "d['carina_mm'], d['carina_ridge_mm'], d['main_bronchi'][1]['direction'], d['sdf']['dims'], d['mesh']['triangles'], d['build_ms'], d['bbox_mm'], d['entry_mm'], d['source']" >/dev/null || fail "fields"
python3 - "$TMP/tree.json" <<'PY' || fail "carina not at node 1"
import json, math, sys
d = json.load(open(sys.argv[1]))
assert math.dist(d["carina_mm"], [150.057, 109.387, 203.7]) < 3
assert d["mesh"]["triangles"] > 100000
PY
# The exported centerline reads back as the same tree.
"$EG" inspect "$TMP/c.csv" --json "$TMP/c.json" >/dev/null || fail "centerline round trip"
[ "$(json_get "$TMP/c.json" "d['branches']")" = 3597 ] || fail "round trip branches"

# Scaled: the carina scales about the origin.
"$EG" inspect "$TREE" --scale 2 --json "$TMP/s.json" >/dev/null || fail "scaled"
python3 - "$TMP/tree.json" "$TMP/s.json" <<'PY' || fail "scale"
import json, math, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
assert math.dist([2 * x for x in a["carina_mm"]], b["carina_mm"]) < 1e-6
PY

# A scenario with a phantom.
echo '{"anatomy": {"phantom": "bent", "radius_mm": 8}}' >"$TMP/bent.json"
"$EG" inspect "$TMP/bent.json" --json "$TMP/bent-out.json" --mesh "$TMP/bent.stl" >/dev/null || fail "phantom scenario"
[ "$(json_get "$TMP/bent-out.json" "d['branches']")" = 1 ] || fail "bent branches"

# Bad input: exit 2, one line naming the file and row or field, nothing written.
H=id,parent,radius_mm,x1,y1,z1,x2,y2,z2
printf '%s\n0,-1,5,0,0,0,0,0,-10\n1,0,nan,0,0,-10,0,5,-20\n' $H >"$TMP/nan.csv"
printf '%s\n0,-1,-5,0,0,0,0,0,-10\n' $H >"$TMP/neg.csv"
printf '%s\n0,-1,5,0,0,0,0,0,-10\n1,9,3,0,0,-10,0,5,-20\n' $H >"$TMP/dangling.csv"
printf '%s\n0,-1,5,0,0,0,0,0,-10\n1,2,3,0,0,-10,0,5,-20\n2,1,3,0,0,-10,0,5,-20\n' $H >"$TMP/cycle.csv"
printf '%s\n' $H >"$TMP/header.csv"
printf '%s\n0,-1,5,0,0,0,0,0,-10\n1,0,3,0,0,-10,0x10,5,-20\n' $H >"$TMP/hex.csv"
OUT=$TMP/never.json
expect_input_error nan "nan.csv:3: field 'radius_mm'" "$OUT" -- inspect "$TMP/nan.csv" --json "$OUT"
expect_input_error hex "hex.csv:3: field 'x2': not a finite number: '0x10'" "$OUT" -- inspect "$TMP/hex.csv" --json "$OUT"
expect_input_error negative "neg.csv:2: field 'radius_mm'" "$OUT" -- inspect "$TMP/neg.csv" --json "$OUT"
expect_input_error dangling "dangling.csv:3: field 'parent'" "$OUT" -- inspect "$TMP/dangling.csv" --json "$OUT"
expect_input_error cycle "cycle" "$OUT" -- inspect "$TMP/cycle.csv" --json "$OUT"
expect_input_error header-only "header.csv:1: branch table has a header but no branches" "$OUT" -- inspect "$TMP/header.csv" --json "$OUT"
expect_input_error missing "missing.csv: file not found" "$OUT" -- inspect "$TMP/missing.csv" --json "$OUT"
expect_input_error scale "--scale" "$OUT" -- inspect "$TREE" --scale 0 --json "$OUT"
expect_input_error scale-neg "--scale" "$OUT" -- inspect "$TREE" --scale -1 --json "$OUT"
echo '{"anatomy": {"phantom": "bent", "radius": 8}}' >"$TMP/badkey.json"
expect_input_error unknown-key "field 'anatomy.radius': unknown key" "$OUT" -- inspect "$TMP/badkey.json" --json "$OUT"
echo '{"anatomy": {"phantom": "straight", "entry_mm": [500, 0, 0]}}' >"$TMP/noentry.json"
expect_input_error no-lumen "no lumen at the entry" "$OUT" -- inspect "$TMP/noentry.json" --json "$OUT"
expect_input_error usage "input is required" "$OUT" -- inspect
exit 0
