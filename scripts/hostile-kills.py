#!/usr/bin/env python3
"""A report killed with SIGKILL at random moments (issue 18, "Done when"): after
each kill the report folder is one whole report, the old or the new (every file
its manifest.json lists, with that SHA-256, and nothing else), and the next run
succeeds with no cleanup and leaves no temporary sibling.

Usage: LOADERCAL_BIN=target/release/loadercal python3 scripts/hostile-kills.py
       [--campaign data/demo/campaign.toml] [--kills 30] [--min 0.05] [--max 1.5]
       [--seed 1]
Standard library only. The delays are drawn uniformly in [min, max] s from the
seed, so a run is repeatable. Prints one line per kill (the delay, which report
was left: the run date of its manifest) and exits 1 on the first broken folder.
"""
import argparse
import hashlib
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def entries(folder):
    out = set()
    for base, dirs, files in os.walk(folder):
        rel = os.path.relpath(base, folder)
        for d in dirs:
            out.add(os.path.normpath(os.path.join(rel, d)) + "/")
        for f in files:
            out.add(os.path.normpath(os.path.join(rel, f)))
    return out


def whole(folder):
    """The run date of the whole report in `folder`, or the reason it is not whole."""
    try:
        with open(os.path.join(folder, "manifest.json"), "rb") as f:
            m = json.load(f)
    except (OSError, ValueError) as e:
        return None, f"no readable manifest.json: {e}"
    listed = {"manifest.json"}
    for f in m["files"]:
        p = os.path.join(folder, f["path"])
        if not os.path.isfile(p) or sha256(p) != f["sha256"]:
            return None, f"{f['path']} is missing or not the file the manifest lists"
        listed.add(os.path.normpath(f["path"]))
    for d in m["folders"]:
        listed.add(os.path.normpath(d) + "/")
    found = entries(folder)
    if found != listed:
        return None, f"not one whole report: extra {sorted(found - listed)[:5]}, missing {sorted(listed - found)[:5]}"
    return m["run_date_utc"], None


def main():
    a = argparse.ArgumentParser()
    a.add_argument("--campaign", default="data/demo/campaign.toml")
    a.add_argument("--kills", type=int, default=30)
    a.add_argument("--min", type=float, default=0.05)
    a.add_argument("--max", type=float, default=1.5)
    a.add_argument("--seed", type=int, default=1)
    args = a.parse_args()
    binary = os.environ.get("LOADERCAL_BIN", "target/release/loadercal")
    campaign = os.path.abspath(args.campaign)
    tmp = tempfile.mkdtemp(prefix="hostile-kills.")
    out = os.path.join(tmp, "report")

    def cmd(epoch):
        env = dict(os.environ, SOURCE_DATE_EPOCH=str(epoch))
        return [binary, "-q", "report", campaign, "--out", out], env

    def full_run(epoch):
        c, env = cmd(epoch)
        t0 = time.monotonic()
        p = subprocess.run(c, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        return p.returncode, time.monotonic() - t0, p.stderr.decode(errors="replace")

    code, secs, err = full_run(1)
    print(f"first run: exit {code} in {secs:.2f} s")
    if code not in (0, 1):
        print(err, file=sys.stderr)
        return 1
    rng = random.Random(args.seed)
    left = {}
    for i in range(args.kills):
        delay = rng.uniform(args.min, args.max)
        c, env = cmd(1000 + i)
        p = subprocess.Popen(c, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(delay)
        finished = p.poll() is not None
        if not finished:
            p.send_signal(signal.SIGKILL)
        p.wait()
        date, why = whole(out)
        state = "finished before the kill" if finished else "killed"
        if why:
            print(f"kill {i + 1}: {state} after {delay:.3f} s: BROKEN: {why}")
            return 1
        new = date != "1970-01-01T00:00:01Z" and date == time.strftime(
            "%Y-%m-%dT%H:%M:%SZ", time.gmtime(1000 + i))
        left[date] = left.get(date, 0) + 1
        print(f"kill {i + 1}: {state} after {delay:.3f} s: whole, {'the new' if new else 'an old'} report ({date})")
    code2, secs2, err2 = full_run(2_000_000_000)
    date, why = whole(out)
    stray = [e for e in os.listdir(tmp) if e != "report"]
    print(f"next run: exit {code2} in {secs2:.2f} s; {'whole' if not why else why}; "
          f"siblings left: {stray}")
    shutil.rmtree(tmp)
    ok = code2 == code and not why and not stray and date == "2033-05-18T03:33:20Z"
    print(f"{args.kills} kills in [{args.min}, {args.max}] s: reports left {left}; {'OK' if ok else 'FAILED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
