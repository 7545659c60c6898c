#!/usr/bin/env bash
# Runs one CLI test script in a fresh temporary directory.
# Usage: run_one.sh SCRIPT TELETUNE SOURCE_DIR. The script sees $TT (the binary), $SRC (source
# dir) and the helpers below.
set -euo pipefail
script=$1
export TT=$2 SRC=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
# expect_exit CODE cmd...: runs cmd, fails unless it exits with CODE; keeps stdout in out.txt and
# stderr in err.txt.
expect_exit() {
  local want=$1; shift
  set +e; "$@" >out.txt 2>err.txt; local got=$?; set -e
  if [ "$got" != "$want" ]; then
    echo "FAIL: expected exit $want, got $got: $*"; echo "--- stdout"; head -50 out.txt
    echo "--- stderr"; head -50 err.txt; exit 1
  fi
}
# expect_grep PATTERN FILE
expect_grep() { grep -q -- "$1" "$2" || { echo "FAIL: '$1' not in $2:"; head -50 "$2"; exit 1; }; }
export -f expect_exit expect_grep
source "$script"
