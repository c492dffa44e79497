# Chen 2005, Color Plate I: four PBVOs built from one point cloud (here CGAL's ChineseDragon-10kv,
# 10000 points, standing in for the 437645-point Stanford dragon) immersed in artificial clouds
# (a procedural fBm random field in place of the Erlangen clouds dataset). The four dragons share
# one loaded point set and one octree.
data_path: [../data]
objects:
  dragon:
    type: points
    file: cgal/meshes/ChineseDragon-10kv.off
    radius: 3.0
    kernel: {name: chen, alpha1: 1.2, alpha2: 3}
    opacity: [[0, 0], [0.3, 1]]
    color: [0.85, 0.7, 0.3]
  clouds:
    type: procedural
    field: random
    resolution: 12
    octaves: 4
    seed: 7
    bbox: [[-260, -90, -160], [260, 110, 160]]
    opacity: [[0, 0], [0.55, 0], [0.7, 0.012], [1, 0.03]]
    color: [[0.5, 0.55, 0.6, 0.75], [1, 0.97, 0.98, 1]]
  d1: {type: cvg, term: dragon, transform: [{translate: [3.6, -3.7, 982]}, {rotate: [0, 1, 0, 20]}, {translate: [-180, 0, -20]}]}
  d2: {type: cvg, term: dragon, transform: [{translate: [3.6, -3.7, 982]}, {rotate: [0, 1, 0, 60]}, {translate: [-60, 0, 20]}]}
  d3: {type: cvg, term: dragon, transform: [{translate: [3.6, -3.7, 982]}, {rotate: [0, 1, 0, 100]}, {translate: [60, 0, 20]}]}
  d4: {type: cvg, term: dragon, transform: [{translate: [3.6, -3.7, 982]}, {rotate: [0, 1, 0, 140]}, {translate: [180, 0, -20]}]}
scene: union(d1, d2, d3, d4, clouds)
camera: {type: perspective, eye: [0, 40, 560], at: [0, 0, 0], up: [0, 1, 0], fov: 42, width: 512, height: 512}
render: {mode: dvr, shading: true, step: 1.0, reference_step: 2.0, background: [0.12, 0.22, 0.42]}
