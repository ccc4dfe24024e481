#!/usr/bin/env bash
# endoguide carina: the JSON fields, the two rolls agree within 2 deg, and
# turning the anatomy by g about the trachea axis (with the start pose held
# fixed in the world) turns rotation zero by g within 1 deg; with the
# default start pose (world-fixed: anterior projected) within 1.5 deg; the
# main bronchi are named with their image sides.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

# The real tree, and the same tree turned by 30 deg about its trachea axis.
python3 - "$SRC/assets/anatomies/schmidt2004-human-bronchial-tree.csv" "$TMP/turned.csv" 30 <<'PY'
import csv, math, sys
rows = list(csv.reader(open(sys.argv[1])))
head, body = rows[0], rows[1:]
ix = [head.index(k) for k in ("x1", "y1", "z1", "x2", "y2", "z2")]
t = body[0]
e = [float(t[i]) for i in ix[:3]]
c = [float(t[i]) for i in ix[3:]]
n = math.dist(e, c); k = [(c[i] - e[i]) / n for i in range(3)]
g = math.radians(float(sys.argv[3])); cs, sn = math.cos(g), math.sin(g)
def turn(p):  # Rodrigues about axis k through e
    v = [p[i] - e[i] for i in range(3)]
    kv = sum(k[i] * v[i] for i in range(3))
    cr = [k[1] * v[2] - k[2] * v[1], k[2] * v[0] - k[0] * v[2], k[0] * v[1] - k[1] * v[0]]
    return [e[i] + v[i] * cs + cr[i] * sn + k[i] * kv * (1 - cs) for i in range(3)]
for r in body:
    for a in (ix[:3], ix[3:]):
        p = turn([float(r[i]) for i in a])
        for i, v in zip(a, p): r[i] = "%.6f" % v
csv.writer(open(sys.argv[2], "w", newline="")).writerows([head] + body)
PY
for name in tree turned; do
  csv="$SRC/assets/anatomies/schmidt2004-human-bronchial-tree.csv"
  [ $name = turned ] && csv="$TMP/turned.csv"
  cat >"$TMP/$name.json" <<JSON
{"anatomy": {"tree": "$csv", "sdf_spacing_mm": 1.0},
 "endoscope": "$SRC/assets/endoscopes/thin-bronchoscope-5mm.json",
 "start": {"position_mm": [151.459, 70.12, 321.3], "direction": [-0.011307, 0.316695, -0.948451], "x_axis": [1, 0, 0]},
 "render": {"size": [320, 320]}}
JSON
  "$EG" carina "$TMP/$name.json" --out "$TMP/$name" >/dev/null || fail "carina $name"
  [ -s "$TMP/$name/carina.png" ] || fail "carina.png $name"
done
# The default start pose (no "start" key): x = anterior (LPS -y) projected.
for name in tree turned; do
  csv="$SRC/assets/anatomies/schmidt2004-human-bronchial-tree.csv"
  [ $name = turned ] && csv="$TMP/turned.csv"
  cat >"$TMP/$name-default.json" <<JSON
{"anatomy": {"tree": "$csv", "sdf_spacing_mm": 1.0},
 "endoscope": "$SRC/assets/endoscopes/thin-bronchoscope-5mm.json",
 "render": {"size": [320, 320]}}
JSON
  "$EG" carina "$TMP/$name-default.json" --out "$TMP/$name-default" >/dev/null || fail "carina $name default"
done
python3 - "$TMP/tree-default/carina.json" "$TMP/turned-default/carina.json" <<'PY' || fail "default start"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
wrap = lambda x: (x + 90) % 180 - 90
shift = wrap(b["roll_zero_deg"] - a["roll_zero_deg"] - 30)
assert abs(shift) < 1.5, (a["roll_zero_deg"], b["roll_zero_deg"])
for d in (a, b):
    sides = {m["bronchus"]: m["image_side"] for m in d["main_bronchi"]}
    assert sorted(sides.values()) == ["left", "right"], sides
print("default start: rotation zero %.2f -> %.2f deg (turned 30), right main bronchus on the %s" % (a["roll_zero_deg"], b["roll_zero_deg"], a["main_bronchi"][0]["image_side"]))
PY
python3 - "$TMP/tree/carina.json" "$TMP/turned/carina.json" <<'PY' || fail "carina.json"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for d in (a, b):
    for k in ["carina_touch_depth_mm", "rotation_site_depth_mm", "roll_zero_deg", "roll_geometric_deg",
              "roll_image_deg", "agreement_deg", "sign_convention"]:
        assert k in d, k
    assert abs(d["carina_touch_depth_mm"] - 30 - d["rotation_site_depth_mm"]) < 1e-9
    assert d["agreement_deg"] < 2, d["agreement_deg"]
    assert "clockwise" in d["sign_convention"]
wrap = lambda x: (x + 90) % 180 - 90
shift = wrap(b["roll_zero_deg"] - a["roll_zero_deg"] - 30)
assert abs(shift) < 1, (a["roll_zero_deg"], b["roll_zero_deg"])
assert abs(a["carina_touch_depth_mm"] - b["carina_touch_depth_mm"]) <= 2
PY
# An anatomy without a carina: exit 2 naming the anatomy.
echo "{\"anatomy\": {\"phantom\": \"straight\", \"sdf_spacing_mm\": 1.0}, \"endoscope\": \"$SRC/assets/endoscopes/thin-bronchoscope-5mm.json\"}" >"$TMP/tube.json"
expect_input_error "no carina" "anatomy" "$TMP/tube/carina.json" -- carina "$TMP/tube.json" --out "$TMP/tube"
echo "render carina: ok"
