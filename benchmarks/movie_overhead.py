#!/usr/bin/python3
"""A movie's overhead over its frames (issue 33): the turntable of Color Plate II(c)
(scenes/turntable.yaml, 120 frames at 256²) as one cvg-render movie against 120 cvg-render runs,
one per frame with that frame's camera (--eye/--at/--up/--fov from the movie's stats), each
parsing, loading and indexing the scene again.

Target: movie wall time <= 1.1 x (the 120 single runs' render times + one load). Also checks that
every frame file of the movie equals its single run byte for byte. Writes OUT/movie_overhead.json
and prints a Markdown table.

  benchmarks/movie_overhead.py OUT BUILD [--frames 120] [--size 256]
"""
import argparse
import filecmp
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(cmd):
    start = time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"movie_overhead: {' '.join(cmd)} failed:\n{r.stderr[-2000:]}")
    return time.monotonic() - start


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("build")
    ap.add_argument("--frames", type=int, default=120)
    ap.add_argument("--size", type=int, default=256)
    a = ap.parse_args()
    folder = f"{ROOT}/results/movie"
    os.makedirs(f"{folder}/movie", exist_ok=True)
    os.makedirs(f"{folder}/single", exist_ok=True)
    os.makedirs(a.out, exist_ok=True)
    exe, scene = f"{a.build}/tools/cvg-render/cvg-render", f"{ROOT}/scenes/turntable.yaml"
    size = ["--width", str(a.size), "--height", str(a.size)]
    last = str(a.frames - 1)
    movie_seconds = run([exe, scene, "-o", f"{folder}/movie/f_%03d.png", "--quiet", *size,
                         "--frames", f"0:{last}", "--stats", f"{folder}/movie.json"])
    with open(f"{folder}/movie.json") as f:
        movie = json.load(f)
    vec = lambda v: ",".join(repr(x) for x in v)
    renders, loads, singles, same = [], [], [], 0
    for frame in movie["frames"]["rendered"]:
        c, k = frame["camera"], frame["frame"]
        png, stats = f"{folder}/single/f_{k:03d}.png", f"{folder}/single.json"
        singles.append(run([exe, f"{ROOT}/scenes/plate2c.yaml", "-o", png, "--quiet", *size,
                            "--eye", vec(c["eye"]), "--at", vec(c["at"]), "--up", vec(c["up"]),
                            "--fov", repr(c["fov"]), "--stats", stats]))
        with open(stats) as f:
            t = json.load(f)["timings"]
        renders.append(t["render_seconds"])
        loads.append(t["parse_seconds"] + t["load_seconds"] + t["index_build_seconds"])
        same += filecmp.cmp(png, f"{folder}/movie/f_{k:03d}.png", shallow=False)
    budget = sum(renders) + loads[0]
    result = {"frames": a.frames, "size": a.size, "movie_seconds": movie_seconds,
              "single_runs_seconds": sum(singles), "single_render_seconds": sum(renders),
              "one_load_seconds": loads[0], "ratio": movie_seconds / budget,
              "identical_frames": same}
    with open(f"{a.out}/movie_overhead.json", "w") as f:
        json.dump(result, f, indent=1)
    print(f"| {a.frames}-frame {a.size}² turntable of plate2c | seconds |\n|---|---|")
    print(f"| one movie (cvg-render -o f_%03d.png), wall | {movie_seconds:.2f} |")
    print(f"| {a.frames} single runs, wall | {sum(singles):.2f} |")
    print(f"| their render times, summed | {sum(renders):.2f} |")
    print(f"| one load (parse + load + index) | {loads[0]:.2f} |")
    print(f"| movie / (renders + one load) | {movie_seconds / budget:.3f} (target <= 1.1) |")
    print(f"| frames identical to their single runs | {same} of {len(singles)} |")


if __name__ == "__main__":
    main()
