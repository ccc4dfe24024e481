#!/usr/bin/env bash
# DICOM as it comes (issue 10): the same synthetic CT written as NIfTI and as
# DICOM series the ways PACS exports come (JPEG 2000, JPEG lossless,
# JPEG-LS, RLE, deflate; blank Series UID, files named by UID; one Enhanced
# CT multi-frame object) gives the same Airway: carina within 0.5 mm.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

CT=(--generations 4 --spacing 1.0 --lesion-radius 0)
"$EG" synthetic-ct "${CT[@]}" --nifti "$TMP/ct.nii.gz" --json "$TMP/truth.json" || fail "synthetic-ct"
"$EG" segment "$TMP/ct.nii.gz" --out "$TMP/nii" >/dev/null || fail "segment nifti"
variant() {  # NAME SYNTHETIC-CT-OPTIONS...
  local name=$1
  shift
  "$EG" synthetic-ct "${CT[@]}" --dicom "$TMP/$name" "$@" || fail "synthetic-ct $name"
  "$EG" segment "$TMP/$name" --out "$TMP/out-$name" >"$TMP/$name.stdout" || fail "segment $name"
  python3 - "$TMP/nii/segment.json" "$TMP/out-$name/segment.json" "$name" <<'PY' || fail "$name != nifti"
import json, math, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
assert a["dims"] == b["dims"], (a["dims"], b["dims"])
assert math.dist(a["carina_mm"], b["carina_mm"]) < 0.5, (sys.argv[3], a["carina_mm"], b["carina_mm"])
assert a["voxels"] == b["voxels"] and a["branches"] == b["branches"], sys.argv[3]
assert b["checks"]["passed"] is True
PY
}
for codec in jpeg2000 jpeg-lossless jpeg-ls rle deflate; do
  variant "$codec" --dicom-codec "$codec" --dicom-blank-uid --dicom-uid-names
done
variant multiframe --dicom-multiframe
# Files without an extension, and the blank UID, really were written.
ls "$TMP/jpeg2000" | grep -q "\.dcm$" && fail "uid-named files end in .dcm"
[ "$(ls "$TMP/multiframe" | wc -l)" -eq 1 ] || fail "multi-frame is not one file"
echo "ct_dicom: ok"
