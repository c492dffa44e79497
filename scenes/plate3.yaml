# Chen 2005, Color Plate III: the RBFs on a PBVO of five points (radius 0.5): from the top left
# Blinn (beta = 2), Nishimura, Wyvill; below SK97, Chen (alpha1 = 1.2, alpha2 = 3), Wendland C2.
# Blinn's kernel jumps from exp(-2) to 0 at the support boundary: the sharp rim of the first one.
data_path: [data]
objects:
  blinn:     {type: points, file: five-points.ply, radius: {from: radius}, kernel: "blinn:beta=2",
              opacity: [[0, 0], [1, 0.5]], color: [[0, 0.2, 0.35, 0.9], [0.5, 0.95, 0.85, 0.45], [1, 1, 0.95, 0.8]]}
  nishimura: {type: points, file: five-points.ply, radius: {from: radius}, kernel: nishimura,
              opacity: [[0, 0], [1, 0.5]], color: [[0, 0.2, 0.35, 0.9], [0.5, 0.95, 0.85, 0.45], [1, 1, 0.95, 0.8]]}
  wyvill:    {type: points, file: five-points.ply, radius: {from: radius}, kernel: wyvill,
              opacity: [[0, 0], [1, 0.5]], color: [[0, 0.2, 0.35, 0.9], [0.5, 0.95, 0.85, 0.45], [1, 1, 0.95, 0.8]]}
  sk97:      {type: points, file: five-points.ply, radius: {from: radius}, kernel: sk97,
              opacity: [[0, 0], [1, 0.5]], color: [[0, 0.2, 0.35, 0.9], [0.5, 0.95, 0.85, 0.45], [1, 1, 0.95, 0.8]]}
  chen:      {type: points, file: five-points.ply, radius: {from: radius}, kernel: "chen:alpha1=1.2,alpha2=3",
              opacity: [[0, 0], [1, 0.5]], color: [[0, 0.2, 0.35, 0.9], [0.5, 0.95, 0.85, 0.45], [1, 1, 0.95, 0.8]]}
  wendland:  {type: points, file: five-points.ply, radius: {from: radius}, kernel: wendland,
              opacity: [[0, 0], [1, 0.5]], color: [[0, 0.2, 0.35, 0.9], [0.5, 0.95, 0.85, 0.45], [1, 1, 0.95, 0.8]]}
  b: {type: cvg, term: blinn, transform: {translate: [-1.8, 0.9, 0]}}
  n: {type: cvg, term: nishimura, transform: {translate: [0, 0.9, 0]}}
  w: {type: cvg, term: wyvill, transform: {translate: [1.8, 0.9, 0]}}
  s: {type: cvg, term: sk97, transform: {translate: [-1.8, -0.9, 0]}}
  c: {type: cvg, term: chen, transform: {translate: [0, -0.9, 0]}}
  e: {type: cvg, term: wendland, transform: {translate: [1.8, -0.9, 0]}}
scene: union(b, n, w, s, c, e)
camera: {type: orthographic, eye: [0, 0, 5], at: [0, 0, 0], up: [0, 1, 0], view_height: 5.6, width: 512, height: 512}
render: {mode: dvr, step: 0.005, reference_step: 0.05, background: [0.04, 0.04, 0.07]}
