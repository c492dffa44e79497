# expect: 4:6: end of map flow not found
objects:
  s: {type: procedural, field: sphere
scene: s
camera: {width: 10}
