# The scale workload of benchmarks/dragon-scale: a cloud sampled from the CGAL demo mesh
# ChineseDragon-10kv.off (a lion-dog statue, about 113 units tall, centred near z = -981) by
# pbvo-make-cloud --kind mesh, radius from the sampling density (about 13 points per ball), value
# a smooth function of position in [0.5, 1]. The file name is substituted by the script.
data_path: [../../results/scale]
objects:
  dragon:
    type: points
    file: CLOUD
    kernel: wyvill
    opacity: [[0, 0], [1, 0.5]]
scene: dragon
camera: {type: perspective, eye: [-3.6, 3.7, -730], at: [-3.6, 3.7, -981.9], up: [0, 1, 0], fov: 30, width: 512, height: 512}
render: {mode: dvr, shading: true}
