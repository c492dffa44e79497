"""pbvo.render_frames, SceneBuilder.animation and pbvo.VideoWriter: an animation's frames are
renders of their cameras, a time series' frames renders of their snapshots alone, and the files
(image sequences, videos) are written whole or not at all."""

import math
import os

import numpy as np
import pytest

import pbvo


def blobs():
    """Two coloured spheres, off centre, so that each frame of a turn looks different."""
    b = pbvo.SceneBuilder()
    b.procedural("s", "sphere", bbox=[[0, 0, 0], [1, 0.6, 0.8]], opacity=[[0, 0], [1, 0.6]],
                 color=[[0, 0.1, 0.4, 0.9], [1, 1, 0.2, 0.1]])
    b.procedural("t", "sphere", bbox=[[0.7, 0.4, 0.5], [1.1, 0.8, 0.9]],
                 opacity=[[0, 0], [1, 1]], color=[0.2, 0.9, 0.3])
    b.scene("union(s, t)")
    b.camera(eye=[0.5, 0.6, 2.4], at=[0.5, 0.3, 0.4], up=[0, 1, 0], fov=40, width=48, height=32)
    b.render(step=0.02)
    return b


def test_frames_are_renders_of_their_cameras():
    scene = blobs().animation(8, rate=30, orbit={"axis": [0, 1, 0], "degrees": 360}).build()
    assert scene.animation == {"frames": 8, "rate": 30.0,
                               "orbit": {"axis": (0.0, 1.0, 0.0), "degrees": 360.0}}
    frames = list(pbvo.render_frames(scene, threads=1))
    assert [k for k, _ in frames] == list(range(8))
    for k, r in frames:
        c = r.stats["camera"]
        alone = pbvo.render(scene, eye=c["eye"], at=c["at"], up=c["up"], fov=c["fov"], threads=1)
        assert np.array_equal(alone.rgba, r.rgba), k
        # The orbit turns the eye about the vertical axis through `at` by 45 degrees a frame.
        angle = 2 * math.pi * k / 8
        expected = (0.5 + 2.0 * math.sin(angle), 0.6, 0.4 + 2.0 * math.cos(angle))
        assert c["eye"] == pytest.approx(expected, abs=1e-12), k
    assert not np.array_equal(frames[1][1].rgba, frames[0][1].rgba)
    # Keys: the camera passes through each key at its time (frame = time x rate).
    keyed = blobs().animation(5, rate=2, keys=[
        {"time": 0, "eye": [0.5, 0.6, 2.4], "at": [0.5, 0.3, 0.4]},
        {"time": 2, "eye": [2.4, 0.6, 0.4], "at": [0.5, 0.3, 0.4], "fov": 30}]).build()
    last = list(pbvo.render_frames(keyed, frames=4))[0][1].stats["camera"]
    assert last["eye"] == pytest.approx((2.4, 0.6, 0.4)) and last["fov"] == pytest.approx(30)


def test_a_time_series_frame_is_its_snapshot_alone(tmp_path):
    files = []
    for k in range(3):
        z = np.linspace(-1, 1, 200)
        phi = 2.399963 * np.arange(200)
        r = np.sqrt(1 - z * z) * (0.4 + 0.1 * k)
        path = tmp_path / f"snap_{k}.csv"
        np.savetxt(path, np.column_stack([r * np.cos(phi) * (1 + 0.3 * k), r * np.sin(phi),
                                          (0.4 + 0.1 * k) * z]), delimiter=",",
                   header="x,y,z", comments="")
        files.append(str(path))

    def scene_of(points, frames=None):
        b = pbvo.SceneBuilder()
        b.points("gas", points, radius=0.12, opacity=[[0, 0], [1, 0.4]], color=[0.9, 0.6, 0.3])
        b.scene("gas")
        b.camera(eye=[0, 0.3, 3], at=[0, 0, 0], up=[0, 1, 0], fov=40, width=32, height=24)
        b.render(step=0.02)
        if frames:
            b.animation(frames)
        return b.build()

    for points in (files, str(tmp_path / "snap_{frame}.csv")):
        series = scene_of(points, 3)
        assert series.time_series and series.frame == 0
        assert series.load_frame(2).frame == 2
        previous = None
        for k, r in pbvo.render_frames(series, threads=1):
            alone = pbvo.render(scene_of(files[k]), threads=1)
            assert np.array_equal(alone.rgba, r.rgba), (points, k)
            assert previous is None or not np.array_equal(previous, r.rgba)
            previous = r.rgba
    os.remove(files[1])
    with pytest.raises(pbvo.Error, match="snap_1.csv' not found"):
        list(pbvo.render_frames(scene_of(str(tmp_path / "snap_{frame}.csv"), 3)))


def test_files_are_written_whole_or_not_at_all(tmp_path):
    scene = blobs().animation(6, orbit={"axis": [0, 1, 0], "degrees": 90}).build()
    pattern = str(tmp_path / "f_%02d.png")
    assert [k for k, _ in pbvo.render_frames(scene, frames=range(1, 4), out=pattern)] == [1, 2, 3]
    assert sorted(os.listdir(tmp_path)) == ["f_01.png", "f_02.png", "f_03.png"]
    os.remove(tmp_path / "f_02.png")
    resumed = [k for k, _ in pbvo.render_frames(scene, out=pattern, resume=True)]
    assert resumed == [0, 2, 4, 5]
    video = tmp_path / "m.mp4"
    for _ in pbvo.render_frames(scene, out=video, rate=12):
        pass
    assert video.stat().st_size > 1000
    for k, _ in pbvo.render_frames(scene, out=tmp_path / "early.webm"):
        if k == 2:
            break  # the loop left early: no video, no temporary file
    assert not any(n.startswith(".") or n.startswith("early") for n in os.listdir(tmp_path))
    with pbvo.VideoWriter(str(tmp_path / "w.mkv"), 48, 32, rate=25) as w:
        for _, r in pbvo.render_frames(scene, frames=[0, 1]):
            w.add(r.rgba, r.stats["background"])
        assert w.codec == "h264" and w.quality == 16 and w.frames == 2
    assert (tmp_path / "w.mkv").exists()


def test_bad_requests_are_refused():
    scene = blobs().animation(4, orbit={}).build()
    with pytest.raises(ValueError, match="frame 4 is not an animation frame, 0 to 3"):
        list(pbvo.render_frames(scene, frames=[4]))
    with pytest.raises(ValueError, match="resume applies to an image sequence"):
        list(pbvo.render_frames(scene, out="m.mp4", resume=True))
    with pytest.raises(ValueError, match="the scene has no animation section"):
        list(pbvo.render_frames(blobs().build()))
    with pytest.raises(TypeError, match="unknown keyword 'widht' \\(did you mean 'width'\\?\\)"):
        list(pbvo.render_frames(scene, widht=3))
    with pytest.raises(pbvo.Error, match="needs an even width and height, not 47 x 32"):
        list(pbvo.render_frames(scene, out="odd.mp4", width=47))
    with pytest.raises(pbvo.Error, match="SceneBuilder|animation: frames must be"):
        blobs().animation(0, orbit={}).build()
