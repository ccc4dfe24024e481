#!/usr/bin/env bash
# The layer rule (model/README.md, DESIGN.md "Layers"), read from the code's
# own includes: every `#include "a/b/..."` in a layer's files must name the
# layer itself or one below it. Fails on an include that runs up or sideways.
# Usage: include_layers.sh SOURCE_DIR
set -euo pipefail
src=${1:?source dir}
cd "$src"

# Each layer and the layers it may include (itself included).
declare -A allowed=(
  [model/base]="model/base"
  [model/geometry]="model/base model/geometry"
  [model/anatomy]="model/base model/geometry model/anatomy"
  [model/ct]="model/base model/geometry model/anatomy model/ct"
  [model/instrument]="model/base model/geometry model/anatomy model/instrument"
  [model/scenario]="model/base model/geometry model/anatomy model/ct model/instrument model/scenario"
  [render]="model/base model/geometry model/anatomy model/ct model/instrument model/scenario render"
  [planning]="model/base model/geometry model/anatomy model/ct model/instrument model/scenario render planning"
  [app]="model/base model/geometry model/anatomy model/ct model/instrument model/scenario render planning app"
)

layer_of() {  # the layer a project path (file or include) belongs to
  case "$1" in
    model/*/*) echo "${1%/*}" | cut -d/ -f1-2 ;;
    model/*) echo "model" ;;  # a file straight in model/: not a layer
    render/* | planning/* | app/*) echo "${1%%/*}" ;;
    *) echo "" ;;
  esac
}

bad=0
while IFS= read -r file; do
  from=$(layer_of "$file")
  if [ "$from" = model ]; then
    echo "$file: model/ holds only sub-layers; put the file in one of them"; bad=1; continue
  fi
  [ -n "$from" ] || continue
  while IFS=: read -r line inc; do
    to=$(layer_of "$inc")
    [ -n "$to" ] || continue  # system, library or generated header
    case " ${allowed[$from]} " in
      *" $to "*) ;;
      *) echo "$file:$line: $from may not include $inc ($to is not below it)"; bad=1 ;;
    esac
  done < <(grep -noE '^[[:space:]]*#[[:space:]]*include[[:space:]]*"[^"]+"' "$file" | sed -E 's/^([0-9]+):.*"([^"]+)"/\1:\2/')
done < <(find model render planning app -type f \( -name '*.h' -o -name '*.cc' \) | sort)

[ $bad -eq 0 ] && echo "include_layers: every include points down"
exit $bad
