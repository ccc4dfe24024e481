#!/usr/bin/env bash
# One registration: `carina` and `plan` on the same scenarios report the same
# carina touch depth and rotation zero (within 0.01 deg), and an anatomy
# without a carina is bad input (exit 2) for both.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

# The lung phantom with the GIF-100, and the real tree turned by 40 deg
# about its trachea axis (a held-out pose) with the 5 mm bronchoscope.
python3 - "$SRC/assets/anatomies/schmidt2004-human-bronchial-tree.csv" "$TMP/turned.csv" 40 <<'PY'
import csv, math, sys
rows = list(csv.reader(open(sys.argv[1])))
head, body = rows[0], rows[1:]
ix = [head.index(k) for k in ("x1", "y1", "z1", "x2", "y2", "z2")]
e = [float(body[0][i]) for i in ix[:3]]
c = [float(body[0][i]) for i in ix[3:]]
n = math.dist(e, c); k = [(c[i] - e[i]) / n for i in range(3)]
g = math.radians(float(sys.argv[3])); cs, sn = math.cos(g), math.sin(g)
def turn(p):  # Rodrigues about the trachea axis through the entry
    v = [p[i] - e[i] for i in range(3)]
    kv = sum(k[i] * v[i] for i in range(3))
    cr = [k[1] * v[2] - k[2] * v[1], k[2] * v[0] - k[0] * v[2], k[0] * v[1] - k[1] * v[0]]
    return [e[i] + v[i] * cs + cr[i] * sn + k[i] * kv * (1 - cs) for i in range(3)]
for r in body:
    for a in (ix[:3], ix[3:]):
        for i, v in zip(a, turn([float(r[i]) for i in a])): r[i] = "%.6f" % v
csv.writer(open(sys.argv[2], "w", newline="")).writerows([head] + body)
PY
cat >"$TMP/phantom.json" <<JSON
{"anatomy": {"phantom": "lung", "sdf_spacing_mm": 1.5},
 "endoscope": "$SRC/assets/endoscopes/olympus-gif-100.json",
 "model": {"method": "approx", "n_prime": 6, "k": 2, "p": 20},
 "target": {"center_mm": [333.8, 247.1, 349.5], "semi_axes_mm": [5, 2, 2], "points": 500},
 "biopsy_site": {"branch": 1, "offset_mm": 60},
 "needles": {"k": 2, "coverage": 0.9},
 "render": {"size": [160, 160]}}
JSON
cat >"$TMP/turned.json" <<JSON
{"anatomy": {"tree": "$TMP/turned.csv", "sdf_spacing_mm": 1.0},
 "endoscope": "$SRC/assets/endoscopes/thin-bronchoscope-5mm.json",
 "model": {"method": "approx", "n_prime": 6, "k": 2, "p": 20},
 "target": {"center_mm": [0, 0, 0], "semi_axes_mm": [4, 2, 2], "points": 300},
 "biopsy_site": {"branch": 1, "offset_mm": 20},
 "needles": {"k": 2, "coverage": 0.9, "tip_model": "free"},
 "render": {"size": [160, 160]}}
JSON
# The target of the turned case: 3 mm outside the left main bronchus's wall, 30 mm in.
python3 - "$TMP/turned.csv" "$TMP/turned.json" <<'PY'
import csv, json, math, sys
rows = list(csv.DictReader(open(sys.argv[1])))
b = rows[1]
a = [float(b[k]) for k in ("x1", "y1", "z1")]; c = [float(b[k]) for k in ("x2", "y2", "z2")]
L = math.dist(a, c); d = [(c[i] - a[i]) / L for i in range(3)]
r = math.sqrt(float(b["volume"]) / (math.pi * float(b["length"])))
side = [d[1], -d[0], 0]; s = math.hypot(*side); side = [x / s for x in side]
j = json.load(open(sys.argv[2]))
j["target"]["center_mm"] = [a[i] + 30 * d[i] + (r + 3) * side[i] for i in range(3)]
json.dump(j, open(sys.argv[2], "w"))
PY
for name in phantom turned; do
  "$EG" carina "$TMP/$name.json" --out "$TMP/$name-carina" >/dev/null || fail "carina $name"
  "$EG" plan "$TMP/$name.json" --out "$TMP/$name-plan" >/dev/null || fail "plan $name"
  python3 - "$TMP/$name-carina/carina.json" "$TMP/$name-plan/protocol.json" <<'PY' || fail "agreement $name"
import json, sys
c, p = (json.load(open(f)) for f in sys.argv[1:3])
assert abs(c["carina_touch_depth_mm"] - p["carina_touch_depth_mm"]) < 1e-9, (c["carina_touch_depth_mm"], p["carina_touch_depth_mm"])
assert abs(c["rotation_site_depth_mm"] - p["rotation_site_depth_mm"]) < 1e-9
assert abs(c["roll_zero_deg"] - p["roll_zero_deg"]) <= 0.01, (c["roll_zero_deg"], p["roll_zero_deg"])
assert c["rotation_site_back_mm"] == 30
PY
done
# No carina: bad input (exit 2) for both commands.
echo "{\"anatomy\": {\"phantom\": \"straight\", \"sdf_spacing_mm\": 1.0}, \"endoscope\": \"$SRC/assets/endoscopes/thin-bronchoscope-5mm.json\", \"target\": {\"center_mm\": [0, 12, -100], \"semi_axes_mm\": [3, 2, 2]}, \"biopsy_site\": {\"point_mm\": [0, 0, -100]}}" >"$TMP/tube.json"
expect_input_error "carina, no carina" "anatomy" "$TMP/tube-c/carina.json" -- carina "$TMP/tube.json" --out "$TMP/tube-c"
expect_input_error "plan, no carina" "anatomy" "$TMP/tube-p/protocol.json" -- plan "$TMP/tube.json" --out "$TMP/tube-p"
echo "planning carina agreement: ok"
