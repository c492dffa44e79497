# expect: 5:32: cycle in the scene graph: c1 -> c2 -> c1
objects:
  a: {type: procedural, field: sphere}
  c1: {type: cvg, term: "c2"}
  c2: {type: cvg, term: "union(c1, a)"}
scene: c1
