#!/usr/bin/env bash
# endoguide segment on a synthetic CT of the real tree (NIfTI and DICOM),
# a CT scenario, and broken input (exit 2, one line, nothing written).
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

"$EG" segment --help | grep -q -- '--lesion-seed' || fail "segment --help"
"$EG" synthetic-ct --generations 6 --spacing 0.8 --nifti "$TMP/ct.nii.gz" --dicom "$TMP/dcm" \
  --json "$TMP/truth.json" || fail "synthetic-ct"
LESION=$(json_get "$TMP/truth.json" "','.join(map(str, d['lesion']['center_mm']))")

"$EG" segment "$TMP/ct.nii.gz" --lesion-seed "$LESION" --out "$TMP/nii" >"$TMP/stdout" || fail "segment nifti"
for f in airway.stl airway.vtp centerline.csv segment.json lesion.stl lesion_points.csv; do
  [ -s "$TMP/nii/$f" ] || fail "segment wrote no $f"
done
python3 - "$TMP/nii/segment.json" "$TMP/truth.json" <<'PY' || fail "segment.json vs the tree"
import json, math, sys
s, t = (json.load(open(p)) for p in sys.argv[1:3])
for k in ["dims", "spacing_mm", "threshold_hu", "voxels", "branches", "generations", "carina_mm",
          "leak_stopped", "lesion", "elapsed_ms"]:
    assert k in s, k
assert s["dims"] == t["dims"], (s["dims"], t["dims"])
assert math.dist(s["carina_mm"], t["carina_mm"]) < 2, s["carina_mm"]
assert s["generations"] >= 5, s["generations"]
assert s["leak_stopped"] is True and -1000 < s["threshold_hu"] < -300
assert math.dist(s["lesion"]["center_mm"], t["lesion"]["center_mm"]) < 1
v = 4 / 3 * math.pi * t["lesion"]["radius_mm"] ** 3
assert abs(s["lesion"]["volume_mm3"] - v) < 0.1 * v, s["lesion"]
PY
# The centerline reads back as a branch table.
"$EG" inspect "$TMP/nii/centerline.csv" --json "$TMP/c.json" >/dev/null || fail "centerline.csv reads back"

# The DICOM series of the same CT gives the same airway; so does a given seed.
SEED=$(json_get "$TMP/truth.json" "','.join(map(str, d['trachea_point_mm']))")
"$EG" segment "$TMP/dcm" --seed "$SEED" --out "$TMP/dicom" >/dev/null || fail "segment dicom"
python3 - "$TMP/nii/segment.json" "$TMP/dicom/segment.json" <<'PY' || fail "dicom != nifti"
import json, math, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
assert a["dims"] == b["dims"] and a["voxels"] == b["voxels"] and a["threshold_hu"] == b["threshold_hu"]
assert math.dist(a["carina_mm"], b["carina_mm"]) < 0.1
assert b["seed_found"] is False and a["seed_found"] is True
PY

# A scenario with the CT as its anatomy.
printf '{"anatomy": {"ct": "ct.nii.gz", "seed_mm": [%s]}}\n' "$SEED" >"$TMP/ct-scenario.json"
"$EG" inspect "$TMP/ct-scenario.json" --json "$TMP/scenario-out.json" >/dev/null || fail "ct scenario"
python3 - "$TMP/scenario-out.json" "$TMP/truth.json" <<'PY' || fail "ct scenario carina"
import json, math, sys
s, t = (json.load(open(p)) for p in sys.argv[1:3])
assert math.dist(s["carina_mm"], t["carina_mm"]) < 2
PY

# Broken input.
python3 - "$TMP" <<'PY'
import struct, sys, gzip
def nifti(path, dims, pixdim, value, slope=1.0):
    h = bytearray(352)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, 3, *dims, 1, 1, 1, 1)
    struct.pack_into("<hh", h, 70, 4, 16)
    struct.pack_into("<8f", h, 76, 1, pixdim, pixdim, pixdim, 1, 1, 1, 1)
    struct.pack_into("<fff", h, 108, 352, slope, 0)
    h[344:348] = b"n+1\0"
    n = dims[0] * dims[1] * dims[2]
    open(path, "wb").write(bytes(h) + struct.pack("<%dh" % n, *([value] * n)))
d = sys.argv[1]
nifti(d + "/flat2d.nii", (64, 64, 1), 0.8, -1000)
nifti(d + "/nospacing.nii", (32, 32, 32), 0.0, -1000)
nifti(d + "/noair.nii", (32, 32, 32), 0.8, 40)
nifti(d + "/nanslope.nii", (32, 32, 32), 0.8, -1000, float("nan"))
PY
head -c 3000000 "$TMP/ct.nii.gz" >"$TMP/truncated.nii.gz"
echo "not an image" >"$TMP/text.nii"
mkdir "$TMP/mixed"
"$EG" synthetic-ct --generations 1 --spacing 3 --lesion-radius 0 --dicom "$TMP/small" || fail "small series"
cp "$TMP/dcm"/slice_000*.dcm "$TMP/mixed/"
for f in "$TMP/small"/*.dcm; do cp "$f" "$TMP/mixed/b_$(basename "$f")"; done

OUT=$TMP/bad
expect_input_error "truncated" "truncated.nii.gz" "$OUT" -- segment "$TMP/truncated.nii.gz" --out "$OUT"
expect_input_error "text" "NIfTI" "$OUT" -- segment "$TMP/text.nii" --out "$OUT"
expect_input_error "2D" "2D" "$OUT" -- segment "$TMP/flat2d.nii" --out "$OUT"
expect_input_error "no spacing" "spacing" "$OUT" -- segment "$TMP/nospacing.nii" --out "$OUT"
expect_input_error "no air" "no air" "$OUT" -- segment "$TMP/noair.nii" --out "$OUT"
expect_input_error "NaN slope" "nanslope.nii: scl_slope / scl_inter not finite" "$OUT" -- segment "$TMP/nanslope.nii" --out "$OUT"
expect_input_error "mixed series" "mixed DICOM series" "$OUT" -- segment "$TMP/mixed" --out "$OUT"
expect_input_error "missing" "not found" "$OUT" -- segment "$TMP/none.nii.gz" --out "$OUT"
expect_input_error "seed outside" "outside the volume" "$OUT" -- segment "$TMP/ct.nii.gz" --seed 0,0,-500 --out "$OUT"
expect_input_error "seed not in air" "not in air" "$OUT" -- segment "$TMP/ct.nii.gz" --seed "$LESION" --out "$OUT"
expect_input_error "bad seed" "--seed" "$OUT" -- segment "$TMP/ct.nii.gz" --seed 1,2 --out "$OUT"
expect_input_error "lesion leak" "leaks" "$OUT" -- segment "$TMP/ct.nii.gz" --lesion-seed "$LESION" --lesion-window -1000,400 --out "$OUT"
echo "ct_segment: ok"
