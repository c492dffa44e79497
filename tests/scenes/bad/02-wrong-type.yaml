# expect: 7:10: object 'b': eta must be a finite number, got 'high'
objects:
  b:
    type: points
    file: pts.xyz
    radius: 0.1
    eta: high
scene: b
