# Chen 2005, Figure 3: Chen's RBF with (alpha1, alpha2) on a grid, the iso-surface V = 0.95 of the
# bunny PBVO rendered directly. Rows: alpha1 = 0.5, 1.2, 3 (top to bottom); columns: alpha2 = 1, 2, 3.
# alpha2 sets the strength of the kernel, alpha1 the smoothness of the blending. Nine objects share
# one point set and one octree.
data_path: [../data]
objects:
  c00:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: {name: chen, alpha1: 0.5, alpha2: 1}
    color: [0.92, 0.8, 0.62]
  gc00: {type: cvg, term: c00, transform: {translate: [-0.163, 0.061, 0]}}
  c01:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: {name: chen, alpha1: 0.5, alpha2: 2}
    color: [0.92, 0.8, 0.62]
  gc01: {type: cvg, term: c01, transform: {translate: [0.017, 0.061, 0]}}
  c02:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: {name: chen, alpha1: 0.5, alpha2: 3}
    color: [0.92, 0.8, 0.62]
  gc02: {type: cvg, term: c02, transform: {translate: [0.197, 0.061, 0]}}
  c10:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: {name: chen, alpha1: 1.2, alpha2: 1}
    color: [0.92, 0.8, 0.62]
  gc10: {type: cvg, term: c10, transform: {translate: [-0.163, -0.109, 0]}}
  c11:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: {name: chen, alpha1: 1.2, alpha2: 2}
    color: [0.92, 0.8, 0.62]
  gc11: {type: cvg, term: c11, transform: {translate: [0.017, -0.109, 0]}}
  c12:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: {name: chen, alpha1: 1.2, alpha2: 3}
    color: [0.92, 0.8, 0.62]
  gc12: {type: cvg, term: c12, transform: {translate: [0.197, -0.109, 0]}}
  c20:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: {name: chen, alpha1: 3.0, alpha2: 1}
    color: [0.92, 0.8, 0.62]
  gc20: {type: cvg, term: c20, transform: {translate: [-0.163, -0.279, 0]}}
  c21:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: {name: chen, alpha1: 3.0, alpha2: 2}
    color: [0.92, 0.8, 0.62]
  gc21: {type: cvg, term: c21, transform: {translate: [0.017, -0.279, 0]}}
  c22:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: {name: chen, alpha1: 3.0, alpha2: 3}
    color: [0.92, 0.8, 0.62]
  gc22: {type: cvg, term: c22, transform: {translate: [0.197, -0.279, 0]}}
scene: union(gc00, gc01, gc02, gc10, gc11, gc12, gc20, gc21, gc22)
camera: {type: orthographic, eye: [0, 0, 1], at: [0, 0, 0], up: [0, 1, 0], view_height: 0.54, width: 512, height: 512}
render: {mode: iso, iso: 0.95, step: 0.0005, background: [0.04, 0.04, 0.07]}
