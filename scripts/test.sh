#!/usr/bin/env bash
# The whole test suite, on a fresh machine or this one: installs the
# independent tools the tests check our outputs with, runs cargo test, then the
# house rules (scripts/house_check.sh: clippy, rustdoc, file sizes), and closes
# with one line totalling every test binary: "N passed, N failed".
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-test-tools.sh
# A build from nothing (a fresh clone, CI) gains nothing from incremental
# compilation's caches and pays for writing them: leave them out there.
[ -d "${CARGO_TARGET_DIR:-target}" ] || export CARGO_INCREMENTAL=0
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
status=0
cargo test --locked --all-targets "$@" 2>&1 | tee "$log" || status=$?
passed=$(grep -Eo 'test result: [a-zA-Z]+\. [0-9]+ passed' "$log" | grep -Eo '[0-9]+ passed' | awk '{s+=$1} END {print s+0}')
failed=$(grep -Eo '[0-9]+ failed;' "$log" | awk '{s+=$1} END {print s+0}')
if [ "$status" -ne 0 ] && [ "$failed" -eq 0 ]; then
  failed=1  # the build or a test binary failed before it could report
fi
house=0
bash scripts/house_check.sh || house=$?
if [ "$house" -ne 0 ]; then
  failed=$((failed + 1))
  [ "$status" -ne 0 ] || status=$house
fi
echo
echo "$passed passed, $failed failed"
exit "$status"
