#!/usr/bin/python3
"""The computations of benchmarks/figure4 (which runs the tools): the view of a volume, one row
of table.csv per PBVO render, the labelled montage of the renders, and table.md with the
error-against-time plot.

  figure4.py header                     the header of table.csv
  figure4.py view STATS VX,VY,VZ SIZE   camera (YAML flow map) and ray step, one per line
  figure4.py row OUT EXTRACT_TAG TAG NAME FIELD EPS R ERROR_JSON   one CSV row of table.csv
  figure4.py montage PNG COLS LABEL TILE [LABEL TILE ...]   the tiles in rows of COLS, each
                                        labelled (TILE "-": an empty cell holding only its label)
  figure4.py report OUT                 table.md and error-vs-time.png from table.csv
"""
import csv
import json
import math
import sys

COLUMNS = ["volume", "field", "epsilon_percent", "radius_voxels", "points", "extract_seconds", "index_seconds",
           "render_seconds", "rmse", "psnr", "max_abs"]


def view(stats, voxel_size, size):
    """Looks at the volume's centre from its +y side (anterior for the MRI), z up."""
    nx, ny, nz = json.load(open(stats))["volume"]["dims"]
    vx, vy, vz = (float(v) for v in voxel_size.split(","))
    cx, cy, cz = (nx - 1) * vx / 2, (ny - 1) * vy / 2, (nz - 1) * vz / 2
    height = 1.15 * max((nx - 1) * vx, (nz - 1) * vz)
    eye = cy + 3 * (ny - 1) * vy
    print(f"{{type: orthographic, eye: [{cx}, {eye}, {cz}], at: [{cx}, {cy}, {cz}], up: [0, 0, 1], "
          f"view_height: {height}, width: {size}, height: {size}}}")
    print(0.5 * min(vx, vy, vz))


def row(out, extract_tag, tag, name, field, eps, r, error):
    e = json.load(open(f"{out}/{extract_tag}-extract.json"))
    rr = json.load(open(f"{out}/{tag}-render.json"))
    d = json.loads(error)
    cells = {"volume": name, "field": field, "epsilon_percent": eps, "radius_voxels": r, "points": e["work"]["points_extracted"],
             "extract_seconds": f"{e['timings']['extract_seconds']:.4f}",
             "index_seconds": f"{rr['timings']['index_build_seconds']:.3f}",
             "render_seconds": f"{rr['timings']['render_seconds']:.3f}", "rmse": f"{d['rmse']:.5f}",
             "psnr": f"{d['psnr']:.2f}", "max_abs": f"{d['max_abs']:.4f}"}
    print(",".join(str(cells[c]) for c in COLUMNS))


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def montage(target, cols, *labelled_tiles):
    """The tiles at their own pixels in rows of `cols`, in order, each with its label written at
    its top left; a tile "-" is a black cell with only its label (a legend)."""
    plt = pyplot()
    labels, paths = labelled_tiles[0::2], labelled_tiles[1::2]
    images = {p: plt.imread(p) for p in paths if p != "-"}
    cols = int(cols)
    rows = math.ceil(len(paths) / cols)
    h, w = next(iter(images.values())).shape[:2]
    dpi = 100
    fig = plt.figure(figsize=(cols * w / dpi, rows * h / dpi), dpi=dpi, facecolor="black")
    for k, (path, label) in enumerate(zip(paths, labels)):
        r, c = divmod(k, cols)
        if path != "-":
            fig.figimage(images[path], xo=c * w, yo=(rows - 1 - r) * h, origin="upper")
        fig.text((c * w + 0.03 * w) / (cols * w), 1 - (r * h + 0.03 * h) / (rows * h), label, color="white",
                 fontsize=max(6.0, w / 24), ha="left", va="top", wrap=True)
    fig.savefig(target, dpi=dpi, facecolor="black")


def report(out):
    rows = list(csv.DictReader(open(f"{out}/table.csv")))
    names = sorted({r["volume"] for r in rows})
    with open(f"{out}/table.md", "w") as md:
        for name in names:
            ref = json.load(open(f"{out}/{name}-reference.json"))
            md.write(f"\n**{name}** — reference DVR: {ref['timings']['render_seconds']:.2f} s "
                     f"({ref['timings']['load_seconds']:.2f} s load), {ref['render']['width']}², "
                     f"step {ref['render']['step']:g}. RBF: the paper's PBVO (kernel chen, octree); "
                     f"Delaunay: `field: delaunay` on the same points (one render per ε: it does not "
                     f"use the radius). ε all: every voxel the opacity shows (value ≥ its last zero), "
                     f"beyond the paper's sweep\n\n")
            md.write("| ε (%) | radius (voxels) | points | extraction (s) | RBF index build (s) | RBF render (s) | "
                     "RBF RMSE | RBF PSNR (dB) | Delaunay build (s) | Delaunay render (s) | Delaunay RMSE | "
                     "Delaunay PSNR (dB) |\n")
            md.write("|---|---|---|---|---|---|---|---|---|---|---|---|\n")
            delaunay = {r["epsilon_percent"]: r for r in rows if r["volume"] == name and r["field"] == "delaunay"}
            for r in rows:
                if r["volume"] == name and r["field"] == "rbf":
                    d = delaunay[r["epsilon_percent"]]
                    md.write(f"| {r['epsilon_percent']} | {r['radius_voxels']} | {int(r['points']):,} | "
                             f"{r['extract_seconds']} | {r['index_seconds']} | {r['render_seconds']} | {r['rmse']} | "
                             f"{r['psnr']} | {d['index_seconds']} | {d['render_seconds']} | {d['rmse']} | "
                             f"{d['psnr']} |\n")
    try:
        plt = pyplot()
    except ImportError:
        print("python3-matplotlib is missing: no plot (apt-get install python3-matplotlib)")
    else:
        fig, axes = plt.subplots(1, len(names), figsize=(6 * len(names), 4.5), squeeze=False)
        for ax, name in zip(axes[0], names):
            series = [(f"RBF, radius {radius} voxels", marker,
                       [r for r in rows if r["volume"] == name and r["field"] == "rbf" and r["radius_voxels"] == radius])
                      for radius, marker in (("2", "o"), ("4", "s"), ("6", "^"))]
            series.append(("Delaunay", "D", [r for r in rows if r["volume"] == name and r["field"] == "delaunay"]))
            for label, marker, pts in series:
                t = [float(r["extract_seconds"]) + float(r["index_seconds"]) + float(r["render_seconds"])
                     for r in pts]
                ax.plot(t, [float(r["rmse"]) for r in pts], marker=marker, label=label)
                for x, r in zip(t, pts):
                    eps = r["epsilon_percent"]
                    ax.annotate(eps if eps == "all" else f"{eps}%", (x, float(r["rmse"])), fontsize=7, xytext=(3, 3),
                                textcoords="offset points")
            ax.set_xscale("log")
            ax.set_xlabel("extraction + index build + render time (s)")
            ax.set_ylabel("RMSE vs direct volume rendering (RGBA)")
            ax.set_title(f"{name}: fields from extracted voxels (labels: ε)")
            ax.grid(True, alpha=0.3)
            ax.legend()
        fig.tight_layout()
        fig.savefig(f"{out}/error-vs-time.png", dpi=110)
    print(open(f"{out}/table.md").read())


if __name__ == "__main__":
    command, args = sys.argv[1], sys.argv[2:]
    if command == "header":
        print(",".join(COLUMNS))
    else:
        {"view": view, "row": row, "montage": montage, "report": report}[command](*args)
