# Chen 2005, Figure 2: the RBFs on the Stanford bunny PBVO (35947 points, radius from confidence):
# from the top left Blinn (beta = 2), Nishimura, Wyvill; below SK97, Chen (1.2, 3), Wendland C2.
# All six objects share one loaded point set and one octree.
data_path: [../data]
objects:
  blinn:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: "blinn:beta=2"
    opacity: [[0, 0], [0.5, 0.35], [1, 0.7]]
    color: [[0, 0.5, 0.4, 0.3], [1, 0.95, 0.85, 0.7]]
  nishimura:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: "nishimura"
    opacity: [[0, 0], [0.5, 0.35], [1, 0.7]]
    color: [[0, 0.5, 0.4, 0.3], [1, 0.95, 0.85, 0.7]]
  wyvill:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: "wyvill"
    opacity: [[0, 0], [0.5, 0.35], [1, 0.7]]
    color: [[0, 0.5, 0.4, 0.3], [1, 0.95, 0.85, 0.7]]
  sk97:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: "sk97"
    opacity: [[0, 0], [0.5, 0.35], [1, 0.7]]
    color: [[0, 0.5, 0.4, 0.3], [1, 0.95, 0.85, 0.7]]
  chen:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: "chen:alpha1=1.2,alpha2=3"
    opacity: [[0, 0], [0.5, 0.35], [1, 0.7]]
    color: [[0, 0.5, 0.4, 0.3], [1, 0.95, 0.85, 0.7]]
  wendland:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: "wendland"
    opacity: [[0, 0], [0.5, 0.35], [1, 0.7]]
    color: [[0, 0.5, 0.4, 0.3], [1, 0.95, 0.85, 0.7]]
  g_blinn: {type: cvg, term: blinn, transform: {translate: [-0.173, -0.019, 0]}}
  g_nishimura: {type: cvg, term: nishimura, transform: {translate: [0.017, -0.019, 0]}}
  g_wyvill: {type: cvg, term: wyvill, transform: {translate: [0.207, -0.019, 0]}}
  g_sk97: {type: cvg, term: sk97, transform: {translate: [-0.173, -0.199, 0]}}
  g_chen: {type: cvg, term: chen, transform: {translate: [0.017, -0.199, 0]}}
  g_wendland: {type: cvg, term: wendland, transform: {translate: [0.207, -0.199, 0]}}
scene: union(g_blinn, g_nishimura, g_wyvill, g_sk97, g_chen, g_wendland)
camera: {type: orthographic, eye: [0, 0, 1], at: [0, 0, 0], up: [0, 1, 0], view_height: 0.58, width: 512, height: 512}
render: {mode: dvr, shading: true, step: 0.0005, reference_step: 0.002, background: [0.04, 0.04, 0.07]}
