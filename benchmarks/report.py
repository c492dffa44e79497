#!/usr/bin/python3
"""Writes the benchmark report (report.md, CSV tables, PNG plots) from the files benchmarks/run
leaves in its output folder: bench.json (pbvo-bench), micro.json (Google Benchmark), vtk.json,
sph_peers.json (benchmarks/sph_peers.py).

One function per section (SECTIONS, in report order): it gets the section's rows (also written
as OUT/<name>.csv) and returns the section's Markdown below its heading; a section without rows
is left out."""
import json
import os
import sys
from dataclasses import dataclass
from typing import Callable

from chen2005 import PAPER_BRUTE, PAPER_T1, PAPER_T2, PMAX
from report_common import fmt, load_json, machine, table, write_csv

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    plt = None


@dataclass
class Inputs:
    out: str
    bench: dict
    micro: dict
    vtk: dict
    sph: dict  # sph_peers.json: pbvo's SPH interpolant beside yt's and SPLASH's
    seconds: str  # benchmarks/run's whole run, from seconds.txt


def plot(out, name, draw, figsize):
    """Draws one figure with `draw(fig)` into OUT/name; returns its Markdown image line."""
    fig = plt.figure(figsize=figsize)
    alt = draw(fig)
    fig.tight_layout()
    fig.savefig(f"{out}/{name}", dpi=110)
    return f"![{alt}]({name})\n"


def log_axes(ax, xlabel, ylabel, title=None, legend_size=8):
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=legend_size)


def workloads(rows):
    return dict.fromkeys(r["workload"] for r in rows)


# ---------------------------------------------------------------- sections
def indexes(inp, idx):
    md = ["Single-thread time per query on the camera-ray query set, mean candidates tested against true "
          "influencers, memory of the structure, speedup per query over brute force, and the throughput ratio "
          "of 2 threads over 1.\n"]
    for w in workloads(idx):
        rows = [r for r in idx if r["workload"] == w and "error" not in r]
        failed = [r for r in idx if r["workload"] == w and "error" in r]
        md.append(f"**{w}** ({rows[0]['points']:,} points, {rows[0]['queries']:,} queries)\n")
        md.append(table(rows, [("structure", "structure"), ("build (s)", "build_seconds"),
                               ("memory (MB)", lambda r: r["bytes"] / 1e6),
                               ("µs / query", lambda r: 1e6 * r["seconds_per_query"]),
                               ("candidates", "mean_candidates"), ("influencers", "mean_influences"),
                               ("speedup", "speedup_per_query"), ("2 / 1 threads", "thread_scaling")]))
        for r in failed:
            md.append(f"\n{r['structure']}: not built — {r['error']}")
        md.append("")
    fastest, cheapest = {}, {}
    for w in workloads(idx):
        rows = [r for r in idx if r["workload"] == w and r["structure"] != "brute" and "error" not in r]
        fastest[w] = min(rows, key=lambda r: r["seconds_per_query"])["structure"]
        cheapest[w] = min(rows, key=lambda r: r["build_seconds"] + 1e6 * r["seconds_per_query"])["structure"]
    md.append("Fastest structure per query: " + ", ".join(f"{w}: {s}" for w, s in fastest.items()) + ".\n")
    md.append("Cheapest for a build plus 10⁶ queries (about one 128² render): "
              + ", ".join(f"{w}: {s}" for w, s in cheapest.items()) + ".\n")
    md.append("`index: auto` weighs each structure's build against the job's queries with the measured costs of the "
              "scaling section (docs/scene-format.md, \"The `auto` table\").\n")
    scal = [r for r in idx if r["workload"].startswith("ball-") and "error" not in r]
    if plt and scal:
        def draw(fig):
            ax = fig.subplots()
            for s in dict.fromkeys(r["structure"] for r in scal):
                pts = sorted((r["points"], 1e6 * r["seconds_per_query"]) for r in scal if r["structure"] == s)
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=s)
            log_axes(ax, "points (random ball, constant density for the scaled runs)", "µs per query (1 thread)")
            return "query time against points"
        md.append(plot(inp.out, "scaling.png", draw, (6.5, 4.5)))
    return md


def scaling_rows(inp):
    return load_json(f"{inp.out}/scaling.json", [])


def kernel_ns(inp, name):
    """CPU ns of one micro-benchmark call (kernelSample/wyvill: one ω and dω/du), or None."""
    for b in micro_rows(inp):
        if b["name"] == name:
            return b["cpu_time"] * (1 if b.get("time_unit") == "ns" else 1000)
    return None


def scaling(inp, rows):
    ok = [r for r in rows if "error" not in r]
    # The evaluation floor of a sample: its kernel evaluations at the micro-benchmark's cost each
    # (the dragon scene's kernel is ωW with shading: kernelSample/wyvill).
    floor = kernel_ns(inp, "kernelSample/wyvill")
    for r in ok:
        if floor and r.get("influences_per_sample"):
            r["floor_ns"] = r["influences_per_sample"] * floor
            r["floor_ratio"] = r["ns_per_sample"] / r["floor_ns"]
    md = [f"Clouds sampled from the CGAL dragon mesh at about 13 points per ball (pbvo-make-cloud --kind mesh), "
          f"benchmarks/scenes/dragon.yaml (DVR, shading) at {rows[0]['size']}², one cvg-render process per row "
          "(benchmarks/scaling.py). Bytes per point: the point set as stored, the index, and the process's peak "
          "RSS over n. ns per sample: render time × threads over the samples evaluated (core time per sample "
          "along the camera rays, every cost of a sample included); fewer of them meet a ball as n grows (the "
          "occupancy grid's cells are about 2 r_max wide, 64³ to 256³). Probe: pbvo-probe on 10⁵ queries within one radius of "
          "random points, in random order (a constant number of influencers, no ray coherence), core ns per "
          "query. Floor: kernels per sample × one ωW evaluation with its derivative (kernelSample/wyvill of "
          "the micro-benchmarks), the cost of a sample if finding its influencers and everything else were "
          "free; × floor: ns per sample over it.\n",
          table(ok, [("points", "points"), ("structure", "structure"), ("load (s)", "load_seconds"),
                     ("build (s)", "build_seconds"), ("B/pt points", "point_bytes_per_point"),
                     ("B/pt index", "index_bytes_per_point"), ("B/pt peak RSS", "peak_rss_bytes_per_point"),
                     ("ns / sample", "ns_per_sample"), ("candidates / sample", "candidates_per_sample"),
                     ("kernels / sample", "influences_per_sample"),
                     ("floor ns / sample", lambda r: r.get("floor_ns", "")),
                     ("× floor", lambda r: r.get("floor_ratio", "")), ("render (s)", "render_seconds"),
                     ("probe ns / query", lambda r: r.get("probe_ns_per_query", "")),
                     ("probe influencers", lambda r: r.get("probe_influences_per_query", ""))])]
    for r in rows:
        if "error" in r:
            md.append(f"\n{r['points']:,} points, {r['structure']}: {r['error']}")
    md.append("")
    if plt and ok:
        def draw(fig):
            axes = fig.subplots(1, 4)
            for key, label, ax in (("ns_per_sample", "ns per sample along rays (core)", axes[0]),
                                   ("probe_ns_per_query", "ns per probe query (core)", axes[1]),
                                   ("build_seconds", "build (s)", axes[2]),
                                   ("peak_rss_bytes_per_point", "peak RSS bytes per point", axes[3])):
                for s in dict.fromkeys(r["structure"] for r in ok):
                    pts = sorted((r["points"], r[key]) for r in ok if r["structure"] == s and r.get(key, 0) > 0)
                    ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=s)
                log_axes(ax, "points", label, legend_size=6)
            return "scaling: ns per sample, build time and peak RSS per point against points"
        md.append(plot(inp.out, "scaling-dragon.png", draw, (19, 4.5)))
    return md


def renders(inp, ren):
    md = []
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
    return md


def table1(inp, t1):
    md = [f"DVR of the random clouds; ours at {t1[0]['size']}², octree h_max = 7, p_max = 10 (paper rule). "
          "Cells: ours | paper (seconds; the paper's image size is not stated).\n"]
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
    return md


def table2(inp, t2):
    md = ["The octree with h_max = 7 and the paper's rule (prune=off); DVR for the random clouds, direct "
          "iso-surface rendering for the bunny, as in the paper. Cells: ours | paper; our renders at "
          f"{t2[0]['size']}², brute force at the same size.\n"]
    # Row label, our cell, the paper's column in PAPER_T2.
    lines = [("preprocessing (s)", lambda r: f"{r['preprocessing_seconds']:.3g}", 0),
             ("render (s)", lambda r: f"{r['render_seconds']:.3g}", 1),
             ("speedup brute / (pre + render)", lambda r: f"{r['speedup']:.3g}", 2),
             ("actual octree height", lambda r: f"{r['height']}", 3),
             ("octree space (MB)", lambda r: f"{r['megabytes']:.3g}", 4),
             ("[min, max] points per leaf", lambda r: f"[{r['min_points_per_leaf']},{r['max_points_per_leaf']}]", 5)]
    for w in workloads(t2):
        rows = [r for r in t2 if r["workload"] == w]
        paper = dict(zip(PMAX, PAPER_T2.get(w, [])))
        cols = ["| row | " + " | ".join(str(r["pmax"]) for r in rows) + " |", "|---|" + "---|" * len(rows)]
        for label, ours, k in lines:
            cells = [f"{ours(r)} \\| {paper[r['pmax']][k] if r['pmax'] in paper else '—'}" for r in rows]
            cols.append(f"| {label} | " + " | ".join(cells) + " |")
        md.append(f"**{w}** (brute force: ours {rows[0]['brute_render_seconds']:.3g} s \\| paper "
                  f"{PAPER_BRUTE.get(w, '—')} s)\n")
        md.append("\n".join(cols))
        md.append("")
    ren = inp.bench.get("renders", [])
    if ren:
        md.append("Best structure per Table 2 workload (speedup over brute force, build + render, same size):\n")
        for w in workloads(t2):
            mode = "iso" if w == "bunny" else "dvr"
            cand = [r for r in ren if r["workload"] == w and r["mode"] == mode and r["structure"] != "brute"]
            if cand:
                b = max(cand, key=lambda r: r["speedup_total"])
                c = max(cand, key=lambda r: r["speedup_render"])
                md.append(f"- {w} ({mode}, {b['size_small']}²): build + render **{b['structure']}** "
                          f"{b['speedup_total']:.1f}×; render only **{c['structure']}** {c['speedup_render']:.1f}×")
        md.append("")
    return md


def error(inp, err):
    md = ["Every approximate option against an exact reference render: the step sweep against step r/16, every "
          "other option against the exact render at the default step r/2 (so that each row shows its own "
          "error). Time = build (index or raster) + render. Error over RGBA in [0, 1].\n",
          table(err, [("option", "option"), ("setting", "value"), ("build (s)", "build_seconds"),
                      ("render (s)", "render_seconds"), ("total (s)", "seconds"),
                      ("RMSE", lambda r: r.get("rmse", "—")), ("PSNR (dB)", lambda r: r.get("psnr", "—")),
                      ("max |Δ|", lambda r: r.get("max_abs", "—")),
                      ("kernel table error", lambda r: r.get("kernel_max_error", "—"))]),
          ""]
    if plt:
        def draw(fig):
            ax = fig.subplots()
            for opt, marker in (("step", "o"), ("raster", "s"), ("kernel table", "^"), ("early termination", "D"),
                                ("reference", "*")):
                pts = [r for r in err if r["option"] == opt and "rmse" in r]
                if not pts:
                    continue
                ax.scatter([r["seconds"] for r in pts], [max(r["rmse"], 1e-9) for r in pts], marker=marker, label=opt)
                for r in pts:
                    ax.annotate(r["value"], (r["seconds"], max(r["rmse"], 1e-9)), fontsize=6, xytext=(3, 2),
                                textcoords="offset points")
            log_axes(ax, "build + render time (s)", "RMSE against the exact render",
                     "bunny: error against time (Pareto)")
            return "bunny: error against time"
        md.append(plot(inp.out, "pareto-bunny.png", draw, (7, 4.8)))
    return md


def stiff(inp, rows_all):
    md = ["A transfer function jumping from 0 to O at F = 0.5 (docs/numerics.md). `sphere`: the procedural "
          "sphere, O = 0.3 on the ball r = 1/4, error against the closed-form image A = 1 − 0.7^(L/0.01). "
          "Cloud: the field V of the cloud, O = 0.5 above V = 0.5, error against a uniform render at 1/128 of "
          "step 0.02. Refinement: `refine_threshold` 0.1, `refine_factor` n. Error over RGBA in [0, 1].\n"]
    for w in workloads(rows_all):
        md.append(f"### {w}\n")
        md.append(table([r for r in rows_all if r["workload"] == w],
                        [("step", "step"), ("refine n", lambda r: r["refine_factor"] or "—"),
                         ("render (s), best of 3", "render_seconds"), ("lattice samples", "samples"),
                         ("refined segments", "refined_segments"), ("sub-samples", "refinement_samples"),
                         ("RMSE", "rmse"), ("max |Δ|", "max_abs")]))
        md.append("")
    if plt:
        names = list(workloads(rows_all))

        def draw(fig):
            for ax, w in zip(fig.subplots(1, len(names), squeeze=False)[0], names):
                rows = [r for r in rows_all if r["workload"] == w]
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
                log_axes(ax, "render time (s)", "RMSE", f"{w}: steep transfer function", legend_size=7)
            return "steep transfer function: error against time"
        md.append(plot(inp.out, "stiff-refinement.png", draw, (6 * len(names), 4.6)))
    return md


def atlas(inp, atl):
    md = ["OpenVDB's own `ParticleIndexAtlas::Iterator::worldSpaceSearchAndUpdate(q, R)`, raw (no pbvo code "
          "between), built as pbvo builds it; queries: half camera-ray samples as in the index tables, half inside "
          "the balls and exactly at the points; each result checked against brute force for the balls containing "
          "q. pbvo's `particle-atlas` index filters every candidate exactly and removes duplicates, and the "
          "correctness gate (tests/test_indexes.cpp) checks it.\n",
          table(atl, [("workload", "workload"), ("levels", "levels"), ("R / r_max", "search_factor"),
                      ("queries", "queries"), ("queries missing an influencer", "queries_missing_an_influencer"),
                      ("influences missed", "influences_missed"), ("duplicates", "duplicates_reported"),
                      ("µs / query", lambda r: 1e6 * r["seconds_per_query"]), ("mean reported", "mean_reported")])]
    dup = [r["search_factor"] for r in atl if r["duplicates_reported"] > 0]
    md.append(f"\nOver {sum(r['queries'] for r in atl)} queries the iterator missed "
              f"{sum(r['influences_missed'] for r in atl)} influencers; it reported particles more than once "
              f"in {len(dup)} of {len(atl)} rows (R / r_max up to {max(dup) if dup else '-'}). pbvo's "
              "`particle-atlas:mode=iterator` therefore defaults to R = 0 and removes duplicates.\n")
    md.append("")
    return md


def peer_rows(inp):
    rows = list(inp.bench.get("peers", []))
    if "missing" not in inp.vtk:
        rows.append({"implementation": inp.vtk["implementation"],
                     "what": "field value (Gaussian, normalised), multi-threaded",
                     "queries_per_second": inp.vtk["queries_per_second"], "agreement": inp.vtk["max_abs_difference"]})
    return rows


def peers(inp, rows):
    pw, vtk = inp.bench.get("peer_workload", {}), inp.vtk
    md = [f"Workload: the bunny's points with one radius R = {pw.get('radius')} and values varying over the "
          "surface; VTK's Gaussian kernel exp(−(s d/R)²) with sharpness s = 2 normalised equals pbvo's Blinn "
          "kernel with β = s² = 4 under Eq. (2) with η = 0. pbvo rows run on 1 thread.\n",
          table(rows, [("implementation", "implementation"), ("what", "what"),
                       ("queries / s", "queries_per_second"), ("mean found", lambda r: r.get("mean_found", "—")),
                       ("max \\|V − V_pbvo\\|", lambda r: r.get("agreement", "—"))])]
    if "missing" in vtk:
        md.append(f"\nVTK: {vtk['missing']}\n")
    else:
        md.append(f"\nAgreement with VTK: max |Δ| = {vtk['max_abs_difference']:.3g} over {vtk['queries']:,} queries, "
                  f"{vtk['coverage_disagreements']} queries covered by one and not the other.\n")
    return md


def sph_peer_rows(inp):
    """sph_peers.json's comparisons, one row each (values, then column densities), flat for the CSV."""
    rows = []
    for r in inp.sph.get("values", []) + inp.sph.get("projections", []):
        flat = {k: v for k, v in r.items() if k != "samples" and not isinstance(v, dict)}
        for key in ("peer_vs_exact", "peer_vs_own_table", "own_table_vs_exact", "pbvo_vs_exact"):
            if key in r:
                flat.update({f"{key}_{k}": v for k, v in r[key].items()})
        rows.append(flat)
    return rows


def sph_peers(inp, rows):
    sph = inp.sph
    snap, ver = sph["snapshot"], sph["versions"]
    rel = lambda key: (lambda r: r.get(key, "—"))  # noqa: E731
    sub = lambda part, key: (lambda r: r.get(f"{part}_{key}", "—"))  # noqa: E731
    values = [r for r in rows if r["field"] != "Σ = ∫ρ dz"]
    columns = [r for r in rows if r["field"] == "Σ = ∫ρ dz"]
    below = sum(r.get("tiny_values", 0) for r in rows)
    tiny = "none was below" if below == 0 else f"{below:,} were below, counted apart in sph_peers.csv"
    md = [f"One snapshot, {snap['particles']:,} gas particles in the periodic unit box (`{snap['generator']}`: "
          f"SmoothingLength = the M4 support H, {snap['H_min']:.3g} to {snap['H_max']:.3g}), read by pbvo-probe "
          f"and yt {ver['yt']} from the HDF5 file and by SPLASH {ver['splash']} (Debian's, without HDF5) from "
          "the same particles as ASCII columns x y z h m density u with h = H/2 (SPLASH's cubic spline has "
          "support 2h). pbvo: `--kernel m4 --support h --periodic`; relative differences |peer − pbvo| / |pbvo| "
          "(|SPLASH − yt| / |yt| in the rows with yt as the reference) "
          f"over every value above {1e-6:g} × the largest ({tiny}). Conventions: docs/sph.md, "
          "\"Peers: yt and SPLASH\".\n",
          table(values, [("peer", "peer"), ("field", "field"), ("grid", "grid"), ("peer setting", "peer_setting"),
                         ("pbvo blend", "pbvo_blend"), ("same convention", "conventions_match"),
                         ("median rel.", rel("median_rel")), ("max rel.", rel("max_rel")), ("note", "note")])]
    if columns:
        md.append(f"\nColumn densities Σ = ∫ρ dz along z through the box at the {snap['pixels']}² pixel centres. "
                  "*Exact*: a NumPy sum over the particles of the closed-form line integral of the M4 spline; "
                  "*own table*: the same sum through a copy of the peer's kernel-integral table.\n")
        md.append(table(columns, [("peer", "peer"), ("peer setting", "peer_setting"), ("box", "box"),
                                  ("pbvo vs peer: median", rel("median_rel")), ("max", rel("max_rel")),
                                  ("peer vs exact: median", sub("peer_vs_exact", "median_rel")),
                                  ("max", sub("peer_vs_exact", "max_rel")),
                                  ("peer vs own table: max", sub("peer_vs_own_table", "max_rel")),
                                  ("pbvo vs exact: median", sub("pbvo_vs_exact", "median_rel")),
                                  ("max", sub("pbvo_vs_exact", "max_rel"))]))
    samples = []
    for r in sph.get("values", []) + sph.get("projections", []):
        if r.get("conventions_match", True) and not r.get("pbvo_blend", "").startswith("— (yt"):
            for s in r["samples"][:3]:
                samples.append({"peer": r["peer"], "field": r["field"], "pbvo blend": r.get("pbvo_blend", "—"),
                                "at": ", ".join(f"{c:.4g}" for c in s["at"]),
                                "pbvo": "—" if s["pbvo"] is None else f"{s['pbvo']:.10g}",
                                "peer value": f"{s['peer']:.10g}"})
    md.append("\nSample values (the first cell or pixel, the largest, the smallest):\n")
    md.append(table(samples, [("peer", "peer"), ("field", "field"), ("pbvo blend", "pbvo blend"), ("at", "at"),
                              ("pbvo", "pbvo"), ("peer", "peer value")]))
    load = sph.get("load_average", ["?", "?"])
    md.append("\nTime and memory, one process per row (GNU time: wall, CPU of all threads, peak RSS); "
              "*work*: the interpolation alone, where the tool says (pbvo: --stats, yt: timed after import "
              f"and load). The machine's load average was {fmt(load[0])} before and {fmt(load[1])} after.\n")
    md.append(table(sph["timings"], [("tool", "tool"), ("operation", "operation"), ("wall (s)", "seconds"),
                                     ("CPU (s)", lambda r: r.get("cpu_seconds", "—")),
                                     ("work (s)", lambda r: r.get("operation_seconds", "—")),
                                     ("peak RSS (MB)", lambda r: r.get("peak_rss_mb", "—")),
                                     ("command", lambda r: f"`{r['command']}`")]))
    md.append(f"\nCommands run in {sph['work']} (SPLASH in its splash/ folder, beside splash.limits); "
              f"the yt and pbvo.render rows run benchmarks/sph_peers.py's workers, whose calls are:\n")
    for api in dict.fromkeys(r["api"] for r in sph["timings"] if r.get("api")):
        md.append(f"- `{api}`")
    md.append("")
    return md


def micro_rows(inp):
    return [b for b in inp.micro.get("benchmarks", []) if b.get("run_type", "iteration") == "iteration"]


def micro(inp, rows):
    return [table(rows, [("benchmark", "name"),
                         ("ns / call", lambda b: b["cpu_time"] if b.get("time_unit") == "ns" else b["cpu_time"] * 1000),
                         ("iterations", "iterations")]),
            "\nindexQuery: one influence query (search + exact filter) along a ray through the bunny; kernelValue/"
            "kernelSample: one ω(u) (and dω/du).\n"]


@dataclass
class Section:
    name: str  # its rows: bench.json's key, unless `rows` gives them; also the CSV's name
    title: str
    write: Callable
    rows: Callable = None


def delaunay(inp, rows):
    build = [r for r in rows if r["part"] == "build"]
    samples = [r for r in rows if r["part"] == "samples"]
    md = ["`field: delaunay` (lib/include/pbvo/field/delaunay.hpp): CGAL's `Delaunay_triangulation_3` built with "
          "`Parallel_tag` on TBB, the duplicate merge, the local spacing and the walk's start grid included. "
          "Beside it, CGAL's own sequential triangulation of the same bare points (no vertex data, no support): "
          "the machine's pace for this work. Bytes: the triangulation's vertices and cells, the spacing and the "
          "start grid; peak: how far the resident set rose during the build (Linux's VmHWM after a reset).\n",
          table(build, [("points", "points"), ("build (s), 2 threads", "build_seconds"),
                        ("build (s), 1 thread", "build_seconds_1_thread"),
                        ("CGAL sequential (s)", "cgal_sequential_seconds"),
                        ("CGAL seq. / ours", lambda r: r["cgal_sequential_seconds"] / r["build_seconds"]),
                        ("tetrahedra", "tetrahedra"), ("in the support", "support_tetrahedra"),
                        ("bytes / point", "bytes_per_point"),
                        ("peak / point", lambda r: r["peak_rss_growth_bytes"] / r["points"]
                         if r["peak_rss_growth_bytes"] is not None else "-")]),
          "\nSamples: whole rays (256 samples each along −z through the domain, every k-th of 64 × 64 rays), one "
          "thread, each sample's walk starting from the previous sample's cell; and a DVR render (both threads) "
          "with its samples inside the object's box, time × threads per sample (the render's own work "
          "included). The default RBF render (`index: auto`) of the same scene beside it.\n",
          table(samples, [("workload", "workload"), ("points", "points"), ("tetrahedra", "tetrahedra"),
                          ("build (s)", "build_seconds"), ("ray samples", "queries"),
                          ("of them in the support", "queries_inside"),
                          ("ns / sample, 1 thread", "ns_per_query_1_thread"), ("cells / sample", "cells_per_query"),
                          ("render", lambda r: f"{r['size']}²"), ("render (s)", "render_seconds"),
                          ("render ns / sample / thread", "render_ns_per_sample_and_thread"),
                          ("render cells / sample", "render_cells_per_sample"),
                          ("RBF auto render (s)", "rbf_auto_render_seconds")]), ""]
    return md


SECTIONS = [
    Section("indexes", "Acceleration structures (exact, all behind one interface)", indexes),
    Section("renders", "Renders per structure", renders),
    Section("scaling", "Scaling: 10⁴ to 10⁸ points per structure", scaling, scaling_rows),
    Section("table1", "Chen 2005 Table 1 beside ours", table1),
    Section("table2", "Chen 2005 Table 2 beside ours", table2),
    Section("error", "Error against run time (bunny, DVR)", error),
    Section("stiff", "A stiff integrand: uniform steps against adaptive refinement (DVR)", stiff),
    Section("atlas", "OpenVDB ParticleAtlas: what its iterator returns against its search radius", atlas),
    Section("peers", "Peers (same points, values and queries)", peers, peer_rows),
    Section("sph_peers", "SPH peers: yt and SPLASH (same snapshot)", sph_peers, sph_peer_rows),
    Section("delaunay", "The Delaunay field: build, memory, samples along rays", delaunay),
    Section("micro", "Micro-benchmarks (Google Benchmark)", micro, micro_rows),
]


def header(inp):
    b = inp.bench
    seconds = inp.seconds or "?"
    md = [f"# pbvo benchmark report ({b['mode']} run)\n",
          f"Machine: {machine()}; shared, so every ratio below comes from one run of both sides. Whole run: {seconds} s "
          f"(pbvo-bench {b['seconds']:.0f} s).\n",
          "## Workloads\n",
          table(b["workloads"], [("workload", "name"), ("points", "points"), ("radius and placement", "note")]),
          f"\nQueries: {b['query_set']}. Renders: a perspective camera on the domain's centre from +z at 2.2× its "
          "extent, fov 28°, step = r_min/2 (the default), DVR with opacity [[0, 0], [1, 0.5]] of V, iso-surfaces "
          "at O = 0.5; renders use both cores (TBB tiles). Where brute force renders at a smaller size than the "
          "structures, the table says so; every speedup compares equal work (the same size, the same rays).\n"]
    if not plt:
        md.append("(python3-matplotlib is missing: no plots)\n")
    return md


def main(out):
    seconds = f"{out}/seconds.txt"
    inp = Inputs(out, json.load(open(f"{out}/bench.json")), load_json(f"{out}/micro.json", {"benchmarks": []}),
                 load_json(f"{out}/vtk.json", {"missing": "not run"}),
                 load_json(f"{out}/sph_peers.json", {}),
                 open(seconds).read().strip() if os.path.exists(seconds) else "")
    md = header(inp)
    for s in SECTIONS:
        rows = s.rows(inp) if s.rows else inp.bench.get(s.name, [])
        write_csv(f"{out}/{s.name}.csv", rows)
        if rows:
            md.append(f"## {s.title}\n")
            md.extend(s.write(inp, rows))
    open(f"{out}/report.md", "w").write("\n".join(md) + "\n")
    with open(f"{out}/report.json", "w") as f:
        json.dump({"bench": inp.bench, "vtk": inp.vtk, "sph_peers": inp.sph, "micro": micro_rows(inp)}, f)
    print("\n".join(md))


if __name__ == "__main__":
    main(sys.argv[1])
