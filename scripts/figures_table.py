#!/usr/bin/python3
"""The table of scripts/render-figures: times and counters per figure from the cvg-render --stats
files (docs/stats.md). Needs benchmarks/ on the module path (report_common).

  figures_table.py STATS_FOLDER NAME...
"""
import json
import sys

from report_common import cpu


def main(folder, names):
    stats = {n: json.load(open(f"{folder}/{n}.json")) for n in names}
    first = stats[names[0]]
    r = first["render"]
    print(f"{r['width']} x {r['height']}, samples per pixel: {r['spp']}, threads: {first['threads']}, "
          f"on {cpu()}.\n")
    print("| scene | mode | step | load + index (s) | render (s) | samples evaluated | skipped | kernel evaluations | "
          "peak memory (MB) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n, j in stats.items():
        t, r, w = j["timings"], j["render"], j["work"]
        print(f"| {n} | {r['mode']} | {r['step']:g} | {t['load_seconds'] + t['index_build_seconds']:.2f} | "
              f"{t['render_seconds']:.2f} | {w['samples_evaluated']:,} | {w['samples_skipped']:,} | "
              f"{w['kernel_evaluations']:,} | {j['peak_memory_bytes'] / 1e6:.0f} |")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
