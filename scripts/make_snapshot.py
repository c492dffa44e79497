#!/usr/bin/python3
"""Writes a small SPH particle snapshot in HDF5, in the Gadget or the SWIFT layout.

A periodic box of side L holding n^3 gas particles (PartType0) of equal mass on a jittered
lattice, displaced by a Gaussian random field (Zel'dovich-like, so the density varies), with
velocities from another Gaussian random field of power spectrum P(k) ~ k^-4 (a turbulent box) and
an internal energy exp(a third field). Smoothing lengths hold N_ngb neighbours inside the kernel's
support, and densities are the SPH sums of the M4 cubic spline over those neighbours (periodic),
so the file is self-consistent: rho_j = sum_i m_i W(|r_ij|, h_j).

Conventions written: Gadget -- `SmoothingLength` is the support radius H (W(r, H) = 8/(pi H^3)
(1 - 6q^2 + 6q^3) for q = r/H < 1/2, 2(1 - q)^3 below 1), `Density`, `InternalEnergy`, equal
masses in Header/MassTable (no `Masses` dataset); SWIFT -- `SmoothingLengths` is h = H / gamma
with gamma = 1.825742 (its cubic spline), `Densities`, `InternalEnergies`, `Masses`, a `Units`
group (cgs) and HydroScheme attributes naming the kernel. `--files K` splits the particles over
snap.0.hdf5 ... snap.K-1.hdf5 (NumFilesPerSnapshot = K). Needs python3-h5py and python3-scipy.

  scripts/make_snapshot.py out.hdf5 --n 16 --layout gadget [--files 2] [--seed 1] [--displacement 0.15]
"""
import argparse
import math

import h5py
import numpy as np
from scipy.spatial import cKDTree

SWIFT_GAMMA = 1.825742  # SWIFT's H/h for the cubic spline (kernel_gamma)


def gaussian_field(n, seed, slope):
    """A real Gaussian random field on an n^3 grid with power ~ k^slope, unit variance."""
    rng = np.random.default_rng(seed)
    k = np.fft.fftfreq(n) * n
    kk = np.sqrt(k[:, None, None] ** 2 + k[None, :, None] ** 2 + k[None, None, :] ** 2)
    kk[0, 0, 0] = 1
    amplitude = kk ** (slope / 2)
    amplitude[0, 0, 0] = 0
    noise = np.fft.fftn(rng.standard_normal((n, n, n)))
    field = np.real(np.fft.ifftn(noise * amplitude))
    return field / field.std()


def m4(q):
    """Gadget's M4 cubic spline with support 1: W = 8/pi (...) for q = r/H."""
    w = np.where(q < 0.5, 1 - 6 * q ** 2 + 6 * q ** 3, 2 * (1 - q) ** 3)
    return np.where(q < 1, 8 / math.pi * w, 0.0)


def particles(n, box, seed, neighbours, displacement=0.15):
    rng = np.random.default_rng(seed)
    cell = box / n
    grid = (np.indices((n, n, n)).reshape(3, -1).T + 0.5) * cell
    shift = np.stack([gaussian_field(n, seed + a, -3.0).ravel() for a in range(3)], axis=1)
    pos = grid + displacement * cell * shift + 0.05 * cell * rng.standard_normal(grid.shape)
    pos %= box
    vel = np.stack([gaussian_field(n, seed + 10 + a, -4.0).ravel() for a in range(3)], axis=1)
    u = np.exp(0.3 * gaussian_field(n, seed + 20, -3.0).ravel())
    mass = 1.0 * box ** 3 / n ** 3  # mean density 1
    tree = cKDTree(pos, boxsize=box)
    support, rho = np.empty(len(pos)), np.empty(len(pos))
    chunk = 1 << 17  # neighbour lists a chunk at a time: 10^7 particles fit in memory
    for a in range(0, len(pos), chunk):
        dist, _ = tree.query(pos[a:a + chunk], k=neighbours + 1, workers=-1)
        h = dist[:, -1] * 1.0001  # H: the N_ngb-th neighbour inside, strictly
        support[a:a + chunk] = h
        rho[a:a + chunk] = (mass * m4(dist / h[:, None])).sum(axis=1) / h ** 3
    return pos, vel, u, mass, support, rho


def header(f, count, total, files, box, mass, swift):
    h = f.create_group("Header")
    counts = np.zeros(6, dtype=np.uint32)
    counts[0] = count
    totals = np.zeros(6, dtype=np.uint64)
    totals[0] = total
    h.attrs["NumPart_ThisFile"] = counts
    h.attrs["NumPart_Total"] = totals.astype(np.uint32)
    h.attrs["NumPart_Total_HighWord"] = np.zeros(6, dtype=np.uint32)
    h.attrs["NumFilesPerSnapshot"] = np.int32(files)
    table = np.zeros(6)
    if not swift:
        table[0] = mass
    h.attrs["MassTable"] = table
    h.attrs["BoxSize"] = np.array([box] * 3) if swift else box
    h.attrs["Time"] = 0.0
    h.attrs["Redshift"] = 0.0
    if swift:
        h.attrs["Code"] = np.bytes_("SWIFT")  # fixed-length ASCII, as SWIFT writes it
        h.attrs["Dimension"] = np.int32(3)
        units = f.create_group("Units")
        for key, value in [("Unit mass in cgs (U_M)", 1.98841e43), ("Unit length in cgs (U_L)", 3.08567758e24),
                           ("Unit time in cgs (U_t)", 3.08567758e19), ("Unit current in cgs (U_I)", 1.0),
                           ("Unit temperature in cgs (U_T)", 1.0)]:
            units.attrs[key] = np.array([value])
        hydro = f.create_group("HydroScheme")
        hydro.attrs["Kernel function"] = np.bytes_("Cubic spline (M4)")
        hydro.attrs["Kernel target N_ngb"] = np.array([48.0])


def write(path, parts, box, layout, files, precision):
    pos, vel, u, mass, support, rho = parts
    swift = layout == "swift"
    total = len(pos)
    bounds = np.linspace(0, total, files + 1).astype(int)
    names = [path] if files == 1 else [path.replace(".hdf5", f".{k}.hdf5") for k in range(files)]
    for k, name in enumerate(names):
        a, b = bounds[k], bounds[k + 1]
        with h5py.File(name, "w") as f:
            header(f, b - a, total, files, box, mass, swift)
            g = f.create_group("PartType0")
            g["Coordinates"] = pos[a:b].astype(precision)
            g["Velocities"] = vel[a:b].astype(np.float32)
            g["ParticleIDs"] = np.arange(a, b, dtype=np.uint64)
            if swift:
                g["SmoothingLengths"] = (support[a:b] / SWIFT_GAMMA).astype(np.float32)
                g["Densities"] = rho[a:b].astype(np.float32)
                g["InternalEnergies"] = u[a:b].astype(np.float32)
                g["Masses"] = np.full(b - a, mass, dtype=np.float32)
            else:
                g["SmoothingLength"] = support[a:b].astype(np.float32)
                g["Density"] = rho[a:b].astype(np.float32)
                g["InternalEnergy"] = u[a:b].astype(np.float32)
    return names


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out", help="the snapshot (NAME.hdf5; with --files K: NAME.0.hdf5 ...)")
    ap.add_argument("--n", type=int, default=16, help="particles per side (n^3 in all)")
    ap.add_argument("--box", type=float, default=1.0, help="the periodic box's side")
    ap.add_argument("--layout", choices=["gadget", "swift"], default="gadget")
    ap.add_argument("--files", type=int, default=1)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--neighbours", type=int, default=48, help="N_ngb inside each support")
    ap.add_argument("--double", action="store_true", help="float64 coordinates (else float32)")
    ap.add_argument("--displacement", type=float, default=0.15,
                    help="the displacement field's standard deviation in lattice cells (larger: "
                         "denser filaments and emptier voids)")
    args = ap.parse_args()
    if not args.out.endswith(".hdf5"):
        ap.error("the output name must end in .hdf5")
    parts = particles(args.n, args.box, args.seed, args.neighbours, args.displacement)
    names = write(args.out, parts, args.box, args.layout, args.files,
                  np.float64 if args.double else np.float32)
    print(f"make_snapshot: {len(parts[0])} particles in {', '.join(names)}")


if __name__ == "__main__":
    main()
