"""Per-sample cost of every scene in scenes/ and of the 10^7-point dragon scene (benchmarks/dragon-
scale), for several renderer builds and flags in one run: samples evaluated and skipped, point
queries, candidates and kernel evaluations, render seconds, core nanoseconds per evaluated sample.

Usage: /usr/bin/python3 benchmarks/per_sample.py OUT NAME=CVG_RENDER[:FLAGS] ... [--reps N]
                                                  [--size S] [--dragon PATH.yaml]
Each configuration renders each scene N times, interleaved configuration by configuration (the
machine is shared: the minimum render time over the repetitions is reported), at the scene's own
size or S x S. Writes OUT/per-sample.md, OUT/per-sample.csv and the stats JSON of every run, and
checks that all configurations give the same image of each scene (idiff, exact)."""
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from report_common import machine, table, write_csv  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    args = sys.argv[1:]
    reps, size, dragon = 3, None, None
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
    rows = []
    for scene in scenes:
        label = os.path.splitext(os.path.basename(scene))[0]
        best = {}
        for rep in range(reps):
            for name, exe, flags in configs:
                stem = os.path.join(out, f"{label}-{name}")
                cmd = [exe, scene, "-o", stem + ".exr", "--stats", stem + ".json", "--quiet"] + flags
                if size:
                    cmd += ["--width", str(size), "--height", str(size)]
                subprocess.run(cmd, check=True)
                with open(stem + ".json") as f:
                    s = json.load(f)
                if name not in best or s["timings"]["render_seconds"] < best[name]["timings"]["render_seconds"]:
                    best[name] = s
        reference = os.path.join(out, f"{label}-{configs[0][0]}.exr")
        for name, _, _ in configs:
            s = best[name]
            w, t = s["work"], s["timings"]
            same = subprocess.run(["idiff", "-fail", "0", "-warn", "0", reference,
                                   os.path.join(out, f"{label}-{name}.exr")],
                                  capture_output=True).returncode == 0
            rows.append({
                "scene": label, "config": name,
                "size": f"{s['render']['width']}x{s['render']['height']}",
                "samples": w["samples_evaluated"], "skipped": w["samples_skipped"],
                "point_queries": w["point_queries"], "swept": w.get("swept_point_queries", 0),
                "candidates": w["candidates_tested"], "kernel_evals": w["kernel_evaluations"],
                "render_s": t["render_seconds"], "setup_s": t.get("ray_setup_seconds", 0.0),
                "ns_per_sample": t["render_seconds"] * s["threads"] * 1e9 / max(1, w["samples_evaluated"]),
                "same_image": same, "peak_mb": s["peak_memory_bytes"] / 1e6,
            })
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
               ("image = first", "same_image"), ("peak MB", "peak_mb")]
    text = (f"# Per-sample cost, {len(configs)} builds, best of {reps} interleaved runs\n\n"
            f"Machine: {machine()}. Configurations: "
            + "; ".join(f"`{n}` = {os.path.relpath(e, ROOT)} {' '.join(fl)}" for n, e, fl in configs)
            + ".\n\n" + table(rows, columns) + "\n")
    with open(os.path.join(out, "per-sample.md"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
