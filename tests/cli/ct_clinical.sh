#!/usr/bin/env bash
# A real patient's path (issue 10) on the clinical test CT: cut 60 mm above
# the carina, lateral FOV cut, contrast vessels, 1.4 mm slices, a station 7
# node. segment passes the plausibility checks and extends the trachea to r;
# the shipped station 7 scenario plans end to end with f_coll from the right
# main bronchus just below the carina (exit 0, sheet with views), and
# `render` draws the lesion grown from its ct_seed_mm.
# A CT without airways (gas in soft tissue) is refused with exit 2.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

"$EG" synthetic-ct --clinical --nifti "$TMP/clinical-chest-ct.nii.gz" --json "$TMP/truth.json" \
  || fail "synthetic-ct --clinical"
"$EG" segment "$TMP/clinical-chest-ct.nii.gz" --out "$TMP/seg" >"$TMP/seg.stdout" || fail "segment"
grep -q "trachea extended" "$TMP/seg.stdout" || fail "segment does not say the trachea was extended"
python3 - "$TMP/seg/segment.json" "$TMP/truth.json" <<'PY' || fail "segment.json"
import json, math, sys
s, t = (json.load(open(p)) for p in sys.argv[1:3])
assert s["checks"]["passed"] is True, s["checks"]
for k in ["trachea", "carina", "lungs"]:
    assert s["checks"][k]["passed"] is True, k
assert math.dist(s["carina_mm"], t["carina_mm"]) < 2, (s["carina_mm"], t["carina_mm"])
# 120 mm to r along the trachea; the CT shows about 60 of them.
assert 50 < s["proximal_extension_mm"] < 66, s["proximal_extension_mm"]
assert s["entry_mm"][2] > t["top_mm"] + 40, (s["entry_mm"], t["top_mm"])
assert s["generations"] >= 4, s["generations"]
PY

# The scenario's biopsy site is branch 1 of the CT's centerline: it must be
# the right main bronchus (a child of the trachea heading to the patient's
# right, -x in LPS).
python3 - "$TMP/seg/centerline.csv" <<'PY' || fail "branch 1 is not the right main bronchus"
import csv, sys
b = {r["id"]: r for r in csv.DictReader(open(sys.argv[1]))}
assert b["1"]["parent"] == "0", b["1"]
assert float(b["1"]["x2"]) < float(b["1"]["x1"]) - 5, b["1"]
PY

# The shipped scenario, its endoscope path made absolute, a smaller workspace.
python3 - "$SRC/assets/scenarios/station7-clinical-ct.json" "$TMP/case.json" "$SRC" "$TMP/truth.json" <<'PY' || fail "scenario"
import json, math, sys
c = json.load(open(sys.argv[1]))
t = json.load(open(sys.argv[4]))
# The scenario's seed is the synthetic node's centre (synthetic-ct --clinical is deterministic).
assert math.dist(c["target"]["ct_seed_mm"], t["lesion"]["center_mm"]) < 1, t["lesion"]
c["endoscope"] = sys.argv[3] + "/assets/endoscopes/" + c["endoscope"].split("/")[-1]
c["model"]["p"] = 40
c["render"] = {"size": [160, 160]}
json.dump(c, open(sys.argv[2], "w"))
PY
"$EG" plan "$TMP/case.json" --out "$TMP/plan" >"$TMP/plan.stdout" || fail "plan (exit $?)"
for f in protocol.json protocol.pdf views/carina.png views/overview.png views/needle-1.png; do
  [ -s "$TMP/plan/$f" ] || fail "plan wrote no $f"
done
python3 - "$TMP/plan/protocol.json" "$TMP/seg/segment.json" <<'PY' || fail "protocol.json"
import json, sys
p, s = (json.load(open(a)) for a in sys.argv[1:3])
assert abs(p["proximal_extension_mm"] - s["proximal_extension_mm"]) < 1e-6
assert len(p["needles"]) >= 1 and p["needles"][0]["probability"] > 0, p["needles"]
assert p["tip_model"] == "collision", p["tip_model"]  # f_coll, the default
# The records from the CT header (issue 14): a NIfTI carries none of them.
c = p["records"]["ct"]
assert c["format"] == "NIfTI" and c["patient_id"] is None and c["study_date"] is None, c
assert p["insertion_depth_mm"] > 0
PY
pdftotext -layout "$TMP/plan/protocol.pdf" "$TMP/plan.txt" || fail "pdftotext"
grep -q "trachea extended" "$TMP/plan.txt" || fail "the sheet does not name the extension"

# render draws the lesion grown from ct_seed_mm: at the biopsy depth the
# external view differs from the same scenario's without a target.
python3 - "$TMP/case.json" "$TMP/notarget.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
del c["target"]
json.dump(c, open(sys.argv[2], "w"))
PY
depth=$(json_get "$TMP/plan/protocol.json" 'd["biopsy_depth_mm"]')
"$EG" render "$TMP/case.json" --depth "$depth" --view external --out "$TMP/lesion.png" >/dev/null \
  || fail "render with the ct_seed_mm target"
"$EG" render "$TMP/notarget.json" --depth "$depth" --view external --out "$TMP/nolesion.png" \
  >/dev/null || fail "render without a target"
cmp -s "$TMP/lesion.png" "$TMP/nolesion.png" && fail "render draws no lesion for ct_seed_mm"

# Not a chest CT: a tube of gas in soft tissue (bowel), no lungs.
python3 - "$TMP/abdomen.nii" <<'PY'
import struct, sys
n, h = (80, 80, 60), 2.0
hdr = bytearray(352)
struct.pack_into("<i", hdr, 0, 348)
struct.pack_into("<8h", hdr, 40, 3, *n, 1, 1, 1, 1)
struct.pack_into("<hh", hdr, 70, 4, 16)
struct.pack_into("<8f", hdr, 76, 1, h, h, h, 1, 1, 1, 1)
struct.pack_into("<fff", hdr, 108, 352, 1, 0)
hdr[344:348] = b"n+1\0"
v = []
for k in range(n[2]):
    for j in range(n[1]):
        for i in range(n[0]):
            body = (i - 40) ** 2 / 36 ** 2 + (j - 40) ** 2 / 30 ** 2 <= 1
            gas = (i - 40) ** 2 + (j - 44) ** 2 <= 16
            v.append(-1000 if gas or not body else 40 + (i * 7 + j * 3 + k) % 21 - 10)
open(sys.argv[1], "wb").write(bytes(hdr) + struct.pack("<%dh" % len(v), *v))
PY
expect_input_error "abdomen" "is this a chest CT?" "$TMP/abd" -- segment "$TMP/abdomen.nii" --out "$TMP/abd"
echo "ct_clinical: ok"
