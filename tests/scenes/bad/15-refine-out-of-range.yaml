# expect: 5:28: render: refine_threshold must be in (0, 1], got 0
# expect: 5:46: render: refine_factor must be an integer in [2, 1024], got 4096
objects:
  s: {type: procedural, field: sphere}
render: {refine_threshold: 0, refine_factor: 4096}
scene: s
