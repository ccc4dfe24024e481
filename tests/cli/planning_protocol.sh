#!/usr/bin/env bash
# endoguide plan on a small lung-phantom scenario: protocol.json fields, the
# instructions and the PDF carry its numbers (pdftotext), the PDF has its
# images (pdfimages), scans.csv matches, and a second run gives the same bytes.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

"$EG" plan --help | grep -q -- '--coverage' || fail "plan --help"
cat >"$TMP/case.json" <<JSON
{
  "name": "CLI test: TBNA beside the left main bronchus",
  "anatomy": {"phantom": "lung", "sdf_spacing_mm": 1.5},
  "endoscope": "$SRC/assets/endoscopes/olympus-gif-100.json",
  "model": {"method": "approx", "n_prime": 6, "k": 2, "p": 40},
  "target": {"center_mm": [333.8, 247.1, 349.5], "semi_axes_mm": [5, 2, 2],
             "axes": [[0.6567, 0.3057, -0.6895], [0.0, 0.9142, 0.4053], [-0.7542, 0.2662, -0.6003]],
             "points": 2000},
  "biopsy_site": {"branch": 1, "offset_mm": 60},
  "needles": {"k": 4, "coverage": 0.95},
  "render": {"size": [160, 160]}
}
JSON
"$EG" plan "$TMP/case.json" --out "$TMP/a" --patient "Doe^Jane 0012345" --author "Dr. Ä. Lead" \
  >"$TMP/stdout" || fail "plan"
grep -q "greedy vs exact" "$TMP/stdout" || fail "plan printed no table"
for f in protocol.json protocol.pdf scans.csv views/carina.png views/overview.png views/needle-1.png; do
  [ -s "$TMP/a/$f" ] || fail "plan wrote no $f"
done
pdftotext -layout "$TMP/a/protocol.pdf" "$TMP/a.txt" || fail "pdftotext"
python3 - "$TMP/a/protocol.json" "$TMP/a.txt" "$TMP/a/scans.csv" <<'PY' || fail "protocol.json / PDF / scans"
import csv, json, sys
j = json.load(open(sys.argv[1])); text = open(sys.argv[2]).read()
for k in ["scenario", "endoscope", "insertion_depth_mm", "carina_touch_depth_mm", "rotation_site_depth_mm",
          "roll_zero_deg", "candidates", "cell", "needles", "greedy_vs_exact", "instructions", "timings_ms"]:
    assert k in j, k
assert j["cell"] == [5, 5, 2] and j["candidates"] == 40
assert "kcp_greedy" in j["timings_ms"]
g = j["greedy_vs_exact"]
assert set(g) >= {"k", "greedy", "exact"} and g["greedy"] <= g["exact"] + 1e-12
assert g["greedy"] >= (1 - 1 / 2.718281828) * g["exact"]
n = j["needles"]
assert 1 <= len(n) <= 4
cum = 0
for i, x in enumerate(n):
    assert set(x) >= {"index", "alpha_deg", "beta_deg", "wheel_deg", "needle_mm", "probability", "cumulative"}
    assert x["index"] == i + 1
    if i: assert x["probability"] <= n[i - 1]["probability"] + 1e-12
    cum += x["probability"]
    assert abs(x["cumulative"] - cum) < 1e-9 and x["cumulative"] <= 1 + 1e-12
    # The sheet and the instructions carry the numbers.
    for s in ["%+.0f°" % x["alpha_deg"], "%+.0f°" % x["wheel_deg"], "%.0f mm" % x["needle_mm"],
              "%.1f %%" % (100 * x["probability"]), "%.1f %%" % (100 * x["cumulative"])]:
        assert s in text, (s, "not in the PDF")
    line = j["instructions"][10 + i]
    for s in ["%+.0f deg" % x["alpha_deg"], "%+.0f deg" % x["wheel_deg"], "%.0f mm" % x["needle_mm"]]:
        assert s in line, (s, line)
l = j["insertion_depth_mm"]
assert "l = %.0f" % l in text and "l = %.0f" % l in " ".join(j["instructions"])
assert "%.0f mm" % (j["carina_touch_depth_mm"]) in text
assert "For research use only" in text and "endoguide" in text
# The target and each needle in clinical words (issue 14), on the sheet and in the JSON.
st = j["target"]["station"]
assert st["iaslc"] == "10L" and st["nearest_airway"] == "LMB", st  # beside the left main bronchus
assert "station 10L" in text and "left hilar" in text
m = j["target"]["metrics"]
assert abs(m["diameters_mm"][0] - 10) < 0.5 and abs(m["diameters_mm"][1] - 4) < 0.3, m
assert j["records"]["patient"] == "Doe^Jane 0012345" and "Doe^Jane 0012345" in text
assert "Dr. Ä. Lead" in text and j["records"]["passes_per_needle"] == 3
for x in n:
    s = x["site"]
    assert s["reaches_wall"] and s["airway"] == "LMB" and s["carina"] == "main carina", s
    assert s["relation"] == "distal" and s["cartilage_interspaces"] == round(s["from_carina_mm"] / 4)
    assert 0 < s["wall_angle_deg"] <= 90 and s["clock"].endswith("o'clock"), s
    assert s["wang"] == "W11 left hilar", s
    assert (s["target_near_mm"] is None) == (s["line_to_target_mm"] > 1.5), s
    assert "%s at rotation zero" % s["clock"] in text, s["clock"]
# Turn by turn: the site is in the LMB, one bifurcation (the main carina) on the way.
r = j["route"]["steps"]
assert [x["take"] for x in r] == ["LMB"] and r[0]["other"] == "RMB", r
assert abs(r[0]["past_main_carina_mm"]) < 1 and -180 < r[0]["roll_deg"] <= 180, r
assert 0 < r[0]["flex_deg"] < 90 and "Route to the biopsy site" in text
# scans.csv: Eq. 2.12 rows, viewpoints 1..|P|, the needles are its grid points.
rows = list(csv.reader(open(sys.argv[3])))
assert rows[0] == ["alpha_deg", "beta_deg", "d_mm", "viewpoint"]
assert len(rows) - 1 == j["scan_rows"] > 0
vp = [int(r[3]) for r in rows[1:]]
assert min(vp) >= 1 and max(vp) <= j["candidates"]
import math
amin = math.floor(min(float(r[0]) for r in rows[1:])); bmin = math.floor(min(float(r[1]) for r in rows[1:]))
dmin = math.floor(min(float(r[2]) for r in rows[1:]))
for x in n:
    for v, o, c in [(x["alpha_deg"], amin, 5), (x["beta_deg"], bmin, 5), (x["needle_mm"], dmin, 2)]:
        assert abs((v - o) / c - round((v - o) / c)) < 1e-9, (v, o, c)
PY
# An independent Algorithm 2.1 (Appendix A.3, in Python) on scans.csv gives the same needles.
python3 - "$TMP/a/protocol.json" "$TMP/a/scans.csv" <<'PY' || fail "independent kCP_Greedy disagrees"
import csv, json, math, sys
j = json.load(open(sys.argv[1]))
rows = [(float(a), float(b), float(d), int(p)) for a, b, d, p in list(csv.reader(open(sys.argv[2])))[1:]]
cell = j["cell"]; P = j["candidates"]
lo = [math.floor(min(r[i] for r in rows)) for i in range(3)]
hi = [math.ceil(max(r[i] for r in rows)) for i in range(3)]
dims = [int((hi[i] - lo[i]) // cell[i]) + 2 for i in range(3)]
cells = {}
for r in rows:
    idx = tuple(int(math.floor((r[i] - lo[i]) / cell[i] + 0.5)) for i in range(3))
    cells.setdefault(idx, set()).add(r[3])
order = sorted(cells, key=lambda c: (c[2], c[1], c[0]))  # Matlab's column-major order
left, cum = set(range(1, P + 1)), 0.0
for n in j["needles"]:
    best = max(order, key=lambda c: (len(cells[c] & left), -order.index(c)))
    gain = len(cells[best] & left)
    centre = [lo[i] + best[i] * cell[i] for i in range(3)]
    assert -180 < n["alpha_deg"] <= 180, n  # the cell's alpha, wrapped into (-180, 180]
    assert abs((centre[0] - n["alpha_deg"] + 180) % 360 - 180) < 1e-9, (centre, n)
    assert abs(centre[1] - n["beta_deg"]) < 1e-9, (centre, n)
    assert abs(centre[2] - n["needle_mm"]) < 1e-9, (centre, n)
    assert abs(gain / P - n["probability"]) < 1e-12, (gain, n)
    left -= cells[best]
PY
# One image per view: the registration view, the tip view per needle, the overview.
NEEDLES=$(json_get "$TMP/a/protocol.json" "len(d['needles'])")
ROUTE=$(json_get "$TMP/a/protocol.json" "len(d['route']['steps'])")
IMAGES=$(pdfimages -list "$TMP/a/protocol.pdf" | tail -n +3 | grep -c image)
[ "$IMAGES" -eq $((NEEDLES + 2 + 2 * ROUTE)) ] ||
  fail "pdfimages lists $IMAGES images, expected $((NEEDLES + 2 + 2 * ROUTE))"
grep -q CreationDate "$TMP/a/protocol.pdf" && fail "the PDF has a timestamp"
# Same input, same bytes.
"$EG" plan "$TMP/case.json" --out "$TMP/b" --patient "Doe^Jane 0012345" --author "Dr. Ä. Lead" >/dev/null || fail "second plan"
for f in protocol.pdf scans.csv views/needle-1.png; do
  cmp -s "$TMP/a/$f" "$TMP/b/$f" || fail "$f differs between two runs"
done
# --k 1 --coverage: one needle, the best one.
"$EG" plan "$TMP/case.json" --out "$TMP/c" --k 1 >/dev/null || fail "plan --k 1"
[ "$(json_get "$TMP/c/protocol.json" "len(d['needles'])")" -eq 1 ] || fail "--k 1"
[ "$(json_get "$TMP/c/protocol.json" "d['needles'][0]['alpha_deg']")" = \
  "$(json_get "$TMP/a/protocol.json" "d['needles'][0]['alpha_deg']")" ] || fail "--k 1 changed needle 1"
echo "ok"
