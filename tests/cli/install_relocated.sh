#!/usr/bin/env bash
# The binary finds its assets beside itself, never through the source tree:
# `cmake --install` into a fresh prefix, then `demo` run from another folder.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"
BUILD=$(dirname "$EG")

cmake --install "$BUILD" --prefix "$TMP/x" >"$TMP/install.log" || fail "cmake --install: $(cat "$TMP/install.log")"
[ -x "$TMP/x/bin/endoguide" ] || fail "no bin/endoguide in the prefix"
[ -f "$TMP/x/share/endoguide/assets/scenarios/demo-lung-gif100.json" ] || fail "no assets in the prefix"
for module in movie dicom; do  # FFmpeg and GDCM, loaded on first use (model/base/lazy_module.h)
  [ -f "$TMP/x/lib/endoguide/libendoguide_$module.so" ] || fail "no lib/endoguide/libendoguide_$module.so in the prefix"
done
! grep -qF "$SRC/" "$TMP/x/bin/endoguide" || fail "the binary names the source tree $SRC"

mkdir "$TMP/elsewhere"
cd "$TMP/elsewhere" || fail "cd"
env -u ENDOGUIDE_ASSETS "$TMP/x/bin/endoguide" demo --out D >"$TMP/demo.log" 2>&1 \
  || fail "installed demo: $(tail -3 "$TMP/demo.log")"
[ -s D/protocol.json ] && [ -s D/protocol.pdf ] && [ -s D/scans.csv ] || fail "demo outputs missing"

# A moved installation still works; one without its assets says so (exit 1, not a crash).
mv "$TMP/x" "$TMP/moved"
"$TMP/moved/bin/endoguide" inspect "$TMP/moved/share/endoguide/assets/scenarios/anatomy-lung-phantom.json" \
  >/dev/null 2>"$TMP/err" || fail "moved installation: $(cat "$TMP/err")"
# Its modules too: DICOM (GDCM) and a movie (FFmpeg) from the moved prefix.
"$TMP/moved/bin/endoguide" synthetic-ct --generations 1 --spacing 3 --lesion-radius 0 \
  --dicom "$TMP/dcm" >/dev/null 2>"$TMP/err" || fail "moved installation, DICOM: $(cat "$TMP/err")"
route_case "$TMP/route.json" "96, 72"
"$TMP/moved/bin/endoguide" flythrough "$TMP/route.json" --to 1715 --frames 4 --size 96x72 \
  --out "$TMP/fly" >/dev/null 2>"$TMP/err" || fail "moved installation, movie: $(cat "$TMP/err")"
[ -s "$TMP/fly/flythrough.mp4" ] || fail "moved installation wrote no movie"
# One without a module says so, naming the places tried (exit 1, not a crash).
rm "$TMP/moved/lib/endoguide/libendoguide_dicom.so"
code=0
"$TMP/moved/bin/endoguide" synthetic-ct --generations 1 --spacing 3 --lesion-radius 0 \
  --dicom "$TMP/dcm2" >/dev/null 2>"$TMP/err" || code=$?
[ "$code" -eq 1 ] && grep -q "libendoguide_dicom.so is not installed (looked in $TMP/moved/bin/lib/endoguide" "$TMP/err" \
  || fail "no DICOM module: exit $code: $(cat "$TMP/err")"
rm -r "$TMP/moved/share"
code=0
"$TMP/moved/bin/endoguide" demo --out D2 >/dev/null 2>"$TMP/err" || code=$?
[ "$code" -eq 1 ] && grep -q "assets are not installed" "$TMP/err" || fail "no assets: exit $code: $(cat "$TMP/err")"
[ ! -e D2 ] || fail "D2 written without assets"
exit 0
