#!/usr/bin/env bash
# Needles that keep their distance from vessels (issue 15) on the clinical
# test CT (contrast aorta and pulmonary arteries at +320 HU, a station 7
# node): the vessels are found, every needle's planned tracks keep the
# margin; a margin wider than the best needle's clearance changes the plan;
# the same CT without contrast says so and skips the check; the sheet and
# protocol.json carry p with execution error beside p.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

"$EG" synthetic-ct --clinical --nifti "$TMP/contrast.nii.gz" >/dev/null || fail "synthetic-ct --clinical"
# The same body without contrast: --clinical's options one by one, no --vessels.
"$EG" synthetic-ct --spacing 0.7 --slice-factor 2 --crop-above-carina 60 --fov 170 --station7 \
  --tissue-hu -100 --generations 6 --lesion-radius 5 --nifti "$TMP/plain.nii.gz" >/dev/null \
  || fail "synthetic-ct without contrast"

case_json() {  # case_json CT OUT MARGIN
  python3 - "$SRC/assets/scenarios/station7-clinical-ct.json" "$2" "$SRC" "$1" "$3" <<'PY' || fail "scenario"
import json, sys
c = json.load(open(sys.argv[1]))
c["endoscope"] = sys.argv[3] + "/assets/endoscopes/" + c["endoscope"].split("/")[-1]
c["anatomy"]["ct"] = sys.argv[4]
c["model"]["p"] = 40
c["target"]["points"] = 1500
c["needles"]["vessel_margin_mm"] = float(sys.argv[5])
c["render"] = {"size": [96, 96]}
json.dump(c, open(sys.argv[2], "w"))
PY
}
case_json "$TMP/contrast.nii.gz" "$TMP/c2.json" 2
"$EG" plan "$TMP/c2.json" --out "$TMP/c2" >/dev/null || fail "plan, contrast CT"
python3 - "$TMP/c2/protocol.json" >"$TMP/clearance" <<'PY' || fail "contrast CT: $(cat "$TMP/clearance")"
import json, sys
d = json.load(open(sys.argv[1]))
v = d["vessels"]
assert v["checked"] is True, v
assert "vessel region" in v["note"], v
for n in d["needles"]:
    assert n["vessel_clearance_mm"] >= v["margin_mm"], n
    assert 0 < n["probability_with_error"] <= 1, n
# Under Experiment 3.6's error the plan covers less than nominally.
assert d["needles"][-1]["cumulative_with_error"] < d["needles"][-1]["cumulative"], d["needles"]
assert d["execution_error"]["samples"] >= 38416, d["execution_error"]
print(d["needles"][0]["vessel_clearance_mm"], d["needles"][0]["alpha_deg"], d["needles"][0]["beta_deg"], d["needles"][0]["needle_mm"])
PY
read -r best alpha beta d <"$TMP/clearance"
# A margin just beyond the best needle's clearance: its tracks are left out, the plan moves.
wide=$(python3 -c "print(min(20, $best + 0.3))")
case_json "$TMP/contrast.nii.gz" "$TMP/cw.json" "$wide"
"$EG" plan "$TMP/cw.json" --out "$TMP/cw" >/dev/null || fail "plan, margin $wide"
python3 - "$TMP/cw/protocol.json" "$alpha" "$beta" "$d" <<'PY' || fail "wide margin"
import json, sys
d = json.load(open(sys.argv[1]))
v = d["vessels"]
assert v["scans_excluded"] > 0, v
first = d["needles"][0]
assert (first["alpha_deg"], first["beta_deg"], first["needle_mm"]) != tuple(map(float, sys.argv[2:5])), first
for n in d["needles"]:
    assert n["vessel_clearance_mm"] >= v["margin_mm"], n
PY
pdftotext "$TMP/cw/protocol.pdf" - | tr -s ' \n' ' ' >"$TMP/cw.txt"
grep -q "p with error" "$TMP/cw.txt" || fail "sheet: no 'p with error' column"
grep -q "Execution error assumed" "$TMP/cw.txt" || fail "sheet: the execution error is not stated"
grep -q "nearest vessel" "$TMP/cw.txt" || fail "sheet: no vessel clearance per needle"
grep -q "left out before choosing the needles" "$TMP/cw.txt" || fail "sheet: no vessel line"

case_json "$TMP/plain.nii.gz" "$TMP/p.json" 2
"$EG" plan "$TMP/p.json" --out "$TMP/p" >/dev/null || fail "plan, plain CT"
python3 - "$TMP/p/protocol.json" <<'PY' || fail "plain CT"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["vessels"]["checked"] is False, d["vessels"]
assert "non-contrast" in d["vessels"]["note"], d["vessels"]
assert all(n["vessel_clearance_mm"] is None for n in d["needles"])
PY
pdftotext "$TMP/p/protocol.pdf" - | tr -s ' \n' ' ' | grep -q "Vessels not checked" \
  || fail "sheet: a non-contrast CT does not say the vessels were not checked"
echo "ok"
