# The CT skull of libcgal-demo rendered directly (left) and as a PBVO built from its voxels near an
# iso-surface (right), side by side in one CVG scene, with the same transfer functions.
# The point set is made first (scripts/render-figures does it):
#   pbvo-extract data/cgal/images/skull_2.9.inr -o data/extracted/skull.vdb --iso 40% --epsilon 20% --radius 2
data_path: [../data]
objects:
  skull:
    type: volume
    file: cgal/images/skull_2.9.inr
    opacity: [[0, 0], [1.8, 0], [2.6, 0.5], [5.5, 0.9]]
    color: [[1.8, 0.85, 0.65, 0.5], [3, 1, 0.95, 0.85], [5.5, 1, 1, 1]]
  points:
    type: points
    file: extracted/skull.vdb          # radius (pscale) and value from the file
    kernel: {name: chen, alpha1: 1.2, alpha2: 3}
    opacity: [[0, 0], [1.8, 0], [2.6, 0.5], [5.5, 0.9]]
    color: [[1.8, 0.85, 0.65, 0.5], [3, 1, 0.95, 0.85], [5.5, 1, 1, 1]]
  # Voxel coordinates times the voxel size line the PBVO up with the volume; then 280 to the right.
  pbvo: {type: cvg, term: points, transform: [{scale: [3.94305, 3.94305, 3.65079]}, {translate: [280, 0, 0]}]}
scene: union(skull, pbvo)
camera: {type: orthographic, eye: [264, 900, 115], at: [264, 124, 115], up: [0, 0, 1], view_height: 290,
         width: 1024, height: 512}
render: {mode: dvr, shading: true, step: 1.8, background: [0, 0, 0]}
