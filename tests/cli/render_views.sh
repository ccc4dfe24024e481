#!/usr/bin/env bash
# endoguide render and flythrough: PNG sizes, the movie (ffprobe), the JSON
# fields, and broken input (bad sizes exit 2, an unreachable depth exit 3,
# an unknown branch exit 2, OSMesa unavailable exit 1 naming it).
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

S="$TMP/gif.json"
cat >"$S" <<JSON
{"anatomy": {"phantom": "lung", "sdf_spacing_mm": 1.5},
 "endoscope": "$SRC/assets/endoscopes/olympus-gif-100.json",
 "route": {"branch": 1715, "margin_mm": 3},
 "model": {"method": "approx", "n_prime": 6, "k": 2, "p": 3},
 "insertion": {"depth_mm": 300},
 "target": {"center_mm": [300, 230, 280], "radius_mm": 8},
 "render": {"size": [256, 256], "light_mm": 15}}
JSON
size_of() { ffprobe -v error -show_entries stream=width,height -of csv=p=0 "$1"; }

"$EG" render "$S" --view tip --out "$TMP/tip.png" >/dev/null || fail "render tip"
[ "$(size_of "$TMP/tip.png")" = "256,256" ] || fail "tip size $(size_of "$TMP/tip.png")"
"$EG" render "$S" --depth 280 --view external --size 300x200 --workspace --rings --out "$TMP/ext.png" >/dev/null \
  || fail "render external"
[ "$(size_of "$TMP/ext.png")" = "300,200" ] || fail "external size"
python3 - "$TMP/tip.png" <<'PY' || fail "tip view statistics"
import struct, sys, zlib
# PNG -> grey rows without third-party modules (8-bit RGB, filter types 0-4).
data = open(sys.argv[1], "rb").read()
w, h, depth, ctype = struct.unpack(">IIBB", data[16:26])
assert depth == 8 and ctype == 2, (depth, ctype)
idat, i = b"", 8
while i < len(data):
    n = struct.unpack(">I", data[i:i + 4])[0]
    if data[i + 4:i + 8] == b"IDAT": idat += data[i + 8:i + 8 + n]
    i += 12 + n
raw, stride, rows, prev = zlib.decompress(idat), 3 * w, [], bytearray(3 * w)
for y in range(h):
    f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
    for x in range(stride):
        a = line[x - 3] if x >= 3 else 0; b = prev[x]; c = prev[x - 3] if x >= 3 else 0
        if f == 1: line[x] = (line[x] + a) & 255
        elif f == 2: line[x] = (line[x] + b) & 255
        elif f == 3: line[x] = (line[x] + (a + b) // 2) & 255
        elif f == 4:
            p = a + b - c; pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    rows.append(line); prev = line
grey = [[sum(r[3 * x:3 * x + 3]) / 3 for x in range(w)] for r in rows]
mean = sum(map(sum, grey)) / (w * h)
assert mean > 25, mean  # not blank
assert max(map(max, grey)) - min(map(min, grey)) > 60  # not flat
PY

# Bad sizes: exit 2 naming --size, nothing written.
expect_input_error "size 0" "--size" "$TMP/bad.png" -- render "$S" --size 0x100 --out "$TMP/bad.png"
expect_input_error "size > 8192" "--size" "$TMP/bad.png" -- render "$S" --size 8193x64 --out "$TMP/bad.png"
expect_input_error "size text" "--size" "$TMP/bad.png" -- render "$S" --size big --out "$TMP/bad.png"
# A depth the scope cannot reach: exit 3, saying where it got stuck.
code=0
"$EG" render "$S" --depth 700 --out "$TMP/deep.png" >/dev/null 2>"$TMP/stderr" || code=$?
[ "$code" -eq 3 ] || fail "unreachable depth: exit $code ($(cat "$TMP/stderr"))"
grep -q "stuck at" "$TMP/stderr" || fail "unreachable depth: no 'stuck at': $(cat "$TMP/stderr")"
[ ! -e "$TMP/deep.png" ] || fail "unreachable depth wrote a PNG"
# OSMesa unable to give OpenGL 4.5: exit 1 naming OSMesa.
code=0
MESA_GL_VERSION_OVERRIDE=3.3 "$EG" render "$S" --out "$TMP/nogl.png" >/dev/null 2>"$TMP/stderr" || code=$?
[ "$code" -eq 1 ] && grep -q "OSMesa" "$TMP/stderr" || fail "no GL 4.5: exit $code ($(cat "$TMP/stderr"))"

# Flythrough: the movie has the frames, the size and the codec.
A="$TMP/tree.json"
echo "{\"anatomy\": {\"tree\": \"$SRC/assets/anatomies/schmidt2004-human-bronchial-tree.csv\", \"sdf_spacing_mm\": 1.0}}" >"$A"
"$EG" flythrough "$A" --to 1715 --frames 24 --size 160x120 --out "$TMP/fly" >/dev/null || fail "flythrough"
probe=$(ffprobe -v error -select_streams v:0 -count_frames \
  -show_entries stream=codec_name,width,height,pix_fmt,nb_read_frames -of csv=p=0 "$TMP/fly/flythrough.mp4")
[ "$probe" = "h264,160,120,yuv420p,24" ] || fail "flythrough movie: $probe"
python3 - "$TMP/fly/flythrough.json" <<'PY' || fail "flythrough.json"
import json, sys
d = json.load(open(sys.argv[1]))
for k in ["frames", "triangles", "render_fps", "elapsed_ms"]: assert k in d, k
assert d["frames"] == 24 and d["triangles"] > 10000 and d["render_fps"] > 0, d
PY
"$EG" flythrough "$A" --to 150,100,200 --frames 5 --size 64x64 --no-video --out "$TMP/fly2" >/dev/null \
  || fail "flythrough to a point"
[ -s "$TMP/fly2/flythrough.json" ] && [ ! -e "$TMP/fly2/flythrough.mp4" ] || fail "--no-video"
expect_input_error "unknown branch" "no branch with id 999999" "$TMP/fly3" -- flythrough "$A" --to 999999 --out "$TMP/fly3"
expect_input_error "bad point" "--to" "$TMP/fly3" -- flythrough "$A" --to 1,2 --out "$TMP/fly3"
echo "render views: ok"
