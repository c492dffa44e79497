"""pbvo: point-based volume objects in constructive volume geometry scene graphs.

Point clouds, volumes and procedural fields as volume objects (O, R, G, B), combined by CVG
operators, evaluated and rendered by the C++ library (M. Chen, "Combining Point Clouds and
Volume Objects in Volume Scene Graphs", 2005). Arrays in and out are NumPy; evaluation and
rendering run in parallel without the GIL.

    import pbvo
    scene = pbvo.Scene.load("scenes/example.yaml")
    image = pbvo.render(scene, width=256, height=256)
    image.rgba      # (256, 256, 4) float32, premultiplied RGBA

Errors in scenes and data raise pbvo.Error (with file, line and column where known); bad
arguments raise ValueError or TypeError naming the argument.
"""

import difflib as _difflib
import os as _os
import functools as _functools
import json as _json
import re as _re
import warnings as _warnings
from typing import NamedTuple as _NamedTuple, Optional as _Optional

import numpy as _np

from ._pbvo import (  # noqa: F401
    Error,
    PointField,
    PointSet,
    Scene,
    SceneBuilder,
    VideoWriter,
    Volume,
    __version__,
    extract,
    index_types,
)
from ._pbvo import _PointRecords, _save_image
from ._pbvo import render as _render


class Rendering(_NamedTuple):
    """What render() returns."""

    rgba: _np.ndarray  #: (H, W, 4) float32, premultiplied RGBA, alpha = coverage
    depth: _Optional[_np.ndarray]  #: (H, W) float32 ray distance of the hit (iso), +inf: none
    stats: dict  #: the render's counters, times, camera and coverage (docs/stats.md keys)
    column: _Optional[_np.ndarray] = None  #: (H, W) float32 column integrals (mode 'project')

    def save(self, path) -> None:
        """Writes the image by the path's extension, as cvg-render does: .png (8-bit) and .jpg
        (8-bit RGB, lossy) composited over the render's background, .tif (16-bit), .exr (float
        premultiplied RGBA, with a Z channel when there is depth; mode 'project': the column
        integrals alone, channel Y). Written to a temporary file and renamed; raises pbvo.Error
        naming the file.
        """
        _save_image(str(path), self.rgba, self.depth, self.column, self.stats["background"])


def render(scene, *, width=None, height=None, spp=None, mode=None, step=None,
           reference_step=None, early_termination=None, iso=None, refine_threshold=None,
           refine_factor=None, tile=None, skip=None, sweep=False, camera=None, eye=None,
           at=None, up=None, fov=None, background=None, shading=None, progress=None,
           threads=None) -> Rendering:
    """Renders `scene` with its camera and render settings, each keyword overriding one as the
    cvg-render option of the same name does (docs/tools.md).

    mode: 'dvr', 'iso' or 'project' (column integrals of one point object's field, in
    Rendering.column; docs/sph.md); iso: the iso threshold on O; background: (r, g, b);
    camera: None (the scene's camera, or the framed scene when it has none), 'auto' (frame the
    scene's bounds: a 3/4 view fitted to the field of view) or a dict of camera-section keys
    (eye, at, up, fov, type, view_height); eye/at/up (3 numbers) and fov (degrees) replace the
    camera's own (over the dict's), as cvg-render's --eye/--at/--up/--fov do. sweep: point objects answer each ray's samples from its ray sweeps (the
    same image); progress: called with the fraction of tiles done (0 to 1) from the rendering
    threads, one call at a time; threads: worker threads (default all).

    stats has the keys of docs/stats.md (samples_evaluated, render_seconds, ...), the camera
    used (stats["camera"], pasteable into a scene) and, for an image no ray covered,
    stats["empty_image"] saying why (also issued as a RuntimeWarning).
    """
    return _rendering(scene, dict(
        width=width, height=height, spp=spp, mode=mode, step=step, reference_step=reference_step,
        early_termination=early_termination, iso=iso, refine_threshold=refine_threshold,
        refine_factor=refine_factor, tile=tile, skip=skip, sweep=sweep, camera=camera, eye=eye,
        at=at, up=up, fov=fov, background=background, shading=shading, progress=progress,
        threads=threads))


def _rendering(scene, keywords, frame=None, frame_base=None):
    """render()'s work; frame: the camera of that animation frame, moving frame_base."""
    unknown = set(keywords) - set(_RENDER_KEYWORDS)
    if unknown:
        name = sorted(unknown)[0]
        close = _difflib.get_close_matches(name, _RENDER_KEYWORDS, n=1)
        raise TypeError(f"unknown keyword '{name}'" +
                        (f" (did you mean '{close[0]}'?)" if close else ""))
    k = dict(keywords)
    k["mode"], k["skip"] = k.get("mode") or "", k.get("skip") or ""
    rgba, depth, stats, column = _render(scene, **k, frame=frame, frame_base=frame_base)
    if stats["empty_image"]:
        _warnings.warn("pbvo.render: the image is empty: " + stats["empty_image"],
                       RuntimeWarning, stacklevel=3)
    return Rendering(rgba, depth, stats, column)


_RENDER_KEYWORDS = ("width", "height", "spp", "mode", "step", "reference_step",
                    "early_termination", "iso", "refine_threshold", "refine_factor", "tile",
                    "skip", "sweep", "camera", "eye", "at", "up", "fov", "background", "shading",
                    "progress", "threads")


def _frame_list(frames, count):
    """The frames to render: all of the animation's, one, or an iterable of them, each checked."""
    if frames is None:
        return list(range(count))
    chosen = [frames] if isinstance(frames, int) else list(frames)
    for k in chosen:
        if not isinstance(k, int) or not 0 <= k < count:
            raise ValueError(f"frames: frame {k!r} is not an animation frame, 0 to {count - 1}")
    return chosen


class _FrameOutput:
    """Where render_frames' frames go: nowhere, the files of an image sequence (a %d or %0Nd in
    out), or a video opened at the first frame's size."""

    def __init__(self, out, rate, quality, codec):
        self.out, self.video = None if out is None else str(out), None
        self.pattern = self.out is not None and bool(_re.search(r"%0?[1-9]?d",
                                                                self.out.replace("%%", "")))
        self.settings = dict(rate=rate, quality=quality, codec=codec or "")

    def path_of(self, k):
        return self.out % k if self.pattern else None

    def put(self, k, rendering):
        if self.out is None:
            return
        if self.pattern:
            rendering.save(self.out % k)
            return
        if self.video is None:
            height, width = rendering.rgba.shape[:2]
            self.video = VideoWriter(self.out, width, height, **self.settings)
        self.video.add(rendering.rgba, rendering.stats["background"])

    def finish(self):
        if self.video is not None:
            self.video.finish()

    def close(self):
        if self.video is not None:
            self.video.close()  # unfinished: no file


def render_frames(scene, frames=None, *, out=None, resume=False, rate=None, quality=None,
                  codec=None, **keywords):
    """Renders the frames of `scene`'s animation section (docs/scene-format.md, "animation"),
    yielding (frame, Rendering) as it is iterated; each frame is render(scene, **keywords) with
    that frame's camera, the keywords as render()'s (a camera= or eye= they give is the camera
    the animation moves).

    frames: None (all), a frame number, or an iterable of them (range(10, 20)).
    out: None, an image sequence ('frames/f_%04d.png': each frame saved as Rendering.save does,
    whole or not at all; resume=True skips the frames whose files exist), or a video ('.mp4',
    '.mov', '.mkv': H.264; '.webm': VP9; rate: frames per second, default the animation's;
    quality and codec as pbvo.VideoWriter's), finished when the last frame has been taken (a
    loop left early, or an error, leaves no video file).
    A time series (a file with {frame} in it, or a list: Scene.time_series) renders snapshot k
    at frame k, the next frame's scene loaded in the background (on the cores the render leaves
    idle: Scene::loadFrameInBackground) while the current one renders;
    the camera is that of the first frame's scene, so a series framed automatically keeps its
    view.
    """
    animation = scene.animation
    if animation is None:
        raise ValueError("the scene has no animation section (docs/scene-format.md)")
    chosen = _frame_list(frames, animation["frames"])
    output = _FrameOutput(out, rate or animation["rate"], quality, codec)
    if resume and not output.pattern:
        raise ValueError("resume applies to an image sequence (out with a frame number)")
    todo = [k for k in chosen if not (resume and _os.path.exists(output.path_of(k)))]
    base, current, upcoming = None, scene, None
    try:
        for i, k in enumerate(todo):
            if current.time_series and current.frame != k:
                current = upcoming.result() if upcoming else current.load_frame(k)
            upcoming = (current._load_frame_in_background(todo[i + 1])
                        if current.time_series and i + 1 < len(todo) else None)
            r = _rendering(current, keywords, frame=k, frame_base=base)
            base = r.stats["frame_base"]
            output.put(k, r)
            yield k, r
        output.finish()
    finally:
        output.close()


def _from_dict(d, *, name="<dict>", data_path=()):
    """A scene given as the dict a scene file's YAML would load into (docs/scene-format.md).
    Its errors are located in the dict's JSON text, one key per line (json.dumps(d, indent=1)).
    """
    if not isinstance(d, dict):
        raise TypeError(f"d must be a dict, got {type(d).__name__}")
    return Scene.from_yaml(_json.dumps(d, indent=1), name=name, data_path=list(data_path))


Scene.from_dict = staticmethod(_from_dict)


def _parameters(function):
    """The parameters of a pybind11 function from its signature line: [(name, has_default)]."""
    first = (function.__doc__ or "").split("\n", 1)[0]
    inside = first[first.find("(") + 1:first.rfind(") ->")] if "(" in first else ""
    names = []
    for part in _re.split(r",\s*(?![^\[\]]*\])", inside):
        m = _re.match(r"\s*(\w+)\s*:[^=]*(=)?", part)
        if m and m.group(1) != "self":
            names.append((m.group(1), m.group(2) is not None))
    return names


def _described(value):
    """An argument as a message names it: an array by shape and dtype, never its values."""
    if isinstance(value, _np.ndarray):
        return f"ndarray of shape {value.shape}, {value.dtype}"
    return type(value).__name__


def _concise(qualname, function, method):
    """`function` with pybind11's "incompatible function arguments" (which prints every
    argument, arrays whole) replaced by a TypeError naming the unknown or missing keyword, the
    accepted ones and the types given. method: the first argument is self."""
    parameters = _parameters(function)
    accepted = [n for n, _ in parameters]

    @_functools.wraps(function)
    def call(*args, **kwargs):
        try:
            return function(*args, **kwargs)
        except TypeError as e:
            if "incompatible" not in str(e) or "arguments" not in str(e):
                raise
        for key in kwargs:
            if key not in accepted:
                close = _difflib.get_close_matches(key, accepted, n=1)
                hint = f" (did you mean '{close[0]}'?)" if close else ""
                raise TypeError(f"{qualname}(): unknown keyword '{key}'{hint}; it takes "
                                f"{', '.join(accepted)}") from None
        given = args[1:] if method else args
        named = set(accepted[:len(given)]) | set(kwargs)
        missing = [n for n, has_default in parameters if not has_default and n not in named]
        if missing:
            raise TypeError(f"{qualname}(): missing argument '{missing[0]}'; it takes "
                            f"{', '.join(accepted)}") from None
        types = ", ".join([_described(a) for a in given] +
                          [f"{k}={_described(v)}" for k, v in kwargs.items()])
        raise TypeError(f"{qualname}(): arguments of the wrong type ({types}); see "
                        f"help(pbvo.{qualname})") from None
    return call


def _wrap_bindings():
    for cls in (PointField, PointSet, Scene, SceneBuilder, VideoWriter, Volume):
        for name, member in list(vars(cls).items()):
            if name.startswith("_") and name != "__init__":
                continue
            if isinstance(member, staticmethod):
                setattr(cls, name, staticmethod(_concise(f"{cls.__name__}.{name}",
                                                         member.__func__, False)))
            elif callable(member) and type(member).__name__ == "instancemethod":
                setattr(cls, name, _concise(cls.__name__ if name == "__init__" else
                                            f"{cls.__name__}.{name}", member, True))


_wrap_bindings()


def _with_properties(init):
    """PointSet.__init__ taking properties={name: (N,) array}: kept beside the store as the
    records SceneBuilder.points maps by radius, value and colour (see help(pbvo.PointSet))."""
    @_functools.wraps(init)
    def call(self, *args, properties=None, **kwargs):
        init(self, *args, **kwargs)
        if properties is not None:
            if not isinstance(properties, dict):
                raise TypeError(f"properties must be a dict of arrays, got "
                                f"{type(properties).__name__}")
            given = dict(zip(("positions", "radii", "values", "colors"), args), **kwargs)
            self._records = _PointRecords(given["positions"], given["radii"],
                                          given.get("values"), given.get("colors"), properties)
    return call


PointSet.__init__ = _with_properties(PointSet.__init__)
PointSet.properties = property(
    lambda self: self._records.properties if hasattr(self, "_records") else {},
    doc="The named properties given to PointSet(..., properties=...), float64, input order.")
extract = _concise("extract", extract, False)

__all__ = ["Error", "PointField", "PointSet", "Rendering", "Scene", "SceneBuilder", "VideoWriter",
           "Volume", "extract", "index_types", "render", "render_frames"]
