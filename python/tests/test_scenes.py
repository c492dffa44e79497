"""Scenes from files, text, dicts and the builder: the same image bytes, evaluation bit for bit
against pbvo-probe, errors with their positions, renders and extraction."""

import json

import numpy as np
import pytest

import pbvo
from conftest import SOURCE, probe

EXAMPLE = SOURCE / "scenes" / "example.yaml"
DATA = SOURCE / "data"


def example_built_in_python(points=None, head=None):
    """scenes/example.yaml, call by call (data from files, or the given objects in memory)."""
    b = pbvo.SceneBuilder()
    bunny = points or str(DATA / "stanford-bunny" / "bun_zipper.ply")
    radius = None if points else {"from": "confidence", "map": [0, 1, 0.002, 0.006]}
    b.points("bunny", bunny, kernel="chen:alpha1=1.2,alpha2=3", eta=1, radius=radius,
             value=None if points else 1, index="octree", color=(0.9, 0.75, 0.6))
    b.procedural("cyl", "cylinder", bbox=((-0.03, 0.05, -0.08), (0.03, 0.11, 0.08)),
                 opacity=[(0, 0), (0.01, 0.3), (0.5, 0.3), (0.51, 1), (1, 1)],
                 color=(0.8, 0.1, 0.1))
    b.volume("head", head or str(DATA / "mri" / "ch2.nii.gz"),
             bbox=((-0.09, 0.03, -0.06), (0.06, 0.19, 0.06)),
             opacity=[(0, 0), (60, 0), (120, 1)], color=(0.9, 0.9, 0.9))
    b.cvg("hollow", "difference(bunny, cyl)")
    t = np.eye(4)
    t[0, 3] = 0.2
    b.cvg("hollow2", "hollow", transform=t)
    b.scene("union(hollow, hollow2, head)")
    b.camera(type="perspective", eye=(0, 0.11, 0.4), at=(-0.017, 0.11, 0), up=(0, 1, 0),
             fov=30, width=512, height=512)
    b.render(mode="dvr", step=0.0005)
    return b.build()


def same_bytes(a, b):
    return a.rgba.tobytes() == b.rgba.tobytes() and (
        (a.depth is None and b.depth is None) or a.depth.tobytes() == b.depth.tobytes())


@pytest.mark.parametrize("mode", ["dvr", "iso"])
def test_the_example_built_in_python_renders_the_bytes_of_its_yaml(mode):
    from_file = pbvo.Scene.load(str(EXAMPLE))
    text = EXAMPLE.read_text().replace("data_path: [../data]", f"data_path: [{DATA}]")
    from_text = pbvo.Scene.from_yaml(text)
    built = example_built_in_python()
    in_memory = example_built_in_python(
        points=pbvo.PointSet.load(str(DATA / "stanford-bunny" / "bun_zipper.ply"),
                                  radius={"from": "confidence", "map": [0, 1, 0.002, 0.006]}),
        head=pbvo.Volume.load(str(DATA / "mri" / "ch2.nii.gz")))
    kw = dict(width=64, height=64, step=0.002, mode=mode)
    ref = pbvo.render(from_file, **kw)
    assert ref.rgba.shape == (64, 64, 4) and ref.rgba.dtype == np.float32
    assert (ref.depth is not None) == (mode == "iso")
    assert ref.rgba[..., 3].sum() > 200  # the view shows the scene
    assert ref.stats["rays"] == 64 * 64 and ref.stats["step"] == 0.002
    for scene in (from_text, built, in_memory):
        assert same_bytes(pbvo.render(scene, **kw), ref)
    swept = pbvo.render(from_file, sweep=True, **kw)
    assert same_bytes(swept, ref)  # ray sweeps give the image of index queries, bit for bit
    assert swept.stats["point_queries"] == ref.stats["point_queries"]


def test_a_dict_is_a_scene_file_loaded():
    d = {"objects": {"a": {"type": "procedural", "field": "sphere",
                           "bbox": [[-1, -1, -1], [1, 1, 1]]}},
         "scene": "a", "camera": {"eye": [0, 0, 4], "at": [0, 0, 0], "width": 16, "height": 16}}
    b = pbvo.SceneBuilder()
    b.procedural("a", "sphere", bbox=((-1, -1, -1), (1, 1, 1)))
    b.scene("a")
    b.camera(eye=(0, 0, 4), at=(0, 0, 0), width=16, height=16)
    assert same_bytes(pbvo.render(pbvo.Scene.from_dict(d)), pbvo.render(b.build()))
    with pytest.raises(pbvo.Error) as e:
        pbvo.Scene.from_dict({"objects": {"a": {"type": "procedural", "field": "spher"}},
                              "scene": "a"})
    assert e.value.file == "<dict>" and e.value.line == 5 and "unknown field 'spher'" in str(e.value)
    with pytest.raises(TypeError, match="d must be a dict, got list"):
        pbvo.Scene.from_dict([])


def test_evaluate_equals_pbvo_probe_bit_for_bit(tmp_path):
    scene = pbvo.Scene.load(str(EXAMPLE))
    rng = np.random.default_rng(5)
    q = np.array([-0.1, 0.03, -0.07]) + np.array([0.36, 0.16, 0.14]) * rng.random((2000, 3))
    o, r, g, b, grad = scene.evaluate(q, gradient=True)
    ref = probe(tmp_path, q, "--scene", str(EXAMPLE), "--gradient")
    assert np.count_nonzero(o) > 200 and o.shape == (2000,) and grad.shape == (2000, 3)
    assert np.array_equal(o, ref[:, 0])
    assert np.array_equal(np.stack([r, g, b], axis=1), ref[:, 1:4])
    assert np.array_equal(grad, ref[:, 4:7])
    o2, r2, g2, b2 = scene.evaluate(q, color=False)
    assert np.array_equal(o2, o) and r2 is None and g2 is None and b2 is None


def test_errors_carry_file_line_and_column(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("objects:\n  a: {type: procedural, field: sphere}\n"
                   "  b: {type: points, file: nowhere.ply, eta: 3}\n"
                   "camera: {fov: 200}\nscene: union(a, c)\n")
    with pytest.raises(pbvo.Error) as e:
        pbvo.Scene.load(str(bad))
    err = e.value
    assert [(x.file, x.line, x.column) for x in err.errors] == [
        (str(bad), 3, 45), (str(bad), 4, 15)]
    assert err.errors[0].message == "object 'b': eta must be in [0, 1], got 3"
    assert err.errors[1].message == "camera: fov must be in (0, 180), got 200"
    assert (err.file, err.line, err.column) == (str(bad), 3, 45)
    assert str(err).splitlines() == [str(x) for x in err.errors]
    # The builder's: the same message without a file, and a term's position in it.
    b = pbvo.SceneBuilder()
    b.procedural("ball", "sphere")
    b.camera(fov=200)
    b.scene("a")
    with pytest.raises(pbvo.Error) as e:
        b.build()
    assert [(x.file, x.message) for x in e.value.errors] == [
        (None, "camera: fov must be in (0, 180), got 200")]
    b = pbvo.SceneBuilder()
    b.procedural("ball", "sphere")
    b.scene("union(ball, bal)")
    with pytest.raises(pbvo.Error) as e:
        b.build()
    assert [(x.file, x.line, x.column, x.message) for x in e.value.errors] == [
        ("scene term", 1, 13, "unknown object id 'bal' (did you mean 'ball'?)")]
    with pytest.raises(TypeError, match="camera\\(\\) got an unexpected keyword 'fvo'"):
        pbvo.SceneBuilder().camera(fvo=30)
    with pytest.raises(ValueError, match="field: unknown field 'spher'"):
        pbvo.SceneBuilder().procedural("a", "spher")
    with pytest.raises(ValueError, match="transform must have shape"):
        pbvo.SceneBuilder().cvg("c", "a", transform=np.eye(3))
    with pytest.raises(ValueError, match="mode must be dvr, iso or project, got 'mip'"):
        pbvo.render(pbvo.Scene.from_dict({"objects": {"a": {"type": "procedural",
                                                            "field": "sphere"}},
                                          "scene": "a"}), mode="mip")


def test_a_volume_from_an_array_is_indexed_x_y_z_and_placed_by_its_origin():
    rng = np.random.default_rng(2)
    a = rng.random((6, 5, 4)).astype(np.float32)
    v = pbvo.Volume(a, voxel_size=(0.5, 0.25, 2), origin=(10, -3, 1))
    assert v.shape == (6, 5, 4) and v.voxel_size == (0.5, 0.25, 2)
    b = pbvo.SceneBuilder()
    b.volume("v", v)
    b.scene("v")
    scene = b.build()
    i, j, k = np.meshgrid(np.arange(6), np.arange(5), np.arange(4), indexing="ij")
    world = np.stack([10 + 0.5 * i, -3 + 0.25 * j, 1 + 2.0 * k], axis=-1).reshape(-1, 3)
    got = scene.evaluate(world, color=False)[0]
    assert np.array_equal(got, a.reshape(-1).astype(np.float64))  # at voxels: their values
    # Midway between voxels along x: the linear interpolant.
    mid = world[(i < 5).reshape(-1)] + [0.25, 0, 0]
    lo = a[:5].reshape(-1).astype(np.float64)
    hi = a[1:].reshape(-1).astype(np.float64)
    assert np.allclose(scene.evaluate(mid, color=False)[0], 0.5 * (lo + hi), atol=1e-7)
    with pytest.raises(ValueError, match=r"array must have shape"):
        pbvo.Volume(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="Volume: .*finite"):
        pbvo.Volume(np.full((2, 2, 2), np.nan))


def test_a_delaunay_points_object_interpolates_barycentrically():
    # One tetrahedron: V is the barycentric mix of its four values, 0 outside it (x + y + z > 1).
    corners = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)
    values = np.array([0.125, 0.25, 0.5, 0.75])
    b = pbvo.SceneBuilder()
    b.points("t", pbvo.PointSet(corners, np.full(4, 0.01), values=values), field="delaunay",
             max_edge=2, opacity=[(0, 0), (1, 1)])
    b.scene("t")
    scene = b.build()
    rng = np.random.default_rng(4)
    w = rng.dirichlet(np.ones(4), size=200)  # barycentric weights, each row summing to 1
    O = scene.evaluate(w @ corners, color=False)[0]
    assert np.allclose(O, w @ values, rtol=0, atol=1e-14)
    assert scene.evaluate(np.array([[0.9, 0.9, 0.9]]), color=False)[0][0] == 0
    with pytest.raises(ValueError, match="field must be 'rbf' or 'delaunay'"):
        pbvo.SceneBuilder().points("t", pbvo.PointSet(corners, np.full(4, 0.01)), field="voronoi")


def test_extract_keeps_the_voxels_within_epsilon_of_iso():
    rng = np.random.default_rng(4)
    a = rng.random((12, 10, 8))
    a32 = a.astype(np.float32).astype(np.float64)  # the volume's float voxels
    lo, hi = a32.min(), a32.max()
    points = pbvo.extract(pbvo.Volume(a), iso="40%", epsilon="5%", direction="above", radius=1.5)
    tau = lo + 0.4 * (hi - lo)
    eps = 0.05 * (hi - lo)
    keep = (a32 >= tau) & (a32 <= tau + eps)
    assert len(points) == np.count_nonzero(keep) > 20
    got = {tuple(p) for p in np.round(points.positions).astype(int)}
    assert got == {tuple(x) for x in np.argwhere(keep)}
    assert np.all(points.radii == 1.5)
    with pytest.raises(ValueError, match="iso must be a number or a percentage"):
        pbvo.extract(pbvo.Volume(a), iso="forty")
    with pytest.raises(ValueError, match="direction must be"):
        pbvo.extract(pbvo.Volume(a), direction="up")


def nifti_float32(path, values, srow):
    """A NIfTI-1 file of float32 voxels (values indexed [x, y, z]) whose sform is srow (3 x 4)."""
    import struct
    h = bytearray(352)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, 3, *values.shape, 1, 1, 1, 1)
    struct.pack_into("<hh", h, 70, 16, 32)
    struct.pack_into("<8f", h, 76, 1, 1, 1, 1, 1, 1, 1, 1)
    struct.pack_into("<f", h, 108, 352.0)
    struct.pack_into("<h", h, 254, 1)
    struct.pack_into("<12f", h, 280, *np.asarray(srow, dtype=np.float64).reshape(-1))
    h[344:348] = b"n+1\0"
    path.write_bytes(bytes(h) + values.astype("<f4").tobytes(order="F"))


def test_a_volume_in_its_file_frame_with_nan_voxels_as_background(tmp_path):
    rng = np.random.default_rng(8)
    a = rng.random((5, 4, 3)).astype(np.float32) + 1
    a[0, 0, 0] = np.nan
    a[4, 3, 2] = np.inf
    srow = [[0, -2, 0, 10.5], [1.5, 0, 0, -4], [0, 0, 3, 7.25]]  # a turn about z, scaled
    nifti_float32(tmp_path / "m.nii", a, srow)
    with pytest.raises(pbvo.Error, match=r"m.nii: voxel \(0, 0, 0\) is not finite \(non_finite: "):
        pbvo.Volume.load(str(tmp_path / "m.nii"))
    v = pbvo.Volume.load(str(tmp_path / "m.nii"), non_finite="background")
    assert v.non_finite_voxels == 2
    assert np.array_equal(np.array(v.file_frame), np.array(srow + [[0, 0, 0, 1]]))
    b = pbvo.SceneBuilder()
    b.volume("v", str(tmp_path / "m.nii"), frame="file", non_finite="background",
             opacity=[(0, 0), (4, 1)])
    b.scene("v")
    scene = b.build()
    assert scene.stats["files"][0]["non_finite_voxels"] == 2
    i, j, k = np.meshgrid(np.arange(5), np.arange(4), np.arange(3), indexing="ij")
    ijk = np.stack([i, j, k], axis=-1).reshape(-1, 3).astype(np.float64)
    world = ijk @ np.array(srow)[:, :3].T + np.array(srow)[:, 3]
    want = np.where(np.isfinite(a), a, 0).reshape(-1).astype(np.float64) / 4
    assert np.allclose(scene.evaluate(world, color=False)[0], want, rtol=0, atol=1e-15)
    points = pbvo.extract(v, iso=1.5, epsilon="100%", direction="above", radius=1, file_frame=True)
    assert len(points) > 20
    frame = np.array(srow)
    ijk_of = np.linalg.solve(frame[:, :3], (np.array(points.positions) - frame[:, 3]).T).T
    assert np.allclose(ijk_of, np.round(ijk_of), atol=1e-4)  # each at the frame image of a voxel
    with pytest.raises(ValueError, match="non_finite must be 'refuse' or 'background'"):
        pbvo.Volume.load(str(tmp_path / "m.nii"), non_finite="skip")
    with pytest.raises(ValueError, match="frame='file' applies to volumes loaded from files"):
        pbvo.SceneBuilder().volume("a", pbvo.Volume(np.ones((2, 2, 2)), origin=(1, 2, 3)),
                                   frame="file")
    assert pbvo.Volume.load(str(tmp_path / "m.nii"), non_finite="background").non_finite_voxels == 2
    b2 = pbvo.SceneBuilder()  # a loaded Volume in its file's frame, as the path is
    b2.volume("v", v, frame="file", opacity=[(0, 0), (4, 1)])
    b2.scene("v")
    assert np.array_equal(b2.build().evaluate(world, color=False)[0],
                          scene.evaluate(world, color=False)[0])
    with pytest.raises(ValueError, match="frame must be 'voxels' or 'file'"):
        pbvo.SceneBuilder().volume("v", str(tmp_path / "m.nii"), frame="scanner")


def test_a_points_colour_from_a_property_through_a_colour_map(tmp_path):
    ply = tmp_path / "c.ply"
    ply.write_text("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                   "property float z\nproperty float t\nend_header\n0 0 0 0\n1 0 0 1\n")
    b = pbvo.SceneBuilder()
    b.points("c", str(ply), radius=0.75, value=1,
             color={"from": "t", "map": (0, 1, 0, 1), "colormap": [(0, 1, 0, 0), (1, 0, 0, 1)]})
    b.scene("c")
    scene = b.build()
    o, r, g, bl = scene.evaluate(np.array([[0.0, 0, 0], [0.5, 0, 0], [1, 0, 0]]))
    # At each point only its own colour (the other is 1 away, beyond r); midway the equal mix.
    assert np.allclose(r, [1, 0.5, 0]) and np.allclose(bl, [0, 0.5, 1]) and np.all(g == 0)
    with pytest.raises(ValueError, match="unknown key 'colourmap'"):
        pbvo.SceneBuilder().points("c", str(ply), radius=1, color={"from": "t", "colourmap": []})


def test_points_extracted_in_the_mri_frame_sit_on_their_voxels_under_frame_file():
    head = str(DATA / "mri" / "ch2.nii.gz")
    volume = pbvo.Volume.load(head)
    skin = pbvo.extract(volume, iso="15%", epsilon="4%", direction="above", radius=3,
                        file_frame=True)
    p = np.array(skin.positions)
    lo, hi = 0.15 * 254, 0.19 * 254  # the selected range [iso, iso + eps] of values 0..254
    for frame, misplaced in (("file", 0), ("voxels", len(p) // 2)):
        b = pbvo.SceneBuilder()
        b.volume("head", head, frame=frame, opacity=[(0, 0), (255, 1)])
        b.scene("head")
        v = 255 * b.build().evaluate(p, color=False)[0]
        outside = np.count_nonzero((v < lo - 1e-9) | (v > hi + 1e-9))
        # In the file's frame each point samples its own voxel; placed by voxel indices most miss.
        assert (outside == 0) if frame == "file" else (outside > misplaced), (frame, outside)
