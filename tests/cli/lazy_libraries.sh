#!/usr/bin/env bash
# FFmpeg and GDCM load on first use (issue 17, model/base/lazy_module.h):
# the binary does not link them, `--help` maps neither, a DICOM command maps
# GDCM and not FFmpeg, a movie maps FFmpeg. What the loader maps, from
# LD_DEBUG=files (its "file=NAME" lines).
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

heavy='lib(avformat|avcodec|swscale|avutil|gdcm[A-Za-z]*)\.so'
if command -v readelf >/dev/null; then
  needed=$(readelf -d "$EG" | grep NEEDED) || fail "readelf -d $EG"
  ! grep -E "$heavy" <<<"$needed" || fail "endoguide links FFmpeg or GDCM: $needed"
fi

# mapped NAME ARGS...: the libraries the loader maps running endoguide ARGS into $TMP/NAME.libs.
mapped() {
  local name=$1
  shift
  LD_DEBUG=files "$EG" "$@" >"$TMP/$name.out" 2>"$TMP/$name.debug" || fail "$name: $(tail -3 "$TMP/$name.debug")"
  grep -oE 'file=[^ ]+' "$TMP/$name.debug" | sort -u >"$TMP/$name.libs"
  grep -q 'file=libc\.so' "$TMP/$name.libs" || fail "$name: LD_DEBUG=files shows no libc: the check sees nothing"
}

mapped help --help
! grep -E "$heavy|libendoguide_" "$TMP/help.libs" || fail "--help maps FFmpeg or GDCM"

mapped dicom synthetic-ct --generations 1 --spacing 3 --lesion-radius 0 --dicom "$TMP/dcm"
grep -q 'libendoguide_dicom\.so' "$TMP/dicom.libs" || fail "synthetic-ct --dicom did not load libendoguide_dicom.so"
grep -q 'libgdcmMSFF\.so' "$TMP/dicom.libs" || fail "synthetic-ct --dicom did not map GDCM"
! grep -E 'lib(avformat|avcodec)\.so' "$TMP/dicom.libs" || fail "synthetic-ct --dicom maps FFmpeg"

route_case "$TMP/route.json" "96, 72"
mapped movie flythrough "$TMP/route.json" --to 1715 --frames 4 --size 96x72 --out "$TMP/fly"
grep -q 'libendoguide_movie\.so' "$TMP/movie.libs" || fail "flythrough did not load libendoguide_movie.so"
grep -q 'libavformat\.so' "$TMP/movie.libs" || fail "flythrough did not map FFmpeg"
ls "$TMP/fly"/*.mp4 >/dev/null 2>&1 || fail "flythrough wrote no movie: $(ls "$TMP/fly")"
exit 0
