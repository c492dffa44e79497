#!/usr/bin/python3
"""The `auto` rule's table from a scaling run (OUT/scaling.json of benchmarks/run): per structure
and size, the index build in ns per point (wall) and the render cost per sample in ns (core),
rounded to three significant digits, as the C++ rows of lib/src/index/auto_rule.cpp and the
Markdown rows of docs/scene-format.md ("The `auto` table").

Usage: auto_table.py OUT"""
import json
import sys


def sig3(x):
    return float(f"{x:.3g}")


def num(x):
    return f"{x:.3g}".replace("e+0", "e").replace("e+", "e")


def main(out):
    rows = [r for r in json.load(open(f"{out}/scaling.json")) if "error" not in r]
    order = list(dict.fromkeys(r["structure"] for r in rows))
    table = [(s, r["points"], sig3(1e9 * r["build_seconds"] / r["points"]), sig3(r["ns_per_sample"]))
             for s in order for r in sorted(rows, key=lambda r: r["points"]) if r["structure"] == s]
    print("// C++ (lib/src/index/auto_rule.cpp)")
    for s, n, b, c in table:
        print(f'    {{"{s}", {num(n)}, {num(b)}, {num(c)}}},')
    print("\n<!-- Markdown (docs/scene-format.md) -->")
    print("| structure | points | build (ns per point) | ns per sample |\n|---|---|---|---|")
    for s, n, b, c in table:
        print(f"| {s} | {num(n)} | {num(b)} | {num(c)} |")


if __name__ == "__main__":
    main(sys.argv[1])
