#!/usr/bin/env bash
# The house rules the test command checks besides the tests: clippy with every
# warning an error (functions over 120 lines included, clippy.toml), rustdoc
# with no warning, no file in src/ over 700 lines and no `too_many_arguments`
# allowed. Prints one line per rule and exits 1 if any fails.
set -uo pipefail
cd "$(dirname "$0")/.."
status=0
check() {
  local name="$1"
  shift
  if "$@" >/tmp/house_check.$$ 2>&1; then
    echo "house: $name: ok"
  else
    echo "house: $name: FAILED"
    tail -40 /tmp/house_check.$$
    status=1
  fi
}
check "clippy -D warnings" cargo clippy --locked --all-targets -- -D warnings
check "cargo doc" env RUSTDOCFLAGS="-D warnings" cargo doc --locked --no-deps
long=$(find src -name '*.rs' -exec awk 'END { if (NR > 700) print FILENAME ": " NR " lines" }' {} \;)
check "files of 700 lines at most" test -z "$long"
[ -n "$long" ] && echo "$long"
allows=$(grep -rn "too_many_arguments" src tests benches examples || true)
check "no too_many_arguments allowed" test -z "$allows"
[ -n "$allows" ] && echo "$allows"
rm -f /tmp/house_check.$$
exit "$status"
