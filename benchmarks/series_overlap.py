#!/usr/bin/python3
"""A time series' loads hidden behind its renders (issue 33): cvg-render loads snapshot k+1 on
another thread while frame k renders.

Makes SNAPSHOTS Gadget-layout snapshots of n^3 SPH particles (scripts/make_snapshot.py, once; kept
in results/series, which git ignores), the same seed with a growing displacement (structure
forming), and a scene whose gas object's file is snap_{frame:03d}.hdf5 (a 256² DVR of the SPH
density). Then, one process each:
  - the series as one movie (cvg-render -o frames/f_%03d.png): its loop's wall time and, per
    frame, how long the loop waited for the next scene (the stats' frames.series);
  - every snapshot alone (cvg-render of a scene naming it): its load (parse + load + index) and its
    render, each in a process of its own, nothing else running.
The hidden share of the loads is (sum of the alone loads and renders - the movie's loop) / the sum
of the alone loads: 1 when every load ran entirely behind a render, 0 when none did. Writes
OUT/series_overlap.json and prints a Markdown table.

  benchmarks/series_overlap.py OUT BUILD [--n 100] [--snapshots 20] [--size 256] [--threads T]

The loads can hide only in the cores the renders leave idle: a render on every core leaves almost
none (Scene::loadFrameInBackground takes only idle cores, so that the render does not slow
down). --threads T renders (and loads) on T threads, for a machine with cores to spare.
"""
import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GAS = ("type: points, radius: {from: SmoothingLength}, kernel: m4, blend: sph, support: h,\n"
       "        value: {from: Density}, density: {from: Density},\n"
       "        opacity: [[0.6, 0], [1.2, 0.05], [2.5, 0.3]],\n"
       "        color: [[0.6, 0.2, 0.3, 0.8], [1.2, 0.9, 0.6, 0.3], [2.5, 1, 1, 0.8]]")


def make_snapshots(folder, n, count):
    """snap_000.hdf5 ... with displacement 0.02 + 0.01 k, made once."""
    for k in range(count):
        path, part = f"{folder}/snap_{k:03d}.hdf5", f"{folder}/part.hdf5"
        if not os.path.exists(path):
            subprocess.run(["/usr/bin/python3", f"{ROOT}/scripts/make_snapshot.py", part,
                            "--n", str(n), "--layout", "gadget", "--seed", "1",
                            "--displacement", f"{0.02 + 0.01 * k:.3f}"], check=True,
                           stdout=subprocess.DEVNULL)
            os.replace(part, path)


def scene(folder, name, file, size, frames=0):
    text = (f"objects:\n  gas: {{file: '{file}', {GAS}}}\nscene: gas\n"
            f"camera: {{eye: [2.2, 1.6, 2.6], at: [0.5, 0.5, 0.5], up: [0, 1, 0], fov: 30, "
            f"width: {size}, height: {size}}}\nrender: {{step: 0.004}}\n")
    if frames:
        text += f"animation: {{frames: {frames}}}\n"
    path = f"{folder}/{name}"
    with open(path, "w") as f:
        f.write(text)
    return path


def render(cmd, stats, threads):
    r = subprocess.run(cmd + ["--quiet", "--stats", stats] +
                       (["--threads", str(threads)] if threads else []),
                       capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"series_overlap: {' '.join(cmd)} failed:\n{r.stderr[-2000:]}")
    with open(stats) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("build")
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--snapshots", type=int, default=20)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--threads", type=int, default=0, help="worker threads (0: all cores)")
    a = ap.parse_args()
    folder = f"{ROOT}/results/series/n{a.n}"
    os.makedirs(f"{folder}/frames", exist_ok=True)
    os.makedirs(a.out, exist_ok=True)
    make_snapshots(folder, a.n, a.snapshots)
    exe = f"{a.build}/tools/cvg-render/cvg-render"
    movie = render([exe, scene(folder, "series.yaml", "snap_{frame:03d}.hdf5", a.size, a.snapshots),
                    "-o", f"{folder}/frames/f_%03d.png"], f"{folder}/series.json", a.threads)
    frames = movie["frames"]
    alone = []
    for k in range(a.snapshots):
        t = render([exe, scene(folder, "alone.yaml", f"snap_{k:03d}.hdf5", a.size), "-o",
                    f"{folder}/alone.png"], f"{folder}/alone.json", a.threads)["timings"]
        alone.append({"frame": k, "load_seconds": t["parse_seconds"] + t["load_seconds"] +
                      t["index_build_seconds"], "render_seconds": t["render_seconds"]})
    loads = sum(x["load_seconds"] for x in alone[1:])  # frame 0 loads before the loop
    serial = loads + sum(x["render_seconds"] for x in alone)
    hidden = (serial - frames["seconds"]) / loads
    result = {"particles": a.n ** 3, "snapshots": a.snapshots, "size": a.size,
              "threads": a.threads or os.cpu_count(),
              "movie_loop_seconds": frames["seconds"], "series": frames["series"],
              "alone": alone, "serial_seconds": serial, "hidden_share_of_loads": hidden}
    with open(f"{a.out}/series_overlap{'-t' + str(a.threads) if a.threads else ''}.json",
              "w") as f:
        json.dump(result, f, indent=1)
    s = frames["series"]
    print(f"| {a.snapshots} snapshots of {a.n ** 3:,} particles, {a.size}², "
          f"{result['threads']} threads on {os.cpu_count()} cores | seconds |\n|---|---|")
    print(f"| alone: loads of frames 1..{a.snapshots - 1} (parse + load + index) | {loads:.2f} |")
    print(f"| alone: renders of all frames | {serial - loads:.2f} |")
    print(f"| movie: its frame loop (renders, writes, waits) | {frames['seconds']:.2f} |")
    print(f"| movie: renders / waits for the next scene | {frames['render_seconds']:.2f} / "
          f"{s['waited_seconds']:.2f} |")
    print(f"| hidden share of the alone loads, (serial - loop) / loads | {hidden:.0%} |")


if __name__ == "__main__":
    main()
