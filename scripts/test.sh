#!/usr/bin/env bash
# The whole test suite, on a fresh machine or this one: installs the
# independent tools the tests check our outputs with, then runs cargo test.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-test-tools.sh
cargo test --locked --all-targets "$@"
