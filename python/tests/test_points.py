"""PointSet and PointField: NumPy in and out, values bit for bit against pbvo-probe, refused
arguments with messages naming them, and the GIL released while evaluating."""

import threading
import time

import numpy as np
import pytest

import pbvo
from conftest import probe


@pytest.fixture(scope="module")
def queries():
    rng = np.random.default_rng(7)
    lo, hi = np.array([-0.095, 0.03, -0.062]), np.array([0.062, 0.19, 0.06])
    return lo + (hi - lo) * rng.random((3000, 3))


def test_values_and_gradients_equal_pbvo_probe_bit_for_bit(tmp_path, bunny_path, queries):
    points = pbvo.PointSet.load(bunny_path, radius={"from": "confidence",
                                                    "map": [0, 1, 0.002, 0.006]})
    assert len(points) == 35947
    field = pbvo.PointField(points, kernel="wendland", index="kdtree", eta=0.8)
    v, g = field.values(queries, gradient=True)
    assert v.shape == (3000,) and g.shape == (3000, 3) and v.dtype == np.float64
    ref = probe(tmp_path, queries, "--points", bunny_path, "--radius-from", "confidence",
                "--radius-map", "0,1,0.002,0.006", "--kernel", "wendland", "--index", "octree",
                "--eta", "0.8", "--gradient")
    assert np.count_nonzero(v) > 300  # the queries meet the bunny (520 of 3000)
    assert np.array_equal(v, ref[:, 0])
    assert np.array_equal(g, ref[:, 1:4])
    assert np.array_equal(field.values(queries), v)  # without gradients, the same values


def test_points_from_arrays_in_any_layout_equal_the_file(tmp_path, bunny_path, queries):
    loaded = pbvo.PointSet.load(bunny_path, radius=0.004)
    # The file's vertices in input order, rebuilt as arrays: float64 C order, float32, and a
    # strided (Fortran-order) view; all three store the same points as the file.
    p = np.empty_like(loaded.positions)
    p[loaded.input_index] = loaded.positions
    ref = pbvo.PointField(loaded, index="brute").values(queries)
    for positions in (p, p.astype(np.float32).astype(np.float64), np.asfortranarray(p)):
        s = pbvo.PointSet(positions, 0.004)
        assert np.array_equal(pbvo.PointField(s, index="brute").values(queries), ref)
    # Queries in float32 or strided give the values of their float64 copy.
    f = pbvo.PointField(loaded, index="octree")
    q32 = queries.astype(np.float32)
    assert np.array_equal(f.values(q32), f.values(q32.astype(np.float64)))
    assert np.array_equal(f.values(np.asfortranarray(queries)), ref)


def test_values_equal_eq2_evaluated_in_numpy():
    """Eq. (2) (eta = 1) with Chen's kernel (1 - 2u^(2 a1) / (1 + u^2))^a2 in closed form, over
    every point by brute force in NumPy, at the stored positions, radii and values."""
    rng = np.random.default_rng(3)
    points = pbvo.PointSet(rng.random((200, 3)), 0.1 + 0.2 * rng.random(200), rng.random(200))
    q = rng.random((500, 3))
    got = pbvo.PointField(points, kernel="chen:alpha1=1.2,alpha2=3", index="cell-grid").values(q)
    p, r, v = points.positions, points.radii, points.values
    u = np.linalg.norm(q[:, None, :] - p[None, :, :], axis=2) / r
    a1, a2 = 1.2, 3.0
    w = np.where(u < 1, (1 - 2 * u ** (2 * a1) / (1 + u * u)).clip(0) ** a2, 0.0)
    s, ws = (w * v).sum(axis=1), w.sum(axis=1)
    ref = np.where(ws > 1, s / np.where(ws > 1, ws, 1), s)
    assert np.count_nonzero(ws > 1) > 50 and np.count_nonzero((ws > 0) & (ws < 1)) > 50
    assert np.allclose(got, ref, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("args, error, words", [
    (dict(positions=np.zeros((4, 3), dtype=np.complex128), radii=0.1), TypeError,
     "positions must hold numbers (float32, float64 or integers), got complex128"),
    (dict(positions=np.zeros((4, 2)), radii=0.1), ValueError,
     "positions must have shape (N, 3), got (4, 2)"),
    (dict(positions=np.zeros(12), radii=0.1), ValueError, "positions must have shape (N, 3)"),
    (dict(positions=np.zeros((4, 3)), radii=np.ones(3)), ValueError,
     "radii has 3 rows, positions 4"),
    (dict(positions=np.zeros((4, 3)), radii=np.ones((4, 1))), ValueError,
     "radii must have shape (N,), got (4, 1)"),
    (dict(positions=np.zeros((4, 3)), radii=0.1, values="a"), TypeError, "values must"),
    (dict(positions=np.zeros((4, 3)), radii=0.1, colors=np.full((4, 3), "a")),
     TypeError, "colors must hold numbers (float32, float64 or integers), got <U1"),
    (dict(positions=np.zeros((4, 3)), radii=None), ValueError, "radii must be given"),
    (dict(positions=np.array([[0, 0, 0], [np.nan, 0, 0.]]), radii=0.1), ValueError,
     "PointSet: point 1: non-finite"),
    (dict(positions=np.zeros((2, 3)), radii=np.array([0.1, -1])), ValueError,
     "PointSet: point 1"),
    (dict(positions=np.zeros((0, 3)), radii=0.1), ValueError, "PointSet:"),
])
def test_point_arrays_are_refused_with_messages_naming_them(args, error, words):
    with pytest.raises(error) as e:
        pbvo.PointSet(**args)
    assert words in str(e.value)


def test_field_arguments_are_refused_with_messages_naming_them():
    points = pbvo.PointSet(np.zeros((3, 3)), 0.5)
    for kwargs, words in [(dict(kernel="chen:alpha1=-1"), "kernel: "),
                          (dict(kernel="gauss"), "kernel: "),
                          (dict(index="octtree"), "index: "),
                          (dict(eta=2.0), "eta: "),
                          (dict(blend="max"), "blend must be eq2")]:
        with pytest.raises(ValueError) as e:
            pbvo.PointField(points, **kwargs)
        assert words in str(e.value), (kwargs, str(e.value))
    with pytest.raises(TypeError, match="points must be a pbvo.PointSet, got ndarray"):
        pbvo.PointField(np.zeros((3, 3)))
    field = pbvo.PointField(points)
    with pytest.raises(ValueError, match=r"q must have shape \(N, 3\), got \(3,\)"):
        field.values(np.zeros(3))
    with pytest.raises(ValueError, match="threads must be >= 1, got 0"):
        field.values(np.zeros((2, 3)), threads=0)
    with pytest.raises(pbvo.Error) as e:
        pbvo.PointSet.load("no-such.ply", radius=0.1)
    assert e.value.file == "no-such.ply" and "no-such.ply" in str(e.value)


def test_the_gil_is_released_while_evaluating(bunny_path):
    """While one thread is inside values(), another runs Python code: with the GIL held it
    could not run at all until values() returned."""
    points = pbvo.PointSet.load(bunny_path, radius=0.004)
    field = pbvo.PointField(points, index="brute")
    rng = np.random.default_rng(1)
    q = np.array([-0.09, 0.03, -0.06]) + np.array([0.15, 0.16, 0.12]) * rng.random((4000, 3))
    inside = threading.Event()
    done = threading.Event()
    ticks_while_inside = 0

    def evaluate():
        inside.set()
        field.values(q, threads=1)
        done.set()

    t = threading.Thread(target=evaluate)
    t.start()
    inside.wait()
    while not done.is_set():
        ticks_while_inside += 1
        time.sleep(0)
    t.join()
    assert ticks_while_inside > 100

    # How long two such calls take at once against one: benchmarks/python-overhead (timings are
    # measured there, not asserted here).
