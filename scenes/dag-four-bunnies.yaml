# Four instances of one point object (the paper's Color Plate I shares one point cloud between
# four PBVOs): the file is loaded once and its octree built once.
data_path: [../data]
objects:
  bunny:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: {name: chen, alpha1: 1.2, alpha2: 3}
    index: {name: octree, hmax: 7, pmax: 10}
    color: [0.9, 0.75, 0.6]
  b1: {type: cvg, term: bunny, transform: {translate: [0.2, 0, 0]}}
  b2: {type: cvg, term: bunny, transform: {rotate: {axis: [0, 1, 0], degrees: 90}, translate: [0.4, 0, 0]}}
  b3: {type: cvg, term: bunny, transform: {scale: 0.5, translate: [0.6, 0.05, 0]}}
scene: union(bunny, b1, b2, b3)
camera: {type: perspective, eye: [0.3, 0.12, 0.8], at: [0.3, 0.1, 0], up: [0, 1, 0], fov: 30, width: 512, height: 256}
render: {mode: dvr}
