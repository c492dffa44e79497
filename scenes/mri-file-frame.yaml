# The MRI head of mricron-data in its own frame and a point cloud in the same millimetres, aligned
# by their files alone: no bbox, no transform. `frame: file` places the volume by its NIfTI sform
# (MNI millimetres: x right, y anterior, z superior; voxel (0, 0, 0) at (-90, -125, -71)); the
# points are the head's voxels near its skin, written at the same sform by pbvo-extract
# (scripts/render-figures makes them):
#   pbvo-extract data/mri/ch2.nii.gz -o data/extracted/ch2-skin.vdb --file-frame --iso 15% --epsilon 4% --radius 3
# Left of x = 0 the volume is drawn, right of it the point cloud: the skin runs on across the seam.
data_path: [../data]
objects:
  head:
    type: volume
    file: mri/ch2.nii.gz
    frame: file
    opacity: [[0, 0], [30, 0], [45, 0.9], [255, 1]]
    color: [[0, 0.75, 0.45, 0.35], [60, 0.95, 0.7, 0.6], [255, 1, 0.95, 0.9]]
  skin:
    type: points
    file: extracted/ch2-skin.vdb       # P in millimetres, pscale 3 mm, value the voxel's intensity
    kernel: {name: chen, alpha1: 1.2, alpha2: 3}
    opacity: [[0, 0], [20, 0], [30, 1]]  # V of Eq. (2) falls below the points' values off the shell
    color: [0.3, 0.65, 1.0]
  right_half: {type: procedural, field: constant, value: 1, bbox: [[0, -140, -90], [110, 110, 120]]}
  left_half: {type: procedural, field: constant, value: 1, bbox: [[-110, -140, -90], [0, 110, 120]]}
  volume_left: {type: cvg, term: "difference(head, right_half)"}
  points_right: {type: cvg, term: "difference(skin, left_half)"}
scene: union(volume_left, points_right)
camera: {type: perspective, eye: [120, 420, 50], at: [0, -15, 5], up: [0, 0, 1], fov: 36,
         width: 512, height: 512}
render: {mode: dvr, shading: true, step: 0.5, background: [0.04, 0.04, 0.07]}
