# expect: 8:5: unknown key 'radious' in object 'b' (did you mean 'radius'?)
objects:
  b:
    type: points
    file: pts.xyz
    kernel: wyvill
    radius: 0.1
    radious: 0.2
scene: b
