#!/usr/bin/env python3
"""Writes the benchmark report (report.md, CSV tables, PNG plots) from the files benchmarks/run
leaves in its output folder: bench.json (pbvo-bench), micro.json (Google Benchmark), vtk.json."""
import csv
import json
import os
import platform
import sys

from chen2005 import PAPER_BRUTE, PAPER_T1, PAPER_T2, PMAX

OUT = sys.argv[1]
B = json.load(open(f"{OUT}/bench.json"))
MICRO = json.load(open(f"{OUT}/micro.json")) if os.path.exists(f"{OUT}/micro.json") else {"benchmarks": []}
VTK = json.load(open(f"{OUT}/vtk.json")) if os.path.exists(f"{OUT}/vtk.json") else {"missing": "not run"}
SECONDS = open(f"{OUT}/seconds.txt").read().strip() if os.path.exists(f"{OUT}/seconds.txt") else "?"


def cpu():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def memory_gib():
    try:
        for line in open("/proc/meminfo"):
            if line.startswith("MemTotal"):
                return f"{int(line.split()[1]) / 2**20:.0f} GiB"
    except OSError:
        pass
    return "?"


def fmt(x, digits=3):
    if isinstance(x, bool):
        return "yes" if x else "NO"
    if isinstance(x, int):
        return f"{x:,}"
    if isinstance(x, float):
        if x == 0:
            return "0"
        if abs(x) >= 1000:
            return f"{x:,.0f}"
        return f"{x:.{digits}g}"
    return str(x)


def table(rows, columns):
    """Markdown table of dict rows; columns: (header, key or function)."""
    lines = ["| " + " | ".join(h for h, _ in columns) + " |", "|" + "---|" * len(columns)]
    for r in rows:
        cells = []
        for _, k in columns:
            v = k(r) if callable(k) else r.get(k, "")
            cells.append(fmt(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_csv(name, rows):
    if not rows:
        return
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(f"{OUT}/{name}.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


md = []
md.append(f"# pbvo benchmark report ({B['mode']} run)\n")
md.append(f"Machine: {cpu()}, {os.cpu_count()} cores, {memory_gib()}, {platform.system()} {platform.release()}; "
          f"shared, so every ratio below comes from one run of both sides. Whole run: {SECONDS} s "
          f"(pbvo-bench {B['seconds']:.0f} s).\n")
md.append("## Workloads\n")
md.append(table(B["workloads"], [("workload", "name"), ("points", "points"), ("radius and placement", "note")]))
md.append(f"\nQueries: {B['query_set']}. Renders: a perspective camera on the domain's centre from +z at 2.2× its "
          "extent, fov 28°, step = r_min/2 (the default), DVR with opacity [[0, 0], [1, 0.5]] of V, iso-surfaces "
          "at O = 0.5; renders use both cores (TBB tiles). Where brute force renders at a smaller size than the "
          "structures, the table says so; every speedup compares equal work (the same size, the same rays).\n")

# ---------------------------------------------------------------- structures
idx = B.get("indexes", [])
write_csv("indexes", idx)
if idx:
    md.append("## Acceleration structures (exact, all behind one interface)\n")
    md.append("Single-thread time per query on the camera-ray query set, mean candidates tested against true "
              "influencers, memory of the structure, speedup per query over brute force, and the throughput ratio "
              "of 2 threads over 1.\n")
    for w in dict.fromkeys(r["workload"] for r in idx):
        rows = [r for r in idx if r["workload"] == w and "error" not in r]
        failed = [r for r in idx if r["workload"] == w and "error" in r]
        md.append(f"**{w}** ({rows[0]['points']:,} points, {rows[0]['queries']:,} queries)\n")
        md.append(table(rows, [("structure", "structure"), ("build (s)", "build_seconds"),
                               ("memory (MB)", lambda r: r["bytes"] / 1e6), ("µs / query", lambda r: 1e6 * r["seconds_per_query"]),
                               ("candidates", "mean_candidates"), ("influencers", "mean_influences"),
                               ("speedup", "speedup_per_query"), ("2 / 1 threads", "thread_scaling")]))
        for r in failed:
            md.append(f"\n{r['structure']}: not built — {r['error']}")
        md.append("")
    # index: auto
    fastest, cheapest = {}, {}
    for w in dict.fromkeys(r["workload"] for r in idx):
        rows = [r for r in idx if r["workload"] == w and r["structure"] != "brute" and "error" not in r]
        fastest[w] = min(rows, key=lambda r: r["seconds_per_query"])["structure"]
        cheapest[w] = min(rows, key=lambda r: r["build_seconds"] + 1e6 * r["seconds_per_query"])["structure"]
    md.append("Fastest structure per query: " + ", ".join(f"{w}: {s}" for w, s in fastest.items()) + ".\n")
    md.append("Cheapest for a build plus 10⁶ queries (about one 128² render): "
              + ", ".join(f"{w}: {s}" for w, s in cheapest.items()) + ".\n")
    md.append("`index: auto` (influence.hpp) follows the second list between the octree and the VDB grid: the VDB "
              "influence grid for 4096 to 500000 points whose radii span at most a factor 16, else the octree.\n")

# ---------------------------------------------------------------- scaling plot
try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    HAVE_PLT = True
except ImportError:
    HAVE_PLT = False
    md.append("(python3-matplotlib is missing: no plots)\n")

scal = [r for r in idx if r["workload"].startswith("ball-") and "error" not in r]
if HAVE_PLT and scal:
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for s in dict.fromkeys(r["structure"] for r in scal):
        pts = sorted((r["points"], 1e6 * r["seconds_per_query"]) for r in scal if r["structure"] == s)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=s)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("points (random ball, constant density for the scaled runs)")
    ax.set_ylabel("µs per query (1 thread)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(f"{OUT}/scaling.png", dpi=110)
    md.append("![query time against points](scaling.png)\n")

# ---------------------------------------------------------------- renders
ren = B.get("renders", [])
write_csv("renders", ren)
if ren:
    md.append("## Renders per structure\n")
    for (w, mode) in dict.fromkeys((r["workload"], r["mode"]) for r in ren):
        rows = [r for r in ren if r["workload"] == w and r["mode"] == mode]
        small, big = rows[0]["size_small"], next((r.get("size") for r in rows if r.get("size")), None)
        columns = [("structure", "structure"), ("index build (s)", "index_build_seconds"),
                   (f"render {small}² (s)", "render_seconds_small"), ("speedup (render)", "speedup_render"),
                   ("speedup (build + render)", "speedup_total"), ("image = brute force", "identical_to_brute")]
        if big != small:
            md.append(f"**{w}, {mode}** — speedups at {small}² against brute force at {small}²; "
                      f"the last column renders at {big}²\n")
            columns.append((f"render {big}² (s)", lambda r: "—" if r["structure"] == "brute" else r["render_seconds"]))
        else:
            md.append(f"**{w}, {mode}** — all at {small}², brute force included\n")
        md.append(table(rows, columns))
        md.append("")

# ---------------------------------------------------------------- Table 1
t1 = B.get("table1", [])
write_csv("table1", t1)
if t1:
    md.append("## Chen 2005 Table 1 beside ours\n")
    md.append(f"DVR of the random clouds; ours at {t1[0]['size']}², octree h_max = 7, p_max = 10 (paper rule). "
              "Cells: ours | paper (seconds; the paper's image size is not stated).\n")
    rows = []
    for r in t1:
        kind, n = r["workload"].split("-")
        p = PAPER_T1.get(kind, {}).get(int(n))
        rows.append({"cloud": f"{n} points {'on a sphere' if kind == 'sphere' else 'in a ball'}",
                     "brute": f"{r['brute_render_seconds']:.3g} \\| {p[0] if p else '—'}",
                     "build": f"{r['octree_build_seconds']:.3g} \\| {p[1] if p else '—'}",
                     "render": f"{r['octree_render_seconds']:.3g} \\| {p[2] if p else '—'}",
                     "speedup": f"{r['speedup']:.3g} \\| {p[3] if p else '—'}",
                     "same": r["identical"]})
    md.append(table(rows, [("cloud", "cloud"), ("brute force (s)", "brute"), ("octree build (s)", "build"),
                           ("octree render (s)", "render"), ("speedup", "speedup"), ("identical image", "same")]))
    md.append("")

# ---------------------------------------------------------------- Table 2
t2 = B.get("table2", [])
write_csv("table2", t2)
if t2:
    md.append("## Chen 2005 Table 2 beside ours\n")
    md.append("The octree with h_max = 7 and the paper's rule (prune=off); DVR for the random clouds, direct "
              "iso-surface rendering for the bunny, as in the paper. Cells: ours | paper; our renders at "
              f"{t2[0]['size']}², brute force at the same size.\n")
    for w in dict.fromkeys(r["workload"] for r in t2):
        rows = [r for r in t2 if r["workload"] == w]
        paper = dict(zip(PMAX, PAPER_T2.get(w, [])))
        cols = ["| row | " + " | ".join(str(r["pmax"]) for r in rows) + " |", "|---|" + "---|" * len(rows)]

        def line(label, ours, k):
            cells = []
            for r in rows:
                p = paper.get(r["pmax"])
                cells.append(f"{ours(r)} \\| {p[k] if p else '—'}")
            return f"| {label} | " + " | ".join(cells) + " |"
        cols.append(line("preprocessing (s)", lambda r: f"{r['preprocessing_seconds']:.3g}", 0))
        cols.append(line("render (s)", lambda r: f"{r['render_seconds']:.3g}", 1))
        cols.append(line("speedup brute / (pre + render)", lambda r: f"{r['speedup']:.3g}", 2))
        cols.append(line("actual octree height", lambda r: f"{r['height']}", 3))
        cols.append(line("octree space (MB)", lambda r: f"{r['megabytes']:.3g}", 4))
        cols.append(line("[min, max] points per leaf", lambda r: f"[{r['min_points_per_leaf']},{r['max_points_per_leaf']}]", 5))
        md.append(f"**{w}** (brute force: ours {rows[0]['brute_render_seconds']:.3g} s \\| paper "
                  f"{PAPER_BRUTE.get(w, '—')} s)\n")
        md.append("\n".join(cols))
        md.append("")
    if ren:
        md.append("Best structure per Table 2 workload (speedup over brute force, build + render, "
                  "same size):\n")
        for w in dict.fromkeys(r["workload"] for r in t2):
            mode = "iso" if w == "bunny" else "dvr"
            cand = [r for r in ren if r["workload"] == w and r["mode"] == mode and r["structure"] != "brute"]
            if cand:
                b = max(cand, key=lambda r: r["speedup_total"])
                c = max(cand, key=lambda r: r["speedup_render"])
                md.append(f"- {w} ({mode}, {b['size_small']}²): build + render **{b['structure']}** "
                          f"{b['speedup_total']:.1f}×; render only **{c['structure']}** {c['speedup_render']:.1f}×")
        md.append("")

# ---------------------------------------------------------------- error against time
err = B.get("error", [])
write_csv("error", err)
if err:
    md.append("## Error against run time (bunny, DVR)\n")
    md.append("Every approximate option against an exact reference render: the step sweep against step r/16, every "
              "other option against the exact render at the default step r/2 (so that each row shows its own "
              "error). Time = build (index or raster) + render. Error over RGBA in [0, 1].\n")
    md.append(table(err, [("option", "option"), ("setting", "value"), ("build (s)", "build_seconds"),
                          ("render (s)", "render_seconds"), ("total (s)", "seconds"), ("RMSE", lambda r: r.get("rmse", "—")),
                          ("PSNR (dB)", lambda r: r.get("psnr", "—")), ("max |Δ|", lambda r: r.get("max_abs", "—")),
                          ("kernel table error", lambda r: r.get("kernel_max_error", "—"))]))
    md.append("")
    if HAVE_PLT:
        fig, ax = plt.subplots(figsize=(7, 4.8))
        for opt, marker in (("step", "o"), ("raster", "s"), ("kernel table", "^"), ("early termination", "D"),
                            ("reference", "*")):
            pts = [r for r in err if r["option"] == opt and "rmse" in r]
            if not pts:
                continue
            ax.scatter([r["seconds"] for r in pts], [max(r["rmse"], 1e-9) for r in pts], marker=marker, label=opt)
            for r in pts:
                ax.annotate(r["value"], (r["seconds"], max(r["rmse"], 1e-9)), fontsize=6, xytext=(3, 2),
                            textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("build + render time (s)")
        ax.set_ylabel("RMSE against the exact render")
        ax.set_title("bunny: error against time (Pareto)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(f"{OUT}/pareto-bunny.png", dpi=110)
        md.append("![bunny: error against time](pareto-bunny.png)\n")

# ---------------------------------------------------------------- stiff integrands
stiff = B.get("stiff", [])
write_csv("stiff", stiff)
if stiff:
    md.append("## A stiff integrand: uniform steps against adaptive refinement (DVR)\n")
    md.append("A transfer function jumping from 0 to O at F = 0.5 (docs/numerics.md). `sphere`: the procedural "
              "sphere, O = 0.3 on the ball r = 1/4, error against the closed-form image A = 1 − 0.7^(L/0.01). "
              "Cloud: the field V of the cloud, O = 0.5 above V = 0.5, error against a uniform render at 1/128 of "
              "step 0.02. Refinement: `refine_threshold` 0.1, `refine_factor` n. Error over RGBA in [0, 1].\n")
    for w in dict.fromkeys(r["workload"] for r in stiff):
        md.append(f"### {w}\n")
        md.append(table([r for r in stiff if r["workload"] == w],
                        [("step", "step"), ("refine n", lambda r: r["refine_factor"] or "—"),
                         ("render (s), best of 3", "render_seconds"), ("lattice samples", "samples"),
                         ("refined segments", "refined_segments"), ("sub-samples", "refinement_samples"),
                         ("RMSE", "rmse"), ("max |Δ|", "max_abs")]))
        md.append("")
    if HAVE_PLT:
        workloads = list(dict.fromkeys(r["workload"] for r in stiff))
        fig, axes = plt.subplots(1, len(workloads), figsize=(6 * len(workloads), 4.6), squeeze=False)
        for ax, w in zip(axes[0], workloads):
            rows = [r for r in stiff if r["workload"] == w]
            uniform = sorted((r for r in rows if not r["refine_factor"]), key=lambda r: r["render_seconds"])
            ax.plot([r["render_seconds"] for r in uniform], [max(r["rmse"], 1e-9) for r in uniform], "o-",
                    label="uniform step")
            for r in uniform:
                ax.annotate(fmt(r["step"]), (r["render_seconds"], max(r["rmse"], 1e-9)), fontsize=6,
                            xytext=(3, 2), textcoords="offset points")
            for step in dict.fromkeys(r["step"] for r in rows if r["refine_factor"]):
                ref = [r for r in rows if r["refine_factor"] and r["step"] == step]
                ax.plot([r["render_seconds"] for r in ref], [max(r["rmse"], 1e-9) for r in ref], "s--",
                        label=f"step {fmt(step)}, refined n = " + ", ".join(str(r["refine_factor"]) for r in ref))
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("render time (s)")
            ax.set_ylabel("RMSE")
            ax.set_title(f"{w}: steep transfer function")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(f"{OUT}/stiff-refinement.png", dpi=110)
        md.append("![steep transfer function: error against time](stiff-refinement.png)\n")

# ---------------------------------------------------------------- ParticleAtlas
atl = B.get("atlas", [])
write_csv("atlas", atl)
if atl:
    md.append("## OpenVDB ParticleAtlas: what its iterator returns against its search radius\n")
    md.append("OpenVDB's own `ParticleIndexAtlas::Iterator::worldSpaceSearchAndUpdate(q, R)`, raw (no pbvo code "
              "between), built as pbvo builds it; queries: half camera-ray samples as in the index tables, half inside the balls and exactly at the points; each result "
              "checked against brute force for the balls containing q. pbvo's `particle-atlas` index filters every "
              "candidate exactly and removes duplicates, and the correctness gate (tests/test_indexes.cpp) checks it.\n")
    md.append(table(atl, [("workload", "workload"), ("levels", "levels"), ("R / r_max", "search_factor"),
                          ("queries", "queries"), ("queries missing an influencer", "queries_missing_an_influencer"),
                          ("influences missed", "influences_missed"), ("duplicates", "duplicates_reported"),
                          ("µs / query", lambda r: 1e6 * r["seconds_per_query"]), ("mean reported", "mean_reported")]))
    dup = [r["search_factor"] for r in atl if r["duplicates_reported"] > 0]
    md.append(f"\nOver {sum(r['queries'] for r in atl)} queries the iterator missed "
              f"{sum(r['influences_missed'] for r in atl)} influencers; it reported particles more than once "
              f"in {len(dup)} of {len(atl)} rows (R / r_max up to {max(dup) if dup else '-'}). pbvo's "
              "`particle-atlas:mode=iterator` therefore defaults to R = 0 and removes duplicates.\n")
    md.append("")

# ---------------------------------------------------------------- peers
peers = list(B.get("peers", []))
if "missing" not in VTK:
    peers.append({"implementation": VTK["implementation"], "what": "field value (Gaussian, normalised), multi-threaded",
                  "queries_per_second": VTK["queries_per_second"], "agreement": VTK["max_abs_difference"]})
write_csv("peers", peers)
if peers:
    pw = B.get("peer_workload", {})
    md.append("## Peers (same points, values and queries)\n")
    md.append(f"Workload: the bunny's points with one radius R = {pw.get('radius')} and values varying over the "
              "surface; VTK's Gaussian kernel exp(−(s d/R)²) with sharpness s = 2 normalised equals pbvo's Blinn "
              "kernel with β = s² = 4 under Eq. (2) with η = 0. pbvo rows run on 1 thread.\n")
    md.append(table(peers, [("implementation", "implementation"), ("what", "what"),
                            ("queries / s", "queries_per_second"), ("mean found", lambda r: r.get("mean_found", "—")),
                            ("max \\|V − V_pbvo\\|", lambda r: r.get("agreement", "—"))]))
    if "missing" in VTK:
        md.append(f"\nVTK: {VTK['missing']}\n")
    else:
        md.append(f"\nAgreement with VTK: max |Δ| = {VTK['max_abs_difference']:.3g} over {VTK['queries']:,} queries, "
                  f"{VTK['coverage_disagreements']} queries covered by one and not the other.\n")

# ---------------------------------------------------------------- micro
micro = [b for b in MICRO.get("benchmarks", []) if b.get("run_type", "iteration") == "iteration"]
if micro:
    md.append("## Micro-benchmarks (Google Benchmark)\n")
    md.append(table(micro, [("benchmark", "name"), ("ns / call", lambda b: b["cpu_time"] if b.get("time_unit") == "ns" else b["cpu_time"] * 1000),
                            ("iterations", "iterations")]))
    md.append("\nindexQuery: one influence query (search + exact filter) along a ray through the bunny; kernelValue/"
              "kernelSample: one ω(u) (and dω/du).\n")

open(f"{OUT}/report.md", "w").write("\n".join(md) + "\n")
with open(f"{OUT}/report.json", "w") as f:
    json.dump({"bench": B, "vtk": VTK, "micro": micro}, f)
print("\n".join(md))
