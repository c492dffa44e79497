# expect: 6:16: object 'g': transform: transform is singular
objects:
  s: {type: procedural, field: sphere}
  g:
    type: cvg
    transform: {matrix: [[1, 0, 0, 0], [0, 1, 0, 0], [1, 1, 0, 0], [0, 0, 0, 1]]}
    term: s
scene: g
