#!/usr/bin/env bash
# Same input, same bytes, whatever the thread count (global --threads 1, 2,
# 8): plan (protocol.json minus timings_ms, scans.csv, protocol.pdf, every
# PNG), segment (every output; segment.json minus its timings), insert's
# JSON and movie, flythrough's movie (JSON files minus wall-clock timings;
# MP4s byte for byte: render/movie_writer encodes with one thread). Every file of the 1-thread run must exist and match in the others.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

"$EG" synthetic-ct --generations 4 --spacing 1.2 --nifti "$TMP/ct.nii.gz" --json "$TMP/truth.json" \
  >/dev/null || fail "synthetic-ct"
LESION=$(json_get "$TMP/truth.json" "','.join(map(str, d['lesion']['center_mm']))")
lung_case "$TMP/case.json" 1000 "128, 96"
route_case "$TMP/route.json" "128, 96"

for t in 1 2 8; do
  "$EG" --threads $t plan "$TMP/case.json" --out "$TMP/plan-$t" >/dev/null || fail "plan --threads $t"
  "$EG" --threads $t segment "$TMP/ct.nii.gz" --lesion-seed "$LESION" --out "$TMP/seg-$t" \
    >/dev/null || fail "segment --threads $t"
  "$EG" --threads $t insert "$TMP/route.json" --from 200 --to 240 --step 4 --video --out "$TMP/ins-$t" \
    >/dev/null || fail "insert --threads $t"
  "$EG" --threads $t flythrough "$TMP/route.json" --to 1715 --frames 12 --out "$TMP/fly-$t" \
    >/dev/null || fail "flythrough --threads $t"
done

for t in 2 8; do
  same "$TMP/plan-1" "$TMP/plan-$t"
  same "$TMP/seg-1" "$TMP/seg-$t"
  same "$TMP/ins-1" "$TMP/ins-$t"
  same "$TMP/fly-1" "$TMP/fly-$t"
done
[ -s "$TMP/ins-1/insertion.mp4" ] && [ -s "$TMP/fly-1/flythrough.mp4" ] || fail "no movie written"
for f in protocol.json protocol.pdf scans.csv; do [ -s "$TMP/plan-1/$f" ] || fail "plan wrote no $f"; done
ls "$TMP"/plan-1/views/*.png >/dev/null || fail "plan wrote no PNG"
echo "same bytes: ok"
