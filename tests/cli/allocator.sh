#!/usr/bin/env bash
# The command line runs on jemalloc with transparent huge pages (app/allocator.cc), except in
# the sanitizer builds (their allocators replace any malloc).
EG=$1 SRC=$2
source "$SRC/tests/cli/lib.sh"
if readelf -Ws "$EG" | grep -qE ' (__asan_init|__tsan_init)$'; then
  readelf -d "$EG" | grep -q 'libjemalloc' && fail "a sanitizer build links jemalloc"
  echo "sanitizer build: glibc's malloc under the sanitizer's, as meant"
  exit 0
fi
readelf -d "$EG" | grep -q 'NEEDED.*libjemalloc\.so' || fail "endoguide does not link jemalloc"
# jemalloc prints its options at exit with stats_print: the compiled-in ones must be in force.
MALLOC_CONF=stats_print:true "$EG" --version >"$TMP/out" 2>&1 || fail "--version under stats_print"
grep -q '^endoguide ' "$TMP/out" || fail "--version printed no version"
grep -q 'opt.thp: "always"' "$TMP/out" || fail "jemalloc's thp is not 'always': $(grep 'opt.thp' "$TMP/out")"
grep -q 'opt.metadata_thp: "auto"' "$TMP/out" || fail "metadata_thp is not 'auto'"
echo "ok"
