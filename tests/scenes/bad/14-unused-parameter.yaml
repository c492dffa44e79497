# expect: 6:14: object 'c': 'octaves' does not apply to the cylinder field
objects:
  c:
    type: procedural
    field: cylinder
    octaves: 3
scene: c
