"""Render mode project against a brute force: each pixel's column integral against a fine
quadrature of the field itself along the pixel's ray (pbvo.PointField values, themselves checked
against a NumPy SPH sum in test_sph.py), for orthographic and perspective cameras (the eye inside
the cloud: rays start inside balls), a periodic box (rays end at its faces) and the sum blend;
the integral of the image against the closed form (the total mass); and the refusals."""

import math
import subprocess
import sys

import numpy as np
import pytest

import pbvo
from conftest import SOURCE, tool

MAKE = [sys.executable, str(SOURCE / "scripts" / "make_snapshot.py")]
NODES, WEIGHTS = np.polynomial.legendre.leggauss(6)


@pytest.fixture(scope="module")
def snap(tmp_path_factory):
    path = tmp_path_factory.mktemp("project") / "snap.hdf5"
    subprocess.run([*MAKE, str(path), "--n", "8", "--layout", "gadget"], check=True,
                   capture_output=True)
    return str(path)


def rays(camera, width, height):
    """Every pixel centre's ray as camera.cpp makes it: (origins, unit directions)."""
    eye, at, up = (np.array(camera[k], float) for k in ("eye", "at", "up"))
    forward = (at - eye) / np.linalg.norm(at - eye)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    ortho = camera.get("type") == "orthographic"
    half_h = 0.5 * camera["view_height"] if ortho else math.tan(math.radians(camera["fov"]) / 2)
    half_w = half_h * width / height
    px, py = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    sx = ((2 * px / width - 1) * half_w).reshape(-1, 1)
    sy = ((1 - 2 * py / height) * half_h).reshape(-1, 1)
    if ortho:
        return eye + right * sx + up * sy, np.tile(forward, (len(sx), 1))
    d = forward + right * sx + up * sy
    return np.tile(eye, (len(sx), 1)), d / np.linalg.norm(d, axis=1, keepdims=True)


def brute_force(field, origins, directions, t0, t1, panels=3000):
    """∫ V dl over [t0, t1] per ray: composite 6-point Gauss-Legendre on `panels` panels."""
    h = (t1 - t0) / panels
    t = (t0[:, None] + h[:, None] * (np.arange(panels)[:, None] + (NODES + 1) / 2).reshape(1, -1))
    q = origins[:, None, :] + directions[:, None, :] * t[:, :, None]
    v = field.values(q.reshape(-1, 3)).reshape(t.shape)
    w = np.tile(WEIGHTS / 2, panels)
    return (v * w).sum(axis=1) * h


def box_span(origins, directions, lo, hi):
    """[t0, t1] of each ray inside the box (t >= 0)."""
    with np.errstate(divide="ignore"):
        a = (lo - origins) / directions
        b = (hi - origins) / directions
    t0 = np.maximum(np.minimum(a, b).max(axis=1), 0.0)
    t1 = np.maximum(a, b).min(axis=1)
    return t0, np.maximum(t1, t0)


def render(snap, camera, width, blend="sph", periodic=False, kernel="m4", value="Density"):
    b = pbvo.SceneBuilder()
    b.points("gas", snap, radius="SmoothingLength", value=value, kernel=kernel, blend=blend,
             support="h", periodic=periodic)
    b.scene("gas")
    b.camera(width=width, height=width, **camera)
    return pbvo.render(b.build(), mode="project")


def field_of(snap, blend="sph", periodic=False, kernel="m4", value="Density"):
    points = pbvo.PointSet.load(snap, radius="SmoothingLength", value=value, support="h",
                                sph=blend == "sph", kernel=kernel, periodic=periodic)
    return pbvo.PointField(points, kernel=kernel, blend=blend)


CASES = {
    "orthographic": dict(camera=dict(type="orthographic", eye=(0.3, 0.8, 3.0), at=(0.5, 0.5, 0.5),
                                     up=(0, 1, 0), view_height=1.5)),
    "perspective, eye inside": dict(camera=dict(eye=(0.5, 0.45, 0.55), at=(0.9, 0.3, 0.2),
                                                up=(0, 1, 0), fov=70)),
    # Rays start on the plane through the eye: balls it cuts go ray by ray, those behind add 0.
    "orthographic, eye inside": dict(camera=dict(type="orthographic", eye=(0.5, 0.45, 0.55),
                                                 at=(0.9, 0.3, 0.2), up=(0, 1, 0),
                                                 view_height=1.2)),
    "periodic, oblique": dict(camera=dict(type="orthographic", eye=(2.5, 1.9, 2.2),
                                          at=(0.5, 0.5, 0.5), up=(0, 1, 0), view_height=1.8),
                              periodic=True),
    "sum blend, wendland": dict(camera=dict(type="orthographic", eye=(0.5, 0.5, -2.0),
                                            at=(0.5, 0.5, 0.5), up=(1, 0, 0), view_height=1.3),
                                blend="sum", kernel="wendland", value="InternalEnergy"),
}


@pytest.mark.parametrize("case", CASES)
def test_each_pixel_is_the_integral_of_the_field_along_its_ray(snap, case):
    c = CASES[case]
    width = 20
    opts = {k: v for k, v in c.items() if k != "camera"}
    image = render(snap, c["camera"], width, **opts)
    column = image.column.astype(np.float64).reshape(-1)
    o, d = rays(c["camera"], width, width)
    if opts.get("periodic"):
        t0, t1 = box_span(o, d, 0.0, 1.0)
    else:  # the balls lie within 0.3 of the unit cube
        t0, t1 = box_span(o, d, -0.3, 1.3)
    reference = brute_force(field_of(snap, **opts), o, d, t0, t1)
    big = reference > 1e-3 * reference.max()
    relative = np.abs(column[big] - reference[big]) / reference[big]
    print(f"{case}: {big.sum()} pixels, max relative error {relative.max():.2e}, "
          f"max |error| / max {np.abs(column - reference).max() / reference.max():.2e}")
    assert big.sum() > 0.5 * len(column)
    assert relative.max() < 1e-6
    assert np.abs(column - reference).max() < 1e-6 * reference.max()


def test_pixels_either_side_of_tile_edges_are_the_integrals_along_their_rays(snap):
    """Orthographic balls are drawn four rays at a time within tiles of 64² rays, each tile by
    one thread (render/ball_rows.cpp): the pixels beside the tile edges of a 140² image, where
    balls are cut and the last rays of a row are masked, against the brute force."""
    camera = CASES["orthographic"]["camera"]
    width = 140
    column = render(snap, camera, width).column.astype(np.float64).reshape(-1)
    o, d = rays(camera, width, width)
    edges, lines = np.array([62, 63, 64, 65, 126, 127, 128, 129]), np.arange(1, width, 7)
    pick = np.concatenate([(lines[:, None] * width + edges).reshape(-1),     # columns at edges
                           (edges[:, None] * width + lines).reshape(-1)])    # rows at edges
    t0, t1 = box_span(o[pick], d[pick], -0.3, 1.3)
    reference = brute_force(field_of(snap), o[pick], d[pick], t0, t1)
    big = reference > 1e-3 * reference.max()
    relative = np.abs(column[pick][big] - reference[big]) / reference[big]
    print(f"tile edges: {big.sum()} pixels, max relative error {relative.max():.2e}")
    assert big.sum() > 0.5 * len(pick)
    assert relative.max() < 1e-6


def test_the_image_integrates_to_the_total_mass(snap):
    import h5py
    with h5py.File(snap) as f:
        mass = f["Header"].attrs["MassTable"][0] * f["Header"].attrs["NumPart_ThisFile"][0]
    camera = dict(type="orthographic", eye=(0.5, 0.5, 3), at=(0.5, 0.5, 0.5), up=(0, 1, 0))
    wide = render(snap, {**camera, "view_height": 1.6}, 200)   # every ball inside the view
    open_error = wide.column.astype(np.float64).sum() * (1.6 / 200) ** 2 / mass - 1
    box = render(snap, {**camera, "view_height": 1.0}, 200, periodic=True)  # one period exactly
    periodic_error = box.column.astype(np.float64).sum() * (1.0 / 200) ** 2 / mass - 1
    print(f"mass: open box {open_error:.1e}, one period {periodic_error:.1e}")
    assert abs(open_error) < 1e-6
    assert abs(periodic_error) < 1e-5


@pytest.mark.parametrize("camera", [
    dict(eye=(0.5, 0.45, 0.55), at=(0.9, 0.3, 0.2), up=(0, 1, 0), fov=70),   # ray by ray
    dict(type="orthographic", eye=(0.3, 0.8, 3.0), at=(0.5, 0.5, 0.5), up=(0, 1, 0),
         view_height=1.5)])                                                  # four rays at a time
def test_the_image_does_not_depend_on_the_thread_count(snap, camera):
    b = pbvo.SceneBuilder()
    b.points("gas", snap, radius="SmoothingLength", value="Density", kernel="m4", blend="sph",
             support="h", periodic="fov" in camera)
    b.scene("gas")
    b.camera(width=96, height=96, spp=4, **camera)
    scene = b.build()
    one = pbvo.render(scene, mode="project", threads=1)
    two = pbvo.render(scene, mode="project", threads=2)
    assert one.column.tobytes() == two.column.tobytes()
    assert one.rgba.tobytes() == two.rgba.tobytes()
    assert one.stats["samples_evaluated"] == two.stats["samples_evaluated"] > 0


def test_refusals_name_what_has_no_exact_line_integral(snap, tmp_path):
    b = pbvo.SceneBuilder()
    b.points("a", snap, radius="SmoothingLength", value="Density", kernel="m4", blend="sph",
             support="h")
    b.points("b", snap, radius="SmoothingLength", value="Density", kernel="m4", blend="eq2")
    b.scene("union(a, b)")
    with pytest.raises(ValueError, match="CVG operator union"):
        pbvo.render(b.build(), mode="project", width=8, height=8)
    b.scene("b")
    with pytest.raises(ValueError, match="blend eq2"):
        pbvo.render(b.build(), mode="project", width=8, height=8)
    scene = tmp_path / "s.yaml"
    scene.write_text("objects:\n  v: {type: procedural, field: sphere}\nscene: v\n"
                     "render: {mode: project}\n")
    r = subprocess.run([tool("cvg-render"), str(scene), "-o", str(tmp_path / "o.png")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "'v' is not a point object" in r.stderr, r.stderr
    assert not (tmp_path / "o.png").exists()


def test_the_builder_and_the_file_take_the_same_projection_keys(snap, tmp_path):
    camera = dict(type="orthographic", eye=(0.5, 0.5, 3), at=(0.5, 0.5, 0.5), up=(0, 1, 0),
                  view_height=1.0, width=32, height=32)
    projection = {"scale": "linear", "range": (0.2, 1.5), "colormap": [(0, 0, 0, 0), (1, 1, 1, 1)]}
    b = pbvo.SceneBuilder()
    b.points("gas", snap, radius="SmoothingLength", value="Density", kernel="m4", blend="sph",
             support="h")
    b.scene("gas")
    b.camera(**camera)
    b.render(mode="project", projection=projection)
    built = pbvo.render(b.build())
    text = (f"objects:\n  gas: {{type: points, file: {snap}, radius: {{from: SmoothingLength}},\n"
            "        value: {from: Density}, kernel: m4, blend: sph, support: h}\nscene: gas\n"
            "camera: {type: orthographic, eye: [0.5, 0.5, 3], at: [0.5, 0.5, 0.5], up: [0, 1, 0],\n"
            "         view_height: 1, width: 32, height: 32}\n"
            "render: {mode: project, projection: {scale: linear, range: [0.2, 1.5],\n"
            "         colormap: [[0, 0, 0, 0], [1, 1, 1, 1]]}}\n")
    loaded = pbvo.render(pbvo.Scene.from_yaml(text))
    assert built.stats["column_range"] == loaded.stats["column_range"] == (0.2, 1.5)
    assert built.rgba.tobytes() == loaded.rgba.tobytes()
    # the grey map, linear over [0.2, 1.5]: every covered pixel's grey is its clamped position
    c = built.column.astype(np.float64)
    grey = np.clip((c - 0.2) / 1.3, 0, 1)
    covered = c > 0
    np.testing.assert_allclose(built.rgba[..., 0][covered], grey[covered], atol=1e-6)
    with pytest.raises(ValueError, match="range must be"):
        pbvo.SceneBuilder().render(projection={"range": (0, 1)})   # log needs lo > 0
    with pytest.raises(ValueError, match="unknown key 'scales'"):
        pbvo.SceneBuilder().render(projection={"scales": "log"})
    scene = tmp_path / "bad.yaml"
    scene.write_text(text.replace("range: [0.2, 1.5]", "range: [1.5, 0.2]"))
    r = subprocess.run([tool("cvg-render"), str(scene), "-o", str(tmp_path / "o.png")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "bad.yaml:7:60:" in r.stderr and "lo < hi" in r.stderr, r.stderr
