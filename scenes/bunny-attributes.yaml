# Two properties of one cloud at once: the Stanford bunny's opacity follows its `confidence` and its
# colour its `intensity` (through a map onto [0, 1] and a colour map), from one load of the file and
# one index: the colour is the points' colours blended with the same kernel weights as the value,
# in the same pass (scene stats: one files_loaded entry, one index built).
data_path: [../data]
objects:
  bunny:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: 0.004
    value: {from: confidence}                    # V in [0, 1]: the scanner's confidence
    color: {from: intensity, map: [0.25, 0.5, 0, 1],       # dim returns blue, bright ones amber
            colormap: [[0, 0.1, 0.2, 0.9], [0.6, 0.2, 0.75, 0.8], [0.9, 0.95, 0.75, 0.35], [1, 1, 0.6, 0.2]]}
    kernel: {name: chen, alpha1: 1.2, alpha2: 3}
    opacity: [[0, 0], [0.2, 0], [0.6, 0.15], [1, 0.5]]  # confident parts denser
scene: bunny
camera: {type: perspective, eye: [-0.017, 0.11, 0.42], at: [-0.017, 0.1, 0], up: [0, 1, 0], fov: 24,
         width: 512, height: 512}
render: {mode: dvr, shading: true, step: 0.0004, background: [0.04, 0.04, 0.07]}
