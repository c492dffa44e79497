#!/usr/bin/python3
"""The SPH peers (issue 32): pbvo's SPH interpolant beside yt's and SPLASH's on one snapshot.

One Gadget-layout snapshot (scripts/make_snapshot.py: n^3 gas particles in the periodic unit box,
`SmoothingLength` = the support H of the M4 spline) is given to

  - pbvo-probe (--kernel m4 --support h --blend sph | sph-normalised --periodic) at the centres
    of an N^3 grid over the box, and, when cvg-render has the `project` mode, pbvo.render(...,
    mode="project") for the column integrals of an orthographic W x W image along -z;
  - yt 4.1 (Debian's python3-yt): yt.load of the same HDF5 file, ds.arbitrary_grid over the box
    (scatter; with and without ds.use_sph_normalization; and the gather style with its 32
    neighbours) and ProjectionPlot(ds, "z", ("gas", "density")).frb pixels;
  - SPLASH 3.6 (Debian's splash, built without HDF5): the same particles as an ASCII file
    (x y z h m density u, h = H/2: SPLASH's kernels have support 2h), `splash to gridstream`
    (its 3D interpolation, periodic) and `splash -r 6 -o pfm` (its column-density render).

Every tool runs as its own process under GNU time (its wall time, CPU time and peak RSS). The
column integrals are also compared with a NumPy sum over the particles of the closed-form line
integral of the M4 spline (no table), and each peer's image with the same sum through a copy of
that peer's own kernel-integral table, which says how much of each difference is the table.
Conventions are matched where the peers allow it and every remaining difference is reported,
not tuned away (docs/sph.md, "Peers: yt and SPLASH").

  benchmarks/sph_peers.py OUT BUILD MODE     MODE: quick | standard | full
writes OUT/sph_peers.json and keeps the inputs and outputs of every run in OUT/sph-peers/.
"""
import json
import math
import os
import re
import shlex
import subprocess
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# particles per side, grid cells per side, coarse grid (about one cell per H: SPLASH averages
# the kernel over the cells there), projection pixels per side
MODES = {"quick": dict(n=16, grid=32, coarse=8, pixels=64),
         "standard": dict(n=32, grid=64, coarse=12, pixels=256),
         "full": dict(n=64, grid=128, coarse=24, pixels=512)}
# Code units = cgs with factors 1, so yt's values are the file's numbers (no unit conversion).
YT_UNIT_BASE = {"UnitLength_in_cm": 1.0, "UnitMass_in_g": 1.0, "UnitVelocity_in_cm_per_s": 1.0}
TINY = 1e-6  # values below TINY x the largest are counted apart, not in the relative differences
GAUSS_POINTS = 12  # per axis, for pbvo's cell averages (Gauss-Legendre over each coarse cell)
AVERAGED_CELLS = 512  # of the coarse grid's cells (a random subset beyond), averaged by pbvo


# ------------------------------------------------------------------ processes
def run(cmd, cwd, log, env=None, stdout=None):
    """Runs cmd to completion under GNU time: wall and CPU seconds and peak RSS of that process.
    (Not os.wait4 from here: a child forked from this Python process starts its peak RSS at
    ours, Linux keeping the high-water mark across exec.)"""
    usage = f"{log}.time"
    out = open(stdout, "w") if stdout else open(log, "w")
    err = open(log, "a") if stdout else subprocess.STDOUT
    start = time.perf_counter()
    code = subprocess.call(["/usr/bin/time", "-v", "-o", usage, *cmd], cwd=cwd, stdout=out, stderr=err, env=env)
    seconds = time.perf_counter() - start
    out.close()
    if stdout:
        err.close()
    if code != 0:
        tail = open(log).read()[-2000:]
        raise RuntimeError(f"{shlex.join(cmd)} exited with {code} (log {log}):\n{tail}")
    fields = dict(line.strip().rsplit(": ", 1) for line in open(usage) if ": " in line)
    return {"seconds": seconds,
            "cpu_seconds": float(fields["User time (seconds)"]) + float(fields["System time (seconds)"]),
            "peak_rss_mb": int(fields["Maximum resident set size (kbytes)"]) / 1024.0}


def shown(cmd):
    """cmd for the report: paths in the checkout as $PBVO/..., the rest quoted for the shell."""
    return " ".join("$PBVO/" + shlex.quote(os.path.relpath(a, ROOT)) if a.startswith(ROOT + "/") else shlex.quote(a)
                    for a in cmd)


def cell_centres(n):
    """The centres of an n^3 grid over the unit box, x fastest (SPLASH's and the CSV's order)."""
    c = (np.arange(n) + 0.5) / n
    z, y, x = np.meshgrid(c, c, c, indexing="ij")
    return np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)


def gauss_cell_points(n, k, cells):
    """k^3 Gauss-Legendre points and weights in each of `cells` (indices) of an n^3 grid."""
    t, w = np.polynomial.legendre.leggauss(k)
    t, w = 0.5 * (t + 1) / n, 0.5 * w
    sz, sy, sx = np.meshgrid(t, t, t, indexing="ij")
    wz, wy, wx = np.meshgrid(w, w, w, indexing="ij")
    corners = cell_centres(n)[cells] - 0.5 / n
    sub = np.stack([sx.ravel(), sy.ravel(), sz.ravel()], axis=1)
    return (corners[:, None, :] + sub[None, :, :]).reshape(-1, 3), (wx * wy * wz).ravel()


def read_snapshot(path):
    import h5py
    with h5py.File(path, "r") as f:
        g = f["PartType0"]
        pos = g["Coordinates"][:]
        H = g["SmoothingLength"][:]
        rho = g["Density"][:]
        u = g["InternalEnergy"][:]
        m = np.full(len(H), f["Header"].attrs["MassTable"][0], dtype=np.float32)
        box = float(np.ravel(f["Header"].attrs["BoxSize"])[0])
    return pos, H, m, rho, u, box


def write_splash_inputs(work, parts):
    """The snapshot's particles as SPLASH's ASCII format, with its column labels, h = H/2 (exact
    in float32), and splash.limits so that its grids and images cover the box [0, 1]^3."""
    pos, H, m, rho, u, box = parts
    h = (H / np.float32(2)).astype(np.float32)
    cols = np.column_stack([pos[:, 0], pos[:, 1], pos[:, 2], h, m, rho, u]).astype(np.float64)
    # 17 digits: SPLASH (Debian's build computes in double) reads each float32 of the snapshot
    # exactly, as yt and pbvo do; 9 digits would round-trip to float32 only, off by 5e-9 in double
    np.savetxt(f"{work}/snap.ascii", cols, fmt="%.17g", header="x y z h m density u")
    limits = [(0, box), (0, box), (0, box), (h.min(), h.max()), (0.999 * m[0], 1.001 * m[0]),
              (rho.min(), rho.max()), (u.min(), u.max())]
    with open(f"{work}/splash.limits", "w") as f:
        f.writelines(f"{lo:.9g} {hi:.9g}\n" for lo, hi in limits)
    return h


def splash_exact_fraction(pos, h, n):
    """The fraction of particles SPLASH 3.6's interpolate3D integrates exactly over the cells
    (Petkova et al. 2018) instead of sampling the kernel at the centres: those whose support
    2h spans at most 4 cells, its test ipixmax - ipixmin <= 4 on x."""
    dx = 1.0 / n
    lo = np.floor((pos[:, 0] - 2 * h) / dx)
    hi = np.floor((pos[:, 0] + 2 * h) / dx) + 1
    return float(np.mean(hi - lo <= 4))


# ------------------------------------------------------------------ column integrals
def m4_line_integral(s):
    """F(s) = ∫ W dz through the M4 spline of support 1 at impact parameter s (closed form);
    a particle adds m/H² F(b/H) to a column at distance b."""
    s = np.asarray(s, dtype=np.float64)
    s2 = s * s
    th = np.sqrt(np.clip(0.25 - s2, 0, None))
    t1 = np.sqrt(np.clip(1 - s2, 0, None))
    safe = np.where(s > 0, s, 1.0)

    def primitive(t, c0, c1, c2, c3):  # ∫ c0 + c1 r + c2 r² + c3 r³ dt, r = sqrt(s² + t²)
        r = np.sqrt(s2 + t * t)
        a = np.where(s > 0, np.arcsinh(t / safe), 0.0)
        return (c0 * t + c1 * 0.5 * (t * r + s2 * a) + c2 * (s2 * t + t ** 3 / 3)
                + c3 * (t * r * (2 * t * t + 5 * s2) / 8 + 3 * s2 * s2 * a / 8))

    inner = primitive(th, 1, 0, -6, 6) - primitive(0 * th, 1, 0, -6, 6)  # 1 − 6u² + 6u³
    outer = primitive(t1, 2, -6, 6, -2) - primitive(th, 2, -6, 6, -2)   # 2(1 − u)³
    return np.where(s < 1, 2 * (8 / math.pi) * (inner + outer), 0.0)


def yt_table():
    """yt 4.1's SPHKernelInterpolationTable (pixelization_routines.pyx) for the cubic kernel:
    512 values of F over q² in [0, 1], each a 200-interval trapezoid rule, linear in q²."""
    nvals = 512
    q2 = np.arange(nvals) / (nvals - 1)
    r1 = np.sqrt(1 - q2)
    qz = -r1[:, None] + (2 * r1[:, None] / 200) * np.arange(201)[None, :]
    q = np.sqrt(qz * qz + q2[:, None])
    k = np.where(q <= 0.5, 1 - 6 * q * q * (1 - q), np.where(q <= 1, 2 * (1 - q) ** 3, 0.0)) * 2.5464790894703255
    integral = (k.sum(axis=1) - 0.5 * (k[:, 0] + k[:, -1])) * 2 * r1 / 200
    table = np.append(integral, 0.0)

    def interpolate(s2):
        index = (s2 * (nvals - 1)).astype(np.int64)
        return table[index] + (table[index + 1] - table[index]) * (s2 - q2[np.minimum(index, nvals - 1)]) * (nvals - 1)
    return interpolate


def splash_table():
    """SPLASH 3.6's integrated-kernel table (interpolate3D_projection.f90, setup_integratedkernel):
    1000 values over q² = (r/h)² in [0, 4], each a 100-point trapezoid rule of the cubic spline
    times 2/π, linear in q²; returns the column factor of m/H² at s = r/H (h = H/2)."""
    n = 1000
    dq2 = 4.0 / n
    rxy2 = np.arange(n) * dq2
    dz = np.sqrt(4.0 - rxy2) / 99
    z = np.arange(100)[None, :] * dz[:, None]
    q = np.sqrt(rxy2[:, None] + z * z)
    w = np.where(q < 1, 1 - 1.5 * q * q + 0.75 * q ** 3, np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0))
    coldens = (w.sum(axis=1) - 0.5 * (w[:, 0] + w[:, -1])) * dz
    table = np.append(2 * coldens / math.pi, 0.0)

    def interpolate(s2):
        q2 = 4 * s2  # (r/h)² with h = H/2
        index = np.maximum((q2 / dq2).astype(np.int64), 0)
        index1 = np.minimum(index + 1, n)
        col = table[index] + (table[index1] - table[index]) / dq2 * (q2 - index * dq2)
        return 4.0 * col  # m/h² Y(q²) = m/H² · 4 Y
    return interpolate


def column_images(pos, H, m, pixels, tables):
    """Σ_j m_j/H_j² F(b_ij/H_j) at the pixel centres of the unit square (rows: y upwards), for F
    the closed form ("exact") and each of `tables`, in the periodic box (the images across the x
    and y faces; the z images add nothing to a column through the whole box) and the open one:
    {(periodic, name): image}."""
    pos, H, m = pos.astype(np.float64), H.astype(np.float64), m.astype(np.float64)
    dx = 1.0 / pixels
    reach = int(math.ceil(H.max() / dx)) + 1
    offsets = np.arange(-reach, reach + 1)
    names = ["exact", *tables]
    images = {(p, name): np.zeros(pixels * pixels) for p in (True, False) for name in names}
    batch = max(1, 4_000_000 // len(offsets) ** 2)
    for b in range(0, len(H), batch):
        x, y, h, mm = pos[b:b + batch, 0], pos[b:b + batch, 1], H[b:b + batch], m[b:b + batch]
        ii = np.floor(x / dx).astype(np.int64)[:, None] + offsets[None, :]
        jj = np.floor(y / dx).astype(np.int64)[:, None] + offsets[None, :]
        ddx = (ii + 0.5) * dx - x[:, None]
        ddy = (jj + 0.5) * dx - y[:, None]
        s2 = (ddx[:, None, :] ** 2 + ddy[:, :, None] ** 2) / (h * h)[:, None, None]
        keep = s2 < 1
        s2k = s2[keep]
        I = np.broadcast_to(ii[:, None, :], s2.shape)[keep]
        J = np.broadcast_to(jj[:, :, None], s2.shape)[keep]
        scale = np.broadcast_to((mm / (h * h))[:, None, None], s2.shape)[keep]
        inside = (I >= 0) & (I < pixels) & (J >= 0) & (J < pixels)
        wrapped = (J % pixels) * pixels + I % pixels
        for name in names:
            v = scale * (m4_line_integral(np.sqrt(s2k)) if name == "exact" else tables[name](s2k))
            images[True, name] += np.bincount(wrapped, weights=v, minlength=pixels ** 2)
            images[False, name] += np.bincount(wrapped[inside], weights=v[inside], minlength=pixels ** 2)
    return {k: v.reshape(pixels, pixels) for k, v in images.items()}


# ------------------------------------------------------------------ comparisons
def compare(ref, other):
    """Relative differences |other − ref| / |ref| over the values not tiny (|ref| > TINY max)."""
    ref, other = np.ravel(ref), np.ravel(other)
    tiny = np.abs(ref) <= TINY * np.abs(ref).max()
    signed = (other[~tiny] - ref[~tiny]) / np.abs(ref[~tiny])
    rel = np.abs(signed)
    return {"values": int(ref.size), "median_rel": float(np.median(rel)), "median_signed_rel": float(np.median(signed)),
            "p99_rel": float(np.percentile(rel, 99)), "max_rel": float(rel.max()),
            "tiny_values": int(tiny.sum()),
            "max_abs_where_tiny": float(np.abs(other[tiny] - ref[tiny]).max()) if tiny.any() else 0.0}


def samples(points, ref, other, count=5):
    """A few values side by side: the first cell, the densest, the least dense, two random."""
    ref, other = np.ravel(ref), np.ravel(other)
    rng = np.random.default_rng(7)
    picks = [0, int(np.argmax(ref)), int(np.argmin(ref)), *rng.integers(0, ref.size, count - 3).tolist()]
    return [{"at": [round(float(c), 6) for c in points[i]], "pbvo": float(ref[i]), "peer": float(other[i])}
            for i in picks]


def pixel_centres(pixels):
    c = (np.arange(pixels) + 0.5) / pixels
    y, x = np.meshgrid(c, c, indexing="ij")
    return np.stack([x.ravel(), y.ravel()], axis=1)


# ------------------------------------------------------------------ the runs
class Runner:
    def __init__(self, out, build, mode):
        self.out, self.build, self.mode = out, build, mode
        self.p = MODES[mode]
        self.work = f"{out}/sph-peers"
        os.makedirs(self.work, exist_ok=True)
        self.timings = []  # one row per process

    def rel(self, path):
        return os.path.relpath(path, self.work)

    def timed(self, tool, operation, cmd, cwd=None, env=None, stdout=None, extra=None, log=None):
        cwd = cwd or self.work
        log = log or f"{self.work}/{re.sub(r'[^A-Za-z0-9]+', '-', tool + '-' + operation).strip('-')}.log"
        t = run(cmd, cwd, log, env=env, stdout=stdout)
        row = {"tool": tool, "operation": operation, **t,
               "command": shown(cmd),
               "cwd": os.path.relpath(cwd, ROOT) if cwd.startswith(ROOT) else cwd}
        if extra:
            row.update(extra)
        self.timings.append(row)
        return row

    # pbvo ---------------------------------------------------------------
    def probe(self, queries, value, blend, tag):
        outcsv, stats = f"{self.work}/pbvo-{tag}.csv", f"{self.work}/pbvo-{tag}.stats.json"
        exe = f"{self.build}/tools/pbvo-probe/pbvo-probe"
        cmd = [exe, "--points", "snap.hdf5", "--particle-type", "PartType0", "--radius-from", "SmoothingLength",
               "--value-from", value, "--kernel", "m4", "--support", "h", "--blend", blend, "--periodic",
               "--queries", os.path.basename(queries), "--out", os.path.basename(outcsv),
               "--stats", os.path.basename(stats), "--quiet"]
        row = self.timed("pbvo", f"pbvo-probe {value} --blend {blend} ({tag})", cmd)
        st = json.load(open(stats))["timings"]
        row["operation_seconds"] = st["index_build_seconds"] + st["evaluate_seconds"]
        row["operation_note"] = "index build + evaluation (--stats)"
        row["threads"] = json.load(open(stats)).get("threads")
        return np.loadtxt(outcsv, delimiter=",", skiprows=1, usecols=3)

    def pbvo_project(self, periodic):
        tag = "periodic" if periodic else "open"
        out = f"{self.work}/pbvo-project-{tag}.npy"
        env = dict(os.environ, PYTHONPATH=f"{self.build}/python")
        cmd = [sys.executable, os.path.abspath(__file__), "--pbvo-project", "snap.hdf5", str(self.p["pixels"]),
               str(int(periodic)), os.path.basename(out)]
        info = f"{self.work}/pbvo-project-{tag}.json"
        row = self.timed("pbvo", f"pbvo.render mode=project ({tag} box)", cmd, env=env, stdout=info)
        w = json.load(open(info))
        row.update({"operation_seconds": w["render_seconds"], "operation_note": "pbvo.render (scene load excluded)",
                    "api": w["api"]})
        return np.load(out)

    # yt -----------------------------------------------------------------
    def yt(self, task, args, operation):
        info = f"{self.work}/yt-{task}-{'-'.join(args)}.json"
        cmd = [sys.executable, os.path.abspath(__file__), "--yt", task, "snap.hdf5", *args]
        row = self.timed("yt", operation, cmd, stdout=info)
        w = json.load(open(info))
        row.update({"operation_seconds": w["operation_seconds"], "api": w["api"], "yt_version": w["version"],
                    "operation_note": f"yt work after import ({w['import_seconds']:.2f} s) and load "
                                      f"({w['load_seconds']:.2f} s)"})
        return {k: np.load(f"{self.work}/{v}") for k, v in w["outputs"].items()}

    # SPLASH -------------------------------------------------------------
    def splash_grid(self, n, tag):
        cmd = ["splash", "to", "gridstream", f"--npix={n},{n},{n}", "--periodic=yes", "--rhomin=0", "--grid=6,7",
               "snap.ascii"]
        row = self.timed("SPLASH", f"splash to gridstream {n}³ ({tag})", cmd, cwd=f"{self.work}/splash")
        row["operation_note"] = "the whole process (reads the ASCII file)"
        path = f"{self.work}/splash/snap-{tag}.gridstream"
        os.replace(f"{self.work}/splash/snap.ascii.gridstream", path)
        raw = open(path, "rb").read()
        nx, ny, nz, ncols = np.frombuffer(raw[:16], dtype="<i4")
        assert (nx, ny, nz, ncols) == (n, n, n, 2), (nx, ny, nz, ncols)
        data = np.frombuffer(raw[72:], dtype="<f8").reshape(2, n * n * n)  # i fastest, as the queries
        return {"Density": data[0], "InternalEnergy": data[1]}

    def splash_render(self, pixels):
        cmd = ["splash", "-r", "6", "-dev", "/null", "-o", "pfm", f"--npix={pixels}", "snap.ascii"]
        row = self.timed("SPLASH", f"splash -r 6 column density {pixels}²", cmd, cwd=f"{self.work}/splash")
        row["operation_note"] = "the whole process (reads the ASCII file)"
        raw = open(f"{self.work}/splash/snap.ascii_columndensity_proj.pfm", "rb").read()
        at = 0
        for _ in range(3):  # "Pf", "nx ny", "-1.0" (little-endian), then one Fortran record
            at = raw.index(b"\n", at) + 1
        nx, ny = (int(v) for v in raw.split(b"\n")[1].split())
        assert (nx, ny) == (pixels, pixels), (nx, ny)
        assert np.frombuffer(raw[at:at + 4], "<i4")[0] == 4 * nx * ny
        return np.frombuffer(raw[at + 4:at + 4 + 4 * nx * ny], "<f4").reshape(ny, nx).astype(np.float64)


def value_rows(r, parts, h):
    """The N³ grid (and the coarse grid) from pbvo, yt and SPLASH, compared."""
    p, work = r.p, r.work
    n, nc = p["grid"], p["coarse"]
    centres, coarse = cell_centres(n), cell_centres(nc)
    np.savetxt(f"{work}/grid.csv", centres, delimiter=",", fmt="%.17g", header="x,y,z", comments="")
    np.savetxt(f"{work}/coarse.csv", coarse, delimiter=",", fmt="%.17g", header="x,y,z", comments="")
    cells = np.arange(nc ** 3)
    if len(cells) > AVERAGED_CELLS:
        cells = np.sort(np.random.default_rng(3).choice(cells, AVERAGED_CELLS, replace=False))
    gpts, gw = gauss_cell_points(nc, GAUSS_POINTS, cells)
    np.savetxt(f"{work}/coarse-gauss.csv", gpts, delimiter=",", fmt="%.17g", header="x,y,z", comments="")
    pb = {(v, b): r.probe(f"{work}/grid.csv", v, b, f"{v}-{b}")
          for v in ("Density", "InternalEnergy") for b in ("sph", "sph-normalised")}
    pb_coarse = r.probe(f"{work}/coarse.csv", "Density", "sph", "Density-sph-coarse")
    pb_avg = (r.probe(f"{work}/coarse-gauss.csv", "Density", "sph", "Density-sph-coarse-cell-averages")
              .reshape(len(cells), -1) @ gw)
    yt_norm = r.yt("grid", [str(n), "1", "scatter"], f"arbitrary_grid {n}³ scatter, normalised (default)")
    yt_sum = r.yt("grid", [str(n), "0", "scatter"], f"arbitrary_grid {n}³ scatter, use_sph_normalization=False")
    yt_gather = r.yt("grid", [str(n), "1", "gather"], f"arbitrary_grid {n}³ gather (32 neighbours), normalised")
    sp = r.splash_grid(n, "grid")
    sp_coarse = r.splash_grid(nc, "coarse")
    exact_fraction = {"grid": splash_exact_fraction(parts[0], h, n), "coarse": splash_exact_fraction(parts[0], h, nc)}
    label = {"Density": "ρ (Density)", "InternalEnergy": "u (InternalEnergy)"}
    cases = [
        # peer, field, pbvo blend, peer values, peer's setting, agree (conventions match), note
        ("yt", "Density", "sph-normalised", yt_norm["Density"], "scatter, use_sph_normalization=True (default)", True, ""),
        ("yt", "InternalEnergy", "sph-normalised", yt_norm["InternalEnergy"], "scatter, normalised (default)", True, ""),
        ("yt", "Density", "sph", yt_sum["Density"], "scatter, use_sph_normalization=False", True, ""),
        ("yt", "InternalEnergy", "sph", yt_sum["InternalEnergy"], "scatter, use_sph_normalization=False", True, ""),
        ("SPLASH", "Density", "sph", sp["Density"], "splash to grid, density: not normalised (default)", True,
         f"{100 * exact_fraction['grid']:.0f} % of particles take SPLASH's exact cell-integral path"),
        ("SPLASH", "InternalEnergy", "sph-normalised", sp["InternalEnergy"],
         "splash to grid, other columns: always normalised", True,
         f"{100 * exact_fraction['grid']:.0f} % of particles take SPLASH's exact cell-integral path"),
        ("yt", "Density", "sph-normalised", yt_gather["Density"], "gather, num_neighbors=32, normalised", False,
         "a different interpolant: at each cell the 32 nearest particles, with the distance to the farthest "
         "as the support of every kernel (the particles' own H only in m/(ρH³))"),
        ("yt", "Density", "sph", yt_norm["Density"], "scatter, normalised (default), against pbvo's plain sum",
         False, "normalised against not normalised: the size of the Shepard correction here"),
    ]
    rows = []
    for peer, field, blend, vals, setting, agree, note in cases:
        rows.append({"peer": peer, "field": label[field], "grid": f"{n}³ cell centres", "pbvo_blend": blend,
                     "peer_setting": setting, "conventions_match": agree, "note": note,
                     **compare(pb[field, blend], vals), "samples": samples(centres, pb[field, blend], vals)})
    for field, peer_yt, setting in (("Density", yt_sum, "not normalised"), ("InternalEnergy", yt_norm, "normalised")):
        rows.append({"peer": "SPLASH", "field": label[field], "grid": f"{n}³ cell centres",
                     "pbvo_blend": f"— (yt's, {setting}, as the reference)", "peer_setting": "splash to grid",
                     "conventions_match": True, "note": "the two peers against each other",
                     **compare(peer_yt[field], sp[field]), "samples": samples(centres, peer_yt[field], sp[field])})
    cf = f"{100 * exact_fraction['coarse']:.0f} % of particles take the exact path on this grid"
    rows.append({"peer": "SPLASH", "field": label["Density"], "grid": f"{nc}³ coarse (about one cell per H)",
                 "pbvo_blend": "sph", "peer_setting": "splash to grid (cell averages, Petkova+2018)",
                 "conventions_match": False, "note": f"pbvo's values at the cell centres; {cf}",
                 **compare(pb_coarse, sp_coarse["Density"]), "samples": samples(coarse, pb_coarse, sp_coarse["Density"])})
    rows.append({"peer": "SPLASH", "field": label["Density"], "grid": f"{nc}³ coarse (about one cell per H)",
                 "pbvo_blend": f"sph, cell means ({GAUSS_POINTS}³ Gauss points per cell)",
                 "peer_setting": "splash to grid (cell averages, Petkova+2018)", "conventions_match": True,
                 "note": f"pbvo averaged over {len(cells)} of the cells by quadrature; {cf}",
                 **compare(pb_avg, sp_coarse["Density"][cells]),
                 "samples": samples(coarse[cells], pb_avg, sp_coarse["Density"][cells])})
    return rows


def projection_rows(r, parts):
    """Column densities: yt's ProjectionPlot (periodic) and SPLASH's render (open), beside the
    closed-form NumPy sum, copies of the peers' tables and pbvo's project mode."""
    pos, H, m = parts[0], parts[1], parts[2]
    w = r.p["pixels"]
    start = time.perf_counter()
    refs = column_images(pos, H, m, w, {"yt table": yt_table(), "SPLASH table": splash_table()})
    ref_periodic = {name: img for (p, name), img in refs.items() if p}
    ref_open = {name: img for (p, name), img in refs.items() if not p}
    r.timings.append({"tool": "NumPy", "operation": f"closed-form column sums {w}², periodic and open",
                      "seconds": time.perf_counter() - start, "command": "(inside benchmarks/sph_peers.py)", "cwd": "",
                      "operation_note": "the reference, periodic and open, and both through each peer's table"})
    yt_img = r.yt("proj", [str(w)], f"ProjectionPlot z {w}² (frb pixels)")["column"]
    sp_img = r.splash_render(w)
    pbvo = {True: r.pbvo_project(True), False: r.pbvo_project(False)}
    centres = pixel_centres(w)
    rows = []
    for peer, periodic, img, ref, table, setting in (
            ("yt", True, yt_img, ref_periodic, "yt table", "ProjectionPlot(ds, 'z', ('gas', 'density')), periodic"),
            ("SPLASH", False, sp_img, ref_open, "SPLASH table", "splash -r 6 -o pfm, open box (no periodic renders)")):
        row = {"peer": peer, "field": "Σ = ∫ρ dz", "grid": f"{w}² pixel centres", "peer_setting": setting,
               "box": "periodic in x, y" if periodic else "open",
               "peer_vs_exact": compare(ref["exact"], img), "peer_vs_own_table": compare(ref[table], img),
               "own_table_vs_exact": compare(ref["exact"], ref[table])}
        mine = pbvo[periodic]
        row.update({"pbvo_blend": "sph (project mode)", **compare(mine, img),
                    "pbvo_vs_exact": compare(ref["exact"], mine), "samples": samples(centres, mine, img)})
        rows.append(row)
    return rows


def main(out, build, mode):
    r = Runner(os.path.abspath(out), os.path.abspath(build), mode)
    work = r.work
    os.makedirs(f"{work}/splash", exist_ok=True)
    start, load = time.perf_counter(), os.getloadavg()[0]
    subprocess.run([sys.executable, f"{ROOT}/scripts/make_snapshot.py", f"{work}/snap.hdf5", "--n",
                    str(r.p["n"]), "--layout", "gadget"], check=True, stdout=subprocess.DEVNULL)
    parts = read_snapshot(f"{work}/snap.hdf5")
    h = write_splash_inputs(f"{work}/splash", parts)
    values = value_rows(r, parts, h)
    projections = projection_rows(r, parts)
    yt_version = next((t["yt_version"] for t in r.timings if "yt_version" in t), "?")
    splash_version = subprocess.run(["splash", "--help"], capture_output=True, text=True).stdout
    splash_version = re.search(r"v\d+\.\d+\.\d+", splash_version).group(0) if "SPLASH" in splash_version else "?"
    result = {
        "mode": mode, "seconds": time.perf_counter() - start,
        "load_average": [load, os.getloadavg()[0]],  # the machine's 1-minute load, before and after
        "snapshot": {"particles": int(len(parts[1])),
                     "generator": f"scripts/make_snapshot.py snap.hdf5 --n {r.p['n']} --layout gadget",
                     "H_min": float(parts[1].min()), "H_max": float(parts[1].max()),
                     "grid": r.p["grid"], "coarse": r.p["coarse"], "pixels": r.p["pixels"]},
        "versions": {"yt": yt_version, "splash": splash_version},
        "values": values, "projections": projections, "timings": r.timings,
        "work": os.path.relpath(work, ROOT) if work.startswith(ROOT) else work,
    }
    with open(f"{r.out}/sph_peers.json", "w") as f:
        json.dump(result, f, indent=1)
    for row in values + projections:
        print(f"{row['peer']:7s} {row['field']:20s} {row.get('pbvo_blend', ''):24s} "
              f"median {row.get('median_rel', float('nan')):.2g} max {row.get('max_rel', float('nan')):.2g} "
              f"| {row['peer_setting']}", file=sys.stderr)
        for key in ("peer_vs_exact", "peer_vs_own_table", "own_table_vs_exact", "pbvo_vs_exact"):
            if key in row:
                print(f"        {key:20s} median {row[key]['median_rel']:.2g} max {row[key]['max_rel']:.2g}",
                      file=sys.stderr)


# ------------------------------------------------------------------ workers (own processes)
def yt_worker(task, snap, *args):
    t0 = time.perf_counter()
    import yt
    yt.set_log_level(40)
    t1 = time.perf_counter()
    ds = yt.load(snap, unit_base=dict(YT_UNIT_BASE))  # yt adds keys to the dict
    ds.index
    t2 = time.perf_counter()
    outputs, api = {}, ""
    if task == "grid":
        n, norm, style = int(args[0]), bool(int(args[1])), args[2]
        ds.use_sph_normalization = norm
        ds.sph_smoothing_style = style
        g = ds.arbitrary_grid(ds.domain_left_edge, ds.domain_right_edge, dims=[n, n, n])
        fields = {"Density": ("gas", "density"), "InternalEnergy": ("PartType0", "InternalEnergy")}
        if style == "gather":
            fields = {"Density": fields["Density"]}
        for name, field in fields.items():
            # code units: cgs with factors 1 for ρ; yt takes Gadget's u in (km/s)², whatever the
            # velocity unit, so u in its code_specific_energy is the file's numbers
            a = g[field].to("code_mass/code_length**3" if name == "Density" else "code_specific_energy").d
            path = f"yt-{name}-{n}-{int(norm)}-{style}.npy"
            np.save(path, np.transpose(a, (2, 1, 0)).ravel())  # [i, j, k] -> x fastest
            outputs[name] = path
        api = (f"ds = yt.load('snap.hdf5', unit_base={YT_UNIT_BASE}); ds.use_sph_normalization = {norm}; "
               f"ds.sph_smoothing_style = '{style}'; g = ds.arbitrary_grid(ds.domain_left_edge, "
               f"ds.domain_right_edge, dims=[{n}]*3); "
               + ", ".join(f"g[{f[0]!r}, {f[1]!r}]" for f in fields.values()))
    elif task == "proj":
        w = int(args[0])
        p = yt.ProjectionPlot(ds, "z", ("gas", "density"), center=ds.domain_center, width=ds.domain_width[0],
                              buff_size=(w, w))
        img = p.frb["gas", "density"].to("code_mass/code_length**2").d  # [y, x], y upwards
        np.save(f"yt-proj-{w}.npy", img)
        outputs["column"] = f"yt-proj-{w}.npy"
        api = (f"p = yt.ProjectionPlot(ds, 'z', ('gas', 'density'), center=ds.domain_center, "
               f"width=ds.domain_width[0], buff_size=({w}, {w})); p.frb['gas', 'density']")
    t3 = time.perf_counter()
    print(json.dumps({"version": yt.__version__, "import_seconds": t1 - t0, "load_seconds": t2 - t1,
                      "operation_seconds": t3 - t2, "outputs": outputs, "api": api}))


PROJECT_SCENE = """objects:
  gas:
    type: points
    file: {snap}
    particles: PartType0
    radius: {{from: SmoothingLength}}
    value: {{from: Density}}
    kernel: m4
    support: h
    blend: sph
    periodic: {periodic}
scene: gas
camera: {{type: orthographic, eye: [0.5, 0.5, 3], at: [0.5, 0.5, 0.5], up: [0, 1, 0], view_height: 1,
         width: {w}, height: {w}}}
"""


def pbvo_project_worker(snap, w, periodic, out):
    import pbvo
    w, periodic = int(w), bool(int(periodic))
    path = f"project-{'periodic' if periodic else 'open'}.yaml"
    with open(path, "w") as f:
        f.write(PROJECT_SCENE.format(snap=os.path.abspath(snap), w=w, periodic=str(periodic).lower()))
    scene = pbvo.Scene.load(path)
    start = time.perf_counter()
    image = pbvo.render(scene, mode="project", width=w, height=w)
    seconds = time.perf_counter() - start
    column = np.asarray(image.column, dtype=np.float64)[::-1]  # rows from the top -> y upwards
    np.save(out, column)
    print(json.dumps({"render_seconds": seconds,
                      "api": f"pbvo.render(pbvo.Scene.load('{path}'), mode='project', width={w}, height={w}).column"}))


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--yt":
        yt_worker(*sys.argv[2:])
    elif len(sys.argv) > 2 and sys.argv[1] == "--pbvo-project":
        pbvo_project_worker(*sys.argv[2:])
    elif len(sys.argv) == 4 and sys.argv[3] in MODES:
        main(*sys.argv[1:])
    else:
        sys.exit(__doc__)
