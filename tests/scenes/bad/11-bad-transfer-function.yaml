# expect: 6:14: object 's': opacity transfer function: control point 2 of 2: value 2 outside [0, 1]
objects:
  s:
    type: procedural
    field: sphere
    opacity: [[0, 0], [1, 2]]
scene: s
