"""HDF5 particle snapshots (the Gadget and SWIFT layouts) read by pbvo against h5py's reading of
the same files: positions, every dataset as properties (vectors by component), the MassTable's
masses, one file against the same snapshot split into several, a scene and pbvo-probe with the
particle type; and hostile files refused with the file and the dataset named."""

import shutil
import subprocess
import sys

import h5py
import numpy as np
import pytest

import pbvo
from conftest import SOURCE, tool

MAKE = [sys.executable, str(SOURCE / "scripts" / "make_snapshot.py")]


def snapshot(path, *args):
    subprocess.run([*MAKE, str(path), "--n", "8", *args], check=True, capture_output=True)
    return str(path)


def stored_order(points, array):
    """`array` (in file order) in the point set's storage order."""
    return np.asarray(array)[points.input_index]


@pytest.mark.parametrize("layout", ["gadget", "swift"])
def test_a_snapshot_reads_as_h5py_reads_it(tmp_path, layout):
    path = snapshot(tmp_path / "snap.hdf5", "--layout", layout, "--double")
    h = "SmoothingLength" if layout == "gadget" else "SmoothingLengths"
    rho = "Density" if layout == "gadget" else "Densities"
    # support="h": the radii as stored (by default a SWIFT file's h becomes H = gamma h).
    p = pbvo.PointSet.load(path, radius=h, value=rho, particle_type="PartType0", support="h")
    with h5py.File(path) as f:
        g = f["PartType0"]
        assert len(p) == len(g["Coordinates"])
        # The store keeps positions to 2^-24 of each radius (point_set.hpp, kPositionTolerance).
        error = np.abs(p.positions - stored_order(p, g["Coordinates"][:])).max(axis=1)
        assert (error <= 2.0 ** -24 * p.radii).all(), (error / p.radii).max()
        np.testing.assert_array_equal(p.radii, stored_order(p, g[h][:]))
        np.testing.assert_array_equal(p.values, stored_order(p, g[rho][:]))
    # Vector datasets by component, and Gadget's equal masses from Header/MassTable.
    vy = pbvo.PointSet.load(path, radius=h, value="Velocities.y")
    masses = pbvo.PointSet.load(path, radius=h, value="Masses")
    with h5py.File(path) as f:
        np.testing.assert_array_equal(vy.values, stored_order(vy, f["PartType0/Velocities"][:, 1]))
        mass = f["Header"].attrs["MassTable"][0] if layout == "gadget" else f["PartType0/Masses"][0]
        np.testing.assert_allclose(masses.values, np.float32(mass), rtol=0)


def test_a_snapshot_in_three_files_is_the_snapshot_in_one(tmp_path):
    one = snapshot(tmp_path / "one.hdf5")
    snapshot(tmp_path / "split.hdf5", "--files", "3")
    whole = pbvo.PointSet.load(one, radius="SmoothingLength", value="InternalEnergy")
    for k in range(3):  # from any of its files
        split = pbvo.PointSet.load(str(tmp_path / f"split.{k}.hdf5"), radius="SmoothingLength",
                                   value="InternalEnergy")
        np.testing.assert_array_equal(split.positions, whole.positions)
        np.testing.assert_array_equal(split.values, whole.values)


@pytest.mark.parametrize("empty", [0, 1])
@pytest.mark.parametrize("how", ["no group", "no rows"])
def test_a_file_of_a_snapshot_may_hold_no_particles_of_the_type(tmp_path, empty, how):
    """Gadget writes every file of a snapshot, with NumPart_ThisFile 0 where a file's share of a
    type is empty (and then no group, or an empty one); the others make the snapshot."""
    snapshot(tmp_path / "split.hdf5", "--files", "3")
    kept = [k for k in range(3) if k != empty]
    with h5py.File(tmp_path / f"split.{empty}.hdf5", "a") as f:
        counts = f["Header"].attrs["NumPart_ThisFile"].copy()
        removed = counts[0]
        counts[0] = 0
        f["Header"].attrs["NumPart_ThisFile"] = counts
        del f["PartType0"]
        if how == "no rows":
            g = f.create_group("PartType0")
            g["Coordinates"] = np.zeros((0, 3), np.float32)
    for k in range(3):  # the snapshot's total without them, as its writer would count
        with h5py.File(tmp_path / f"split.{k}.hdf5", "a") as f:
            total = f["Header"].attrs["NumPart_Total"].copy()
            total[0] -= removed
            f["Header"].attrs["NumPart_Total"] = total
    whole = [pbvo.PointSet.load(str(tmp_path / f"split.{k}.hdf5"), radius="SmoothingLength",
                                value="InternalEnergy") for k in kept]
    split = pbvo.PointSet.load(str(tmp_path / f"split.{empty}.hdf5"), radius="SmoothingLength",
                               value="InternalEnergy")
    with h5py.File(tmp_path / f"split.{kept[0]}.hdf5") as a, \
            h5py.File(tmp_path / f"split.{kept[1]}.hdf5") as b:
        expected = np.concatenate([a["PartType0/Coordinates"][:], b["PartType0/Coordinates"][:]])
    assert len(split.positions) == len(expected)
    np.testing.assert_allclose(np.sort(split.positions, axis=0),  # the store keeps float32's
                               np.sort(expected.astype(np.float64), axis=0), rtol=2e-7, atol=1e-9)
    for w in whole:
        np.testing.assert_array_equal(w.positions, split.positions)


def test_scenes_and_the_probe_take_the_particle_type(tmp_path):
    path = snapshot(tmp_path / "snap.hdf5")
    with h5py.File(path, "a") as f:  # dark matter too: PartType1, 8 particles
        f.create_group("PartType1")["Coordinates"] = np.full((8, 3), 0.5) + np.eye(8, 3) * 0.1
    scene = pbvo.Scene.from_dict({
        "objects": {"gas": {"type": "points", "file": path, "particles": "PartType0",
                            "radius": {"from": "SmoothingLength"}, "value": {"from": "Density"}},
                    "dm": {"type": "points", "file": path, "particles": "PartType1",
                           "radius": 0.05}},
        "scene": "union(gas, dm)"})
    loaded = {tuple(f["objects"]): f["elements"] for f in scene.stats["files"]}
    assert loaded == {("gas",): 512, ("dm",): 8}
    bad = {"objects": {"g": {"type": "points", "file": path, "particles": "PartType7",
                             "radius": 0.1}}, "scene": "g"}
    with pytest.raises(pbvo.Error, match="particle type 'PartType7': expected PartType0 to PartType5"):
        pbvo.Scene.from_dict(bad)
    bad["objects"]["g"].update(file=str(SOURCE / "data" / "stanford-bunny" / "bun_zipper.ply"),
                               particles="PartType1")
    with pytest.raises(pbvo.Error, match=r"a particle type \(PartType1\) applies to HDF5"):
        pbvo.Scene.from_dict(bad)
    q = tmp_path / "q.csv"
    q.write_text("0.5,0.5,0.5\n")
    out = subprocess.run([tool("pbvo-probe"), "--points", path, "--particle-type", "PartType1",
                          "--radius", "0.2", "--queries", str(q)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert float(out.stdout.splitlines()[1].split(",")[3]) > 0


def hostile(tmp_path, name, change):
    path = snapshot(tmp_path / f"{name}.hdf5")
    with h5py.File(path, "a") as f:
        change(f)
    return path


def replace(f, name, **dataset):
    """Dataset `name` of PartType0 made again with h5py's create_dataset arguments."""
    del f["PartType0"][name]
    return f["PartType0"].create_dataset(name, **dataset)


def partly_written(f):
    """Density in gzip chunks of 100 rows, the last two never written (a writer that stopped)."""
    rho = f["PartType0/Density"][:]
    d = replace(f, "Density", shape=rho.shape, dtype=rho.dtype, chunks=(100,), compression="gzip")
    d[:400] = rho[:400]


def refused_by_the_probe(tmp_path, path, message):
    """pbvo-probe on the file exits with status 2 and one error line naming it and `message`."""
    q = tmp_path / "q.csv"
    q.write_text("0.5,0.5,0.5\n")
    out = subprocess.run([tool("pbvo-probe"), "--points", path, "--particle-type", "PartType0",
                          "--radius-from", "SmoothingLength", "--value-from", "Density",
                          "--queries", str(q)], capture_output=True, text=True)
    assert out.returncode == 2, (out.returncode, out.stderr)
    assert out.stderr.startswith("pbvo-probe: error: ") and out.stderr.count("\n") == 1, out.stderr
    assert path in out.stderr and message in out.stderr, out.stderr


@pytest.mark.parametrize("name, change, message", [
    ("no-group", lambda f: f.move("PartType0", "PartType3"),
     "no group 'PartType0' (particle types in the file: PartType3)"),
    ("no-coordinates", lambda f: f["PartType0"].move("Coordinates", "Positions"),
     "no dataset 'PartType0/Coordinates'"),
    ("ragged", lambda f: (f["PartType0"].__delitem__("Density"),
                          f["PartType0"].create_dataset("Density", data=np.ones(100))),
     "dataset 'PartType0/Density' has 100 rows for 512 particles (PartType0/Coordinates)"),
    ("nan", lambda f: f["PartType0/Coordinates"].__setitem__((7, 1), np.nan),
     "dataset 'PartType0/Coordinates': particle 7 has a non-finite coordinate"),
    ("negative-h", lambda f: f["PartType0/SmoothingLength"].__setitem__(3, -0.1),
     "vertex 3: radius -0.10000000149011612 (property 'SmoothingLength') must be > 0"),
    ("nan-h", lambda f: f["PartType0/SmoothingLength"].__setitem__(5, np.nan),
     "vertex 5: property 'SmoothingLength' is nan"),
    ("no-h", lambda f: f["PartType0"].__delitem__("SmoothingLength"),
     "no vertex property 'SmoothingLength' for the radius (available: x, y, z, Density, "),
    ("shape", lambda f: (f["PartType0"].__delitem__("Coordinates"),
                         f["PartType0"].create_dataset("Coordinates", data=np.ones((512, 2)))),
     "dataset 'PartType0/Coordinates' must be N x 3 numbers"),
    ("rank-3", lambda f: replace(f, "Coordinates", data=np.ones((512, 3, 2))),
     "dataset 'PartType0/Coordinates' must be N x 3 numbers"),
    ("h-shape", lambda f: replace(f, "SmoothingLength", data=np.ones((512, 2))),
     "SmoothingLength.0, SmoothingLength.1"),  # not the radius: its columns are listed
    # fuzz_snapshot: 2^28 rows declared in a few kilobytes (chunks never written) were read as
    # 6 GiB of fill-value zeros.
    ("unwritten", lambda f: replace(f, "Coordinates", shape=(2**28, 3), dtype="f4", chunks=(64, 3)),
     "dataset 'PartType0/Coordinates': its 268435456 x 3 values are not all stored in the file"),
    ("partly-written", partly_written,
     "dataset 'PartType0/Density': its 512 x 1 values are not all stored in the file"),
    ("huge-count", lambda f: f["Header"].attrs.__setitem__(
        "NumPart_ThisFile", np.array([10**12, 0, 0, 0, 0, 0], dtype=np.uint64)),
     "Header/NumPart_ThisFile counts 1e+12 particles of PartType0 but dataset "
     "'PartType0/Coordinates' has 512 rows"),
    ("huge-total", lambda f: f["Header"].attrs.__setitem__(
        "NumPart_Total", np.array([10**12, 0, 0, 0, 0, 0], dtype=np.uint64)),
     "Header/NumPart_Total counts 1e+12 particles of PartType0"),
    ("high-word", lambda f: f["Header"].attrs.__setitem__(
        "NumPart_Total_HighWord", np.array([1, 0, 0, 0, 0, 0], dtype=np.uint32)),
     "Header/NumPart_Total counts 4294967808 particles of PartType0"),  # 2^32 + 512
    ("files", lambda f: f["Header"].attrs.__setitem__("NumFilesPerSnapshot", 4),
     "NumFilesPerSnapshot is 4 but the file name has no index"),
    ("huge-files", lambda f: f["Header"].attrs.__setitem__("NumFilesPerSnapshot", 10**9),
     "NumFilesPerSnapshot is 1e+09"),
])
def test_hostile_snapshots_name_the_file_and_the_dataset(tmp_path, name, change, message):
    path = hostile(tmp_path, name, change)
    with pytest.raises(pbvo.Error) as e:
        pbvo.PointSet.load(path, radius="SmoothingLength", value="Density")
    assert path in str(e.value) and message in str(e.value), str(e.value)
    refused_by_the_probe(tmp_path, path, message)


def test_truncated_and_missing_files_are_refused(tmp_path):
    path = snapshot(tmp_path / "snap.hdf5")
    data = open(path, "rb").read()
    truncated = tmp_path / "truncated.hdf5"
    truncated.write_bytes(data[: len(data) // 2])
    message = "not an HDF5 file, or unreadable (libhdf5: truncated file: eof = "
    with pytest.raises(pbvo.Error) as e:
        pbvo.PointSet.load(str(truncated), radius="SmoothingLength", value="Density")
    assert str(truncated) in str(e.value) and message in str(e.value), str(e.value)
    refused_by_the_probe(tmp_path, str(truncated), message)
    snapshot(tmp_path / "split.hdf5", "--files", "3")
    (tmp_path / "split.2.hdf5").unlink()
    with pytest.raises(pbvo.Error, match=r"file 2 of the snapshot, '.*split\.2\.hdf5', is missing"):
        pbvo.PointSet.load(str(tmp_path / "split.0.hdf5"), radius="SmoothingLength", value="Density")


def test_compressed_snapshots_read_as_uncompressed_ones(tmp_path):
    """Chunks that do not divide the rows, gzip and shuffle: all stored, so all read (libhdf5's
    space status calls such datasets partly allocated; the reader counts their chunks)."""
    plain = snapshot(tmp_path / "plain.hdf5")
    packed = str(tmp_path / "packed.hdf5")
    shutil.copy(plain, packed)
    with h5py.File(packed, "a") as f:
        for name, chunks in [("Coordinates", (100, 2)), ("SmoothingLength", (100,)),
                             ("Density", (7,))]:
            data = f["PartType0"][name][:]
            replace(f, name, data=data, chunks=chunks, compression="gzip", shuffle=True)
    a, b = (pbvo.PointSet.load(p, radius="SmoothingLength", value="Density")
            for p in (plain, packed))
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.radii, b.radii)
    np.testing.assert_array_equal(a.values, b.values)


def with_userblock(plain, path):
    """The snapshot copied into a file whose HDF5 data starts after a 4 KiB user block."""
    with h5py.File(plain) as src, h5py.File(path, "w", userblock_size=4096) as dst:
        for key in src:
            src.copy(key, dst)
        for k, v in src.attrs.items():
            dst.attrs[k] = v
    return path


@pytest.mark.parametrize("how", ["big-endian", "integer", "user block"])
def test_datasets_stored_in_other_ways_read_as_plain_ones(tmp_path, how):
    """Contiguous little-endian floats are read in place, chunk by chunk with pread, without
    libhdf5 (file_columns.cpp); any other dataset the load uses sends the snapshot through
    libhdf5. Both give the same points, and an offset past a user block is taken as libhdf5
    takes it."""
    plain = snapshot(tmp_path / "plain.hdf5")
    other = str(tmp_path / "other.hdf5")
    if how == "user block":
        with_userblock(plain, other)
    elif how == "big-endian":
        shutil.copy(plain, other)
        with h5py.File(other, "a") as f:
            replace(f, "Coordinates", data=f["PartType0/Coordinates"][:].astype(">f8"))
    else:  # Density as whole numbers, stored so in the other file only
        with h5py.File(plain, "a") as f:
            rho = np.rint(1000 * f["PartType0/Density"][:])
            replace(f, "Density", data=rho.astype("<f4"))
        shutil.copy(plain, other)
        with h5py.File(other, "a") as f:
            replace(f, "Density", data=rho.astype("<i4"))
    a, b = (pbvo.PointSet.load(p, radius="SmoothingLength", value="Density")
            for p in (plain, other))
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.radii, b.radii)
    np.testing.assert_array_equal(a.values, b.values)


@pytest.mark.parametrize("layout", ["gadget", "swift"])
def test_the_header_and_units_are_recorded_as_the_file_states_them(tmp_path, layout):
    path = snapshot(tmp_path / "snap.hdf5", "--layout", layout)
    h = "SmoothingLength" if layout == "gadget" else "SmoothingLengths"
    points = pbvo.PointSet.load(path, radius=h)
    metadata = dict(points.metadata)
    with h5py.File(path) as f:
        expected = {f"{group}/{k}": v for group in ("Header", "Units") if group in f
                    for k, v in f[group].attrs.items()}
    assert sorted(metadata) == sorted(expected)
    for key, value in expected.items():
        if isinstance(value, (bytes, str)):
            assert metadata[key] == (value.decode() if isinstance(value, bytes) else value), key
        else:  # numbers as shortest round-trip text, arrays joined by ", "
            np.testing.assert_array_equal([float(x) for x in metadata[key].split(", ")],
                                          np.atleast_1d(value).astype(float), err_msg=key)
    if layout == "swift":
        assert metadata["Header/Code"] == "SWIFT" and "Units/Unit length in cgs (U_L)" in metadata
    # The same in a scene's stats and pbvo-probe's --stats.
    scene = pbvo.SceneBuilder().points("gas", path, radius=h, kernel="m4").scene("gas").build()
    assert scene.stats["files"][0]["metadata"] == points.metadata


def test_only_the_datasets_a_load_uses_are_read(tmp_path):
    """The loader reads the file's catalogue first and then only the datasets its radius, value,
    colour and weights come from: a dataset it does not use is never read (here one whose values
    the file never stored, which would be refused if it were), yet it is named among the file's
    properties."""
    path = snapshot(tmp_path / "snap.hdf5")
    with h5py.File(path, "a") as f:
        f["PartType0"].create_dataset("Unwritten", shape=(512,), dtype="f4", chunks=(64,))
    points = pbvo.PointSet.load(path, radius="SmoothingLength", value="Density")
    whole = pbvo.PointSet.load(snapshot(tmp_path / "plain.hdf5"), radius="SmoothingLength",
                               value="Density")
    np.testing.assert_array_equal(points.values, whole.values)
    with pytest.raises(pbvo.Error, match="'PartType0/Unwritten': its 512 x 1 values are not all"):
        pbvo.PointSet.load(path, radius="SmoothingLength", value="Unwritten")
    with pytest.raises(pbvo.Error, match=r"available: .*Unwritten.*Velocities\.x"):
        pbvo.PointSet.load(path, radius="SmoothingLength", value="Velocity")
