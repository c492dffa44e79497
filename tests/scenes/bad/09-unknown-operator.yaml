# expect: 5:8: scene: unknown operator 'unite' (expected union, intersection, difference or blend)
objects:
  a: {type: procedural, field: sphere}
  b: {type: procedural, field: cylinder}
scene: unite(a, b)
