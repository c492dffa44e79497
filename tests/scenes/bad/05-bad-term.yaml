# expect: 5:35: object 'h': term: missing ')'
objects:
  a: {type: procedural, field: sphere}
  b: {type: procedural, field: cylinder}
  h: {type: cvg, term: "union(a, b"}
scene: h
