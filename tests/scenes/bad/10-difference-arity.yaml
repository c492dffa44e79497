# expect: 6:8: scene: difference takes exactly 2 operands, got 3
objects:
  a: {type: procedural, field: sphere}
  b: {type: procedural, field: cylinder}
  c: {type: procedural, field: parabolic}
scene: difference(a, b, c)
