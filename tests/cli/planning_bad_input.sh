#!/usr/bin/env bash
# endoguide plan on bad input: exit 2 naming the field (k, cell, coverage,
# a target inside the lumen or outside the anatomy), exit 3 naming the
# depth where the scope gets stuck; nothing written.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

scenario() {  # scenario FILE TARGET_CENTER SITE NEEDLES
  cat >"$1" <<JSON
{
  "anatomy": {"phantom": "lung", "sdf_spacing_mm": 1.5},
  "endoscope": "$SRC/assets/endoscopes/olympus-gif-100.json",
  "model": {"p": 20},
  "target": {"center_mm": $2, "semi_axes_mm": [5, 2, 2], "points": 500},
  "biopsy_site": $3,
  "needles": $4,
  "render": {"size": [96, 96]}
}
JSON
}
GOOD='[333.8, 247.1, 349.5]'
SITE='{"branch": 1, "offset_mm": 60}'
scenario "$TMP/k.json" "$GOOD" "$SITE" '{"k": 0}'
expect_input_error "k = 0" "needles.k" "$TMP/o1" -- plan "$TMP/k.json" --out "$TMP/o1"
scenario "$TMP/ok.json" "$GOOD" "$SITE" '{}'
expect_input_error "--k 0" "--k" "$TMP/o2" -- plan "$TMP/ok.json" --out "$TMP/o2" --k 0
expect_input_error "--coverage 0" "--coverage" "$TMP/o3" -- plan "$TMP/ok.json" --out "$TMP/o3" --coverage 0
expect_input_error "--coverage 1.5" "--coverage" "$TMP/o3" -- plan "$TMP/ok.json" --out "$TMP/o3" --coverage 1.5
expect_input_error "--patient not UTF-8" "--patient" "$TMP/o3" -- plan "$TMP/ok.json" --out "$TMP/o3" --patient $'Doe\xff'
expect_input_error "--author too long" "--author" "$TMP/o3" -- plan "$TMP/ok.json" --out "$TMP/o3" --author "$(printf 'a%.0s' {1..300})"
scenario "$TMP/cell.json" "$GOOD" "$SITE" '{"cell": [5, 0, 2]}'
expect_input_error "cell 0" "needles.cell" "$TMP/o4" -- plan "$TMP/cell.json" --out "$TMP/o4"
scenario "$TMP/cov.json" "$GOOD" "$SITE" '{"coverage": 1.01}'
expect_input_error "coverage > 1" "needles.coverage" "$TMP/o5" -- plan "$TMP/cov.json" --out "$TMP/o5"
scenario "$TMP/key.json" "$GOOD" "$SITE" '{"needle": 3}'
expect_input_error "unknown key" "needles.needle" "$TMP/o6" -- plan "$TMP/key.json" --out "$TMP/o6"
# Execution error and objective (issue 15): bad values name the key.
scenario "$TMP/obj.json" "$GOOD" "$SITE" '{"objective": "safest"}'
expect_input_error "objective" "needles.objective" "$TMP/o6" -- plan "$TMP/obj.json" --out "$TMP/o6"
scenario "$TMP/err.json" "$GOOD" "$SITE" '{"execution_error": {"alpha_deg": -2}}'
expect_input_error "execution_error sd < 0" "needles.execution_error.alpha_deg" "$TMP/o6" -- plan "$TMP/err.json" --out "$TMP/o6"
scenario "$TMP/errk.json" "$GOOD" "$SITE" '{"execution_error": {"beta_deg": 2}}'
expect_input_error "execution_error unknown key" "needles.execution_error.beta_deg" "$TMP/o6" -- plan "$TMP/errk.json" --out "$TMP/o6"
# The target inside the lumen (at the biopsy site), outside the anatomy.
scenario "$TMP/lumen.json" '[327.6, 228.4, 349.8]' "$SITE" '{}'
expect_input_error "target in the lumen" "inside the airway lumen" "$TMP/o7" -- plan "$TMP/lumen.json" --out "$TMP/o7"
scenario "$TMP/far.json" '[0, 0, 0]' "$SITE" '{}'
expect_input_error "target outside" "outside the anatomy" "$TMP/o8" -- plan "$TMP/far.json" --out "$TMP/o8"
scenario "$TMP/nobranch.json" "$GOOD" '{"branch": 99999}' '{}'
expect_input_error "unknown branch" "biopsy_site.branch" "$TMP/o9" -- plan "$TMP/nobranch.json" --out "$TMP/o9"
# A site deep in the right upper lobe: the 11 mm tip gets stuck on the way (exit 3, says where).
scenario "$TMP/deep.json" "$GOOD" '{"branch": 2668, "offset_mm": 3}' '{}'
code=0
"$EG" plan "$TMP/deep.json" --out "$TMP/o10" >/dev/null 2>"$TMP/stderr" || code=$?
[ "$code" -eq 3 ] || fail "unreachable site: exit $code ($(cat "$TMP/stderr"))"
grep -q "stuck at [0-9.]* mm" "$TMP/stderr" || fail "unreachable site: no depth in $(cat "$TMP/stderr")"
[ ! -e "$TMP/o10" ] || fail "unreachable site: output written"

# Inputs that are not what they claim (issue 12): a FIFO (opening it would
# block), a folder, a key given twice, a number beyond a double, a CT that
# is a FIFO: exit 2 at once, naming the file.
mkfifo "$TMP/fifo.json" "$TMP/fifo.nii"
mkdir "$TMP/folder.json"
printf '{"anatomy": {"phantom": "lung"}, "anatomy": {"phantom": "m-path"}}' >"$TMP/twice.json"
printf '{"anatomy": {"phantom": "lung", "sdf_spacing_mm": 1e400}}' >"$TMP/big.json"
expect_input_error "a FIFO" "fifo.json: not a regular file" "$TMP/o11" -- plan "$TMP/fifo.json" --out "$TMP/o11"
expect_input_error "a folder" "folder.json: a folder" "$TMP/o11" -- plan "$TMP/folder.json" --out "$TMP/o11"
expect_input_error "a key twice" "key 'anatomy' given twice" "$TMP/o11" -- plan "$TMP/twice.json" --out "$TMP/o11"
expect_input_error "1e400" "big.json: a number beyond" "$TMP/o11" -- inspect "$TMP/big.json"
expect_input_error "a FIFO CT" "fifo.nii: not a regular file" "$TMP/o11" -- segment "$TMP/fifo.nii" --out "$TMP/o11"

# SDF grids beyond the voxel limit or the memory budget (issue 12: 0.01 mm
# ended in std::bad_alloc, exit 1).
sed 's/"sdf_spacing_mm": 1.5/"sdf_spacing_mm": 0.01/' "$TMP/ok.json" >"$TMP/fine.json"
expect_input_error "sdf_spacing_mm 0.01" "sdf_spacing_mm 0.01 mm: distance grid voxels" "$TMP/o12" -- \
  plan "$TMP/fine.json" --out "$TMP/o12"
expect_input_error "a phantom's limit names the scenario" "fine.json: field 'anatomy.phantom'" \
  "$TMP/o12" -- plan "$TMP/fine.json" --out "$TMP/o12"
expect_input_error "--max-memory 20M" "more than the memory budget of 20 MB" "$TMP/o12" -- \
  --max-memory 20M plan "$TMP/ok.json" --out "$TMP/o12"
echo "ok"
