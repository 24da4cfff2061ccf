#!/bin/sh
# RUSTC_WRAPPER for fuzz builds that reuse a dev build's dependencies (see README.md,
# "Building without cargo-fuzz"): adds libFuzzer's coverage instrumentation (what
# `cargo fuzz build -s none` adds to every crate) and an opt-level (FUZZ_OPT, default
# 2) to the crates the targets exercise (FUZZ_CRATES, default loadercal and calamine)
# and leaves every other crate's command line as it is, so cargo finds the
# dependencies fresh.
# Usage: RUSTC_WRAPPER=fuzz/rustc-sancov.sh cargo build ... ($1 is rustc).
rustc="$1"; shift
name=""
prev=""
for a in "$@"; do
    [ "$prev" = "--crate-name" ] && name="$a"
    prev="$a"
done
# The targets themselves too (fuzz_targets/*.rs): generic code they call, such as
# input::parse_toml::<RawCampaign> and its serde visitors, is compiled in them (an
# upstream crate at opt-level 2 or more shares no generics), uninstrumented otherwise.
target=""
case "$*" in *fuzz_targets/*) target=yes ;; esac
for c in ${FUZZ_CRATES:-loadercal calamine}; do
    if [ "$name" = "$c" ] || [ -n "$target" ]; then
        exec "$rustc" "$@" -Copt-level="${FUZZ_OPT:-2}" -Cpasses=sancov-module \
            -Cllvm-args=-sanitizer-coverage-level=4 \
            -Cllvm-args=-sanitizer-coverage-inline-8bit-counters \
            -Cllvm-args=-sanitizer-coverage-pc-table \
            -Cllvm-args=-sanitizer-coverage-trace-compares \
            -Cllvm-args=-simplifycfg-branch-fold-threshold=0
    fi
done
exec "$rustc" "$@"
