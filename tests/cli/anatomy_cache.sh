#!/usr/bin/env bash
# The anatomy cache (issue 17): plan's outputs are the same without the
# cache, cold and warm; a changed source byte is a new entry; a damaged file
# (of the Airway or of its render setup) is rebuilt; two processes at once;
# --no-cache, XDG_CACHE_HOME, the bound.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"
export XDG_CACHE_HOME="$TMP/xdg"  # never the user's cache
unset ENDOGUIDE_CACHE_MAX
C=$TMP/cache
lung_case "$TMP/case.json" 300 "96, 80"

entries() { find "$1" -maxdepth 1 -name '*.airway' 2>/dev/null | wc -l; }
renders() { find "$1" -maxdepth 1 -name '*.render' 2>/dev/null | wc -l; }

# Without the cache, cold, warm: the same protocol.
"$EG" --no-cache plan "$TMP/case.json" --out "$TMP/none" >/dev/null || fail "plan --no-cache"
[ ! -e "$TMP/xdg/endoguide" ] || fail "--no-cache wrote a cache"
"$EG" --cache "$C" plan "$TMP/case.json" --out "$TMP/cold" >/dev/null || fail "plan cold"
[ "$(entries "$C")" -eq 1 ] || fail "cold run stored $(entries "$C") entries, expected 1"
FILE=$(find "$C" -name '*.airway')
SUM=$(sha256sum <"$FILE")
# The render setup (render/render_cache.h) is kept beside it.
[ "$(renders "$C")" -eq 1 ] || fail "cold run stored $(renders "$C") render setups, expected 1"
RFILE=$(find "$C" -name '*.render')
RSUM=$(sha256sum <"$RFILE")
"$EG" plan "$TMP/case.json" --out "$TMP/warm" --cache "$C" >/dev/null || fail "plan warm (option after the command)"
[ "$(entries "$C")" -eq 1 ] || fail "warm run added an entry"
[ "$(sha256sum <"$FILE")" = "$SUM" ] || fail "warm run rewrote the entry"
[ "$(sha256sum <"$RFILE")" = "$RSUM" ] || fail "warm run rewrote the render setup"
[ "$(renders "$C")" -eq 1 ] || fail "warm run added a render setup"
same "$TMP/none" "$TMP/cold"
same "$TMP/none" "$TMP/warm"
for f in protocol.json protocol.pdf scans.csv; do [ -s "$TMP/warm/$f" ] || fail "warm plan wrote no $f"; done

# A damaged entry (truncated, one byte changed, foreign) is rebuilt, never trusted.
cp "$FILE" "$TMP/good.airway"
truncate -s 1000 "$FILE"
"$EG" --cache "$C" plan "$TMP/case.json" --out "$TMP/trunc" >/dev/null || fail "plan on a truncated entry"
same "$TMP/none" "$TMP/trunc"
cmp -s "$FILE" "$TMP/good.airway" || fail "truncated entry not replaced"
python3 - "$FILE" <<'PY'
import sys
p = sys.argv[1]
b = bytearray(open(p, "rb").read())
b[len(b) // 2] ^= 0x10
open(p, "wb").write(b)
PY
"$EG" --cache "$C" plan "$TMP/case.json" --out "$TMP/flip" >/dev/null || fail "plan on a flipped entry"
same "$TMP/none" "$TMP/flip"
cmp -s "$FILE" "$TMP/good.airway" || fail "flipped entry not replaced"

# A damaged render setup (one byte changed, truncated) is rebuilt, never trusted.
cp "$RFILE" "$TMP/good.render"
python3 - "$RFILE" <<'PY'
import sys
p = sys.argv[1]
b = bytearray(open(p, "rb").read())
b[len(b) // 3] ^= 0x01
open(p, "wb").write(b)
PY
"$EG" --cache "$C" plan "$TMP/case.json" --out "$TMP/rflip" >/dev/null || fail "plan on a flipped render setup"
same "$TMP/none" "$TMP/rflip"
cmp -s "$RFILE" "$TMP/good.render" || fail "flipped render setup not replaced"
truncate -s 4096 "$RFILE"
"$EG" --cache "$C" plan "$TMP/case.json" --out "$TMP/rtrunc" >/dev/null || fail "plan on a truncated render setup"
same "$TMP/none" "$TMP/rtrunc"
cmp -s "$RFILE" "$TMP/good.render" || fail "truncated render setup not replaced"

# inspect: a source byte changes the key; the same bytes elsewhere too (the path is the source).
TREE=$TMP/tree.csv
printf 'id,parent,radius_mm,x1,y1,z1,x2,y2,z2\n1,-1,8,0,0,0,0,0,-60\n2,1,5,0,0,-60,-25,0,-90\n3,1,5,0,0,-60,25,0,-95\n' >"$TREE"
"$EG" --cache "$C" inspect "$TREE" --json "$TMP/i1.json" >/dev/null || fail "inspect"
[ "$(entries "$C")" -eq 2 ] || fail "inspect stored no entry"
sed -i 's/^1,-1,8,/1,-1,9,/' "$TREE"
"$EG" --cache "$C" inspect "$TREE" --json "$TMP/i2.json" >/dev/null || fail "inspect changed"
[ "$(entries "$C")" -eq 3 ] || fail "a changed source byte hit the old entry"
"$EG" --no-cache inspect "$TREE" --json "$TMP/i3.json" >/dev/null || fail "inspect uncached"
cmp -s <(json_get "$TMP/i2.json" "{k: v for k, v in d.items() if k != 'build_ms'}") \
  <(json_get "$TMP/i3.json" "{k: v for k, v in d.items() if k != 'build_ms'}") ||
  fail "cached inspect differs from uncached"
cmp -s <(json_get "$TMP/i1.json" "{k: v for k, v in d.items() if k != 'build_ms'}") \
  <(json_get "$TMP/i2.json" "{k: v for k, v in d.items() if k != 'build_ms'}") &&
  fail "the changed tree gave the old anatomy"

# Two processes at once on an empty cache: both succeed with the same anatomy, one entry.
C2=$TMP/cache2
"$EG" --cache "$C2" inspect "$TREE" --json "$TMP/p1.json" >/dev/null &
P1=$!
"$EG" --cache "$C2" inspect "$TREE" --json "$TMP/p2.json" >/dev/null &
P2=$!
wait $P1 || fail "first of two processes"
wait $P2 || fail "second of two processes"
[ "$(find "$C2" -type f | wc -l)" -eq 1 ] || fail "two processes left $(find "$C2" -type f | wc -l) files"
for p in p1 p2; do
  cmp -s <(json_get "$TMP/$p.json" "{k: v for k, v in d.items() if k != 'build_ms'}") \
    <(json_get "$TMP/i3.json" "{k: v for k, v in d.items() if k != 'build_ms'}") ||
    fail "$p differs from the uncached anatomy"
done

# Two plans at once on an empty cache: both as without it, one Airway and one render setup.
C3=$TMP/cache3
"$EG" --cache "$C3" plan "$TMP/case.json" --out "$TMP/two1" >/dev/null &
P1=$!
"$EG" --cache "$C3" plan "$TMP/case.json" --out "$TMP/two2" >/dev/null &
P2=$!
wait $P1 || fail "first of two plans"
wait $P2 || fail "second of two plans"
same "$TMP/none" "$TMP/two1"
same "$TMP/none" "$TMP/two2"
[ "$(entries "$C3")" -eq 1 ] && [ "$(renders "$C3")" -eq 1 ] ||
  fail "two plans left $(entries "$C3") Airways and $(renders "$C3") render setups"
[ "$(find "$C3" -type f | wc -l)" -eq 2 ] || fail "two plans left temp files"

# The default folder: $XDG_CACHE_HOME/endoguide.
"$EG" inspect "$TREE" --json "$TMP/x.json" >/dev/null || fail "inspect (default cache)"
[ "$(entries "$TMP/xdg/endoguide")" -eq 1 ] || fail "no entry in \$XDG_CACHE_HOME/endoguide"

# A cache folder this user may not enter (another user's home): a build, no error.
if [ "$(id -u)" -eq 0 ] && command -v setpriv >/dev/null; then
  mkdir -p "$TMP/private/cache" "$TMP/pub"
  chmod 700 "$TMP/private"
  chmod 755 "$TMP"
  chmod 777 "$TMP/pub"
  chmod a+r "$TREE"
  setpriv --reuid=65534 --regid=65534 --clear-groups "$EG" --cache "$TMP/private/cache" \
    inspect "$TREE" --json "$TMP/pub/n.json" >/dev/null 2>"$TMP/pub/err" ||
    fail "a cache folder we may not enter: exit $? ($(cat "$TMP/pub/err"))"
  cmp -s <(json_get "$TMP/pub/n.json" "{k: v for k, v in d.items() if k != 'build_ms'}") \
    <(json_get "$TMP/i3.json" "{k: v for k, v in d.items() if k != 'build_ms'}") ||
    fail "the anatomy built beside an unreadable cache differs"
fi

# The bound: an entry larger than it is not stored; a bad size is bad input.
ENDOGUIDE_CACHE_MAX=1K "$EG" --cache "$TMP/tiny" inspect "$TREE" >/dev/null || fail "inspect, 1K cache"
[ "$(entries "$TMP/tiny")" -eq 0 ] || fail "an entry above the bound was stored"
expect_input_error "bad --cache-max" "--cache-max" "$TMP/none2" -- --cache-max lots plan "$TMP/case.json" --out "$TMP/none2"
(
  export ENDOGUIDE_CACHE_MAX=x
  expect_input_error "bad ENDOGUIDE_CACHE_MAX" "ENDOGUIDE_CACHE_MAX" "$TMP/none3" -- \
    plan "$TMP/case.json" --out "$TMP/none3"
) || exit 1
# A --cache that names a file is bad input, not a silent run without the cache.
: >"$TMP/a-file"
expect_input_error "--cache a file" "--cache: '$TMP/a-file' is a file, not a folder" "$TMP/none4" -- \
  --cache "$TMP/a-file" plan "$TMP/case.json" --out "$TMP/none4"
echo "anatomy cache: ok"
