#!/usr/bin/env python3
"""The longest C++ functions of lib/, tools/ and python/, counted by Universal Ctags.

A function's length is end - line + 1 as ctags reports them (`--fields=+ne`: the line of its
name and of its closing brace), lambdas counted within the function that holds them.

  scripts/function_lengths.py [--top N] [--limit L]

prints the N longest (default 10). With --limit, exits 1 when a function is longer than L lines
without a comment `// long: <why>` on one of the three lines above its definition.
"""
import argparse
import os
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FOLDERS = ("lib", "tools", "python")


def functions(ctags):
    out = subprocess.run(
        [ctags, "-R", "--languages=C++", "--c++-kinds=f", "--fields=+ne", "-f", "-", *FOLDERS],
        cwd=ROOT, check=True, capture_output=True, text=True).stdout
    for row in out.splitlines():
        cols = row.split("\t")
        fields = dict(c.split(":", 1) for c in cols[3:] if ":" in c)
        if "line" not in fields or "end" not in fields:
            continue
        scope = fields.get("class", fields.get("namespace", ""))
        name = cols[0] if not scope or "__anon" in scope else f"{scope.split('::')[-1]}::{cols[0]}"
        line, end = int(fields["line"]), int(fields["end"])
        yield end - line + 1, cols[1], line, name


def justified(path, line):
    with open(os.path.join(ROOT, path), errors="replace") as f:
        lines = f.readlines()
    return any("// long:" in l for l in lines[max(0, line - 4):line - 1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--top", type=int, default=10)
    ap.add_argument("--limit", type=int)
    ap.add_argument("--ctags", default=shutil.which("ctags-universal") or "ctags")
    args = ap.parse_args()
    rows = sorted(functions(args.ctags), reverse=True)
    for n, path, line, name in rows[:args.top]:
        print(f"{n:5d}  {path}:{line}  {name}")
    if args.limit is None:
        return 0
    over = [r for r in rows if r[0] > args.limit and not justified(r[1], r[2])]
    for n, path, line, name in over:
        print(f"{path}:{line}: {name} has {n} lines (over {args.limit}) and no '// long:' reason")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
