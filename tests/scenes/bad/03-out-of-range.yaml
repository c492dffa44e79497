# expect: 6:40: camera: fov must be in (0, 180), got 200
objects:
  s: {type: procedural, field: sphere}
scene: s
camera:
  {eye: [0, 0, 3], at: [0, 0, 0], fov: 200}
