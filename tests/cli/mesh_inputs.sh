#!/usr/bin/env bash
# endoguide inspect on lumen surface meshes (STL, PLY, OBJ, VTP) made from a
# known Y-shaped tree, and on broken mesh files (exit 2, one line, nothing written).
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

# A trachea (radius 8 mm) and two main bronchi meeting at the carina (0, 0, -60).
printf 'id,parent,radius_mm,x1,y1,z1,x2,y2,z2\n0,-1,8,0,0,0,0,0,-60\n1,0,5,0,0,-60,35,0,-100\n2,0,5,0,0,-60,-35,0,-100\n' >"$TMP/y.csv"
"$EG" inspect "$TMP/y.csv" --mesh "$TMP/y.stl" >/dev/null || fail "inspect y.csv --mesh"
"$EG" inspect "$TMP/y.csv" --mesh "$TMP/y.vtp" >/dev/null || fail "inspect y.csv --mesh vtp"
"$EG" inspect "$TMP/y.csv" --mesh "$TMP/y.ply" >/dev/null || fail "inspect y.csv --mesh ply"
for f in y.stl y.vtp y.ply; do
  "$EG" inspect "$TMP/$f" --json "$TMP/$f.json" --mesh "$TMP/$f.out.stl" --centerline "$TMP/$f.csv" >"$TMP/out" \
    || fail "inspect $f"
  python3 - "$TMP/$f.json" <<'PY' || fail "$f: summary"
import json, math, sys
d = json.load(open(sys.argv[1]))
for k in ["source", "branches", "generations", "bbox_mm", "entry_mm", "carina_mm", "carina_ridge_mm",
          "main_bronchi", "sdf", "mesh", "build_ms"]:
    assert k in d, k
assert d["branches"] == 3 and d["generations"] == 1, (d["branches"], d["generations"])
assert math.dist(d["carina_mm"], [0, 0, -60]) < 3, d["carina_mm"]
# r: the trachea (60 mm) continued to 120 mm above the carina (issue 10, proximal_extension.h)
assert math.dist(d["entry_mm"], [0, 0, 60]) < 3, d["entry_mm"]
assert d["mesh"]["triangles"] > 1000 and len(d["main_bronchi"]) == 2
assert d["carina_ridge_mm"][2] < d["carina_mm"][2]
PY
  [ -s "$TMP/$f.out.stl" ] && [ -s "$TMP/$f.csv" ] || fail "$f: outputs"
done
# A scenario naming the mesh, with the entry given.
echo '{"anatomy": {"mesh": "y.stl", "entry_mm": [0, 0, -5]}}' >"$TMP/mesh-scenario.json"
"$EG" inspect "$TMP/mesh-scenario.json" --json "$TMP/scenario.json" >/dev/null || fail "mesh scenario"
python3 - "$TMP/scenario.json" <<'PY' || fail "mesh scenario entry"
import json, math, sys
d = json.load(open(sys.argv[1]))
assert math.dist(d["entry_mm"], [0, 0, -5]) < 1e-9 and math.dist(d["carina_mm"], [0, 0, -60]) < 3
PY

# Broken files.
OUT=$TMP/never.json
: >"$TMP/empty.stl"
head -c 2000 "$TMP/y.stl" >"$TMP/truncated.stl"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n' >"$TMP/badindex.obj"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n' >"$TMP/nofaces.obj"
printf 'solid flat\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid flat\n' >"$TMP/flat.stl"
printf 'ply\nformat ascii 1.0\nelement vertex 8\n' >"$TMP/header.ply"
# fuzz_mesh's finding: NUL bytes in a property line made assimp abort (an ai_assert).
tail -c +2 "$SRC/tests/fuzz/corpus/mesh/crash-assimp-ply-nul-property" >"$TMP/nul.ply"
head -c 300 "$TMP/y.vtp" >"$TMP/truncated.vtp"
expect_input_error empty "empty.stl: empty file" "$OUT" -- inspect "$TMP/empty.stl" --json "$OUT"
expect_input_error truncated "truncated.stl: truncated binary STL" "$OUT" -- inspect "$TMP/truncated.stl" --json "$OUT"
expect_input_error bad-index "badindex.obj:4: face: vertex index 7 out of range" "$OUT" -- inspect "$TMP/badindex.obj" --json "$OUT"
expect_input_error no-faces "nofaces.obj" "$OUT" -- inspect "$TMP/nofaces.obj" --json "$OUT"
expect_input_error no-lumen "flat.stl: mesh encloses no volume" "$OUT" -- inspect "$TMP/flat.stl" --json "$OUT"
expect_input_error ply-header "header.ply: truncated PLY header" "$OUT" -- inspect "$TMP/header.ply" --json "$OUT"
expect_input_error ply-nul "nul.ply:6: PLY header: a byte that is not printable ASCII" "$OUT" -- inspect "$TMP/nul.ply" --json "$OUT"
# A face of 0-2 corners made assimp abort too (pure ASCII).
tail -c +2 "$SRC/tests/fuzz/corpus/mesh/crash-assimp-ply-face-of-2" >"$TMP/face2.ply"
expect_input_error ply-face-of-2 "face2.ply: PLY data row 5: a face of 0 vertices (at least 3)" "$OUT" -- inspect "$TMP/face2.ply" --json "$OUT"
expect_input_error vtp "truncated.vtp" "$OUT" -- inspect "$TMP/truncated.vtp" --json "$OUT"
expect_input_error missing "missing.stl: file not found" "$OUT" -- inspect "$TMP/missing.stl" --json "$OUT"
echo '{"anatomy": {"mesh": "y.stl", "entry_mm": [500, 0, 0]}}' >"$TMP/outside.json"
expect_input_error entry-outside "no lumen at the entry" "$OUT" -- inspect "$TMP/outside.json" --json "$OUT"
exit 0
