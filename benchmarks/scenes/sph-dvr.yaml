# README figure (scripts/render-figures): the same snapshot's SPH density field rendered by DVR.
data_path: [../../data]
objects:
  gas: {type: points, file: sph/snap64.hdf5, particles: PartType0, radius: {from: SmoothingLength},
        value: {from: Density}, kernel: m4, blend: sph, support: h, periodic: true,
        opacity: [[1.5, 0], [3, 0.1], [6, 0.7]],
        color: [[1.5, 0.15, 0.2, 0.6], [3, 0.9, 0.45, 0.2], [6, 1, 0.95, 0.7]]}
scene: gas
camera: {eye: [2.3, 1.7, 2.7], at: [0.5, 0.5, 0.5], up: [0, 1, 0], fov: 32, width: 512, height: 512}
render: {mode: dvr, background: [0.02, 0.02, 0.04]}
