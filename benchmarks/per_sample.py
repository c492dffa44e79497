"""Per-sample cost of every scene in scenes/ and of the 10^7-point dragon scene (benchmarks/dragon-
scale), for several renderer builds and flags in one run: samples evaluated and skipped, point
queries, candidates and kernel evaluations, render seconds, core nanoseconds per evaluated sample.

Usage: /usr/bin/python3 benchmarks/per_sample.py OUT NAME=CVG_RENDER[:FLAGS] ... [--reps N]
                                                  [--size S] [--dragon PATH.yaml] [--levels]
Each configuration renders each scene N times, interleaved configuration by configuration (the
machine is shared: the minimum render time over the repetitions is reported), at the scene's own
size or S x S, and once more in iso mode. Writes OUT/per-sample.md, OUT/per-sample.csv and the
stats JSON of every run. Each image is compared with the first configuration's: max |difference|
and RMSE over R, G, B, A of the float EXR and, in iso mode, over the depth Z of the pixels both
hit (with the count of pixels only one of them hits). With --levels the last configuration also
renders at each skipping level (cvg-render --skip none, boxes, occupancy), which splits its
skipped samples into those outside every box, in empty point cells and in zero-opacity volume
cells (every level must give the same image)."""
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from report_common import machine, table, write_csv  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def channel_stats(path):
    """Per-channel lines of `oiiotool --printstats` as {statistic: [values]}."""
    text = subprocess.run(["oiiotool", path, "--printstats"], capture_output=True, text=True,
                          check=True).stdout
    stats = {}
    for line in text.splitlines():
        line = line.strip()
        if line.startswith("Stats "):
            key, _, values = line[6:].partition(":")
            stats[key] = [float(v) for v in values.split("(")[0].split()]
    return stats


def image_difference(a, b):
    """Max |a - b| and RMSE over R, G, B, A; over Z (when both have it) the same for the pixels
    both hit (finite depth), and the count of pixels only one hits. oiiotool prints six decimals,
    so the differences are scaled by 2^40 first (float images: nothing finer than 2^-149)."""
    scale = 2.0 ** 40
    tmp = b + ".diff.exr"
    subprocess.run(["oiiotool", a, b, "--sub", "--abs", "--mulc", str(scale), "-o", tmp], check=True)
    d = channel_stats(tmp)
    subprocess.run(["oiiotool", tmp, "--powc", "2", "-o", tmp], check=True)
    sq = channel_stats(tmp)
    os.remove(tmp)
    n = len(d["Max"])
    rgba = range(min(4, n))
    out = {"max": max(d["Max"][c] for c in rgba) / scale,
           "rmse": (sum(sq["Avg"][c] for c in rgba) / len(rgba)) ** 0.5 / scale,
           "z_max": None, "z_rmse": None, "only_one_hits": 0}
    if n > 4:  # Z: inf - inf is NaN (both miss), x - inf is inf (one hits)
        out.update(z_max=d["Max"][4] / scale, z_rmse=sq["Avg"][4] ** 0.5 / scale,
                   only_one_hits=int(d["InfCount"][4]))
    return out


def main():
    args = sys.argv[1:]
    reps, size, dragon, levels = 3, None, None, False
    configs, out = [], None
    i = 0
    while i < len(args):
        a = args[i]
        if a == "--reps":
            reps, i = int(args[i + 1]), i + 2
        elif a == "--size":
            size, i = int(args[i + 1]), i + 2
        elif a == "--dragon":
            dragon, i = args[i + 1], i + 2
        elif a == "--levels":
            levels, i = True, i + 1
        elif out is None:
            out, i = a, i + 1
        else:
            name, spec = a.split("=", 1)
            exe, _, flags = spec.partition(":")
            configs.append((name, exe, flags.split() if flags else []))
            i += 1
    if out is None or not configs:
        sys.exit(__doc__)
    os.makedirs(out, exist_ok=True)
    scenes = sorted(os.path.join(ROOT, "scenes", f) for f in os.listdir(os.path.join(ROOT, "scenes"))
                    if f.endswith(".yaml"))
    if dragon:
        scenes.append(dragon)
    for made in ("skull.vdb", "ch2-skin.vdb", "ch2-masked.nii.gz"):
        if not os.path.exists(os.path.join(ROOT, "data", "extracted", made)):
            sys.exit(f"per_sample.py: scenes/ need data/extracted/{made}: run "
                     "scripts/render-figures first (it makes the files there)")
    rows, iso_rows = [], []
    for scene in scenes:
        label = os.path.splitext(os.path.basename(scene))[0]

        def run(name, exe, flags, suffix=""):
            stem = os.path.join(out, f"{label}-{name}{suffix}")
            cmd = [exe, scene, "-o", stem + ".exr", "--stats", stem + ".json", "--quiet"] + flags
            if size:
                cmd += ["--width", str(size), "--height", str(size)]
            subprocess.run(cmd, check=True)
            with open(stem + ".json") as f:
                return json.load(f)

        best = {}
        for rep in range(reps):
            for name, exe, flags in configs:
                s = run(name, exe, flags)
                if name not in best or s["timings"]["render_seconds"] < best[name]["timings"]["render_seconds"]:
                    best[name] = s
        # The last run of each configuration left its image; all runs of one build give the same.
        reference = os.path.join(out, f"{label}-{configs[0][0]}.exr")
        split = {}
        if levels:
            name, exe, flags = configs[-1]
            evaluated = {}
            for level in ("none", "boxes", "occupancy"):
                st = run(name, exe, flags + ["--skip", level], f"-skip-{level}")
                evaluated[level] = st["work"]["samples_evaluated"]
                d = image_difference(os.path.join(out, f"{label}-{name}.exr"),
                                     os.path.join(out, f"{label}-{name}-skip-{level}.exr"))
                if d["max"] != 0 or d["only_one_hits"]:
                    sys.exit(f"{label}: skipping level {level} changed the image")
            evaluated["value-ranges"] = best[name]["work"]["samples_evaluated"]
            split = {"by_box": evaluated["none"] - evaluated["boxes"],
                     "by_occupancy": evaluated["boxes"] - evaluated["occupancy"],
                     "by_value_range": evaluated["occupancy"] - evaluated["value-ranges"]}
        for name, _, _ in configs:
            s = best[name]
            w, t = s["work"], s["timings"]
            d = image_difference(reference, os.path.join(out, f"{label}-{name}.exr"))
            row = {
                "scene": label, "config": name,
                "size": f"{s['render']['width']}x{s['render']['height']}",
                "samples": w["samples_evaluated"], "skipped": w["samples_skipped"],
                "point_queries": w["point_queries"], "swept": w.get("swept_point_queries", 0),
                "candidates": w["candidates_tested"], "kernel_evals": w["kernel_evaluations"],
                "render_s": t["render_seconds"], "setup_s": t.get("ray_setup_seconds", 0.0),
                "ns_per_sample": t["render_seconds"] * s["threads"] * 1e9 / max(1, w["samples_evaluated"]),
                "max_diff": d["max"], "rmse": d["rmse"], "peak_mb": s["peak_memory_bytes"] / 1e6,
            }
            if name == configs[-1][0]:
                row.update(split)
            rows.append(row)
        for name, exe, flags in configs:
            run(name, exe, flags + ["--mode", "iso"], "-iso")
        for name, _, _ in configs:
            d = image_difference(os.path.join(out, f"{label}-{configs[0][0]}-iso.exr"),
                                 os.path.join(out, f"{label}-{name}-iso.exr"))
            iso_rows.append({"scene": label, "config": name, "max_diff": d["max"], "rmse": d["rmse"],
                             "z_max_diff": d["z_max"], "z_rmse": d["z_rmse"],
                             "only_one_hits": d["only_one_hits"]})
    write_csv(os.path.join(out, "per-sample.csv"), rows)
    base = {r["scene"]: r["render_s"] for r in rows if r["config"] == configs[0][0]}
    for r in rows:
        r["vs_first"] = r["render_s"] / base[r["scene"]]
    columns = [("scene", "scene"), ("build", "config"), ("size", "size"),
               ("samples evaluated", "samples"), ("skipped", "skipped"),
               ("point queries", "point_queries"), ("swept", "swept"),
               ("candidates", "candidates"), ("kernel evals", "kernel_evals"),
               ("render s", "render_s"), ("of which ray setup s", "setup_s"),
               ("core ns / sample", "ns_per_sample"), (f"vs {configs[0][0]}", "vs_first"),
               ("RGBA max diff", "max_diff"), ("RGBA RMSE", "rmse"), ("peak MB", "peak_mb")]
    if levels:
        columns[5:5] = [("skipped by box", "by_box"), ("by occupancy", "by_occupancy"),
                        ("by value range", "by_value_range")]
    iso_columns = [("scene", "scene"), ("build", "config"), ("RGBA max diff", "max_diff"),
                   ("RGBA RMSE", "rmse"), ("depth max diff", "z_max_diff"), ("depth RMSE", "z_rmse"),
                   ("pixels hit by one build only", "only_one_hits")]
    text = (f"# Per-sample cost, {len(configs)} builds, best of {reps} interleaved runs\n\n"
            f"Machine: {machine()}. Configurations: "
            + "; ".join(f"`{n}` = {os.path.relpath(e, ROOT)} {' '.join(fl)}" for n, e, fl in configs)
            + f". Differences are against `{configs[0][0]}`.\n\n" + table(rows, columns)
            + "\n\n## The same scenes in iso mode (one run each)\n\n" + table(iso_rows, iso_columns) + "\n")
    with open(os.path.join(out, "per-sample.md"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
