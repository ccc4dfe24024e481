#!/usr/bin/env bash
# endoguide experiment kcp (Experiment 2.5): the table's probabilities are |V_i| / |P| of a
# greedy (non-increasing, summing to the covered share), one PNG per greedy step plus the
# start, the plan's own needles are the first of them, the same bytes for any thread count;
# a bad scenario exits 2 naming the user's file (not the derived copy) and writes nothing.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

"$EG" experiment --help | grep -q kcp || fail "experiment --help lacks kcp"
"$EG" experiment kcp --threads 1 --out "$TMP/k1" >"$TMP/k1.txt" || fail "experiment kcp"
grep -q "needle" "$TMP/k1.txt" || fail "summary table"
python3 - "$TMP/k1" <<'PY' || fail "kcp fields"
import csv, json, os, re, sys
d = sys.argv[1]
j = json.load(open(os.path.join(d, "kcp.json")))
P = j["shapes"]
assert P == 283 == j["text"]["shapes"], P  # the text's |P| with the default beam workspace
assert j["target_points"] == 5000 and j["cell"] == [5, 5, 2], (j["target_points"], j["cell"])
assert j["tip_model"] == "collision"
n = j["needles"]
assert len(n) == j["steps"] >= 4, len(n)
gained = [x["shapes"] for x in n]
assert all(a >= b for a, b in zip(gained, gained[1:])), gained  # greedy: non-increasing
assert sum(gained) == j["covered_shapes"] <= j["coverable_shapes"] <= P
assert j["covered_shapes"] >= j["goal_shapes"]
assert j["shapes_without_scan"] == P - j["coverable_shapes"]
cum = 0
for i, x in enumerate(n):
    assert x["needle"] == i + 1
    assert abs(x["probability"] - x["shapes"] / P) < 1e-12
    cum += x["probability"]
    assert abs(x["cumulative"] - cum) < 1e-9 and 0 < x["probability"] <= x["cumulative"] <= 1
    assert -180 < x["alpha_deg"] <= 180 and x["d_mm"] > 0
    if i < 6:
        assert x["text_probability"] == [0.42, 0.28, 0.16, 0.04, 0.04, 0.03][i]
# the plan's needles are the greedy sequence's first ones
for a, b in zip(j["plan_needles"], n):
    assert a["shapes"] == b["shapes"], (a, b)
# one PNG per greedy step and the start (Figure 2.7 (a)), all pages in the PDF
steps = sorted(f for f in os.listdir(d) if f.startswith("kcp-step-") and f.endswith(".png"))
assert steps == ["kcp-step-%02d.png" % s for s in range(len(n) + 1)], steps
pdf = open(os.path.join(d, "kcp-steps.pdf"), "rb").read()
assert len(re.findall(rb"/Type\s*/Page\b(?!s)", pdf)) == len(n) + 1, "pdf pages"
rows = list(csv.DictReader(open(os.path.join(d, "kcp.csv"))))
assert [int(r["shapes"]) for r in rows] == gained
# the derived scenario plans the same case
s = json.load(open(os.path.join(d, "kcp-scenario.json")))
assert s["model"]["p"] == 283 and s["model"]["workspace"] == "beam"
assert os.path.isabs(s["endoscope"]), s["endoscope"]
PY
for f in kcp.png kcp.svg kcp-scans-free.png kcp-scans-free.svg kcp-scans-collision.png kcp-scans-collision.svg; do
  [ -s "$TMP/k1/$f" ] || fail "missing $f"
done
# Frames differ: every greedy step removes shapes from the picture.
python3 - "$TMP/k1" <<'PY' || fail "frames"
import hashlib, os, sys
d = sys.argv[1]
h = [hashlib.sha1(open(os.path.join(d, f), "rb").read()).hexdigest()
     for f in sorted(os.listdir(d)) if f.startswith("kcp-step-") and f.endswith(".png")]
assert len(set(h)) == len(h), "two greedy steps drew the same picture"
PY
"$EG" experiment kcp --threads 2 --out "$TMP/k2" >/dev/null || fail "experiment kcp threads 2"
for f in kcp.csv kcp-step-01.png kcp-scans-collision.svg; do
  cmp -s "$TMP/k1/$f" "$TMP/k2/$f" || fail "$f depends on the thread count"
done

# A smaller workspace of the scenario's own mode: |P| as asked, still a valid table.
"$EG" experiment kcp --p 40 --workspace last_segment --cover 0.9 --out "$TMP/k3" >/dev/null || fail "kcp --p 40"
python3 - "$TMP/k3/kcp.json" <<'PY' || fail "kcp --p 40 fields"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["shapes"] <= 40 and j["workspace"] == "last_segment"
assert j["covered_shapes"] >= j["goal_shapes"] == min(j["coverable_shapes"], -(-9 * j["shapes"] // 10))
PY

# Bad input: the user's file is named, nothing written.
printf '{"anatomy": {"phantom": "lung"}, "endoscope": "nope.json", "target": {"center_mm": [0, 0, 0]}}\n' >"$TMP/bad.json"
expect_input_error "bad endoscope" "nope.json" "$TMP/x/kcp.json" -- experiment kcp --scenario "$TMP/bad.json" --out "$TMP/x"
[ ! -e "$TMP/x/kcp-scenario.json" ] || fail "derived scenario left behind"
expect_input_error "missing scenario" "missing.json" "$TMP/y/kcp.json" -- experiment kcp --scenario "$TMP/missing.json" --out "$TMP/y"
expect_input_error "bad --workspace" "--workspace" "$TMP/z/kcp.json" -- experiment kcp --workspace wide --out "$TMP/z"
echo ok
