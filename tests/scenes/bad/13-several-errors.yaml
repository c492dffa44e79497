# Several problems in one file are reported together.
# expect: 7:12: object 'a': unknown field 'sphear'
# expect: 9:13: object 'b': unknown type 'volumes' (expected points, volume, procedural or cvg)
# expect: 10:16: render: mode must be dvr, iso or project, got 'raytrace'
objects:
  a:
    field: sphear
    type: procedural
  b: {type: volumes, file: x.nii}
render: {mode: raytrace}
scene: union(a, b)
