# Shared helpers for the command-line tests: source it after setting
# EG=<endoguide binary>, SRC=<source dir>. Each test gets a fresh $TMP.
set -u
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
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
