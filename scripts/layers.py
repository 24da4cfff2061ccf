#!/usr/bin/env python3
"""Which module imports from a module later on the data's path (issue 16's "Done when").

Run from anywhere: `python3 scripts/layers.py` (`--root DIR` for another checkout).
Reads every `crate::<module>` path in `src/` (in `use` lines and in code, `use
crate::{a, b}` groups included), WITHOUT the `#[cfg(test)]` items (cut out as
`scripts/metrics.py` does), and checks them against the data path of the README:

    ingest (log) -> calibration (calibrate: the sensor fits, the calibrated samples
    in SI, their motion (rates, accelerations), then fit-dynamics on them) ->
    comparisons (analysis: poses and forces over logs, steady windows, validation,
    payload, ...) -> fleet -> reports (plot, then report)

- A module may import from its own stage and from earlier ones.
- Shared by every stage, so anyone may import them: math, units, limits, input,
  output, console, format, shortest, table, machine (the machine file) and model (the
  equations of poses and forces: no files, no stage's data).
- synth (the SYNTHETIC generator) stands beside the path: it may use the shared
  modules and the log writers' helpers; a stage may read its truth types (typed
  results, listed in TYPED below).
- Nothing outside `cmd/` and `cli.rs` imports from `cmd`; cli and cmd may import
  anything.

An import from a later stage is allowed only as a typed result named in TYPED
(module path prefix). Exit status 0 when there is no violation, 1 otherwise; every
violation is printed as `file: line: from -> to (crate::path)`.
"""

import argparse
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import metrics  # noqa: E402

SHARED = {"message", "math", "units", "limits", "input", "output", "console", "format", "shortest", "table", "machine", "model"}
RANK = {"log": 1, "calibrate": 2, "analysis": 3, "fleet": 4, "plot": 5, "report": 6}
# Modules whose stage is not their folder's: the still-window finder works on the
# channels (samples in SI) before any calibration or comparison and imports nothing
# but std, so calibrate (fit-masses' windows) may call it.
SUBRANK = {"analysis::steady": 1.5}
TOP = {"cli", "cmd", "lib", "main"}
# synth: beside the path (rank 0 for what it may import: shared modules, log helpers)
SYNTH_MAY = {"log"}
# Typed results a stage may read from a later stage or from synth (module path prefixes).
TYPED = [
    # the truths synth writes beside its logs, read back to score the estimates
    ("analysis", "crate::synth::cycles::CycleTruth"),
    ("analysis", "crate::synth::cycles::LoadingTruth"),
]

PATH = re.compile(r"\bcrate::")


def top_of(rel):
    parts = rel.split(os.sep)
    return parts[0][:-3] if len(parts) == 1 else parts[0]


def split_top(text):
    """Items of a `{...}` group's inside, split at top-level commas."""
    items, depth, cur = [], 0, ""
    for c in text:
        if c == "," and depth == 0:
            items.append(cur.strip())
            cur = ""
            continue
        depth += (c == "{") - (c == "}")
        cur += c
    items.append(cur.strip())
    return [i for i in items if i]


def paths(src, at):
    """Every full path (`crate::a::b::C`) written at `at` (just after `crate::`),
    `{...}` groups expanded."""
    m = re.compile(r"(?:[A-Za-z_]\w*::)*").match(src, at)
    prefix, i = m.group(0), m.end()
    if i < len(src) and src[i] == "{":
        depth, j = 0, i
        while j < len(src):
            depth += (src[j] == "{") - (src[j] == "}")
            if depth == 0:
                break
            j += 1
        out = []
        for item in split_top(src[i + 1 : j]):
            if item.startswith("{"):
                continue
            sub = prefix + item
            k = sub.find("{")
            if k >= 0:
                out.extend(prefix + item[: k - len(prefix)] + x for x in split_top(sub[k + 1 : sub.rfind("}")]))
            else:
                out.append(sub)
        return ["crate::" + o for o in out]
    name = re.compile(r"[A-Za-z_]\w*").match(src, i)
    return ["crate::" + prefix + (name.group(0) if name else "")]


def rank(module_path):
    """The stage rank of `a::b::...` (SUBRANK by the longest prefix, else RANK)."""
    for prefix, r in sorted(SUBRANK.items(), key=lambda kv: -len(kv[0])):
        if module_path == prefix or module_path.startswith(prefix + "::"):
            return r
    return RANK.get(module_path.split("::")[0])


def allowed(frm, to, full, frm_path):
    if to in SHARED:
        return True
    if to == frm and rank(full[len("crate::"):]) == rank(frm_path):
        return True
    if frm in TOP:
        return True
    if to in ("cmd", "cli", "lib", "main"):
        return False
    if frm == "synth":
        return to in SYNTH_MAY
    if any(frm == f and full.startswith(p) for f, p in TYPED):
        return True
    if to == "synth":
        return False
    fr, tr = rank(frm_path), rank(full[len("crate::"):])
    if fr is not None and tr is not None:
        return tr <= fr
    return False


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--root", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    args = ap.parse_args()
    root = os.path.abspath(args.root)
    files = {}
    for base, _, names in os.walk(os.path.join(root, "src")):
        for name in names:
            if name.endswith(".rs"):
                path = os.path.join(base, name)
                with open(path, encoding="utf-8") as f:
                    files[os.path.relpath(path, os.path.join(root, "src"))] = metrics.strip_tests(f.read())
    test_files = set()
    for p, (_, _, mods) in files.items():
        for m in mods:
            if m.startswith("path:"):
                test_files.add(os.path.normpath(os.path.join(os.path.dirname(p), m[5:])))
                continue
            test_files.add(os.path.join(metrics.child_dir(p), m + ".rs"))
            test_files.add(os.path.join(metrics.child_dir(p), m, "mod.rs"))
    bad = []
    for rel, (src, masked, _) in sorted(files.items()):
        if rel in test_files:
            continue
        frm = top_of(rel)
        frm_path = "::".join(x for x in rel[:-3].split(os.sep) if x != "mod")
        # paths in code (masked: not in comments or strings)
        for m in PATH.finditer(src):
            if masked[m.start()] == " " and src[m.start()] != " ":
                continue  # inside a comment or a string
            for full in paths(src, m.end()):
                to = full.split("::")[1].split(" ")[0]
                if not allowed(frm, to, full, frm_path):
                    line = src.count("\n", 0, m.start()) + 1
                    bad.append(f"src/{rel}: {line}: {frm} -> {to} ({full})")
    for b in bad:
        print(b)
    print(f"imports against the data path: {len(bad)}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
