#!/usr/bin/env bash
# endoguide insert --video/--frames/--view: one frame per depth step, the
# side-by-side size, H.264 (ffprobe), the image sequence.
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"

S="$TMP/gif.json"
route_case "$S" "192, 160"
"$EG" insert "$S" --from 200 --to 230 --step 3 --out "$TMP/a" --video --frames >/dev/null || fail "insert --video"
probe=$(ffprobe -v error -select_streams v:0 -count_frames \
  -show_entries stream=codec_name,width,height,nb_read_frames -of csv=p=0 "$TMP/a/insertion.mp4")
[ "$probe" = "h264,384,160,11" ] || fail "both views movie: $probe"
[ -s "$TMP/a/frames/00001.png" ] && [ -s "$TMP/a/frames/00011.png" ] && [ ! -e "$TMP/a/frames/00012.png" ] \
  || fail "frames: $(ls "$TMP/a/frames" | head)"
[ -s "$TMP/a/insertion.json" ] || fail "insertion.json"
"$EG" insert "$S" --from 200 --to 210 --step 5 --out "$TMP/b" --video --view tip --size 100x100 >/dev/null \
  || fail "insert --view tip"
probe=$(ffprobe -v error -select_streams v:0 -count_frames \
  -show_entries stream=codec_name,width,height,nb_read_frames -of csv=p=0 "$TMP/b/insertion.mp4")
[ "$probe" = "h264,100,100,3" ] || fail "tip movie: $probe"
expect_input_error "bad view" "--view" "$TMP/c/insertion.json" -- insert "$S" --from 200 --to 210 --step 5 \
  --out "$TMP/c" --video --view sideways
echo "render insert video: ok"
