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

import json as _json
from typing import NamedTuple as _NamedTuple, Optional as _Optional

import numpy as _np

from ._pbvo import (  # noqa: F401
    Error,
    PointField,
    PointSet,
    Scene,
    SceneBuilder,
    Volume,
    __version__,
    extract,
    index_types,
)
from ._pbvo import render as _render


class Rendering(_NamedTuple):
    """What render() returns."""

    rgba: _np.ndarray  #: (H, W, 4) float32, premultiplied RGBA, alpha = coverage
    depth: _Optional[_np.ndarray]  #: (H, W) float32 ray distance of the hit (iso), +inf: none
    stats: dict  #: the render's counters and times (docs/stats.md, "render")


def render(scene, *, width=None, height=None, spp=None, mode=None, step=None,
           early_termination=None, skip=None, sweep=False, threads=None) -> Rendering:
    """Renders `scene` with its camera and render settings, each keyword overriding one
    (as cvg-render's options do). mode: 'dvr' or 'iso'; sweep: point objects answer each ray's
    samples from its ray sweeps (cvg-render --sweep, the same image); threads: worker threads
    (default all).
    """
    rgba, depth, stats = _render(scene, width=width, height=height, spp=spp, mode=mode or "",
                                 step=step, early_termination=early_termination,
                                 skip=skip or "", sweep=sweep, threads=threads)
    return Rendering(rgba, depth, stats)


def _from_dict(d, *, name="<dict>", data_path=()):
    """A scene given as the dict a scene file's YAML would load into (docs/scene-format.md).
    Its errors are located in the dict's JSON text, one key per line (json.dumps(d, indent=1)).
    """
    if not isinstance(d, dict):
        raise TypeError(f"d must be a dict, got {type(d).__name__}")
    return Scene.from_yaml(_json.dumps(d, indent=1), name=name, data_path=list(data_path))


Scene.from_dict = staticmethod(_from_dict)

__all__ = ["Error", "PointField", "PointSet", "Rendering", "Scene", "SceneBuilder", "Volume",
           "extract", "index_types", "render"]
