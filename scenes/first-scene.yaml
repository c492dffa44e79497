# The README's "render your own data": a point file with a property, no camera section (the
# camera frames the cloud), the smallest scene that colours by a property.
data_path: [../data]
objects:
  cloud:
    type: points
    file: stanford-bunny/bun_zipper.ply      # your .ply, .xyz, .off or .vdb points
    radius: 0.003                            # world units, or {from: PROPERTY, map: [...]}
    value: {from: confidence}                # any vertex property (default: 1)
    opacity: [[0, 0], [0.5, 0.2], [1, 0.5]]
    color: [[0, 0.2, 0.3, 0.9], [1, 0.95, 0.6, 0.2]]
scene: cloud
