#!/usr/bin/python3
"""SPH particles at scale (issue 32's 10^7-particle targets): load, 512² DVR and 512² projection.

Makes a Gadget-layout snapshot of n^3 particles (scripts/make_snapshot.py --n N, once; kept in
results/sph, which git ignores) and the same particles as a binary PLY (x y z radius Density
Masses as floats), then measures, one process per run under GNU time:
  - the load alone (pbvo-probe with one query, its stats' load_seconds), HDF5 and PLY interleaved,
    three runs each;
  - a 512² DVR of the SPH density (M4, blend sph) from each file (cvg-render's render_seconds);
  - a 512² orthographic projection (render mode project) from the HDF5 file.
Writes OUT/sph_scale.json and prints a Markdown table.

  benchmarks/sph_scale.py OUT BUILD [--n 216] [--size 512]
"""
import argparse
import json
import os
import subprocess
import sys

import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GAS = ("kernel: m4, blend: sph, support: h, value: {from: Density}, density: {from: Density},\n"
       "        opacity: [[0.6, 0], [1.2, 0.05], [2.5, 0.3]],\n"
       "        color: [[0.6, 0.2, 0.3, 0.8], [1.2, 0.9, 0.6, 0.3], [2.5, 1, 1, 0.8]]")
SOURCES = {"hdf5": "radius: {from: SmoothingLength}",
           "ply": "radius: {from: radius}, mass: {from: Masses}"}


def make_inputs(folder, n):
    """The snapshot and its PLY twin, made once."""
    snap, ply = f"{folder}/snap-{n}.hdf5", f"{folder}/snap-{n}.ply"
    if not os.path.exists(snap):
        subprocess.run(["/usr/bin/python3", f"{ROOT}/scripts/make_snapshot.py", snap, "--n", str(n),
                        "--layout", "gadget"], check=True)
    if not os.path.exists(ply):
        with h5py.File(snap) as f:
            g = f["PartType0"]
            p = g["Coordinates"][:]
            names = ("x", "y", "z", "radius", "Density", "Masses")
            rec = np.zeros(len(p), dtype=[(k, "<f4") for k in names])
            rec["x"], rec["y"], rec["z"] = p[:, 0], p[:, 1], p[:, 2]
            rec["radius"], rec["Density"] = g["SmoothingLength"][:], g["Density"][:]
            rec["Masses"] = f["Header"].attrs["MassTable"][0]
        with open(ply + ".part", "wb") as out:
            out.write(f"ply\nformat binary_little_endian 1.0\nelement vertex {len(p)}\n".encode())
            for k in names:
                out.write(f"property float {k}\n".encode())
            out.write(b"end_header\n")
            out.write(rec.tobytes())
        os.replace(ply + ".part", ply)
    return {"hdf5": snap, "ply": ply}


def timed(cmd, stats):
    """Runs cmd under GNU time; its stats JSON's timings and its peak RSS in MB."""
    r = subprocess.run(["/usr/bin/time", "-f", "%M", *cmd], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"sph_scale: {' '.join(cmd)} failed:\n{r.stderr[-2000:]}")
    with open(stats) as f:
        timings = json.load(f)["timings"]
    return {**timings, "peak_rss_mb": int(r.stderr.strip().splitlines()[-1]) / 1024}


def scene(folder, fmt, path, mode, size):
    camera = ("{type: orthographic, eye: [0.5, 0.5, 3], at: [0.5, 0.5, 0.5], up: [0, 1, 0], "
              "view_height: 1" if mode == "project" else
              "{eye: [2.2, 1.6, 2.6], at: [0.5, 0.5, 0.5], up: [0, 1, 0], fov: 30")
    text = (f"objects:\n  gas: {{type: points, file: {os.path.basename(path)}, {SOURCES[fmt]},\n"
            f"        {GAS}}}\nscene: gas\ncamera: {camera}, width: {size}, height: {size}}}\n"
            f"render: {{mode: {mode}}}\n")
    name = f"{folder}/{fmt}-{mode}.yaml"
    with open(name, "w") as f:
        f.write(text)
    return name


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("build")
    ap.add_argument("--n", type=int, default=216)
    ap.add_argument("--size", type=int, default=512)
    a = ap.parse_args()
    folder = f"{ROOT}/results/sph"
    os.makedirs(folder, exist_ok=True)
    os.makedirs(a.out, exist_ok=True)
    files = make_inputs(folder, a.n)
    probe, render = f"{a.build}/tools/pbvo-probe/pbvo-probe", f"{a.build}/tools/cvg-render/cvg-render"
    with open(f"{folder}/q.csv", "w") as f:
        f.write("0.5,0.5,0.5\n")
    result = {"particles": a.n ** 3, "size": a.size, "load": {"hdf5": [], "ply": []}}
    flags = {"hdf5": ["--radius-from", "SmoothingLength"],
             "ply": ["--radius-from", "radius", "--mass-from", "Masses"]}
    for _ in range(3):
        for fmt in ("hdf5", "ply"):
            stats = f"{folder}/load-{fmt}.json"
            result["load"][fmt].append(timed(
                [probe, "--points", files[fmt], *flags[fmt], "--value-from", "Density",
                 "--density-from", "Density", "--kernel", "m4", "--blend", "sph", "--support", "h",
                 "--index", "brute", "--queries", f"{folder}/q.csv", "--out", os.devnull,
                 "--stats", stats], stats))
    for fmt, mode in (("hdf5", "dvr"), ("ply", "dvr"), ("hdf5", "project")):
        stats = f"{folder}/{fmt}-{mode}.json"
        result[f"{fmt}_{mode}"] = timed(
            [render, scene(folder, fmt, files[fmt], mode, a.size), "-o",
             f"{folder}/{fmt}-{mode}.png", "--quiet", "--stats", stats], stats)
    with open(f"{a.out}/sph_scale.json", "w") as f:
        json.dump(result, f, indent=1)
    median = lambda runs, key: sorted(r[key] for r in runs)[len(runs) // 2]
    print(f"| {a.n ** 3:,} particles | HDF5 | binary PLY |\n|---|---|---|")
    print(f"| load, pbvo-probe (median of 3) | {median(result['load']['hdf5'], 'load_seconds'):.2f} s "
          f"| {median(result['load']['ply'], 'load_seconds'):.2f} s |")
    print(f"| its peak RSS | {median(result['load']['hdf5'], 'peak_rss_mb'):.0f} MB "
          f"| {median(result['load']['ply'], 'peak_rss_mb'):.0f} MB |")
    for key, name in (("load_seconds", "load"), ("render_seconds", "render")):
        print(f"| {a.size}² DVR, cvg-render: {name} | {result['hdf5_dvr'][key]:.2f} s "
              f"| {result['ply_dvr'][key]:.2f} s |")
    print(f"| {a.size}² projection: render | {result['hdf5_project']['render_seconds']:.2f} s | — |")


if __name__ == "__main__":
    main()
