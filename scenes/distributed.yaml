# The scene of the distributed-rendering tests (cvg-render over MPI, tests/mpi_render.sh): every
# kind of terminal and all four CVG operators, overlapping at the centre so that the planes of a
# k-d split into 2-4 bricks cut through the bunny's cloud, the cylinder and the MRI head.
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
    opacity: [[0, 0], [0.01, 0.04], [0.5, 0.04], [0.51, 0.6], [1, 0.6]]
    color: [0.85, 0.15, 0.1]
  head:
    type: volume
    file: mri/ch2.nii.gz
    bbox: [[-0.07, 0.05, -0.1], [0.05, 0.17, 0.0]]
    opacity: [[0, 0], [60, 0], [120, 0.3]]
    color: [0.6, 0.7, 0.9]
  hollow: {type: cvg, term: "difference(r, c)"}
  core: {type: cvg, term: "intersection(r, c)", transform: [{rotate: [0, 1, 0, 90]}, {translate: [0.01, 0, 0.02]}]}
  mix: {type: cvg, term: "blend(head, core)"}
scene: union(hollow, mix)
camera: {type: perspective, eye: [0.05, 0.2, 0.45], at: [-0.015, 0.11, 0], up: [0, 1, 0], fov: 30, width: 96, height: 96}
render: {mode: dvr, shading: true, step: 0.001, reference_step: 0.002, early_termination: 1, iso: 0.3}
