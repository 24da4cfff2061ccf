#!/usr/bin/env python3
"""Times `loadercal inspect` (release, as a whole process) against pandas on the
same SYNTHETIC files (issue 3 item 7). Not part of CI.

    cargo build --release
    cargo bench --bench ingest      # writes target/bench-data/ingest-1m.csv, ingest-100k.xlsx
    pip install pandas openpyxl
    python3 benches/compare_pandas.py [--runs N]

Reports the best and median wall time of N runs of each, the peak resident memory
of the loadercal process (max RSS of the children), and the f64 size of the data.
"""

import argparse
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TARGET = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
DATA = os.path.join(TARGET, "bench-data")
BIN = os.path.join(TARGET, "release", "loadercal")


def timed(fn, runs):
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times)


PEAK = {}


def run_loadercal(path):
    # /usr/bin/time reports the peak RSS of loadercal itself (getrusage of the
    # children would count the forked Python process's pages too).
    cmd = [BIN, "inspect", path, "--format", "json", "--quiet"]
    timed_cmd = ["/usr/bin/time", "-f", "%M"] + cmd if os.path.exists("/usr/bin/time") else cmd
    out = subprocess.run(timed_cmd, capture_output=True)
    if out.returncode != 0:
        sys.exit(f"loadercal failed on {path}: {out.stderr.decode()}")
    if timed_cmd is not cmd:
        kb = int(out.stderr.decode().strip().splitlines()[-1])
        PEAK[path] = max(PEAK.get(path, 0), kb / 1024)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--xlsx-runs", type=int, default=2, help="pandas.read_excel runs (slow)")
    args = ap.parse_args()
    import pandas as pd

    csv = os.path.join(DATA, "ingest-1m.csv")
    xlsx = os.path.join(DATA, "ingest-100k.xlsx")
    for p in (csv, xlsx):
        if not os.path.exists(p):
            sys.exit(f"{p} is missing: run `cargo bench --bench ingest` first")
    if not os.path.exists(BIN):
        sys.exit(f"{BIN} is missing: run `cargo build --release` first")

    rows = []
    # CSV: the file has a comment line first, then the header.
    lb, lm = timed(lambda: run_loadercal(csv), args.runs)
    rss_csv = PEAK.get(csv, float("nan"))
    pb, pm = timed(lambda: pd.read_csv(csv, comment="#"), args.runs)
    df = pd.read_csv(csv, comment="#")
    rows.append(("csv 1M x 8", os.path.getsize(csv), df.shape, lb, lm, pb, pm, "read_csv", rss_csv))

    lb, lm = timed(lambda: run_loadercal(xlsx), args.runs)
    rss_xlsx = PEAK.get(xlsx, float("nan"))
    pb, pm = timed(lambda: pd.read_excel(xlsx, header=1, engine="openpyxl"), args.xlsx_runs)
    dfx = pd.read_excel(xlsx, header=1, engine="openpyxl")
    rows.append(("xlsx 100k x 8", os.path.getsize(xlsx), dfx.shape, lb, lm, pb, pm, "read_excel(openpyxl)", rss_xlsx))

    base = subprocess.run(["/usr/bin/time", "-f", "%M", BIN, "--version"], capture_output=True)
    base_mb = int(base.stderr.decode().strip().splitlines()[-1]) / 1024 if base.returncode == 0 else float("nan")
    print(f"pandas {pd.__version__}; loadercal {BIN}; load average {os.getloadavg()[0]:.1f}")
    print(f"loadercal baseline RSS (--version): {base_mb:.0f} MiB")
    for name, size, shape, lb, lm, pb, pm, what, rss in rows:
        f64_mb = shape[0] * shape[1] * 8 / 2**20
        print(
            f"{name}: {size / 2**20:.1f} MiB file, {shape[0]} rows x {shape[1]} columns ({f64_mb:.1f} MiB as f64)\n"
            f"  loadercal inspect: best {lb:.3f} s, median {lm:.3f} s; peak RSS {rss:.0f} MiB "
            f"({rss / f64_mb:.2f}x the f64 data; {(rss - base_mb) / f64_mb:.2f}x above the baseline)\n"
            f"  pandas.{what}: best {pb:.3f} s, median {pm:.3f} s\n"
            f"  speed-up (best/best): {pb / lb:.1f}x"
        )


if __name__ == "__main__":
    main()
