# Chen 2005, Color Plate IV: CVG operators on the bunny PBVO r and a procedural cylinder c with a
# translucent shell and a solid core. Top: union(r, c), intersection(r, c); bottom: difference(r, c)
# (the shell removes part of r's opacity, the core all of it), blend(r, c).
data_path: [../data]
objects:
  r:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    opacity: [[0, 0], [0.5, 0.4], [1, 0.8]]
    color: [[0, 0.5, 0.4, 0.3], [1, 0.95, 0.85, 0.7]]
  c:
    type: procedural
    field: cylinder
    bbox: [[-0.06, 0.04, -0.09], [0.03, 0.13, 0.09]]
    opacity: [[0, 0], [0.01, 0.04], [0.5, 0.04], [0.51, 0.6], [1, 0.6]]   # translucent shell, solid core
    color: [0.85, 0.15, 0.1]
  u: {type: cvg, term: "union(r, c)", transform: {translate: [-0.083, -0.009, 0]}}
  i: {type: cvg, term: "intersection(r, c)", transform: {translate: [0.117, -0.009, 0]}}
  d: {type: cvg, term: "difference(r, c)", transform: {translate: [-0.083, -0.209, 0]}}
  b: {type: cvg, term: "blend(r, c)", transform: {translate: [0.117, -0.209, 0]}}
scene: union(u, i, d, b)
camera: {type: orthographic, eye: [0, 0, 1], at: [0, 0, 0], up: [0, 1, 0], view_height: 0.42, width: 512, height: 512}
render: {mode: dvr, shading: true, step: 0.0005, reference_step: 0.002, background: [0.04, 0.04, 0.07]}
