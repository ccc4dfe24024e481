#!/usr/bin/env bash
# The layer rule (model/README.md, DESIGN.md "Layers"), read from the code's
# own includes: every `#include "a/b/..."` in a layer's files must name the
# layer itself or one below it. Fails on an include that runs up or sideways.
# One grep and one awk pass over the tree (a shell loop took 9-13 s).
# Usage: include_layers.sh SOURCE_DIR
set -euo pipefail
src=${1:?source dir}
cd "$src"

bad=0
for file in $(find model -maxdepth 1 -type f \( -name '*.h' -o -name '*.cc' \) | sort); do
  echo "$file: model/ holds only sub-layers; put the file in one of them"; bad=1
done
find model/*/ render planning app -type f \( -name '*.h' -o -name '*.cc' \) -print0 | sort -z |
  xargs -0 grep -HnoE '^[[:space:]]*#[[:space:]]*include[[:space:]]*"[^"]+"' |
  awk '
    BEGIN {
      # Each layer and the layers it may include (itself included).
      allowed["model/base"] = "model/base"
      allowed["model/geometry"] = "model/base model/geometry"
      allowed["model/anatomy"] = "model/base model/geometry model/anatomy"
      allowed["model/ct"] = "model/base model/geometry model/anatomy model/ct"
      allowed["model/instrument"] = "model/base model/geometry model/anatomy model/instrument"
      allowed["model/scenario"] = "model/base model/geometry model/anatomy model/ct model/instrument model/scenario"
      allowed["render"] = "model/base model/geometry model/anatomy model/ct model/instrument model/scenario render"
      allowed["planning"] = "model/base model/geometry model/anatomy model/ct model/instrument model/scenario render planning"
      allowed["app"] = "model/base model/geometry model/anatomy model/ct model/instrument model/scenario render planning app"
      bad = 0
    }
    # The layer a project path (file or include) belongs to; "model" for a
    # file straight in model/ (not a layer), "" for anything else.
    function layer(p,   n, a) {
      n = split(p, a, "/")
      if (a[1] == "model") return n >= 3 ? "model/" a[2] : "model"
      if (n >= 2 && (a[1] == "render" || a[1] == "planning" || a[1] == "app")) return a[1]
      return ""
    }
    {
      # file:line:#include "path"
      file = $0; sub(/:.*/, "", file)
      rest = substr($0, length(file) + 2)
      line = rest; sub(/:.*/, "", line)
      inc = substr(rest, length(line) + 2)
      from = layer(file)
      if (from == "" || from == "model") next
      sub(/^[^"]*"/, "", inc); sub(/".*/, "", inc)
      to = layer(inc)
      if (to == "") next  # system, library or generated header
      if (index(" " allowed[from] " ", " " to " ") == 0) {
        print file ":" line ": " from " may not include " inc " (" to " is not below it)"; bad = 1
      }
    }
    END { exit bad }' || bad=1
# FFmpeg and GDCM load on first use (model/base/lazy_module.h): only their
# modules' folders (render/movie/, model/ct/dicom/) may include their headers.
dirs=(model render planning app)
[ -d tests ] && dirs+=(tests)
if grep -rnE '^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"](gdcm[A-Za-z]*\.h|lib(avformat|avcodec|avutil|swscale)/)' \
  "${dirs[@]}" --include='*.h' --include='*.cc' |
  grep -vE '^(render/movie|model/ct/dicom)/'; then
  echo "FFmpeg and GDCM headers only in render/movie/ and model/ct/dicom/ (modules loaded on first use)"; bad=1
fi
[ $bad -eq 0 ] && echo "include_layers: every include points down"
exit $bad
