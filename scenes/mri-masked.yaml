# A masked MRI volume as SPM and FSL write them: the head of mricron-data as float32 with NaN
# outside an ellipsoid around the brain (scripts/make_masked_nifti.py writes it; scripts/
# render-figures runs it). Without `non_finite: background` the file is refused, naming the first
# NaN voxel and this option; with it the NaN voxels become background (0), counted in the stats
# (files_loaded[].non_finite_voxels), and every other voxel keeps its value. Placed by its sform
# (frame: file) and cut open at x = 0 to show the inside of the mask.
data_path: [../data]
objects:
  masked:
    type: volume
    file: extracted/ch2-masked.nii.gz
    frame: file
    non_finite: background
    opacity: [[0, 0], [40, 0], [70, 0.25], [110, 0.9], [255, 1]]
    color: [[0, 0.5, 0.3, 0.3], [70, 0.85, 0.55, 0.5], [110, 1, 0.9, 0.8], [255, 1, 1, 1]]
  right_half: {type: procedural, field: constant, value: 1, bbox: [[0, -140, -90], [110, 110, 120]]}
  cut: {type: cvg, term: "difference(masked, right_half)"}
scene: cut
camera: {type: perspective, eye: [330, 200, 120], at: [0, -17, 15], up: [0, 0, 1], fov: 34,
         width: 512, height: 512}
render: {mode: dvr, shading: true, step: 0.5, background: [0.04, 0.04, 0.07]}
