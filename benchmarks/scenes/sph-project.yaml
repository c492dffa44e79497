# README figure (scripts/render-figures): the column density of a generated SPH snapshot (scripts/make_snapshot.py
# snap64.hdf5 --n 64 --layout gadget --displacement 2.5), periodic, along z.
data_path: [../../data]
objects:
  gas: {type: points, file: sph/snap64.hdf5, particles: PartType0, radius: {from: SmoothingLength},
        value: {from: Density}, kernel: m4, blend: sph, support: h, periodic: true}
scene: gas
camera: {type: orthographic, eye: [0.5, 0.5, 3], at: [0.5, 0.5, 0.5], up: [0, 1, 0], view_height: 1,
         width: 512, height: 512}
render: {mode: project, projection: {scale: log}}
