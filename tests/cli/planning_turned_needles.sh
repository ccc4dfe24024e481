#!/usr/bin/env bash
# endoguide plan on the lung phantom turned by g = 0, 30, 90, 180, 270 deg
# about its trachea axis (the target turned with it, the start pose
# world-fixed; issue 11): rotation zero moves by g (within 1.5 deg, modulo
# 360: not the twin 180 deg away), the main bronchi are named by the
# anatomy (the tree's lobe column) with the right one on the right of the
# image, and the needle alphas, measured from rotation zero, stay within
# the joint discretisation. The GIF-100 model has u = 8 joint axes 45 deg
# apart, fixed to the start frame: g = 90, 180, 270 map the joint lattice
# onto itself (the best needle's alpha within one 5 deg cell; at p = 150
# and 5000 points every alpha came out identical at 90); g = 30 does not
# (other discrete shapes): within half the axis spacing, 22.5 deg
# (measured: 1 deg for the best needle, up to 9 deg for the others).
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

python3 - "$SRC" "$TMP" <<'PY'
import csv, json, math, sys
src, tmp = sys.argv[1:3]
rows = list(csv.reader(open(src + "/assets/anatomies/schmidt2004-human-bronchial-tree.csv")))
head, body = rows[0], rows[1:]
ix = [head.index(k) for k in ("x1", "y1", "z1", "x2", "y2", "z2")]
t = body[0]
scale = 15.0 / math.sqrt(float(t[head.index("volume")]) / (math.pi * float(t[head.index("length")])))
e = [float(t[i]) for i in ix[:3]]
c = [float(t[i]) for i in ix[3:]]
n = math.dist(e, c); k = [(c[i] - e[i]) / n for i in range(3)]
demo = json.load(open(src + "/assets/scenarios/demo-lung-gif100.json"))
for g in (0, 30, 90, 180, 270):
    cs, sn = math.cos(math.radians(g)), math.sin(math.radians(g))
    def rot(v):  # Rodrigues about the trachea axis k
        kv = sum(k[i] * v[i] for i in range(3))
        cr = [k[1] * v[2] - k[2] * v[1], k[2] * v[0] - k[0] * v[2], k[0] * v[1] - k[1] * v[0]]
        return [v[i] * cs + cr[i] * sn + k[i] * kv * (1 - cs) for i in range(3)]
    def turn(p, o):
        r = rot([p[i] - o[i] for i in range(3)])
        return [o[i] + r[i] for i in range(3)]
    out = [head]
    for r in body:
        r = list(r)
        for a in (ix[:3], ix[3:]):
            for i, v in zip(a, turn([float(r[i]) for i in a], e)):
                r[i] = "%.6f" % v
        out.append(r)
    csv.writer(open("%s/tree%d.csv" % (tmp, g), "w", newline="")).writerows(out)
    s = json.loads(json.dumps(demo))
    s["anatomy"] = {"tree": "%s/tree%d.csv" % (tmp, g), "scale": scale, "sdf_spacing_mm": 1.5}
    s["endoscope"] = src + "/assets/endoscopes/olympus-gif-100.json"
    s["model"]["p"] = 50
    s["target"]["points"] = 1000
    s["target"]["center_mm"] = turn(s["target"]["center_mm"], [scale * x for x in e])
    s["target"]["axes"] = [rot(a) for a in s["target"]["axes"]]
    json.dump(s, open("%s/turn%d.json" % (tmp, g), "w"))
PY
for g in 0 30 90 180 270; do
  "$EG" plan "$TMP/turn$g.json" --out "$TMP/out$g" >/dev/null || fail "plan g = $g"
done
# The registration alone (carina.json) says how the bronchi were named.
"$EG" carina "$TMP/turn180.json" --out "$TMP/carina180" >/dev/null || fail "carina g = 180"
json_get "$TMP/carina180/carina.json" "d['main_bronchi_named_by']" | grep -q "^anatomy, source labels" ||
  fail "main bronchi named by the anatomy at g = 180"
python3 - "$TMP" <<'PY' || fail "turned needles"
import json, sys
turns = (0, 30, 90, 180, 270)
d = {g: json.load(open("%s/out%d/protocol.json" % (sys.argv[1], g))) for g in turns}
wrap = lambda x: (x + 180) % 360 - 180
for g in turns:
    moved = wrap(d[g]["roll_zero_deg"] - d[0]["roll_zero_deg"])
    assert abs(wrap(moved - g)) <= 1.5, (g, d[0]["roll_zero_deg"], d[g]["roll_zero_deg"])
    sides = {m["bronchus"]: m["image_side"] for m in d[g]["main_bronchi"]}
    assert sides == {"right": "right", "left": "left"}, (g, sides)
    # The same branch is the right main bronchus at every turn.
    assert d[g]["main_bronchi"][0]["branch_id"] == d[0]["main_bronchi"][0]["branch_id"], g
# The best needle's alpha: at g = 90, 180, 270 (the lattice maps onto itself;
# only the SDF grid and the cells differ) within one alpha cell, 5 deg; at
# g = 30 within half the joint axis spacing, 22.5 deg.
for g, limit in ((90, 5.0), (180, 5.0), (270, 5.0), (30, 22.5)):
    diff = abs(wrap(d[g]["needles"][0]["alpha_deg"] - d[0]["needles"][0]["alpha_deg"]))
    assert diff <= limit, (g, d[0]["needles"][0]["alpha_deg"], d[g]["needles"][0]["alpha_deg"])
print("rotation zero " + " / ".join("%.2f" % d[g]["roll_zero_deg"] for g in turns) +
      " (g = 0 / 30 / 90 / 180 / 270); best alpha " +
      " / ".join("%g" % d[g]["needles"][0]["alpha_deg"] for g in turns) + " deg")
PY
