#!/usr/bin/python3
"""The scaling section of benchmarks/run: every structure on clouds of 10^4 to 10^8 points sampled
from the CGAL demo dragon mesh at a constant number of influencers (pbvo-make-cloud --kind mesh,
radius from the sampling density, about 13 points per ball), each rendered by its own cvg-render
process (benchmarks/scenes/dragon.yaml, DVR with shading) so that the peak RSS is the process's own.

Writes OUT/scaling.json (rows: load s, build s, bytes per point of the point set, of the index and
of the process's peak RSS, ns of core time per evaluated sample, render s) for report.py.

Samples along camera rays meet fewer influencers as n grows (the 64³ occupancy grid's cells are
fixed while the radii shrink), so each row also times pbvo-probe on 10^5 queries jittered within
one radius of random points, in random order: a constant number of influencers per query at every
n, and no ray coherence to hide the memory traffic of a large cloud.

A structure is not run at a size when its run at the previous size projects beyond the budget
(load, build and peak RSS linear in n, the render 1.5 times longer: time over RUN_BUDGET_S or
peak RSS over 0.8 of this machine's memory); the row says so with the projection. Brute force, whose cost is n per sample, runs at 10^4 points only.

Usage: scaling.py OUT BUILD MODE   (MODE: quick | standard | full)"""
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# (sizes, image edge in pixels) per mode; 10^8 only in --full (about 2.5 GB of point storage).
MODES = {"quick": ([10**4, 10**5], 64),
         "standard": ([10**4, 10**5, 10**6], 512),
         "full": ([10**4, 10**5, 10**6, 10**7, 10**8], 512)}
RUN_BUDGET_S = 600
BRUTE_MAX_POINTS = 10**4


def memory_bytes():
    for line in open("/proc/meminfo"):
        if line.startswith("MemTotal"):
            return int(line.split()[1]) * 1024
    return 0


def cloud(build, cache, n):
    """The dragon cloud of n points, generated once into the ignored results folder."""
    path = os.path.join(cache, f"dragon-{n}.ply")
    if not os.path.exists(path):
        mesh = os.path.join(ROOT, "data", "cgal", "meshes", "ChineseDragon-10kv.off")
        subprocess.run([os.path.join(build, "benchmarks", "pbvo-make-cloud"), "cloud", "--kind", "mesh",
                        "--mesh", mesh, "--n", str(n), "--seed", "1", "-o", path + ".part"], check=True)
        os.replace(path + ".part", path)
    return path


def scene(out, cloud_path, structure):
    """benchmarks/scenes/dragon.yaml with the cloud and the structure filled in."""
    text = open(os.path.join(ROOT, "benchmarks", "scenes", "dragon.yaml")).read()
    text = text.replace("data_path: [../../results/scale]", f"data_path: [{os.path.dirname(cloud_path)}]")
    text = text.replace("file: CLOUD", f"file: {os.path.basename(cloud_path)}\n    index: \"{structure}\"")
    path = os.path.join(out, "scaling-scene.yaml")
    open(path, "w").write(text)
    return path


def run(build, out, cloud_path, n, structure, size):
    stats = os.path.join(out, "scaling-stats.json")
    if os.path.exists(stats):
        os.remove(stats)
    cmd = [os.path.join(build, "tools", "cvg-render", "cvg-render"), scene(out, cloud_path, structure),
           "-o", os.path.join(out, "scaling-image.png"), "--width", str(size),
           "--height", str(size), "--stats", stats, "--quiet"]
    t = time.monotonic()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.monotonic() - t
    row = {"points": n, "structure": structure, "size": size, "wall_seconds": wall}
    if p.returncode != 0:
        row["error"] = (p.stderr.strip().splitlines() or [f"exit status {p.returncode}"])[-1]
        return row
    j = json.load(open(stats))
    tm, w, idx = j["timings"], j["work"], j["index"]["built"][0]
    samples = w["samples_evaluated"]
    row.update({
        "parameters": idx["parameters"],
        "load_seconds": tm["load_seconds"],
        "build_seconds": idx["build_seconds"],
        "render_seconds": tm["render_seconds"],
        "point_bytes_per_point": j["scene"]["files_loaded"][0]["bytes"] / n,
        "index_bytes_per_point": idx["bytes"] / n,
        "peak_rss_bytes_per_point": j["peak_memory_bytes"] / n,
        "peak_rss_bytes": j["peak_memory_bytes"],
        "samples": samples,
        "ns_per_sample": 1e9 * tm["render_seconds"] * j["threads"] / max(samples, 1),
        "candidates_per_sample": w["candidates_tested"] / max(samples, 1),
        "influences_per_sample": w["kernel_evaluations"] / max(samples, 1),
        "threads": j["threads"],
        "smallest_feature": j["render"]["smallest_feature"],
    })
    return row


PROBE_QUERIES = 100000


def queries(build, cache, cloud_path, n, radius):
    """PROBE_QUERIES positions within +-radius (a cube) of random points of the cloud."""
    path = os.path.join(cache, f"dragon-{n}-queries.csv")
    if not os.path.exists(path):
        subprocess.run([os.path.join(build, "benchmarks", "pbvo-make-cloud"), "queries", "--points", cloud_path,
                        "--n", str(PROBE_QUERIES), "--seed", "2", "--radius", repr(radius), "--jitter", "1",
                        "-o", path + ".part"], check=True, capture_output=True)
        os.replace(path + ".part", path)
    return path


def probe(build, out, cloud_path, query_path, structure, row):
    stats = os.path.join(out, "scaling-probe.json")
    p = subprocess.run([os.path.join(build, "tools", "pbvo-probe", "pbvo-probe"), "--points", cloud_path,
                        "--queries", query_path, "--index", structure, "--kernel", "wyvill", "--stats", stats,
                        "--out", os.path.join(out, "scaling-probe.csv"), "--quiet"], capture_output=True, text=True)
    if p.returncode != 0:
        row["probe_error"] = (p.stderr.strip().splitlines() or [f"exit status {p.returncode}"])[-1]
        return
    j = json.load(open(stats))
    w = j["work"]
    row.update({"probe_ns_per_query": 1e9 * j["timings"]["evaluate_seconds"] * j["threads"] / w["queries"],
                "probe_candidates_per_query": w["mean_candidates_per_query"],
                "probe_influences_per_query": w["mean_kernel_evaluations_per_query"]})


def main(out, build, mode):
    sizes, size = MODES[mode]
    structures = subprocess.run([os.path.join(build, "benchmarks", "pbvo-bench"), "--list-structures"],
                                capture_output=True, text=True, check=True).stdout.split()
    cache = os.path.join(ROOT, "results", "scale")
    os.makedirs(cache, exist_ok=True)
    limit = 0.8 * memory_bytes()
    rows, last = [], {}
    for n in sizes:
        path = cloud(build, cache, n)
        for s in structures:
            prev = last.get(s)
            skip = None
            if s == "brute" and n > BRUTE_MAX_POINTS:
                skip = f"not run: brute force tests all {n:,} points at every sample"
            elif prev and "error" in prev:
                skip = "not run: failed at the previous size"
            elif prev:
                grow = n / prev["points"]
                t = grow * (prev["build_seconds"] + prev["load_seconds"]) + prev["render_seconds"] * 1.5
                m = grow * prev["peak_rss_bytes"]
                if t > RUN_BUDGET_S:
                    skip = f"not run: projected {t:.0f} s from {prev['points']:,} points (budget {RUN_BUDGET_S} s)"
                elif m > limit:
                    skip = (f"not run: projected peak RSS {m / 2**30:.1f} GiB from {prev['points']:,} points "
                            f"(limit {limit / 2**30:.1f} GiB, 0.8 of this machine)")
            if skip:
                row = {"points": n, "structure": s, "size": size, "error": skip}
            else:
                print(f"  scaling: {n:,} points, {s}", file=sys.stderr, flush=True)
                row = run(build, out, path, n, s, size)
                if "error" not in row:
                    probe(build, out, path, queries(build, cache, path, n, row["smallest_feature"]), s, row)
            rows.append(row)
            last[s] = row
            json.dump(rows, open(os.path.join(out, "scaling.json"), "w"), indent=1)


if __name__ == "__main__":
    main(*sys.argv[1:4])
