#!/usr/bin/env bash
# endoguide validate: markers made from a simulated M-path shape (Experiment 1.4) with a
# known rigid transform and noise give the transform back, an MHD near the noise and
# planar markers; deterministic output; bad input exits 2, a stuck simulation 3.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

"$EG" validate --help | grep -q -- '--shape' || fail "validate --help"
"$EG" simulate "$SRC/assets/scenarios/m-path.json" --out "$TMP/shapes.json" >/dev/null || fail "simulate m-path"

# make_markers SIGMA OUT.csv TRUTH.json: markers every 25 mm over 300-880 mm of shape 0
# (the distal part, where the text's markers were), moved by a known transform.
make_markers() {
  python3 - "$TMP/shapes.json" "$1" "$2" "$3" <<'PY'
import json, math, random, sys
shapes, sigma, out, truth = sys.argv[1], float(sys.argv[2]), sys.argv[3], sys.argv[4]
links = json.load(open(shapes))["shapes"][0]["links"]
pts = [l["origin_mm"] for l in links]
last = links[-1]
pts.append([o + last["length_mm"] * z for o, z in zip(last["origin_mm"], last["z_axis"])])
arc = [0.0]
for a, b in zip(pts, pts[1:]):
    arc.append(arc[-1] + math.dist(a, b))
def at(s):
    for i in range(1, len(pts)):
        if arc[i] >= s:
            t = (s - arc[i - 1]) / (arc[i] - arc[i - 1])
            return [p + t * (q - p) for p, q in zip(pts[i - 1], pts[i])]
    return pts[-1]
axis, angle = [0.3, -0.8, 0.52], 1.9  # the tracker's frame: rotated and moved
n = math.sqrt(sum(a * a for a in axis)); x, y, z = (a / n for a in axis)
c, s = math.cos(angle), math.sin(angle); C = 1 - c
R = [[c + x*x*C, x*y*C - z*s, x*z*C + y*s],
     [y*x*C + z*s, c + y*y*C, y*z*C - x*s],
     [z*x*C - y*s, z*y*C + x*s, c + z*z*C]]
t = [412.0, -1380.5, 77.25]
random.seed(7)
model = [at(300 + 25 * i) for i in range(24)]
moved = [[sum(R[r][k] * p[k] for k in range(3)) + t[r] for r in range(3)] for p in model]
noisy = [[v + random.gauss(0, sigma) for v in p] if sigma > 0 else p for p in moved]
with open(out, "w") as f:
    f.write("# markers of a simulated GIF-100 in the M-path, tracker frame\nx,y,z\n")
    for p in noisy:
        f.write("%.4f,%.4f,%.4f\n" % tuple(p))
json.dump({"model": model, "moved": moved, "sigma": sigma}, open(truth, "w"))
PY
}

# check_validation DIR TRUTH.json MHD_LO MHD_HI POSE_TOL: the transform maps the noiseless
# moved markers back onto the model points, MHD in [lo, hi], planar markers.
check_validation() {
  python3 - "$1/validation.json" "$2" "$3" "$4" "$5" <<'PY'
import json, math, sys
v, truth = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
lo, hi, tol = map(float, sys.argv[3:6])
for k in ["best_shape", "mhd_mm", "hausdorff_mm", "rms_mm", "transform", "marker_plane", "shapes", "markers"]:
    assert k in v, k
M = v["transform"]["matrix"]
assert abs(M[3][3] - 1) < 1e-12 and all(abs(M[3][i]) < 1e-12 for i in range(3))
err = max(math.dist([sum(M[r][k] * p[k] for k in range(3)) + M[r][3] for r in range(3)], q)
          for p, q in zip(truth["moved"], truth["model"]))
assert err < tol, ("pose error", err)
# The markers' side of the MHD measures the noise; the shape's side also sees the
# corners the 25 mm marker chords cut off the 20.45 mm links (M-path: ~1 mm).
best = [s for s in v["shapes"] if s["shape"] == v["best_shape"]][0]
assert lo <= best["mean_markers_to_shape_mm"] <= hi, ("markers->shape", best["mean_markers_to_shape_mm"])
assert best["mean_markers_to_shape_mm"] <= v["mhd_mm"] <= v["hausdorff_mm"] < 3, (v["mhd_mm"], v["hausdorff_mm"])
assert len(v["markers"]) == 24 and all(m["distance_mm"] >= 0 for m in v["markers"])
# Planar within Experiment 1.3's 0.8 mm (the spread of markers on a plane).
assert v["marker_plane"]["rms_mm"] < 0.8, v["marker_plane"]
assert v["mhd_mm"] == min(s["mhd_mm"] for s in v["shapes"])
print("pose error %.3f mm, markers->shape %.3f mm, mhd %.3f mm, plane rms %.3f mm" % (err, best["mean_markers_to_shape_mm"], v["mhd_mm"], v["marker_plane"]["rms_mm"]))
PY
}

# Exact markers: the transform to 0.01 mm, markers on the shape.
make_markers 0 "$TMP/exact.csv" "$TMP/exact.json"
"$EG" validate "$TMP/shapes.json" "$TMP/exact.csv" --shape 0 --out "$TMP/v0" >/dev/null || fail "validate exact"
check_validation "$TMP/v0" "$TMP/exact.json" 0 0.01 0.01 || fail "exact markers"

# sigma = 0.5 mm: the pose within 1.5 mm over the markers, MHD near the noise
# (a 3D Gaussian's distance to a curve has mean 1.25 sigma).
make_markers 0.5 "$TMP/noisy.csv" "$TMP/noisy.json"
"$EG" validate "$TMP/shapes.json" "$TMP/noisy.csv" --out "$TMP/v1" >"$TMP/out" || fail "validate noisy"
check_validation "$TMP/v1" "$TMP/noisy.json" 0.3 1.0 1.5 || fail "noisy markers"
for f in validation.json markers.csv validation.png validation.svg; do
  [ -s "$TMP/v1/$f" ] || fail "missing $f"
done
[ "$(head -1 "$TMP/v1/markers.csv" | cut -d, -f1-4)" = "index,x_mm,y_mm,z_mm" ] || fail "markers.csv header"
[ "$(wc -l <"$TMP/v1/markers.csv")" -eq 25 ] || fail "markers.csv rows"
grep -q "<svg" "$TMP/v1/validation.svg" || fail "svg"
# Same bytes on a second run.
"$EG" validate "$TMP/shapes.json" "$TMP/noisy.csv" --out "$TMP/v2" >/dev/null || fail "validate again"
cmp -s "$TMP/v1/validation.json" "$TMP/v2/validation.json" || fail "validation.json differs between runs"
cmp -s "$TMP/v1/markers.csv" "$TMP/v2/markers.csv" || fail "markers.csv differs between runs"
# The markers in reverse order (tip first): the same fit.
{ head -2 "$TMP/noisy.csv"; tail -n +3 "$TMP/noisy.csv" | tac; } >"$TMP/reversed.csv"
"$EG" validate "$TMP/shapes.json" "$TMP/reversed.csv" --shape 0 --out "$TMP/v3" >/dev/null || fail "validate reversed"
python3 - "$TMP/v1/validation.json" "$TMP/v3/validation.json" <<'PY' || fail "reversed markers"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
sa = [s for s in a["shapes"] if s["shape"] == 0][0]
assert abs(sa["mhd_mm"] - b["mhd_mm"]) < 1e-3, (sa["mhd_mm"], b["mhd_mm"])
assert b["transform"]["markers_reversed"] != a["transform"]["markers_reversed"] or a["best_shape"] != 0
PY

# Bad input: exit 2, one line naming the file and line or field, no output.
printf 'x,y,z\n1,2,3\n4,five,6\n7,8,9\n' >"$TMP/bad.csv"
expect_input_error "bad number" "bad.csv:3" "$TMP/x/validation.json" -- validate "$TMP/shapes.json" "$TMP/bad.csv" --out "$TMP/x"
printf '1,2,3\n4,5\n' >"$TMP/short.csv"
expect_input_error "two fields" "short.csv:2" "$TMP/x/validation.json" -- validate "$TMP/shapes.json" "$TMP/short.csv" --out "$TMP/x"
printf '1,2,3\n4,5,6\n' >"$TMP/two.csv"
expect_input_error "two markers" "at least 3 markers" "$TMP/x/validation.json" -- validate "$TMP/shapes.json" "$TMP/two.csv" --out "$TMP/x"
printf '0,0,0\n1,1,1\n2,2,2\n5,5,5\n' >"$TMP/line.csv"
expect_input_error "collinear" "one line" "$TMP/x/validation.json" -- validate "$TMP/shapes.json" "$TMP/line.csv" --out "$TMP/x"
expect_input_error "shape index" "--shape" "$TMP/x/validation.json" -- validate "$TMP/shapes.json" "$TMP/noisy.csv" --shape 7 --out "$TMP/x"
python3 -c "
import json, sys
d = json.load(open(sys.argv[1])); del d['shapes'][1]['links'][3]['origin_mm']
json.dump(d, open(sys.argv[2], 'w'))" "$TMP/shapes.json" "$TMP/broken.json"
expect_input_error "missing origin" "shapes[1].links[3].origin_mm" "$TMP/x/validation.json" -- validate "$TMP/broken.json" "$TMP/noisy.csv" --out "$TMP/x"
expect_input_error "no such file" "nope.csv" "$TMP/x/validation.json" -- validate "$TMP/shapes.json" "$TMP/nope.csv" --out "$TMP/x"

# A stuck simulation has no shape: infeasible, exit 3, no output.
python3 -c "
import json, sys
d = json.load(open(sys.argv[1])); d['shapes'] = []; d['stuck'] = True
json.dump(d, open(sys.argv[2], 'w'))" "$TMP/shapes.json" "$TMP/stuck.json"
code=0
"$EG" validate "$TMP/stuck.json" "$TMP/noisy.csv" --out "$TMP/x" >/dev/null 2>"$TMP/err" || code=$?
[ "$code" -eq 3 ] || fail "stuck: exit $code"
[ ! -e "$TMP/x/validation.json" ] || fail "stuck wrote output"
echo ok
