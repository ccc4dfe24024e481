#!/usr/bin/env bash
# endoguide experiment tentacles (Figures 1.24/1.27): one tentacle per ~FST segment, each
# tentacle's first k links are the shape's (p = 1 before the closure), the tentacles change
# the picture where they are drawn, and an exact-FST scenario exits 2 without output.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

"$EG" experiment tentacles --threads 2 --out "$TMP/t" >"$TMP/t.txt" || fail "experiment tentacles"
python3 - "$TMP/t" <<'PY' || fail "tentacles fields"
import json, os, sys
d = sys.argv[1]
j = json.load(open(os.path.join(d, "tentacles.json")))
assert [s["scenario"].split("/")[-1] for s in j["scenes"]] == ["m-path.json", "gif100-lung-phantom.json"]
for s in j["scenes"]:
    t = s["tentacles"]
    assert len(t) == s["segments"] >= 2, (len(t), s["segments"])
    assert t[-1]["closure"] and not any(x["closure"] for x in t[:-1])
    for h, x in enumerate(t):
        assert x["first_link"] == h * s["k"] + 1
        assert 1 <= x["links"] <= max(s["n_prime"], s["links"] - h * s["k"])
        assert x["prefix_deviation_mm"] < 1e-6, x  # p = 1: the shape is pieced from them
    assert sum(min(s["k"], x["links"]) for x in t[:-1]) + t[-1]["links"] == s["links"]
    assert s["tentacle_pixels"] > 500, s["tentacle_pixels"]  # the tentacles are drawn
    for f in s["images"]:
        assert os.path.getsize(os.path.join(d, f)) > 10000, f
m = j["scenes"][0]
assert m["links"] == 44 and m["n_prime"] == 20 and m["k"] == 4 and m["segments"] == 9  # Figure 1.24
PY
# Bad input: tentacles need the ~FST.
cat >"$TMP/exact.json" <<JSON
{"anatomy": {"phantom": "m-path"}, "endoscope": "$SRC/assets/endoscopes/catheter-1.5mm.json",
 "model": {"method": "exact"}, "insertion": {"depth_mm": 30}}
JSON
expect_input_error "exact FST" "model" "$TMP/x/tentacles.json" -- experiment tentacles --scenario "$TMP/exact.json" --out "$TMP/x"
echo ok
