#!/usr/bin/env bash
# Style check for new code: every C++ file of the tree must already be as
# clang-format (.clang-format: Google, 100 columns) would write it.
# Fix with `clang-format -i FILE`. Usage: clang_format.sh SOURCE_DIR
set -euo pipefail
src=${1:?source dir}
cd "$src"
command -v clang-format >/dev/null || { echo "clang-format not installed (scripts/setup)" >&2; exit 1; }
# The tracked files when this is a git checkout (build trees are not), else every source folder.
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files -- '*.cc' '*.h')
else
  mapfile -t files < <(find app model planning render tests -name '*.cc' -o -name '*.h')
fi
[ ${#files[@]} -gt 0 ] || { echo "no C++ files found in $src" >&2; exit 1; }
clang-format --dry-run --Werror "${files[@]}"
echo "clang-format: ${#files[@]} files clean"
