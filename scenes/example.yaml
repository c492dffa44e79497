# The example of the scene-graph issue: two hollowed bunnies (a PBVO minus a procedural cylinder
# with a translucent shell and a solid core) and the MRI head of mricron-data.
data_path: [../data]
objects:
  bunny:
    type: points
    file: stanford-bunny/bun_zipper.ply
    kernel: {name: chen, alpha1: 1.2, alpha2: 3}
    eta: 1
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    value: 1
    index: octree            # or {name: octree, hmax: 7, pmax: 10}, brute, ... ; default: chosen automatically
    color: [0.9, 0.75, 0.6]
  cyl:
    type: procedural
    field: cylinder
    bbox: [[-0.03, 0.05, -0.08], [0.03, 0.11, 0.08]]
    opacity: [[0, 0], [0.01, 0.3], [0.5, 0.3], [0.51, 1], [1, 1]]   # translucent shell, solid core
    color: [0.8, 0.1, 0.1]
  head:
    type: volume
    file: mri/ch2.nii.gz
    bbox: [[-0.09, 0.03, -0.06], [0.06, 0.19, 0.06]]
    opacity: [[0, 0], [60, 0], [120, 1]]
    color: [0.9, 0.9, 0.9]
  hollow: {type: cvg, term: "difference(bunny, cyl)"}
  hollow2: {type: cvg, term: "hollow", transform: {translate: [0.2, 0, 0]}}
scene: union(hollow, hollow2, head)
camera: {type: perspective, eye: [0, 0.11, 0.4], at: [-0.017, 0.11, 0], up: [0, 1, 0], fov: 30, width: 512, height: 512}
render: {mode: dvr, step: 0.0005}
