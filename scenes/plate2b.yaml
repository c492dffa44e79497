# Chen 2005, Color Plate II(b): a PBVO built from the Stanford bunny point set (35947 points,
# radius from confidence), rendered by direct volume rendering as a translucent shell.
data_path: [../data]
objects:
  bunny:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: {name: chen, alpha1: 1.2, alpha2: 3}
    opacity: [[0, 0], [0.3, 0.08], [1, 0.15]]
    color: [[0, 0.55, 0.42, 0.32], [1, 0.98, 0.88, 0.72]]
scene: bunny
camera: {type: perspective, eye: [-0.017, 0.112, 0.42], at: [-0.017, 0.108, 0], up: [0, 1, 0], fov: 26,
         width: 512, height: 512}
render: {mode: dvr, shading: true, step: 0.0005, reference_step: 0.002, background: [0.04, 0.04, 0.07]}
