#!/bin/sh
# Wall time of each case of tests/hostile.rs (the debug binary; the release binary is
# faster), slowest first. The suite itself asserts no time: its 60 s timeout is hang
# detection only. Usage: sh tests/hostile-timing.sh
set -e
cd "$(dirname "$0")/.."
cargo test --test integration hostile:: -- --nocapture 2>&1 |
    grep '^hostile case' | sort -k3 -n -r
