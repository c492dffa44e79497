#!/usr/bin/env python3
"""The per-rank table of benchmarks/mpi-scale and the projection to larger clouds and machines.

Reads single-TAG.json / time-single-TAG.txt (one process) and ranksN-TAG.json /
time-ranksN-TAG.txt (mpirun -np N) from --dir. Prints, as Markdown:
1. per rank: points held (own, ghost), peak memory against the single process's / N, the
   seconds of each stage, bytes sent, samples;
2. per N: the largest peak against the target (single / N + 10 %), the slowest rank's render
   against the single process's, the render imbalance (max / mean), the compositing bytes of a
   rank against 2 x image x (1 - 1/N), and the image against the single process's (max |delta|);
3. the projection (model in the printed text).
"""
import argparse
import json
import math
import os
import re
import subprocess


def peak_kb(path):
    with open(path) as f:
        m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", f.read())
    return int(m.group(1)) if m else None


def wall(path):
    with open(path) as f:
        m = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", f.read())
    parts = [float(p) for p in m.group(1).split(":")]
    return sum(p * 60 ** i for i, p in enumerate(reversed(parts)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dir", required=True)
    ap.add_argument("--tag", required=True)
    ap.add_argument("--ranks", nargs="+", type=int, required=True)
    ap.add_argument("--diff", help="pbvo-image-diff, to compare the images")
    a = ap.parse_args()
    d = a.dir
    single = json.load(open(os.path.join(d, f"single-{a.tag}.json")))
    single_peak = peak_kb(os.path.join(d, f"time-single-{a.tag}.txt")) * 1024
    single_render = single["timings"]["render_seconds"]
    width, height = single["render"]["width"], single["render"]["height"]
    image_bytes = width * height * 4 * 4  # float RGBA
    print(f"Single process, 1 thread: peak {single_peak / 1e9:.3f} GB, render {single_render:.2f} s, "
          f"wall {wall(os.path.join(d, f'time-single-{a.tag}.txt')):.1f} s, "
          f"samples {single['work']['samples_evaluated']:.4g}\n")
    print("| N | rank | own points | ghost points | peak GB | peak / (single/N) | plan s | exchange s "
          "| load s | render s | composite s | exchange MB sent | composite MB sent | samples |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    summary = []
    runs = {}
    for n in a.ranks:
        j = json.load(open(os.path.join(d, f"ranks{n}-{a.tag}.json")))
        runs[n] = j
        ranks = j["distributed"]["per_rank"]
        for r in ranks:
            print(f"| {n} | {r['rank']} | {r['points_own']:.0f} | {r['points_ghost']:.0f} | "
                  f"{r['peak_memory_bytes'] / 1e9:.3f} | {r['peak_memory_bytes'] / (single_peak / n):.3f} | "
                  f"{r['plan_seconds']:.2f} | {r['exchange_seconds']:.2f} | {r['load_seconds']:.2f} | "
                  f"{r['render_seconds']:.2f} | {r['composite_seconds']:.3f} | "
                  f"{r['exchange_bytes_sent'] / 1e6:.1f} | {r['composite_bytes_sent'] / 1e6:.3f} | "
                  f"{r['samples_evaluated']:.4g} |")
        peak = max(r["peak_memory_bytes"] for r in ranks)
        render = max(r["render_seconds"] for r in ranks)
        comp = max(r["composite_bytes_sent"] for r in ranks)
        diff = None
        if a.diff:
            out = subprocess.run([a.diff, os.path.join(d, f"single-{a.tag}.exr"),
                                  os.path.join(d, f"ranks{n}-{a.tag}.exr")],
                                 capture_output=True, text=True, check=True).stdout
            diff = json.loads(out)["max_abs"]
        summary.append((n, peak, render, j["distributed"]["render_imbalance"], comp, diff,
                        wall(os.path.join(d, f"time-ranks{n}-{a.tag}.txt"))))
    print("\n| N | largest rank peak GB | target: single/N + 10 % | met | slowest render / single "
          "render | render imbalance (max/mean) | composite bytes of a rank | 2 x image x (1 - 1/N) "
          "| image max abs delta | wall s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n, peak, render, imb, comp, diff, w in summary:
        target = single_peak / n * 1.1
        bound = 2 * image_bytes * (1 - 1 / n)
        print(f"| {n} | {peak / 1e9:.3f} | {target / 1e9:.3f} | {'yes' if peak <= target else 'no'} | "
              f"{render / single_render:.3f} | {imb:.3f} | {comp:.0f} | {bound:.0f} | "
              f"{diff if diff is not None else '-'} | {w:.1f} |")

    # The projection, from the 2-rank run (one rank per core, not oversubscribed) and the
    # largest run's imbalance and ghost share.
    base = runs[2] if 2 in runs else runs[max(runs)]
    nb = base["distributed"]["ranks"]
    rb = base["distributed"]["per_rank"]
    own = sum(r["points_own"] for r in rb)
    load_per_point = max((r["plan_seconds"] + r["exchange_seconds"] + r["load_seconds"]) /
                         max(1, r["points_own"] + r["points_ghost"]) for r in rb)
    sample_seconds = max(r["render_seconds"] / max(1, r["samples_evaluated"]) for r in rb)
    samples = sum(r["samples_evaluated"] for r in rb)
    bytes_per_point = max(r["peak_memory_bytes"] for r in rb) / (own / nb)
    big = runs[max(runs)]["distributed"]
    imbalance = big["render_imbalance"]
    ghost_share = sum(r["points_ghost"] for r in big["per_rank"]) / max(
        1, sum(r["points_own"] for r in big["per_rank"]))
    n_big = big["ranks"]
    bandwidth, latency = 10e9, 2e-6
    print(f"""
Projection. Measured here ({nb} ranks x 1 thread, one per core): load (plan + exchange + scene)
{load_per_point * 1e9:.0f} ns per held point, render {sample_seconds * 1e9:.0f} ns per lattice sample,
peak {bytes_per_point:.1f} bytes per own point (fixed costs included); at {n_big} ranks: render
imbalance {imbalance:.2f}, ghosts {ghost_share * 100:.2f} % of own points. Model for P points on M nodes
like this one (2 cores, 24 GiB), 2 ranks of 1 thread per node (R = 2M ranks):
- load = {load_per_point * 1e9:.0f} ns x (P/R) x (1 + g), g = {ghost_share:.4f} x (R/{n_big})^(1/3)
  (ghost shells grow with the bricks' surface per volume);
- render = {sample_seconds * 1e9:.0f} ns x S/R x {imbalance:.2f}, with S = {samples:.3g} samples for a
  {width}x{height} image: a cloud sampled from the same surface with the same points per ball has
  radii, lattice step and shell thickness shrinking together, so S does not grow with P (stated
  assumption, not measured beyond 10^8);
- composite (direct send) = image x (1 - 1/R) / B + R x latency + image / R / B, B = 10 GB/s and
  latency 2 us per message (an InfiniBand-class network: assumed, not measured here);
- memory per node = 2 x {bytes_per_point:.1f} x P/R bytes (must stay below 24 GiB).
""")
    print("| points | nodes | ranks | load s | render s | composite ms | total s | GB per node | fits |")
    print("|---|---|---|---|---|---|---|---|---|")
    for p in (1e9, 1e10):
        for m in (16, 32, 64, 128, 256):
            r = 2 * m
            g = ghost_share * (r / n_big) ** (1 / 3)
            load = load_per_point * p / r * (1 + g)
            render = sample_seconds * samples / r * imbalance
            comp = image_bytes * (1 - 1 / r) / bandwidth + r * latency + image_bytes / r / bandwidth
            mem = 2 * bytes_per_point * p / r
            print(f"| {p:.0e} | {m} | {r} | {load:.1f} | {render:.2f} | {comp * 1e3:.2f} | "
                  f"{load + render + comp:.1f} | {mem / 1e9:.2f} | {'yes' if mem < 24 * 2**30 else 'no'} |")


if __name__ == "__main__":
    main()
