#!/usr/bin/python3
"""Formats the pbvo-probe --stats files (docs/stats.md) of benchmarks/octree-table2 beside the
paper's Table 2."""
import json
import sys

from chen2005 import PAPER_T2, PMAX
from report_common import machine

# Per cloud: preprocessing s, speedup, height, MB, [min, max] points per leaf of the paper's rows.
PAPER = {w: dict(pre=[r[0] for r in rows], speedup=[r[2] for r in rows], height=[r[3] for r in rows],
                 mb=[r[4] for r in rows], leaf=[r[5] for r in rows])
         for w, rows in (("sphere", PAPER_T2["sphere-10000"]), ("ball", PAPER_T2["ball-10000"]),
                         ("bunny", PAPER_T2["bunny"]))}
TITLES = {"sphere": "10000 random points on a spherical surface (r = 0.1, unit sphere)",
          "ball": "10000 random points in a spherical volume (r = 0.1, unit sphere)",
          "bunny": "Stanford bunny, 35947 points (r from confidence, [0.002, 0.006])"}


def main(out):
    print(f"Machine: {machine()}\n")
    for w in ["sphere", "ball", "bunny"]:
        brute = json.load(open(f"{out}/{w}-brute.json"))
        count, tb = brute["work"]["queries"], brute["timings"]["evaluate_seconds"]
        print(f"### {TITLES[w]}\n")
        print(f"Brute force: {count} field evaluations in {tb:.3f} s "
              f"({brute['work']['mean_candidates_per_query']:.0f} candidates per query). Paper: cells are ours | "
              "paper.\n")
        print("| p_max | " + " | ".join(str(p) for p in PMAX) + " |")
        print("|---|" + "---|" * len(PMAX))
        rows = {k: [] for k in ["pre", "query", "speed_eval", "speed", "height", "mb", "leaf", "cand"]}
        for i, p in enumerate(PMAX):
            s = json.load(open(f"{out}/{w}-p{p}.json"))
            ix, evaluate = s["index"]["built"][0], s["timings"]["evaluate_seconds"]
            pp = PAPER[w]
            rows["pre"].append(f"{ix['build_seconds']:.3f} \\| {pp['pre'][i]}")
            rows["query"].append(f"{evaluate:.3f}")
            rows["speed_eval"].append(f"{tb / evaluate:.1f}")
            rows["speed"].append(f"{tb / (ix['build_seconds'] + evaluate):.1f} \\| {pp['speedup'][i]}")
            rows["height"].append(f"{ix['height']} \\| {pp['height'][i]}")
            rows["mb"].append(f"{ix['megabytes']:.3f} \\| {pp['mb'][i]}")
            rows["leaf"].append(f"[{ix['min_points_per_leaf']},{ix['max_points_per_leaf']}] \\| {pp['leaf'][i]}")
            rows["cand"].append(f"{s['work']['mean_candidates_per_query']:.1f}")
        labels = {"pre": "preprocessing time (s)", "query": f"{count} evaluations (s)",
                  "speed_eval": "speedup brute/eval (ours only)",
                  "speed": "speedup brute/(pre + eval)", "height": "actual octree height",
                  "mb": "octree space (MB)", "leaf": "[min, max] points per leaf", "cand": "mean candidates / query"}
        for k in ["pre", "query", "speed_eval", "speed", "height", "mb", "leaf", "cand"]:
            print(f"| {labels[k]} | " + " | ".join(rows[k]) + " |")
        print()


if __name__ == "__main__":
    main(sys.argv[1])
