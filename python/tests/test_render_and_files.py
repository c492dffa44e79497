"""render()'s settings (camera, iso, background, progress), what an empty image says, files
written and read back (images, point sets, volumes, raw voxels), and argument errors that name
the argument instead of printing it."""

import math
import subprocess
import warnings

import numpy as np
import pytest

import pbvo
from conftest import tool

SPHERE = {
    "objects": {"s": {"type": "procedural", "field": "sphere",
                      "bbox": [[10, 0, 0], [12, 1, 0.5]], "opacity": [[0, 0], [1, 0.6]]}},
    "scene": "s",
    "render": {"step": 0.02},
}


def sphere():
    return pbvo.Scene.from_dict(SPHERE)


def projected(camera, p, width, height):
    """p on the image of a perspective camera dict, in half-image units (pinhole model)."""
    eye, at, up = (np.array(camera[k], float) for k in ("eye", "at", "up"))
    f = (at - eye) / np.linalg.norm(at - eye)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    d = np.asarray(p, float) - eye
    t = math.tan(math.radians(camera["fov"]) / 2)
    return d @ r / (d @ f) / (t * width / height), d @ u / (d @ f) / t


def test_a_scene_without_a_camera_is_framed_and_its_camera_can_be_passed_back():
    scene = sphere()
    framed = pbvo.render(scene, width=40, height=30)
    cam = framed.stats["camera"]
    assert framed.stats["camera_source"] == "framed"
    corners = [(x, y, z) for x in (10, 12) for y in (0, 1) for z in (0, 0.5)]
    widest = max(max(abs(c) for c in projected(cam, p, 40, 30)) for p in corners)
    assert widest == pytest.approx(1 / 1.1, rel=1e-9)
    assert framed.rgba[..., 3].max() > 0.3
    again = pbvo.render(scene, width=40, height=30, camera=dict(cam))
    assert np.array_equal(again.rgba, framed.rgba)
    keywords = pbvo.render(scene, width=40, height=30, eye=cam["eye"], at=cam["at"], fov=30)
    assert np.array_equal(keywords.rgba, framed.rgba)
    with pytest.warns(RuntimeWarning, match="no ray met the scene's bounds"):
        away = pbvo.render(scene, width=8, height=8, eye=(0, 0, 0), at=(-1, 0, 0))
    assert away.stats["covered_rays"] == 0 and away.rgba.max() == 0


def test_iso_background_and_the_empty_image_warning():
    scene = sphere()
    with pytest.warns(RuntimeWarning, match=r"iso threshold 0.95 is above the largest O met "
                                            r"along the rays, 0\.5"):
        empty = pbvo.render(scene, width=24, height=24, mode="iso")
    assert empty.stats["max_opacity"] < 0.6 and empty.stats["empty_image"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        hit = pbvo.render(scene, width=24, height=24, mode="iso", iso=0.3)
    assert hit.stats["empty_image"] is None and hit.stats["iso"] == 0.3
    assert np.isfinite(hit.depth).any() and hit.stats["covered_rays"] > 0
    blue = pbvo.render(scene, width=8, height=8, background=(0, 0, 1))
    assert blue.stats["background"] == (0, 0, 1)


def test_stats_keys_are_those_of_the_stats_doc():
    st = pbvo.render(sphere(), width=8, height=8, reference_step=0.04, tile=4).stats
    for key in ("render_seconds", "samples_evaluated", "samples_skipped", "rays",
                "iso_refinement_evaluations", "refined_segments", "active_intervals",
                "rays_in_bounds", "covered_rays", "samples_with_opacity", "max_opacity"):
        assert key in st, key
    assert st["rays"] == 64 and st["reference_step"] == 0.04 and st["tiles"] == 4


def test_progress_is_called_up_to_one_and_its_exceptions_are_raised():
    seen = []
    pbvo.render(sphere(), width=32, height=32, tile=8, progress=seen.append)
    assert len(seen) == 16 and seen == sorted(seen) and seen[-1] == 1.0

    def fail(fraction):
        raise KeyError("stop")

    with pytest.raises(KeyError, match="stop"):
        pbvo.render(sphere(), width=8, height=8, progress=fail)
    with pytest.raises(TypeError, match="progress must be callable"):
        pbvo.render(sphere(), width=8, height=8, progress=3)


def test_a_rendering_saves_as_png_jpg_tif_and_exr(tmp_path):
    r = pbvo.render(sphere(), width=20, height=10, background=(0, 0, 1))
    for name in ("a.png", "a.jpg", "a.tif", "a.exr"):
        r.save(tmp_path / name)
        assert (tmp_path / name).stat().st_size > 0
    with pytest.raises(pbvo.Error, match="a.bmp: unknown image format"):
        r.save(tmp_path / "a.bmp")
    with pytest.raises(pbvo.Error, match="the folder .* does not exist"):
        r.save(tmp_path / "missing" / "a.png")


def test_point_sets_and_volumes_save_and_load_back(tmp_path):
    rng = np.random.default_rng(3)
    pos = rng.random((50, 3))
    points = pbvo.PointSet(pos, 0.1, values=rng.random(50))
    points.save(tmp_path / "p.ply")
    back = pbvo.PointSet.load(str(tmp_path / "p.ply"))
    assert np.allclose(back.positions, points.positions, rtol=0, atol=1e-8)  # re-stored
    assert np.array_equal(back.radii, points.radii) and np.array_equal(back.values, points.values)

    a = rng.random((6, 5, 4)).astype(np.float32) + 0.5
    vol = pbvo.Volume(a, voxel_size=(0.5, 0.25, 2))
    assert np.array_equal(vol.voxels(), a)
    for name in ("v.vdb", "v.nii", "v.nii.gz"):
        vol.save(str(tmp_path / name))
        loaded = pbvo.Volume.load(str(tmp_path / name))
        assert np.array_equal(loaded.voxels(), a), name
        assert loaded.voxel_size == (0.5, 0.25, 2), name
    with pytest.raises(ValueError, match="path must end with .vdb, .nii or .nii.gz"):
        vol.save(str(tmp_path / "v.raw"))


def test_volume_load_reads_raw_voxels_and_refuses_a_wrong_layout(tmp_path):
    a = (np.arange(4 * 3 * 2, dtype=np.int16).reshape(2, 3, 4) * 7 - 50)  # [z, y, x]
    (tmp_path / "v.raw").write_bytes(b"HEAD" + a.astype(">i2").tobytes())
    v = pbvo.Volume.load(str(tmp_path / "v.raw"), dims=(4, 3, 2), type="int16", endian="big",
                         offset=4)
    assert np.array_equal(v.voxels(), a.transpose(2, 1, 0).astype(np.float32))
    with pytest.raises(pbvo.Error, match=r"raw volume larger than its layout: 4 x 3 x 1 int16"):
        pbvo.Volume.load(str(tmp_path / "v.raw"), dims=(4, 3, 1), type="int16", offset=4)
    with pytest.raises(ValueError, match="give dims too"):
        pbvo.Volume.load(str(tmp_path / "v.raw"), type="int16")


def test_integer_arrays_are_converted():
    points = pbvo.PointSet(np.array([[0, 0, 0], [1, 0, 0]]), 1)
    field = pbvo.PointField(points)
    assert field.values([[0, 0, 0]])[0] == pytest.approx(1.0)
    assert pbvo.Volume(np.ones((2, 2, 2), dtype=np.uint8)).max == 1


def test_argument_errors_name_the_argument_and_never_print_an_array():
    big = np.zeros((200000, 3))
    with pytest.raises(TypeError) as e:
        pbvo.PointSet(big)
    assert "PointSet(): missing argument 'radii'" in str(e.value) and len(str(e.value)) < 200
    b = pbvo.SceneBuilder()
    with pytest.raises(TypeError) as e:
        b.points("p", pbvo.PointSet(big[:10], 0.1), radious=0.1)
    assert "SceneBuilder.points(): unknown keyword 'radious' (did you mean 'radius'?)" in \
        str(e.value) and len(str(e.value)) < 400
    with pytest.raises(TypeError, match=r"render\(\) got an unexpected keyword argument"):
        pbvo.render(sphere(), isoo=0.5)
    with pytest.raises(ValueError, match=r"array must have shape \(X, Y, Z\), got \(4, 4\)"):
        pbvo.Volume(np.zeros((4, 4)))
    with pytest.raises(ValueError, match="camera: unknown key 'eyes'"):
        pbvo.render(sphere(), camera={"eyes": (0, 0, 1)})


# One set of defaults: each row's value is the default of every surface that takes it (each
# surface takes it from the library's PointObject, Kernel and ExtractOptions, as scene files do).
DEFAULTS = [
    # (setting, value, [(surface, how its help shows the default, {} the value)])
    ("index", "auto", [("pbvo-probe", "--index TEXT={}"), ("PointField", "index: str = '{}'"),
                       ("SceneBuilder.points", "index: str = '{}'")]),
    ("kernel", "chen:alpha1=1.2,alpha2=3",
     [("pbvo-probe", "--kernel TEXT={}"), ("PointField", "kernel: str = '{}'"),
      ("SceneBuilder.points", "kernel: str = '{}'")]),
    ("epsilon", "1%", [("pbvo-extract", "--epsilon TEXT={}"), ("extract", "epsilon: object = '{}'")]),
]


def surface_text(surface):
    if surface.startswith("pbvo-"):
        return subprocess.run([tool(surface), "--help"], capture_output=True, text=True).stdout
    target = {"PointField": pbvo.PointField.__init__, "SceneBuilder.points":
              pbvo.SceneBuilder.points, "extract": pbvo.extract}[surface]
    return " ".join(target.__doc__.split())


@pytest.mark.parametrize("setting,value,surfaces", DEFAULTS, ids=[d[0] for d in DEFAULTS])
def test_one_set_of_defaults(setting, value, surfaces):
    for surface, shown in surfaces:
        assert shown.format(value) in " ".join(surface_text(surface).split()), (setting, surface)


def test_named_properties_of_points_in_memory_map_as_a_files_do(tmp_path):
    rng = np.random.default_rng(5)
    pos = rng.random((400, 3))
    temperature = rng.random(400)
    with open(tmp_path / "t.ply", "wb") as f:
        f.write(b"ply\nformat binary_little_endian 1.0\nelement vertex 400\n"
                b"property double x\nproperty double y\nproperty double z\n"
                b"property double temperature\nend_header\n")
        f.write(np.column_stack([pos, temperature]).astype("<f8").tobytes())
    memory = pbvo.PointSet(pos, 0.08, properties={"temperature": temperature})
    assert np.array_equal(memory.properties["temperature"], temperature)
    keys = dict(radius=0.08, value={"from": "temperature", "map": [0, 1, 0.2, 0.9]},
                color={"from": "temperature", "colormap": [(0, 0, 0, 1), (1, 1, 0.5, 0)]},
                opacity=[(0, 0), (1, 0.7)])
    scenes = []
    for points in (memory, str(tmp_path / "t.ply")):
        b = pbvo.SceneBuilder()
        b.points("p", points, **keys)
        b.scene("p")
        scenes.append(b.build())
    q = rng.random((300, 3))
    a, b_ = (s.evaluate(q) for s in scenes)
    assert all(np.array_equal(x, y) for x, y in zip(a, b_))
    assert a[0].max() > 0.1  # the points reach the queries
    with pytest.raises(pbvo.Error, match="no vertex property 'pressure'"):
        b = pbvo.SceneBuilder()
        b.points("p", memory, value={"from": "pressure"})
        b.scene("p")
        b.build()
    with pytest.raises(ValueError, match="temperature has 3 rows, positions 400"):
        pbvo.PointSet(pos, 0.08, properties={"temperature": np.ones(3)})


def cloud(n=300, seed=7):
    rng = np.random.default_rng(seed)
    return rng.random((n, 3)), rng.random(n)


def write_pcd(path, pos, t, data):
    """A PCD v0.7 file as pcl::io::savePCDFile writes it: x y z float, temperature float, rgb
    packed in a float's bits."""
    n = len(pos)
    rgb = (np.arange(n, dtype=np.uint32) % 256) << 16 | np.uint32(0x0080ff)
    header = ("# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
              "FIELDS x y z temperature rgb\nSIZE 4 4 4 4 4\nTYPE F F F F F\nCOUNT 1 1 1 1 1\n"
              f"WIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n")
    f32 = np.column_stack([pos, t]).astype("<f4")
    with open(path, "wb") as f:
        f.write(header.encode())
        if data == "ascii":
            for row, c in zip(f32, rgb.view(np.float32)):
                f.write((" ".join(repr(float(v)) for v in row) + f" {float(c)!r}\n").encode())
        else:
            rec = np.zeros(n, dtype=[("p", "<f4", 4), ("rgb", "<u4")])
            rec["p"], rec["rgb"] = f32, rgb
            f.write(rec.tobytes())
    return f32[:, :3].astype(np.float64), rgb


def write_las(path, pos, t, fmt):
    """An uncompressed LAS 1.2 (format 2: RGB) or 1.4 (format 7: RGB, GPS time) file, header and
    point records packed with NumPy as the ASPRS specification lays them out."""
    n = len(pos)
    scale, offset = 1e-4, np.array([10.0, -20.0, 300.0])
    xyz = np.round((pos + offset - offset) / scale).astype("<i4")  # offset 0 in the file
    header_size = 227 if fmt == 2 else 375
    h = bytearray(header_size)
    h[0:4] = b"LASF"
    h[24], h[25] = 1, 2 if fmt == 2 else 4
    np.frombuffer(h, "<u2", 1, 94)[:] = header_size
    np.frombuffer(h, "<u4", 1, 96)[:] = header_size
    h[104] = fmt
    rec_len = 26 if fmt == 2 else 36
    np.frombuffer(h, "<u2", 1, 105)[:] = rec_len
    np.frombuffer(h, "<u4", 1, 107)[:] = n if fmt == 2 else 0
    np.frombuffer(h, "<f8", 3, 131)[:] = scale
    np.frombuffer(h, "<f8", 3, 155)[:] = 0
    if fmt == 7:
        np.frombuffer(h, "<u8", 1, 247)[:] = n
    intensity = (t * 65535).astype("<u2")
    red = np.arange(n, dtype="<u2") * 100
    if fmt == 2:
        rec = np.zeros(n, dtype=[("xyz", "<i4", 3), ("i", "<u2"), ("ret", "u1"), ("cls", "u1"),
                                 ("ang", "i1"), ("ud", "u1"), ("src", "<u2"), ("rgb", "<u2", 3)])
        rec["ret"] = 1 | (1 << 3)
        rec["cls"] = 2
    else:
        rec = np.zeros(n, dtype=[("xyz", "<i4", 3), ("i", "<u2"), ("ret", "u1"), ("flags", "u1"),
                                 ("cls", "u1"), ("ud", "u1"), ("ang", "<i2"), ("src", "<u2"),
                                 ("gps", "<f8"), ("rgb", "<u2", 3)])
        rec["ret"] = 1 | (2 << 4)
        rec["cls"] = 40
        rec["gps"] = np.arange(n) * 0.5
    assert rec.itemsize == rec_len
    rec["xyz"], rec["i"], rec["src"] = xyz, intensity, 7
    rec["rgb"][:, 0] = red
    with open(path, "wb") as f:
        f.write(bytes(h) + rec.tobytes())
    return xyz * scale, intensity.astype(np.float64), red


def evaluate_file(path, value, q, color=None):
    b = pbvo.SceneBuilder()
    b.points("p", str(path), radius=0.1, value=value, opacity=[(0, 0), (1, 0.8)], color=color)
    b.scene("p")
    return b.build().evaluate(q)


def test_csv_pcd_and_las_points_read_their_positions_and_properties(tmp_path):
    pos, t = cloud()
    q = np.random.default_rng(9).random((200, 3))
    # CSV, written by NumPy: the same field as the points in memory.
    np.savetxt(tmp_path / "p.csv", np.column_stack([t, pos]), delimiter=",",
               header="temperature,X,y,z", comments="", fmt="%.17g")
    memory = pbvo.PointSet(pos, 0.1, properties={"temperature": t})
    ref = evaluate_file(tmp_path / "p.csv", {"from": "temperature"}, q)
    b = pbvo.SceneBuilder()
    b.points("p", memory, radius=0.1, value={"from": "temperature"}, opacity=[(0, 0), (1, 0.8)])
    b.scene("p")
    assert all(np.array_equal(x, y) for x, y in zip(ref, b.build().evaluate(q)))
    assert ref[0].max() > 0.1
    # PCD, ascii and binary: float32 positions and the packed colour as red/green/blue.
    for data in ("ascii", "binary"):
        p32, rgb = write_pcd(tmp_path / f"{data}.pcd", pos, t, data)
        ps = pbvo.PointSet.load(str(tmp_path / f"{data}.pcd"), radius=0.1,
                                value={"from": "temperature"}, colors=True)
        order = ps.input_index
        assert np.array_equal(ps.positions, p32[order].astype(np.float64)) or \
            np.allclose(ps.positions, p32[order], rtol=0, atol=1e-8)
        assert np.array_equal(ps.values, t.astype(np.float32)[order])
        assert np.allclose(ps.colors[:, 0], ((rgb[order] >> 16) & 0xff) / 255, atol=1e-6)
        assert np.allclose(ps.colors[:, 2], 1.0)
    # LAS 1.2 format 2 and 1.4 format 7: scaled integer positions, intensity, 16-bit colour.
    for fmt in (2, 7):
        xyz, intensity, red = write_las(tmp_path / f"f{fmt}.las", pos, t, fmt)
        ps = pbvo.PointSet.load(str(tmp_path / f"f{fmt}.las"), radius=0.1,
                                value={"from": "intensity", "map": [0, 65535, 0, 1]}, colors=True)
        order = ps.input_index
        assert np.allclose(ps.positions, xyz[order], rtol=0, atol=1e-9)
        assert np.allclose(ps.values, intensity[order] / 65535, atol=1e-6)
        assert np.allclose(ps.colors[:, 0], red[order] / 65535, atol=1e-6)
        for prop, want in (("classification", 2 if fmt == 2 else 40), ("return_number", 1),
                           ("number_of_returns", 1 if fmt == 2 else 2), ("point_source_id", 7)):
            got = pbvo.PointSet.load(str(tmp_path / f"f{fmt}.las"), radius=0.1,
                                     value={"from": prop}).values
            assert np.all(got == want), (fmt, prop)
    # Each format as a scene's point file (per-point colour from the file's red, green, blue).
    for name in ("p.csv", "ascii.pcd", "binary.pcd", "f2.las", "f7.las"):
        o = evaluate_file(tmp_path / name, 1, pos[:20])[0]
        assert np.all(o > 0.5), name  # at the points themselves: O = opacity(1) = 0.8


def test_hostile_csv_pcd_and_las_files_are_refused_naming_the_place(tmp_path):
    def refused(name, content, words):
        (tmp_path / name).write_bytes(content)
        with pytest.raises(pbvo.Error) as e:
            pbvo.PointSet.load(str(tmp_path / name), radius=0.1)
        assert words in str(e.value) and name in str(e.value), str(e.value)

    refused("a.csv", b"x,y,z\n0,0,0\n1,zero,0\n", "a.csv:3:3: 'zero' is not a finite number")
    refused("b.csv", b"x,y\n0,0\n", "the header has no column 'z'")
    refused("c.csv", b"x,y,z\n0,0\n", "c.csv:2:1: 2 fields, the header has 3")
    pos, t = cloud(10)
    write_pcd(tmp_path / "t.pcd", pos, t, "binary")
    full = (tmp_path / "t.pcd").read_bytes()
    refused("short.pcd", full[:-7], "truncated")
    refused("lzf.pcd", full.replace(b"DATA binary", b"DATA binary_compressed"),
            "DATA binary_compressed (LZF) is not read")
    refused("huge.pcd", full.replace(b"POINTS 10", b"POINTS 1e300"), "is not a count")
    write_las(tmp_path / "t.las", pos, t, 2)
    las = (tmp_path / "t.las").read_bytes()
    refused("short.las", las[:-5], "truncated: 10 points of 26 bytes")
    laz = bytearray(las)
    laz[104] |= 0x80
    refused("comp.las", bytes(laz), "LAZ (LASzip-compressed)")
    refused("x.laz", las, "LAZ (LASzip-compressed)")
    refused("bad.las", b"LASX" + las[4:], "not a LAS file")


def vtk_image(a, spacing, origin, direction=None):
    """An image of voxels a[x, y, z] for VTK's writers."""
    import vtk
    from vtk.util import numpy_support
    img = vtk.vtkImageData()
    img.SetDimensions(*a.shape)
    img.SetSpacing(*spacing)
    img.SetOrigin(*origin)
    if direction is not None:
        img.SetDirectionMatrix(*np.asarray(direction, float).ravel())
    scalars = numpy_support.numpy_to_vtk(a.transpose(2, 1, 0).ravel(), deep=1)
    scalars.SetName("density")
    img.GetPointData().SetScalars(scalars)
    return img


def test_vtk_metaimage_and_nrrd_volumes_are_read_and_placed_by_their_files(tmp_path):
    import vtk
    rng = np.random.default_rng(11)
    a = (rng.random((5, 4, 3)) + 0.5).astype(np.float32)
    spacing, origin = (0.5, 0.25, 2.0), (10.0, -3.0, 1.0)
    rotation = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]  # voxel axis x along world y, y along -x
    # The expected placement: world = origin + R diag(spacing) index.
    frame = np.eye(4)
    frame[:3, :3] = np.array(rotation) @ np.diag(spacing)
    frame[:3, 3] = origin
    img = vtk_image(a, spacing, origin, rotation)
    for name, writer in (("v.vti", vtk.vtkXMLImageDataWriter()), ("v.mha", vtk.vtkMetaImageWriter()),
                         ("v.vtk", vtk.vtkStructuredPointsWriter())):
        writer.SetFileName(str(tmp_path / name))
        writer.SetInputData(img)
        if name == "v.vtk":
            writer.SetFileTypeToBinary()  # ASCII keeps 6 digits
        writer.Write()
    # MetaImage: VTK's writer leaves the direction out; ITK writes it as TransformMatrix (row i
    # the direction of axis i).
    mha = (tmp_path / "v.mha").read_bytes()
    mha = mha.replace(b"TransformMatrix = 1 0 0 0 1 0 0 0 1", b"TransformMatrix = 0 1 0 -1 0 0 0 0 1")
    (tmp_path / "r.mha").write_bytes(mha)
    header = ("NRRD0004\ntype: float\ndimension: 3\nspace: right-anterior-superior\nsizes: 5 4 3\n"
              "space directions: (0,0.5,0) (-0.25,0,0) (0,0,2)\nspace origin: (10,-3,1)\n"
              "endian: little\nencoding: gzip\n\n")
    import gzip
    (tmp_path / "v.nrrd").write_bytes(header.encode() +
                                      gzip.compress(a.transpose(2, 1, 0).astype("<f4").tobytes()))
    for name, placed in (("v.vti", True), ("r.mha", True), ("v.nrrd", True), ("v.vtk", False),
                         ("v.mha", False)):
        v = pbvo.Volume.load(str(tmp_path / name))
        assert np.array_equal(v.voxels(), a), name
        assert v.voxel_size == spacing, name
        want = frame if placed else np.block([[np.diag(spacing), np.array(origin)[:, None]],
                                              [np.zeros((1, 3)), np.ones((1, 1))]])
        assert np.allclose(np.array(v.file_frame), want, atol=1e-12), (name, v.file_frame)
        # A scene per format: the volume in its file's frame, sampled at a voxel's world position.
        b = pbvo.SceneBuilder()
        b.volume("v", str(tmp_path / name), frame="file")
        b.scene("v")
        i, j, k = 3, 2, 1
        world = (np.array(v.file_frame) @ [i, j, k, 1])[:3]
        assert b.build().evaluate(world[None, :], color=False)[0][0] == pytest.approx(a[i, j, k]), name


def test_vtp_and_vtu_points_carry_their_point_data_as_properties(tmp_path):
    import vtk
    from vtk.util import numpy_support
    rng = np.random.default_rng(12)
    pos, t = rng.random((60, 3)), rng.random(60)
    rgb = (rng.random((60, 3)) * 255).astype(np.uint8)
    points = vtk.vtkPoints()
    points.SetData(numpy_support.numpy_to_vtk(pos, deep=1))
    arrays = []
    for values, name in ((t, "temperature"), (rgb, "RGB")):
        arr = numpy_support.numpy_to_vtk(values, deep=1)
        arr.SetName(name)
        arrays.append(arr)
    for name, data, writer in (("p.vtp", vtk.vtkPolyData(), vtk.vtkXMLPolyDataWriter()),
                               ("p.vtu", vtk.vtkUnstructuredGrid(), vtk.vtkXMLUnstructuredGridWriter())):
        data.SetPoints(points)
        for arr in arrays:
            data.GetPointData().AddArray(arr)
        writer.SetFileName(str(tmp_path / name))
        writer.SetInputData(data)
        writer.Write()
        ps = pbvo.PointSet.load(str(tmp_path / name), radius=0.1, value={"from": "temperature"},
                                colors=True)
        order = ps.input_index
        assert np.allclose(ps.positions, pos[order], rtol=0, atol=1e-8), name
        assert np.array_equal(ps.values, t.astype(np.float32)[order]), name
        assert np.allclose(ps.colors, rgb[order] / 255, atol=1e-6), name
        assert np.all(evaluate_file(tmp_path / name, 1, pos[:10])[0] > 0.5), name


def test_hostile_vtk_and_nrrd_files_are_refused_naming_the_file(tmp_path):
    def refused(name, content, words, points=False):
        (tmp_path / name).write_bytes(content)
        with pytest.raises(pbvo.Error) as e:
            if points:
                pbvo.PointSet.load(str(tmp_path / name), radius=0.1)
            else:
                pbvo.Volume.load(str(tmp_path / name))
        assert words in str(e.value) and name in str(e.value), str(e.value)

    refused("g.vti", b"<?xml version='1.0'?><VTKFile type='ImageData'><Image", "VTK could not read")
    refused("g.vtk", b"# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\nPOINTS 0 float\n",
            "other data than structured points")
    refused("g.mha", b"ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\nElementType = MET_FLOAT\n"
                     b"ElementDataFile = LOCAL\n\x00\x00", "truncated MetaImage data: 256 bytes")
    refused("g.nrrd", b"NRRD0004\ntype: float\ndimension: 4\nsizes: 3 2 2 2\nendian: little\n"
            b"encoding: raw\n\n" +
            bytes(96), "a volume needs 3 axes of scalars, the file has 4 axes")
    refused("h.nrrd", b"NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nendian: little\n"
            b"encoding: raw\n\n" +
            bytes(7), "Teem could not read the NRRD data")
    refused("g.vtp", b"<VTKFile type='PolyData'", "VTK could not read", points=True)


def test_a_tiff_stack_is_a_volume_of_its_pages_in_their_stored_type(tmp_path):
    from PIL import Image  # Pillow writes the stack, as microscopy tools do
    a = (np.arange(5 * 4 * 3).reshape(3, 4, 5) * 37 + 100).astype(np.uint16)  # [z, y, x]
    pages = [Image.fromarray(p) for p in a]
    pages[0].save(tmp_path / "s.tif", save_all=True, append_images=pages[1:])
    v = pbvo.Volume.load(str(tmp_path / "s.tif"))
    assert v.shape == (5, 4, 3) and v.max == a.max()  # not normalised to [0, 1]
    assert np.array_equal(v.voxels(), a.transpose(2, 1, 0).astype(np.float32))
    b = pbvo.SceneBuilder()
    b.volume("v", str(tmp_path / "s.tif"), voxel_size=0.5, frame="voxels")
    b.scene("v")
    assert b.build().bounds == ((0, 0, 0), (2, 1.5, 1))
    rgb = [Image.fromarray(np.zeros((4, 5, 3), np.uint8)) for _ in range(2)]
    rgb[0].save(tmp_path / "rgb.tif", save_all=True, append_images=rgb[1:])
    with pytest.raises(pbvo.Error, match="rgb.tif: page 1 has 3 channels"):
        pbvo.Volume.load(str(tmp_path / "rgb.tif"))
    mixed = [Image.fromarray(np.zeros((4, 5), np.uint8)), Image.fromarray(np.zeros((3, 5), np.uint8))]
    mixed[0].save(tmp_path / "mixed.tif", save_all=True, append_images=mixed[1:])
    with pytest.raises(pbvo.Error, match="mixed.tif: page 2 is 5 x 3 x 1, page 1 5 x 4 x 1"):
        pbvo.Volume.load(str(tmp_path / "mixed.tif"))


def test_empty_space_has_one_colour_in_probe_points_probe_scene_and_python(tmp_path):
    from conftest import probe, BUNNY
    lo = pbvo.PointSet.load(str(BUNNY), radius=0.003).domain[0]
    q = np.array([lo, [0.5, 0.5, 0.5]])  # a corner of the bunny's box (no ball reaches it); outside
    points = probe(tmp_path, q, "--points", str(BUNNY), "--radius", "0.003", "--color-from",
                   "confidence")
    (tmp_path / "s.yaml").write_text(
        f"objects:\n  b: {{type: points, file: {BUNNY}, radius: 0.003}}\nscene: b\n")
    scene = probe(tmp_path, q, "--scene", str(tmp_path / "s.yaml"))
    python = pbvo.Scene.load(str(tmp_path / "s.yaml")).evaluate(q)
    assert np.all(points[:, 0] == 0) and np.all(scene[:, 0] == 0)  # nothing there: V = O = 0
    for rgb in (points[:, 1:4], scene[:, 1:4], np.column_stack(python[1:4])):
        assert np.all(rgb == 0), rgb
