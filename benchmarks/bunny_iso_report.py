#!/usr/bin/python3
"""Formats the cvg-render --stats files of benchmarks/bunny-iso-speedup: index build and render
times and counters per image size and structure, and the speedups of the octree over brute force.

  bunny_iso_report.py OUT
"""
import json
import os
import sys

SIZES = (128, 512)
INDEXES = ("octree", "brute")


def main(out):
    stats = {}
    for s in SIZES:
        for n in INDEXES:
            path = f"{out}/bunny-iso-{n}-{s}.json"
            if os.path.exists(path):
                stats[(n, s)] = json.load(open(path))
    print("| size | index | index build (s) | render (s) | build + render (s) | point queries | candidates tested | "
          "kernel evaluations |")
    print("|---|---|---|---|---|---|---|---|")
    for (n, s), j in stats.items():
        t, w = j["timings"], j["work"]
        print(f"| {s}² | {n} | {t['index_build_seconds']:.2f} | {t['render_seconds']:.2f} | "
              f"{t['index_build_seconds'] + t['render_seconds']:.2f} | {w['point_queries']:,} | "
              f"{w['candidates_tested']:,} | {w['kernel_evaluations']:,} |")
    for s in SIZES:
        if ("octree", s) in stats and ("brute", s) in stats:
            o, b = stats[("octree", s)]["timings"], stats[("brute", s)]["timings"]
            print(f"\nspeedup at {s}²: render {b['render_seconds'] / o['render_seconds']:.1f}x, brute / (octree build + "
                  f"render) {(b['index_build_seconds'] + b['render_seconds']) / (o['index_build_seconds'] + o['render_seconds']):.1f}x")


if __name__ == "__main__":
    main(sys.argv[1])
