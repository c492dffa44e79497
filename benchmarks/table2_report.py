#!/usr/bin/env python3
"""Formats the pbvo-probe --stats files of benchmarks/octree-table2 beside the paper's Table 2."""
import json
import os
import platform
import sys

PMAX = [1000, 500, 100, 50, 40, 30, 20, 10]
# Chen 2005, Table 2 (2 GHz Pentium 4): preprocessing s, height, MB, [min, max] points per leaf.
PAPER = {
    "sphere": dict(pre=[0.03, 0.03, 0.07, 0.14, 0.18, 0.33, 0.47, 0.55], height=[3, 3, 5, 7, 7, 7, 7, 7],
                   mb=[0.156, 0.156, 0.634, 1.701, 2.661, 5.620, 9.385, 11.518],
                   leaf=["[4,411]", "[4,411]", "[1,94]", "[1,50]", "[1,48]", "[1,48]", "[1,48]", "[1,48]"],
                   speedup=[15.90, 15.90, 70.18, 107.55, 120.96, 133.6, 143.19, 147.93]),
    "ball": dict(pre=[0.03, 0.04, 0.10, 0.24, 0.27, 0.51, 0.94, 1.07], height=[3, 4, 5, 6, 7, 7, 7, 7],
                 mb=[0.192, 0.312, 0.969, 3.207, 3.984, 8.948, 18.991, 22.877],
                 leaf=["[24,717]", "[24,498]", "[1,100]", "[1,50]", "[1,40]", "[1,32]", "[1,32]", "[1,32]"],
                 speedup=[12.33, 19.61, 62.57, 80.30, 89.14, 96.17, 108.76, 113.33]),
    "bunny": dict(pre=[0.24, 0.60, 4.27, 4.50, 4.53, 4.57, 4.56, 4.58], height=[5, 6, 7, 7, 7, 7, 7, 7],
                  mb=[2.064, 6.361, 65.181, 68.502, 69.039, 69.573, 70.052, 70.488],
                  leaf=["[2,999]", "[1,500]", "[1,375]", "[1,375]", "[1,375]", "[1,375]", "[1,375]", "[1,375]"],
                  speedup=[104.81, 213.51, 464.06, 500.87, 510.26, 517.74, 525.33, 533.92]),
}
TITLES = {"sphere": "10000 random points on a spherical surface (r = 0.1, unit sphere)",
          "ball": "10000 random points in a spherical volume (r = 0.1, unit sphere)",
          "bunny": "Stanford bunny, 35947 points (r from confidence, [0.002, 0.006])"}


def main(out):
    cpu = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    print(f"Machine: {cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}\n")
    for w in ["sphere", "ball", "bunny"]:
        brute = json.load(open(f"{out}/{w}-brute.json"))
        bq = brute["queries"]
        tb = bq["evaluate_seconds"]
        print(f"### {TITLES[w]}\n")
        print(f"Brute force: {bq['count']} field evaluations in {tb:.3f} s "
              f"({bq['mean_candidates']:.0f} candidates per query). Paper: cells are ours | paper.\n")
        print("| p_max | " + " | ".join(str(p) for p in PMAX) + " |")
        print("|---|" + "---|" * len(PMAX))
        rows = {k: [] for k in ["pre", "query", "speed_eval", "speed", "height", "mb", "leaf", "cand"]}
        for i, p in enumerate(PMAX):
            s = json.load(open(f"{out}/{w}-p{p}.json"))
            ix, q = s["index"], s["queries"]
            pp = PAPER[w]
            rows["pre"].append(f"{ix['build_seconds']:.3f} \\| {pp['pre'][i]}")
            rows["query"].append(f"{q['evaluate_seconds']:.3f}")
            rows["speed_eval"].append(f"{tb / q['evaluate_seconds']:.1f}")
            rows["speed"].append(f"{tb / (ix['build_seconds'] + q['evaluate_seconds']):.1f} \\| {pp['speedup'][i]}")
            rows["height"].append(f"{ix['height']} \\| {pp['height'][i]}")
            rows["mb"].append(f"{ix['megabytes']:.3f} \\| {pp['mb'][i]}")
            rows["leaf"].append(f"[{ix['min_points_per_leaf']},{ix['max_points_per_leaf']}] \\| {pp['leaf'][i]}")
            rows["cand"].append(f"{q['mean_candidates']:.1f}")
        labels = {"pre": "preprocessing time (s)", "query": f"{bq['count']} evaluations (s)",
                  "speed_eval": "speedup brute/eval (ours only)",
                  "speed": "speedup brute/(pre + eval)", "height": "actual octree height",
                  "mb": "octree space (MB)", "leaf": "[min, max] points per leaf", "cand": "mean candidates / query"}
        for k in ["pre", "query", "speed_eval", "speed", "height", "mb", "leaf", "cand"]:
            print(f"| {labels[k]} | " + " | ".join(rows[k]) + " |")
        print()


if __name__ == "__main__":
    main(sys.argv[1])
