#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The kernel check refuses test vectors that other kernels made (issue 30 item 5): a folder without STAMP, and one
# whose STAMP names another checksum, each exit 2 with a one-line reason and run no case.
#   stale-vectors-test.sh <obscura-kernel-check>
set -u
check=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
expect_refused() { # label, pattern
  "$check" --vectors "$dir" gradient >"$dir/out" 2>"$dir/err"
  local status=$?
  [ "$status" -eq 2 ] || fail "$1: exit $status, not 2 ($(cat "$dir/out" "$dir/err"))"
  grep -q "$2" "$dir/err" || fail "$1: stderr lacks '$2': $(cat "$dir/err")"
  [ "$(wc -l <"$dir/err")" -eq 1 ] || fail "$1: the error is not one line: $(cat "$dir/err")"
  grep -q "PASS\|FAIL" "$dir/out" && fail "$1: a case ran"
  echo "ok: $1: $(cat "$dir/err")"
}
expect_refused "no STAMP" "STAMP: missing"
printf 'kernels=%064d\ncommit=0123456789ab\n' 0 >"$dir/STAMP"
expect_refused "another checksum" "made by other kernels (commit 0123456789ab"
exit 0
