#!/bin/sh
# Wall time of every hostile-input case (tests/hostile.rs, tests/hostile_more.rs),
# run with the RELEASE binary, slowest first (issue 18: none should take more than
# a few seconds). The suite itself asserts no time (its 60 s timeout is hang
# detection only); this script is the measurement. It builds the release binary
# (minutes the first time: polars) and the test binary, then runs the cases one at
# a time. Usage: sh scripts/hostile-times.sh [CASE-NAME-FILTER]
set -e
cd "$(dirname "$0")/.."
cargo build --release --bin loadercal
bin="$(pwd)/target/release/loadercal"
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
# Each case prints "hostile case <seconds> s  <name>" on stderr (--nocapture).
HOSTILE_CASE="${1:-}" LOADERCAL_BIN="$bin" \
    cargo test --test integration hostile:: -- --nocapture --test-threads=1 >"$log" 2>&1 ||
    { cat "$log"; echo "hostile-times: the suite failed (above)" >&2; exit 1; }
grep '^hostile case' "$log" | sed 's/^hostile case *//' | sort -n -r
n=$(grep -c '^hostile case' "$log")
slow=$(grep '^hostile case' "$log" | awk '$3 > 3.0' | wc -l)
echo "$n cases, $slow over 3 s (release binary $bin)"
