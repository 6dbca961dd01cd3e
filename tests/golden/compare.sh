#!/usr/bin/env bash
# Compares two folders written by tests/golden/run.sh: every file byte for byte (but the
# outputs' lock files, .<name>.lock). Prints each file that differs (with the first lines of
# its diff) and exits 1 if any does.
set -uo pipefail
a=${1:?usage: tests/golden/compare.sh BEFORE AFTER}
b=${2:?usage: tests/golden/compare.sh BEFORE AFTER}
status=0
while IFS= read -r f; do
  if [ ! -f "$b/$f" ]; then echo "only in $a: $f"; status=1; continue; fi
  if ! cmp -s "$a/$f" "$b/$f"; then
    echo "differs: $f"
    diff "$a/$f" "$b/$f" | head -${GOLDEN_DIFF_LINES:-6}
    status=1
  fi
done < <(cd "$a" && find . -type f ! -name '.*.lock' | sed 's|^\./||' | sort)
while IFS= read -r f; do
  [ -f "$a/$f" ] || { echo "only in $b: $f"; status=1; }
done < <(cd "$b" && find . -type f ! -name '.*.lock' | sed 's|^\./||' | sort)
[ $status = 0 ] && echo "identical: $(cd "$a" && find . -type f ! -name '.*.lock' | wc -l) files"
exit $status
