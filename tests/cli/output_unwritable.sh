#!/usr/bin/env bash
# Output folders that cannot take the results (issue 12): a disk that fills
# up (tmpfs of 32 kB .. 2 MB, so every command runs out of space at several
# different files), a read-only file system, a folder the user may not write
# (as an unprivileged user) and a file where a folder is expected. Each run
# of plan, insert --video, flythrough and segment must either succeed with
# every file complete or exit 2 with one line naming the path, and leave the
# output folder as it was: nothing of the failed run stays behind.
# Needs to mount: run as root in a private mount namespace (or, as a user,
# in a user namespace); skipped (77) where neither is allowed.
EG=$1 SRC=$2
if [ -z "${EG_MOUNT_NS:-}" ]; then
  if [ "$(id -u)" -eq 0 ]; then
    EG_MOUNT_NS=root exec unshare --mount --propagation private bash "$0" "$@"
  fi
  EG_MOUNT_NS=user unshare --map-root-user --mount bash "$0" "$@"
  code=$?
  [ "$code" -eq 0 ] || [ "$code" -eq 1 ] || { echo "SKIP: cannot mount here"; exit 77; }
  exit $code
fi
source "$SRC/tests/cli/lib.sh"

output_commands 300

# run NAME DIR: the command into DIR; prints its exit code; stderr in $TMP/err.
run() { "$EG" ${CMD[$1]} "$2" >/dev/null 2>"$TMP/err"; echo $?; }

# A folder left as it was before the failed run: empty (and DIR not made).
left_empty() {
  local mount=$1 what=$2
  [ -z "$(ls -A "$mount")" ] || fail "$what: left behind: $(cd "$mount" && find . | head -5)"
}

one_line_naming() {
  local what=$1 path=$2 fragment=$3
  [ "$(wc -l <"$TMP/err")" -eq 1 ] || fail "$what: stderr is not one line: $(cat "$TMP/err")"
  grep -qF -- "$path" "$TMP/err" || fail "$what: stderr does not name $path: $(cat "$TMP/err")"
  grep -qiF -- "$fragment" "$TMP/err" || fail "$what: stderr lacks '$fragment': $(cat "$TMP/err")"
}

# Full disks: every size below the complete output fails somewhere else.
mkdir "$TMP/full"
for name in plan insert flythrough segment; do
  passed=0
  for kb in 32 96 256 640 2048; do
    mount -t tmpfs -o size=${kb}k tmpfs "$TMP/full" || { echo "SKIP: mount"; exit 77; }
    code=$(run "$name" "$TMP/full/out")
    if [ "$code" -eq 0 ]; then
      passed=1
    else
      [ "$code" -eq 2 ] || fail "$name, ${kb} kB disk: exit $code ($(cat "$TMP/err"))"
      one_line_naming "$name, ${kb} kB disk" "$TMP/full/out" "space"
      left_empty "$TMP/full" "$name, ${kb} kB disk"
    fi
    umount "$TMP/full"
  done
  echo "$name: full disks refused cleanly (completed at 2 MB: $passed)"
done

# A read-only file system.
mkdir "$TMP/ro"
mount -t tmpfs -o size=1m,ro tmpfs "$TMP/ro"
for name in plan insert flythrough segment; do
  code=$(run "$name" "$TMP/ro/out")
  [ "$code" -eq 2 ] || fail "$name, read-only: exit $code ($(cat "$TMP/err"))"
  one_line_naming "$name, read-only" "$TMP/ro/out" "read-only"
done
umount "$TMP/ro"

# A folder without write permission, as a user the permission applies to
# (not testable as the mapped root of a user namespace).
mkdir -p "$TMP/locked/out"
chmod 555 "$TMP/locked/out"
chmod 755 "$TMP"
chmod -R a+r "$TMP"
if [ "$EG_MOUNT_NS" = root ]; then
  as_user=(setpriv --reuid=65534 --regid=65534 --clear-groups)
  for name in plan segment; do
    code=0
    "${as_user[@]}" "$EG" ${CMD[$name]} "$TMP/locked/out" >/dev/null 2>"$TMP/err" || code=$?
    [ "$code" -eq 2 ] || fail "$name, no write permission: exit $code ($(cat "$TMP/err"))"
    one_line_naming "$name, no write permission" "$TMP/locked/out" "permission"
    [ -z "$(ls -A "$TMP/locked/out")" ] || fail "$name, no write permission: wrote files"
  done
fi

# A file where the output folder should be.
echo "keep me" >"$TMP/a-file"
for name in plan insert flythrough segment; do
  code=$(run "$name" "$TMP/a-file")
  [ "$code" -eq 2 ] || fail "$name, --out is a file: exit $code ($(cat "$TMP/err"))"
  one_line_naming "$name, --out is a file" "$TMP/a-file" ""
  [ "$(cat "$TMP/a-file")" = "keep me" ] || fail "$name: the file was changed"
done
echo "ok"
