#!/usr/bin/env python3
"""Size and repetition metrics of `src/` (issue 16's "Done when"), standard library only.

Run from anywhere: `python3 scripts/metrics.py` (add `--json` for a machine-readable
summary, `--root DIR` for another checkout). Everything is counted WITHOUT the
`#[cfg(test)]` items (modules and functions), which are cut out of each file first:

- file length: physical lines (blank and comment lines included) of what is left;
  the largest file, the median, and every file over 700 lines;
- functions: every `fn` with a body (nested ones and methods included), from the
  line of `fn` to its closing brace; every one over 120 lines;
- commands: the length of every file under `src/cmd/` (the same count), each one
  over 150 lines listed (issue 16: a command is Args -> checked plan -> stage ->
  export -> exit code, "~150 lines at most"); reported, not part of the exit status;
- repeated runs: a "place" is a maximal stretch of a file whose lines belong to a
  run of 6 or more consecutive significant lines that stands, identical, somewhere
  else in `src/` (another file or elsewhere in the same file). Significant lines:
  white space folded; blank lines, comments, lone punctuation (`}`, `});`, ...) and
  `use` lines are passed over (the rules of the `duplicates` tool, identical runs
  only, not runs of the same shape).

The lexer knows Rust's comments (nested block comments), strings, raw strings, byte
strings, char literals and lifetimes, so braces inside them are not counted.
Exit status 0; 1 when a target of issue 16 is missed (largest file > 700, a function
> 120, median outside 150-300, more than 5 repeated places), so CI could gate on it.
"""

import argparse
import json
import os
import re
import statistics
import sys

MAX_FILE = 700
MAX_FN = 120
MEDIAN_RANGE = (150, 300)
RUN = 6
MAX_PLACES = 5
MAX_CMD = 150


def mask(src):
    """The source with the contents of comments, strings and chars blanked (newlines kept)."""
    out = list(src)
    i, n = 0, len(src)

    def blank(a, b):
        for k in range(a, b):
            if out[k] != "\n":
                out[k] = " "

    while i < n:
        c = src[i]
        if src.startswith("//", i):
            j = src.find("\n", i)
            j = n if j < 0 else j
            blank(i, j)
            i = j
        elif src.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if src.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif src.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            blank(i, j)
            i = j
        elif (m := re.compile(r'b?r(#*)"').match(src, i)) and (i == 0 or not (src[i - 1].isalnum() or src[i - 1] == "_")):
            close = '"' + m.group(1)
            j = src.find(close, m.end())
            j = n if j < 0 else j + len(close)
            blank(m.end() - 1, j)
            i = j
        elif c == '"' or (c == "b" and src.startswith('b"', i) and (i == 0 or not (src[i - 1].isalnum() or src[i - 1] == "_"))):
            j = i + (2 if c == "b" else 1)
            while j < n and src[j] != '"':
                j += 2 if src[j] == "\\" else 1
            blank(i + 1, j)
            i = j + 1
        elif c == "'":
            # a char literal ('x', '\n', '\u{1F600}', b'x') or a lifetime ('a)
            m = re.compile(r"'(\\(u\{[0-9a-fA-F]+\}|x[0-9a-fA-F]{2}|.)|[^\\'])'", re.S).match(src, i)
            if m:
                blank(i + 1, m.end() - 1)
                i = m.end()
            else:
                i += 1
        else:
            i += 1
    return "".join(out)


def match_brace(masked, open_at):
    depth = 0
    for k in range(open_at, len(masked)):
        if masked[k] == "{":
            depth += 1
        elif masked[k] == "}":
            depth -= 1
            if depth == 0:
                return k
    return len(masked) - 1


def item_end(masked, start):
    """End offset of the item starting at `start`: its matching brace, or its `;`."""
    for k in range(start, len(masked)):
        if masked[k] == "{":
            return match_brace(masked, k)
        if masked[k] == ";":
            return k
    return len(masked) - 1


CFG_TEST = re.compile(r"#\[cfg\(test\)\]")
PATH_ATTR = re.compile(r'#\[path\s*=\s*"([^"]+)"\]')


TEST_MOD = re.compile(r"\s*(?:#\[[^\]]*\]\s*)*(?:pub(?:\([a-z]+\))?\s+)?mod\s+([A-Za-z_][A-Za-z0-9_]*)\s*;")


def strip_tests(src):
    """(source kept, masked text of it, names of `mod x;` files that are test-only)."""
    masked = mask(src)
    cut, test_mods = [], []
    for m in CFG_TEST.finditer(masked):
        end = item_end(masked, m.end())
        cut.append((m.start(), end))
        if t := TEST_MOD.fullmatch(masked[m.end() : end + 1]):
            # `#[path = "x.rs"]` on the declaration: the file is x.rs beside this one
            at = PATH_ATTR.search(src[m.end() : end + 1])
            test_mods.append("path:" + at.group(1) if at else t.group(1))
    keep_src, keep_mask, last = [], [], 0
    for a, b in cut:
        if a < last:
            continue
        keep_src.append(src[last:a])
        keep_mask.append(masked[last:a])
        last = b + 1
    keep_src.append(src[last:])
    keep_mask.append(masked[last:])
    return "".join(keep_src), "".join(keep_mask), test_mods


def child_dir(path):
    """The folder of a file's `mod x;` children (Rust 2018 paths)."""
    base, name = os.path.split(path)
    if name in ("mod.rs", "lib.rs", "main.rs"):
        return base
    return os.path.join(base, name[:-3])


FN = re.compile(r"\bfn\s+([A-Za-z_][A-Za-z0-9_]*)")


def functions(masked):
    """(name, first line, line count) of every fn with a body."""
    line_of = [0] * (len(masked) + 1)
    line = 1
    for k, ch in enumerate(masked):
        line_of[k] = line
        if ch == "\n":
            line += 1
    line_of[len(masked)] = line
    found = []
    for m in FN.finditer(masked):
        depth = 0
        k = m.end()
        body = None
        while k < len(masked):
            ch = masked[k]
            if ch in "([<":
                depth += 1
            elif ch in ")]>":
                # `->` is not a closing angle bracket
                if not (ch == ">" and masked[k - 1] == "-"):
                    depth -= 1
            elif ch == ";" and depth <= 0:
                break
            elif ch == "{" and depth <= 0:
                body = k
                break
            k += 1
        if body is None:
            continue
        end = match_brace(masked, body)
        first, last = line_of[m.start()], line_of[end]
        found.append((m.group(1), first, last - first + 1))
    return found


PUNCT = re.compile(r"^[\s{}()\[\];,.:?&|=>-]*$")


def significant(lines):
    """[(line number, folded text)] of the lines that count for repetition."""
    out = []
    for no, text in lines:
        t = " ".join(text.split())
        if not t or PUNCT.match(t):
            continue
        if t.startswith(("use ", "pub use ", "pub(crate) use ", "mod ", "pub mod ")):
            continue
        out.append((no, t))
    return out


def repeated_places(files):
    """Maximal stretches of a file inside a >= RUN-line run found elsewhere."""
    windows = {}
    sig = {}
    for path, (src, masked) in files.items():
        # comments are blanked in the masked text; strings are kept from the source
        lines = []
        for no, (s, mk) in enumerate(zip(src.split("\n"), masked.split("\n")), 1):
            if not mk.strip():
                continue
            # drop a trailing comment, keep string contents
            cut = len(mk.rstrip())
            lines.append((no, s[:cut]))
        sig[path] = significant(lines)
        seq = sig[path]
        for k in range(len(seq) - RUN + 1):
            key = tuple(t for _, t in seq[k : k + RUN])
            windows.setdefault(key, []).append((path, k))
    covered = {}
    for key, where in windows.items():
        if len(where) < 2:
            continue
        for path, k in where:
            s = covered.setdefault(path, set())
            s.update(range(k, k + RUN))
    places = []
    for path, idx in sorted(covered.items()):
        seq = sig[path]
        run = []
        for k in sorted(idx):
            if run and k != run[-1] + 1:
                places.append((path, seq[run[0]][0], seq[run[-1]][0]))
                run = []
            run.append(k)
        if run:
            places.append((path, seq[run[0]][0], seq[run[-1]][0]))
    return places


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--root", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    ap.add_argument("--json", action="store_true", help="print a JSON summary")
    args = ap.parse_args()
    root = os.path.abspath(args.root)
    files = {}
    for base, _, names in os.walk(os.path.join(root, "src")):
        for name in names:
            if name.endswith(".rs"):
                path = os.path.join(base, name)
                with open(path, encoding="utf-8") as f:
                    files[os.path.relpath(path, root)] = strip_tests(f.read())
    # a file declared only as `#[cfg(test)] mod x;` is test code: left out whole
    test_files = set()
    for p, (_, _, mods) in files.items():
        for m in mods:
            if m.startswith("path:"):
                test_files.add(os.path.normpath(os.path.join(os.path.dirname(p), m[5:])))
                continue
            test_files.add(os.path.join(child_dir(p), m + ".rs"))
            test_files.add(os.path.join(child_dir(p), m, "mod.rs"))
    files = {p: (s, mk) for p, (s, mk, _) in files.items() if p not in test_files}
    sizes = {p: s.count("\n") + (0 if s.endswith("\n") else 1) for p, (s, _) in files.items()}
    long_fns = []
    for p, (_, mk) in files.items():
        for name, first, count in functions(mk):
            if count > MAX_FN:
                long_fns.append((count, p, first, name))
    long_fns.sort(reverse=True)
    places = repeated_places(files)
    largest = max(sizes.items(), key=lambda kv: kv[1])
    median = statistics.median(sizes.values())
    over = sorted(((n, p) for p, n in sizes.items() if n > MAX_FILE), reverse=True)
    cmd_dir = os.path.join("src", "cmd") + os.sep
    cmds = sorted(((n, p) for p, n in sizes.items() if p.startswith(cmd_dir)), reverse=True)
    cmds_over = [(n, p) for n, p in cmds if n > MAX_CMD]
    ok = (
        largest[1] <= MAX_FILE
        and not long_fns
        and MEDIAN_RANGE[0] <= median <= MEDIAN_RANGE[1]
        and len(places) <= MAX_PLACES
    )
    if args.json:
        print(json.dumps({
            "files": len(sizes),
            "lines": sum(sizes.values()),
            "largest_file": {"path": largest[0], "lines": largest[1]},
            "files_over_700": [{"path": p, "lines": n} for n, p in over],
            "median_file_lines": median,
            "cmd_files": [{"path": p, "lines": n} for n, p in cmds],
            "cmd_files_over_150": [{"path": p, "lines": n} for n, p in cmds_over],
            "functions_over_120": [{"path": p, "line": l, "name": f, "lines": n} for n, p, l, f in long_fns],
            "repeated_places": [{"path": p, "first_line": a, "last_line": b} for p, a, b in places],
            "targets_met": ok,
        }, indent=2))
    else:
        print(f"src/ without #[cfg(test)] items: {len(sizes)} files, {sum(sizes.values())} lines")
        print(f"largest file: {largest[0]} {largest[1]} lines (target <= {MAX_FILE})")
        print(f"median file: {median:g} lines (target {MEDIAN_RANGE[0]}-{MEDIAN_RANGE[1]})")
        print(f"files over {MAX_FILE} lines: {len(over)}")
        for n, p in over:
            print(f"  {n:5} {p}")
        print(f"src/cmd/ files: {len(cmds)}, over {MAX_CMD} lines: {len(cmds_over)} (issue 16: ~{MAX_CMD} at most; not in the exit status)")
        for n, p in cmds:
            print(f"  {n:5} {p}{'  over' if n > MAX_CMD else ''}")
        print(f"functions over {MAX_FN} lines: {len(long_fns)} (target 0)")
        for n, p, l, f in long_fns:
            print(f"  {n:5} {p}:{l} {f}")
        print(f"places repeating a run of {RUN}+ identical lines found elsewhere in src/: {len(places)} (target <= {MAX_PLACES})")
        for p, a, b in places:
            print(f"  {p}:{a}-{b}")
        print("targets met" if ok else "targets not met")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
