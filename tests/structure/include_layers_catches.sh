#!/usr/bin/env bash
# The include-direction test must fail when an include runs up or sideways:
# copies the layers into a temporary tree, plants one bad include at a time
# and expects include_layers.sh to reject each.
set -euo pipefail
src=${1:?source dir}
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
plant() {  # FILE INCLUDE: a copy of the tree with FILE including INCLUDE must fail
  rm -rf "$tmp/t"; mkdir "$tmp/t"; cp -r "$src"/{model,render,planning,app} "$tmp/t/"
  printf '#include "%s"\n' "$2" >> "$tmp/t/$1"
  if bash "$here/include_layers.sh" "$tmp/t" > "$tmp/out"; then
    echo "not caught: $1 including $2"; exit 1
  fi
  grep -q "$1" "$tmp/out" || { echo "message does not name $1"; cat "$tmp/out"; exit 1; }
}
plant model/base/error.h model/geometry/sdf_grid.h            # up
plant model/ct/ct_volume.h model/instrument/energy.h          # sideways
plant model/instrument/energy.h model/ct/ct_volume.h          # sideways
plant model/anatomy/airway.h model/scenario/scenario.h        # up
plant model/geometry/sdf_grid.h render/camera.h               # out of model
plant render/camera.h planning/protocol.h                     # up
plant planning/protocol.h app/commands.h                      # up
plant model/ct/ct_io.cc gdcmReader.h                          # GDCM outside its module
plant render/video.cc libavformat/avformat.h                  # FFmpeg outside its module
bash "$here/include_layers.sh" "$src" > /dev/null
echo "include_layers catches up and sideways includes, FFmpeg and GDCM outside their modules"
