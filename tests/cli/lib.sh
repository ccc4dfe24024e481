# Shared helpers for the command-line tests: source it after setting
# EG=<endoguide binary>, SRC=<source dir>. Each test gets a fresh $TMP.
set -u
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
# The anatomy cache (issue 17) lives in $TMP: a test never reads or fills the
# user's cache, starts cold, and its later commands on one anatomy load it warm.
export XDG_CACHE_HOME="$TMP/xdg-cache"
unset ENDOGUIDE_CACHE_MAX
fail() { echo "FAIL: $*" >&2; exit 1; }

# expect_input_error NAME EXPECTED_FRAGMENT OUTPUT_FILE -- ARGS...
# The command must exit 2, print exactly one line on stderr containing the
# fragment, and leave OUTPUT_FILE unwritten.
expect_input_error() {
  local name=$1 fragment=$2 out=$3
  shift 4
  local code=0
  "$EG" "$@" >"$TMP/stdout" 2>"$TMP/stderr" || code=$?
  [ "$code" -eq 2 ] || fail "$name: exit $code, expected 2 ($(cat "$TMP/stderr"))"
  [ "$(wc -l <"$TMP/stderr")" -eq 1 ] || fail "$name: stderr is not one line: $(cat "$TMP/stderr")"
  grep -qF -- "$fragment" "$TMP/stderr" || fail "$name: stderr lacks '$fragment': $(cat "$TMP/stderr")"
  [ ! -e "$out" ] || fail "$name: $out was written"
}

# json_get FILE EXPR: prints a value of a JSON file (python3 is on Debian 12).
json_get() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print($2)" "$1"; }

# lung_case FILE POINTS "W, H": the small lung-phantom TBNA case beside the
# left main bronchus (GIF-100, p 40, k 3).
lung_case() {
  cat >"$1" <<JSON
{"anatomy": {"phantom": "lung", "sdf_spacing_mm": 1.5},
 "endoscope": "$SRC/assets/endoscopes/olympus-gif-100.json",
 "model": {"method": "approx", "n_prime": 6, "k": 2, "p": 40},
 "target": {"center_mm": [333.8, 247.1, 349.5], "semi_axes_mm": [5, 2, 2],
            "axes": [[0.6567, 0.3057, -0.6895], [0.0, 0.9142, 0.4053], [-0.7542, 0.2662, -0.6003]],
            "points": $2},
 "biopsy_site": {"branch": 1, "offset_mm": 60},
 "needles": {"k": 3, "coverage": 0.9},
 "render": {"size": [$3]}}
JSON
}

# route_case FILE "W, H": the GIF-100 along the lung phantom's route to
# branch 1715 (render_insert_video.sh's case).
route_case() {
  cat >"$1" <<JSON
{"anatomy": {"phantom": "lung", "sdf_spacing_mm": 1.5},
 "endoscope": "$SRC/assets/endoscopes/olympus-gif-100.json",
 "route": {"branch": 1715, "margin_mm": 3},
 "model": {"method": "approx", "n_prime": 6, "k": 2, "p": 1},
 "render": {"size": [$2]}}
JSON
}

# output_commands POINTS: the four commands that write output folders (plan,
# insert --video, flythrough, segment) on small inputs made in $TMP; sets the
# associative array CMD (name -> arguments before the output folder).
output_commands() {
  "$EG" synthetic-ct --generations 4 --spacing 1.2 --nifti "$TMP/ct.nii.gz" \
    --json "$TMP/truth.json" >/dev/null || fail "synthetic-ct"
  lung_case "$TMP/case.json" "$1" "96, 80"
  route_case "$TMP/route.json" "96, 80"
  declare -gA CMD=(
    [plan]="plan $TMP/case.json --out"
    [insert]="insert $TMP/route.json --from 200 --to 221 --step 3 --video --out"
    [flythrough]="flythrough $TMP/route.json --to 1715 --frames 16 --size 96x72 --out"
    [segment]="segment $TMP/ct.nii.gz --out"
  )
}

# same A B: every file under A is in B with the same bytes (JSON: minus the
# wall-clock timing keys, at any depth).
same() {
  local a=$1 b=$2 f rel n=0
  while IFS= read -r -d '' f; do
    rel=${f#"$a"/}
    [ -f "$b/$rel" ] || fail "$b lacks $rel"
    if [[ $rel == *.json ]]; then
      python3 - "$f" "$b/$rel" <<'PY' || fail "$rel differs between $a and $b"
import json, sys
TIMINGS = {"timings_ms", "elapsed_ms", "stages_ms", "total_ms", "render_fps", "build_ms"}  # wall clock, at any depth
def strip(d):
    if isinstance(d, dict):
        return {k: strip(v) for k, v in d.items() if k not in TIMINGS}
    return [strip(v) for v in d] if isinstance(d, list) else d
a, b = (strip(json.load(open(p))) for p in sys.argv[1:3])
if a != b:
    diff = [k for k in set(a) | set(b) if a.get(k) != b.get(k)]
    sys.exit("differ in " + ", ".join(sorted(diff)))
PY
    else
      cmp -s "$f" "$b/$rel" || fail "$rel differs between $a and $b"
    fi
    n=$((n + 1))
  done < <(find "$a" -type f -print0)
  [ "$n" -gt 0 ] || fail "$a is empty"
  echo "$a = $b: $n files"
}
