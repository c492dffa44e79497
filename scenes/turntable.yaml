# A turntable of Color Plate II(c) (plate2c.yaml, the same objects): the camera orbits the bunny's
# vertical axis once in 120 frames, 4 s at 30 frames per second.
#   cvg-render scenes/turntable.yaml -o turntable.mp4        (H.264; .webm: VP9)
#   cvg-render scenes/turntable.yaml -o frames/t_%04d.png    (an image sequence; --resume)
# Chen 2005, Color Plate II(c): U(-(r, c), h) with r the bunny PBVO (translucent shell), c a
# procedural cylinder making a hole in the shell, and h a volume object standing in for the rabbit
# heart: the MRI head of mricron-data (ch2.nii.gz), placed upright inside the bunny and opaque.
data_path: [../data]
objects:
  bunny:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: {name: chen, alpha1: 1.2, alpha2: 3}
    opacity: [[0, 0], [0.3, 0.06], [1, 0.12]]
    color: [[0, 0.55, 0.45, 0.35], [1, 0.95, 0.88, 0.75]]
  cyl:
    type: procedural
    field: cylinder
    bbox: [[-0.05, 0.055, -0.08], [0.03, 0.135, 0.08]]
    opacity: [[0, 0], [0.01, 0.3], [0.5, 0.3], [0.51, 1], [1, 1]]   # translucent shell, solid core
    color: [0.8, 0.1, 0.1]
  head:
    type: volume
    file: mri/ch2.nii.gz
    # Index axes x (left-right), y (anterior), z (superior) -> world -x, +z, +y, centred in the bunny.
    bbox: [[-0.035, -0.042, -0.035], [0.035, 0.042, 0.035]]
    transform: {matrix: [[-1, 0, 0, -0.012], [0, 0, 1, 0.088], [0, 1, 0, -0.002], [0, 0, 0, 1]]}
    opacity: [[0, 0], [35, 0], [60, 1]]
    color: [[0, 0.75, 0.35, 0.3], [90, 0.95, 0.65, 0.55], [255, 1, 0.9, 0.85]]
  hollow: {type: cvg, term: "difference(bunny, cyl)"}
scene: union(hollow, head)
camera: {type: perspective, eye: [-0.017, 0.112, 0.42], at: [-0.017, 0.105, 0], up: [0, 1, 0], fov: 26,
         width: 256, height: 256}
render: {mode: dvr, shading: true, step: 0.0005, reference_step: 0.002, background: [0.04, 0.04, 0.07]}
animation: {frames: 120, rate: 30, orbit: {axis: [0, 1, 0], degrees: 360, center: [-0.017, 0.105, 0]}}
