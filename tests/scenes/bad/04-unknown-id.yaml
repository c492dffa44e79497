# expect: 5:19: unknown object id 'sphre' (did you mean 'sphere'?)
objects:
  sphere: {type: procedural, field: sphere}
  box: {type: procedural, field: constant, value: 0.5}
scene: union(box, sphre)
