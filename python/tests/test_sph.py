"""The SPH interpolant against a brute force in NumPy: A(q) = sum_j (m_j / rho_j) A_j W(|q - p_j|, H_j)
(`sph`) and its Shepard-normalised form (`sph-normalised`), values and analytic gradients, for
every SPH kernel, from snapshots in both HDF5 layouts (Gadget stores the support H, SWIFT
h = H / gamma), through pbvo-probe's command line, the Python PointField and a scene. The
reference kernels are the textbook forms in q = r/h (Monaghan's M4, M5, M6 with their sigma/h^3,
Dehnen & Aly's Wendland functions), written independently of pbvo's forms in u = r/H."""

import math
import subprocess
import sys

import h5py
import numpy as np
import pytest

import pbvo
from conftest import SOURCE, tool

MAKE = [sys.executable, str(SOURCE / "scripts" / "make_snapshot.py")]
SWIFT_GAMMA = {"m4": 1.825742, "m5": 2.018932, "m6": 2.195775, "wendland": 1.936492,
               "wendland-c4": 2.207940, "wendland-c6": 2.449490}


def pos(x):
    return np.maximum(x, 0.0)


# W(r, H) and dW/dr for support radius H, from the literature's forms.
def spline(kappa, sigma_h, terms, power):
    def w(r, H):
        h = H / kappa
        q = r / h
        v = sum(c * pos(e - q) ** power for e, c in terms)
        dv = sum(-c * power * pos(e - q) ** (power - 1) for e, c in terms)
        return sigma_h / h ** 3 * v, sigma_h / h ** 4 * dv
    return w


def wendland(sigma, poly, dpoly, power):
    def w(r, H):
        u = np.minimum(r / H, 1.0)
        t = 1.0 - u
        v = t ** power * poly(u)
        dv = -power * t ** (power - 1) * poly(u) + t ** power * dpoly(u)
        return sigma / H ** 3 * v, sigma / H ** 4 * dv
    return w


KERNELS = {
    "m4": spline(2.0, 1 / math.pi, [(2.0, 0.25), (1.0, -1.0)], 3),
    "m5": spline(2.5, 1 / (20 * math.pi), [(2.5, 1.0), (1.5, -5.0), (0.5, 10.0)], 4),
    "m6": spline(3.0, 1 / (120 * math.pi), [(3.0, 1.0), (2.0, -6.0), (1.0, 15.0)], 5),
    "wendland": wendland(21 / (2 * math.pi), lambda u: 1 + 4 * u, lambda u: 4 + 0 * u, 4),
    "wendland-c4": wendland(495 / (32 * math.pi), lambda u: 1 + 6 * u + 35 / 3 * u * u,
                            lambda u: 6 + 70 / 3 * u, 6),
    "wendland-c6": wendland(1365 / (64 * math.pi), lambda u: 1 + 8 * u + 25 * u * u + 32 * u ** 3,
                            lambda u: 8 + 50 * u + 96 * u * u, 8),
}


def snapshot(path, layout):
    subprocess.run([*MAKE, str(path), "--n", "10", "--layout", layout], check=True,
                   capture_output=True)
    return str(path)


def particles(path, layout, kernel):
    """Positions, support radii H, masses, densities and internal energies as the file gives them."""
    with h5py.File(path) as f:
        g = f["PartType0"]
        p = g["Coordinates"][:].astype(np.float64)
        if layout == "gadget":
            H = g["SmoothingLength"][:].astype(np.float64)
            m = np.full(len(p), f["Header"].attrs["MassTable"][0])
            return p, H, m, g["Density"][:].astype(np.float64), g["InternalEnergy"][:].astype(
                np.float64)
        # pbvo stores H as float32, as it stores every radius
        H = (SWIFT_GAMMA[kernel] * g["SmoothingLengths"][:].astype(np.float64)).astype(
            np.float32).astype(np.float64)
        return (p, H, g["Masses"][:].astype(np.float64), g["Densities"][:].astype(np.float64),
                g["InternalEnergies"][:].astype(np.float64))


def brute_force(q, parts, kernel, normalised, sigma_scale=1.0):
    """(A, grad A) at each query: every particle, in float64."""
    p, H, m, rho, A = parts
    values, grads = [], []
    for x in q:
        d = x - p
        r = np.sqrt((d * d).sum(axis=1))
        inside = r < H
        w, dw = KERNELS[kernel](r[inside], H[inside])
        w, dw = w * sigma_scale, dw * sigma_scale
        vol = m[inside] / rho[inside]
        rr = np.where(r[inside] > 0, r[inside], 1.0)
        gw = (dw / rr)[:, None] * d[inside]  # grad_q W = W'(r) (q - p) / r
        S, gS = (vol * A[inside] * w).sum(), (vol * A[inside] * w)[:, None] * 0
        gS = ((vol * A[inside])[:, None] * gw).sum(axis=0)
        if not normalised:
            values.append(S)
            grads.append(gS)
            continue
        Wsum, gW = (vol * w).sum(), (vol[:, None] * gw).sum(axis=0)
        values.append(S / Wsum if Wsum > 0 else 0.0)
        grads.append((gS - (S / Wsum) * gW) / Wsum if Wsum > 0 else np.zeros(3))
    return np.array(values), np.array(grads)


def queries(tmp_path, n=300, seed=5):
    q = np.random.default_rng(seed).uniform(0.02, 0.98, (n, 3))
    path = tmp_path / "q.csv"
    np.savetxt(path, q, delimiter=",", header="x,y,z", comments="")
    return q, str(path)


def probe(snap, qcsv, out, kernel, blend, support, layout):
    energy = "InternalEnergy" if layout == "gadget" else "InternalEnergies"
    h = "SmoothingLength" if layout == "gadget" else "SmoothingLengths"
    subprocess.run([tool("pbvo-probe"), "--points", snap, "--particle-type", "PartType0",
                    "--radius-from", h, "--value-from", energy, "--kernel", kernel, "--support",
                    support, "--blend", blend, "--queries", qcsv, "--out", out, "--gradient"],
                   check=True, capture_output=True)
    v = np.loadtxt(out, delimiter=",", skiprows=1)
    return v[:, 3], v[:, 4:7]


def agree(v, g, ref_v, ref_g, tol=1e-6):
    """Values within tol relative (of each value, with a floor of tol^2 of the largest), gradients
    within tol of their norm (with the same kind of floor)."""
    vscale, gscale = np.abs(ref_v).max(), np.linalg.norm(ref_g, axis=1).max()
    dv = np.abs(v - ref_v) / np.maximum(np.abs(ref_v), 1e-6 * vscale)
    dg = np.linalg.norm(g - ref_g, axis=1) / np.maximum(np.linalg.norm(ref_g, axis=1),
                                                        1e-6 * gscale)
    return dv.max() <= tol and dg.max() <= tol, dv.max(), dg.max()


@pytest.mark.parametrize("kernel", list(KERNELS))
@pytest.mark.parametrize("blend", ["sph", "sph-normalised"])
def test_the_sph_blends_are_the_brute_force_sum(tmp_path, kernel, blend):
    snap = snapshot(tmp_path / "snap.hdf5", "gadget")
    q, qcsv = queries(tmp_path)
    v, g = probe(snap, qcsv, str(tmp_path / "v.csv"), kernel, blend, "h", "gadget")
    parts = particles(snap, "gadget", kernel)
    ref_v, ref_g = brute_force(q, parts, kernel, blend == "sph-normalised")
    assert (ref_v > 0).sum() > 250, "the queries must lie among the particles"
    ok, dv, dg = agree(v, g, ref_v, ref_g)
    print(f"{kernel} {blend}: values within {dv:.2e}, gradients within {dg:.2e} relative")
    assert ok, (dv, dg)
    # The comparison can fail: a sigma off by 1e-5 (sph) or a support off by 1e-5 (both) is seen.
    H = parts[1]
    wrong_support = (parts[0], H * (1 + 1e-5), *parts[2:])
    wrong_v, wrong_g = brute_force(q, wrong_support, kernel, blend == "sph-normalised")
    assert not agree(v, g, wrong_v, wrong_g)[0]
    if blend == "sph":
        assert not agree(v, g, *brute_force(q, parts, kernel, False, 1 + 1e-5))[0]


def test_swift_files_take_gamma_and_their_own_dataset_names(tmp_path):
    snap = snapshot(tmp_path / "swift.hdf5", "swift")
    q, qcsv = queries(tmp_path, 200, 7)
    v, g = probe(snap, qcsv, str(tmp_path / "v.csv"), "m4", "sph", "gamma", "swift")
    ok, dv, dg = agree(v, g, *brute_force(q, particles(snap, "swift", "m4"), "m4", False))
    assert ok, (dv, dg)
    # The same particles with support h (the convention mistaken): the field is not the same.
    v_h, _ = probe(snap, qcsv, str(tmp_path / "vh.csv"), "m4", "sph", "h", "swift")
    assert np.abs(v_h - v).max() > 0.1 * np.abs(v).max()
    # auto, the default, reads the convention from the file: Header/Code "SWIFT" stores h = H/gamma.
    v_auto, _ = probe(snap, qcsv, str(tmp_path / "va.csv"), "m4", "sph", "auto", "swift")
    np.testing.assert_array_equal(v_auto, v)
    points = pbvo.PointSet.load(snap, radius="SmoothingLengths", kernel="wendland-c6")
    with h5py.File(snap) as f:
        h = f["PartType0/SmoothingLengths"][:].astype(np.float64)
    np.testing.assert_array_equal(points.radii, (2.449490 * h).astype(np.float32)[points.input_index])
    # ...and a kernel without a gamma cannot read it so.
    r = subprocess.run([tool("pbvo-probe"), "--points", snap, "--radius-from", "SmoothingLengths",
                        "--kernel", "chen", "--queries", qcsv], capture_output=True, text=True)
    assert r.returncode == 2 and "this kernel has no gamma" in r.stderr, r.stderr


def test_gadget_files_keep_their_smoothing_lengths_by_default(tmp_path):
    snap = snapshot(tmp_path / "snap.hdf5", "gadget")
    points = pbvo.PointSet.load(snap, radius="SmoothingLength")
    with h5py.File(snap) as f:
        H = f["PartType0/SmoothingLength"][:]
    np.testing.assert_array_equal(points.radii, H[points.input_index])


def test_a_constant_field_is_reproduced_exactly_by_the_normalised_blend(tmp_path):
    # Shepard's correction: A_j = c gives c wherever a particle reaches; the plain sum gives c
    # times the density estimate sum_j (m_j / rho_j) W_j, close to 1 inside a relaxed box only.
    snap = snapshot(tmp_path / "snap.hdf5", "gadget")
    q = np.random.default_rng(2).uniform(0.2, 0.8, (100, 3))
    points = pbvo.PointSet.load(snap, radius="SmoothingLength", value=2.5, sph=True)
    normalised = pbvo.PointField(points, kernel="m4", blend="sph-normalised").values(q)
    np.testing.assert_allclose(normalised, 2.5, rtol=1e-6)
    plain = pbvo.PointField(points, kernel="m4", blend="sph").values(q)
    assert 0.5 * 2.5 < plain.min() and plain.max() < 1.5 * 2.5
    assert np.abs(plain - 2.5).max() > 1e-3


def test_python_and_a_scene_give_the_probes_values(tmp_path):
    snap = snapshot(tmp_path / "snap.hdf5", "gadget")
    q, qcsv = queries(tmp_path, 50, 9)
    v, _ = probe(snap, qcsv, str(tmp_path / "v.csv"), "wendland-c4", "sph", "h", "gadget")
    points = pbvo.PointSet.load(snap, radius="SmoothingLength", value="InternalEnergy",
                                particle_type="PartType0", sph=True)
    with h5py.File(snap) as f:
        m = f["Header"].attrs["MassTable"][0]
        rho = f["PartType0/Density"][:].astype(np.float64)
        H = f["PartType0/SmoothingLength"][:].astype(np.float64)
    np.testing.assert_allclose(points.weights, (m / rho / H ** 3)[points.input_index], rtol=2 ** -23)
    field = pbvo.PointField(points, kernel="wendland-c4", blend="sph")
    np.testing.assert_array_equal(field.values(q), v)
    # A scene maps V to opacity by its transfer function: linear here, O = V / 100.
    scene = (pbvo.SceneBuilder()
             .points("gas", snap, kernel="wendland-c4", blend="sph", radius="SmoothingLength",
                     value="InternalEnergy", particles="PartType0", opacity=[[0, 0], [100, 1]])
             .scene("gas")
             .build())
    assert v.max() < 100
    np.testing.assert_allclose(scene.evaluate(q, color=False)[0] * 100, v, rtol=1e-12)


@pytest.mark.parametrize("args, message", [
    (["--blend", "sph", "--kernel", "chen"], "needs an SPH kernel with a 3D normalisation"),
    (["--blend", "sph", "--kernel", "m4", "--support", "gamma2"], "support 'gamma2'"),
    (["--blend", "sph", "--kernel", "m4", "--mass-from", "Nothing"], "no vertex property 'Nothing'"),
    (["--blend", "eq2", "--kernel", "m4", "--density-from", "Density"],
     "--mass-from and --density-from apply to --blend sph"),
])
def test_bad_sph_requests_are_refused(tmp_path, args, message):
    snap = snapshot(tmp_path / "snap.hdf5", "gadget")
    _, qcsv = queries(tmp_path, 5)
    r = subprocess.run([tool("pbvo-probe"), "--points", snap, "--radius-from", "SmoothingLength",
                        "--value-from", "InternalEnergy", "--queries", qcsv, *args],
                       capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    assert message in r.stderr, r.stderr


def periodic_brute_force(q, parts, kernel, normalised, box=1.0):
    """The sum over the 27 images p + k L (k in {-1, 0, 1}^3) of every particle, q wrapped."""
    p, H, m, rho, A = parts
    shifts = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)])
    images = (p[None, :, :] + box * shifts[:, None, :]).reshape(-1, 3)
    tile = lambda a: np.tile(a, 27)
    return brute_force(np.mod(q, box), (images, tile(H), tile(m), tile(rho), tile(A)), kernel,
                       normalised)


@pytest.mark.parametrize("blend", ["sph", "sph-normalised"])
def test_periodic_boxes_sum_the_27_images(tmp_path, blend):
    snap = snapshot(tmp_path / "snap.hdf5", "gadget")
    rng = np.random.default_rng(11)
    # Near the faces, edges and corners, inside and outside the box (wrapped into it).
    q = np.concatenate([rng.uniform(-0.04, 0.04, (100, 3)) % 1.0, rng.uniform(0, 1, (100, 3)),
                        rng.uniform(-1.5, 2.5, (100, 3)), [[0, 0, 0], [1, 1, 1], [1, 0.5, 0]]])
    qcsv = str(tmp_path / "q.csv")
    np.savetxt(qcsv, q, delimiter=",", header="x,y,z", comments="")
    out = str(tmp_path / "v.csv")
    subprocess.run([tool("pbvo-probe"), "--points", snap, "--radius-from", "SmoothingLength",
                    "--value-from", "InternalEnergy", "--kernel", "m4", "--blend", blend,
                    "--periodic", "--queries", qcsv, "--out", out, "--gradient"], check=True,
                   capture_output=True)
    v = np.loadtxt(out, delimiter=",", skiprows=1)
    parts = particles(snap, "gadget", "m4")
    ref_v, ref_g = periodic_brute_force(q, parts, "m4", blend == "sph-normalised")
    assert (ref_v > 0).all(), "a periodic box has particles everywhere"
    ok, dv, dg = agree(v[:, 3], v[:, 4:7], ref_v, ref_g)
    print(f"periodic {blend}: values within {dv:.2e}, gradients within {dg:.2e} relative")
    assert ok, (dv, dg)
    # The wrap matters: without it the sum near the faces is the open box's, far from the 27.
    plain = brute_force(q[:100], parts, "m4", blend == "sph-normalised")[0]
    assert np.abs(plain - ref_v[:100]).max() > 0.05 * np.abs(ref_v).max()
    # ...and so does the box: a box one part in 10^4 larger moves the images.
    moved = periodic_brute_force(q[:100] % 1.0, parts, "m4", blend == "sph-normalised", 1.0001)
    assert not agree(v[:100, 3], v[:100, 4:7], *moved)[0]


def test_a_periodic_scene_and_python_agree_with_the_probe(tmp_path):
    snap = snapshot(tmp_path / "snap.hdf5", "gadget")
    q = np.random.default_rng(4).uniform(0, 1, (60, 3))
    qcsv = str(tmp_path / "q.csv")
    np.savetxt(qcsv, q, delimiter=",", header="x,y,z", comments="")
    out = str(tmp_path / "v.csv")
    subprocess.run([tool("pbvo-probe"), "--points", snap, "--radius-from", "SmoothingLength",
                    "--value-from", "InternalEnergy", "--kernel", "m4", "--blend", "sph",
                    "--periodic-box", "0,0,0,1,1,1", "--queries", qcsv, "--out", out],
                   check=True, capture_output=True)
    v = np.loadtxt(out, delimiter=",", skiprows=1)[:, 3]
    points = pbvo.PointSet.load(snap, radius="SmoothingLength", value="InternalEnergy", sph=True,
                                periodic=True)
    assert points.domain == ((0, 0, 0), (1, 1, 1))
    assert len(points) > 1000  # the images across the faces are stored too
    np.testing.assert_array_equal(pbvo.PointField(points, kernel="m4", blend="sph").values(q), v)
    scene = (pbvo.SceneBuilder()
             .points("gas", snap, kernel="m4", blend="sph", radius="SmoothingLength",
                     value="InternalEnergy", periodic=True, opacity=[[0, 0], [100, 1]])
             .scene("gas").build())
    np.testing.assert_allclose(scene.evaluate(q, color=False)[0] * 100, v, rtol=1e-12)


@pytest.mark.parametrize("extra, message", [
    (["--periodic-box", "0,0,0,0.1,1,1"], "is not below the periodic box's side"),
    (["--periodic-box", "0,0,0,-1,1,1"], "must be finite and not empty"),
])
def test_bad_periodic_boxes_are_refused(tmp_path, extra, message):
    snap = snapshot(tmp_path / "snap.hdf5", "gadget")
    _, qcsv = queries(tmp_path, 5)
    r = subprocess.run([tool("pbvo-probe"), "--points", snap, "--radius-from", "SmoothingLength",
                        "--queries", qcsv, *extra], capture_output=True, text=True)
    assert r.returncode == 2 and message in r.stderr, r.stderr
