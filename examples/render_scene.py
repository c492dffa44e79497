#!/usr/bin/env python3
"""Renders a CVG scene with pbvo and writes it as a PNG with matplotlib: the project's example
scene loaded from YAML, with a procedural sphere added by the scene builder next to it.

    PYTHONPATH=build/python /usr/bin/python3 examples/render_scene.py [OUT.png]
"""

import pathlib
import sys

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import pbvo  # noqa: E402

root = pathlib.Path(__file__).resolve().parents[1]
data = root / "data"
out = sys.argv[1] if len(sys.argv) > 1 else "example.png"

# The bunny from its file, hollowed by a cylinder, beside a translucent sphere.
bunny = pbvo.PointSet.load(str(data / "stanford-bunny" / "bun_zipper.ply"),
                           radius={"from": "confidence", "map": [0, 1, 0.002, 0.006]})
b = pbvo.SceneBuilder()
b.points("bunny", bunny, index="auto", color=(0.9, 0.75, 0.6))
b.procedural("cyl", "cylinder", bbox=((-0.03, 0.05, -0.08), (0.03, 0.11, 0.08)),
             opacity=[(0, 0), (0.01, 0.3), (0.5, 0.3), (0.51, 1), (1, 1)], color=(0.8, 0.1, 0.1))
b.procedural("ball", "sphere", bbox=((0.07, 0.06, -0.03), (0.13, 0.12, 0.03)),
             opacity=[(0, 0), (1, 0.6)], color=[(0, 0.1, 0.3, 0.9), (1, 0.6, 0.9, 1.0)])
b.scene("union(difference(bunny, cyl), ball)")
b.camera(eye=(0.02, 0.11, 0.4), at=(0.02, 0.11, 0), fov=30, width=384, height=256)
b.render(step=0.0005, shading=True)
scene = b.build()

image = pbvo.render(scene)
rgba = image.rgba
rgb = np.clip(rgba[..., :3] + (1 - rgba[..., 3:4]) * 1.0, 0, 1)  # over a white background
plt.imsave(out, rgb)
s = image.stats
print(f"{out}: {rgba.shape[1]}x{rgba.shape[0]}, {s['samples_evaluated']} samples, "
      f"{s['render_seconds']:.2f} s, alpha sum {rgba[..., 3].sum():.0f}")
