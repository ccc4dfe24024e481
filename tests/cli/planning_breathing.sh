#!/usr/bin/env bash
# Breathing (issue 15, Section 3.4): the lung-phantom case planned on three
# breathing states. protocol.json's breathing block (states, weights, each
# state's candidates in P, the target moved), every needle's p per state adding
# up to its p; one state is the plain plan; the sheet says which phase the CT
# is, what the ensemble assumed and the CT-to-body divergence figures; bad
# keys exit 2 naming the file and the key; a contrast CT's lumen is warped.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

lung_case "$TMP/plain.json" 1500 "96, 96"
with_breathing() {  # with_breathing OUT JSON
  python3 - "$TMP/plain.json" "$1" "$2" <<'PY' || fail "scenario"
import json, sys
c = json.load(open(sys.argv[1]))
c["anatomy"]["breathing"] = json.loads(sys.argv[3])
c["needles"]["execution_error"] = {"samples": 4000}
json.dump(c, open(sys.argv[2], "w"))
PY
}
with_breathing "$TMP/three.json" '{"phases": 3, "amplitude": 0.08}'
with_breathing "$TMP/one.json" '{"phases": 1, "amplitude": 0.08}'
python3 - "$TMP/plain.json" <<'PY' || fail "plain scenario"
import json, sys
c = json.load(open(sys.argv[1]))
c["needles"]["execution_error"] = {"samples": 4000}
json.dump(c, open(sys.argv[1], "w"))
PY

"$EG" plan "$TMP/three.json" --out "$TMP/three" >"$TMP/three.out" || fail "plan, three states"
"$EG" plan "$TMP/one.json" --out "$TMP/one" >/dev/null || fail "plan, one state"
"$EG" plan "$TMP/plain.json" --out "$TMP/plain" >/dev/null || fail "plan, plain"
grep -q "breathing: coverage by phase" "$TMP/three.out" || fail "summary lacks the phases"

python3 - "$TMP/three/protocol.json" "$TMP/one/protocol.json" "$TMP/plain/protocol.json" \
  <<'PY' || fail "protocol.json"
import json, sys
three, one, plain = (json.load(open(f)) for f in sys.argv[1:4])
b = three["breathing"]
assert b["ct_phase"] == "expiration" and b["phases_requested"] == 3, b
ph = b["phases"]
assert [p["state"] for p in ph] == [0, 0.5, 1], ph
assert ph[0]["name"] == "expiration (CT)" and ph[0]["length_scale"] == 1, ph[0]
assert abs(ph[2]["length_scale"] - 1.08) < 1e-12, ph[2]
for p in ph:
    assert abs(p["weight"] - 1 / 3) < 1e-12, p
assert sum(p["candidates"] for p in ph) == three["candidates"], (ph, three["candidates"])
assert [p["first_candidate"] for p in ph] == [0, ph[0]["candidates"], ph[0]["candidates"] + ph[1]["candidates"]]
# The CT's state: the plain plan's candidates; the target moves further the more the lung inflates.
assert ph[0]["candidates"] == plain["candidates"], (ph[0], plain["candidates"])
assert ph[0]["target_shift_mm"] == 0 < ph[1]["target_shift_mm"] < ph[2]["target_shift_mm"], ph
assert "4.5 mm" in b["in_words"] and "15 mm" in b["in_words"], b["in_words"]
P = three["candidates"]
for n in three["needles"]:
    pp = n["phase_probability"]
    assert len(pp) == 3 and all(0 <= x <= 1 for x in pp), n
    w = sum(x * p["candidates"] for x, p in zip(pp, ph)) / P
    assert abs(w - n["probability"]) < 1e-9, (w, n["probability"])
last = three["needles"][-1]
for j, p in enumerate(ph):
    assert p["coverage"] == last["phase_cumulative"][j], (p, last)
# The union widens P: more candidates, more cells than the plain plan.
assert three["candidates"] > plain["candidates"] and three["cells"] > plain["cells"], (three["cells"], plain["cells"])
# One state: the plain plan's needles and numbers, the breathing block beside them.
assert "breathing" not in plain and "phase_probability" not in plain["needles"][0]
for key in ("candidates", "cells", "scan_rows", "insertion_depth_mm", "roll_zero_deg"):
    assert one[key] == plain[key], key
for a, c in zip(one["needles"], plain["needles"]):
    for key in ("alpha_deg", "beta_deg", "needle_mm", "probability", "cumulative",
                "probability_with_error", "cumulative_with_error"):
        assert a[key] == c[key], (key, a[key], c[key])
    assert a["phase_probability"] == [a["probability"]], a
assert len(one["needles"]) == len(plain["needles"])
PY
cmp -s "$TMP/one/scans.csv" "$TMP/plain/scans.csv" || fail "one state: scans.csv differs from the plain plan's"

pdftotext -layout "$TMP/three/protocol.pdf" "$TMP/three.txt" || fail "pdftotext"
tr -s ' \n' ' ' <"$TMP/three.txt" >"$TMP/three.flat"
for phrase in "Breathing" "full expiration" "4.5 mm" "15 mm" "p by state" "over 3 breathing states" "Coverage by state"; do
  grep -qF "$phrase" "$TMP/three.flat" || fail "sheet lacks '$phrase'"
done
pdftotext -layout "$TMP/plain/protocol.pdf" - | grep -q "Breathing" && fail "plain sheet mentions breathing"

# An inspiration CT: the sheet says so; the other states are shorter.
with_breathing "$TMP/insp.json" '{"phases": 2, "amplitude": 0.1, "ct_phase": "inspiration"}'
"$EG" plan "$TMP/insp.json" --out "$TMP/insp" >/dev/null || fail "plan, inspiration CT"
python3 - "$TMP/insp/protocol.json" <<'PY' || fail "inspiration CT"
import json, sys
b = json.load(open(sys.argv[1]))["breathing"]
assert b["ct_phase"] == "inspiration", b
assert b["phases"][0]["name"] == "inspiration (CT)" and b["phases"][1]["state"] == 0, b
assert abs(b["phases"][1]["length_scale"] - 1 / 1.1) < 1e-12, b
PY
pdftotext "$TMP/insp/protocol.pdf" - | tr -s ' \n' ' ' | grep -qF "full inspiration" \
  || fail "sheet lacks the inspiration CT"

# Bad input: exit 2, one line naming the file and the key, nothing written.
with_breathing "$TMP/b1.json" '{"phases": 0}'
expect_input_error "phases 0" "anatomy.breathing.phases" "$TMP/o1" -- plan "$TMP/b1.json" --out "$TMP/o1"
grep -qF "$TMP/b1.json" "$TMP/stderr" || fail "phases 0: the file is not named"
with_breathing "$TMP/b2.json" '{"phases": 3, "amplitude": 2}'
expect_input_error "amplitude 2" "anatomy.breathing.amplitude" "$TMP/o2" -- plan "$TMP/b2.json" --out "$TMP/o2"
with_breathing "$TMP/b3.json" '{"phases": 3, "ct_phase": "held"}'
expect_input_error "ct_phase" "anatomy.breathing.ct_phase" "$TMP/o3" -- plan "$TMP/b3.json" --out "$TMP/o3"
with_breathing "$TMP/b4.json" '{"phases": 3, "rate": 12}'
expect_input_error "unknown key" "rate" "$TMP/o4" -- plan "$TMP/b4.json" --out "$TMP/o4"
with_breathing "$TMP/b5.json" '[3]'
expect_input_error "not an object" "anatomy.breathing" "$TMP/o5" -- plan "$TMP/b5.json" --out "$TMP/o5"

# A CT (the clinical test CT, contrast vessels): its lumen warped per state, the vessel check on
# every state's tracks, the node (grown from the CT seed) moved with its bronchus.
"$EG" synthetic-ct --clinical --nifti "$TMP/ct.nii.gz" >/dev/null || fail "synthetic-ct --clinical"
python3 - "$SRC/assets/scenarios/station7-clinical-ct.json" "$TMP/ct.json" "$SRC" "$TMP/ct.nii.gz" <<'PY' || fail "CT scenario"
import json, sys
c = json.load(open(sys.argv[1]))
c["endoscope"] = sys.argv[3] + "/assets/endoscopes/" + c["endoscope"].split("/")[-1]
c["anatomy"]["ct"] = sys.argv[4]
c["anatomy"]["breathing"] = {"phases": 2, "amplitude": 0.1}
c["model"]["p"] = 30
c["target"]["points"] = 1000
c["needles"]["execution_error"] = {"samples": 3000}
c["render"] = {"size": [64, 64]}
json.dump(c, open(sys.argv[2], "w"))
PY
"$EG" plan "$TMP/ct.json" --out "$TMP/ctp" >/dev/null || fail "plan, CT with breathing"
python3 - "$TMP/ctp/protocol.json" <<'PY' || fail "CT with breathing"
import json, sys
d = json.load(open(sys.argv[1]))
ph = d["breathing"]["phases"]
assert len(ph) == 2 and ph[1]["name"] == "inspiration", ph
assert ph[1]["target_shift_mm"] > 0 and ph[1]["site_shift_mm"] > 0, ph[1]
assert d["candidates"] == ph[0]["candidates"] + ph[1]["candidates"], (d["candidates"], ph)
assert d["vessels"]["checked"] is True, d["vessels"]
for n in d["needles"]:
    assert len(n["phase_probability"]) == 2 and n["vessel_clearance_mm"] >= d["vessels"]["margin_mm"], n
PY
echo ok
