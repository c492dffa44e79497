// cvg-view's page: an orbit camera over progressive frames of GET /api/frame, the scene graph and
// its transfer functions edited as the scene's JSON and sent back with PUT /api/scene, and the
// render settings passed as frame parameters. Everything it does goes through the documented
// API (docs/viewer.md); window.pbvoViewer exposes its state to scripts and the browser test.
'use strict';

const $ = (id) => document.getElementById(id);
const state = {
  scene: null,        // the scene as JSON (GET /api/scene?format=json), edited in place
  registries: null,   // operators, modes, kernels (GET /api/registries)
  hidden: {},         // object id -> its opacity before it was hidden
  radiusBase: {},     // object id -> its radius before scaling
  camera: null,       // {eye, at, up, fov}: the view being shown
  home: null,         // the scene's own camera (or the framed one): Reset
  size: 512,
  step: 0,            // the scene's step (X-Step of a full-size frame), for the coarse passes
  render: {mode: '', step: '', iso: '', early_termination: '', spp: ''},
  client: Math.random().toString(36).slice(2),
  sequence: 0,  // counts this page's frames: the server drops one that arrives after a newer one
  generation: 0,
  controller: null,
  passes: [],         // {label, ms, renderMs} of the frames of the last change
  finalCamera: null,  // the camera of the final frame on the canvas, null while refining
  selected: null,
  errors: [],
};
window.pbvoViewer = state;

// ------------------------------------------------------------------ vectors and the camera
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const mul = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                         a[0] * b[1] - a[1] * b[0]];
const len = (a) => Math.sqrt(dot(a, a));
const unit = (a) => mul(a, 1 / len(a));

// v rotated by `angle` radians about the unit axis k (Rodrigues).
function rotate(v, k, angle) {
  const c = Math.cos(angle), s = Math.sin(angle);
  return add(add(mul(v, c), mul(cross(k, v), s)), mul(k, dot(k, v) * (1 - c)));
}

// Orbits the eye about `at`: azimuth about the up vector, elevation about the view's right
// axis, kept 1 degree away from the poles so that up stays meaningful.
function orbit(azimuth, elevation) {
  const c = state.camera, up = unit(c.up);
  let offset = rotate(sub(c.eye, c.at), up, azimuth);
  const right = unit(cross(offset, up));
  const polar = Math.acos(Math.max(-1, Math.min(1, dot(unit(offset), up))));
  const limit = Math.PI / 180;
  const next = Math.max(limit, Math.min(Math.PI - limit, polar - elevation));
  offset = rotate(offset, right, polar - next);
  c.eye = add(c.at, offset);
}

// Moves eye and at across the view by a drag of (dx, dy) canvas pixels.
function pan(dx, dy) {
  const c = state.camera, forward = sub(c.at, c.eye), distance = len(forward);
  const right = unit(cross(forward, c.up)), up = unit(cross(right, forward));
  const perPixel = 2 * distance * Math.tan(c.fov * Math.PI / 360) / canvasCssSize();
  const move = add(mul(right, -dx * perPixel), mul(up, dy * perPixel));
  c.eye = add(c.eye, move);
  c.at = add(c.at, move);
}

function zoom(factor) {
  const c = state.camera;
  c.eye = add(c.at, mul(sub(c.eye, c.at), factor));
}

const canvasCssSize = () => $('canvas').getBoundingClientRect().width || state.size;
const fmt = (v) => String(v);  // the shortest text that reads back as the same double
const point = (p) => '[' + p.map(fmt).join(', ') + ']';

function cameraYaml(c) {
  return `camera: {type: perspective, eye: ${point(c.eye)}, at: ${point(c.at)}, up: ` +
         `${point(c.up)}, fov: ${fmt(c.fov)}, width: ${state.size}, height: ${state.size}}`;
}

// ------------------------------------------------------------------ progressive frames
// The coarse passes also sample each ray more sparsely: `stride` times the step (the opacity
// correction to the reference step keeps their look); the full-size passes use the step itself.
function frameParams(size, spp, format, withCamera, stride = 1) {
  const p = new URLSearchParams({width: size, height: size, format, client: state.client,
                                 seq: ++state.sequence});
  if (withCamera) {
    const c = state.camera;
    p.set('eye', c.eye.map(fmt).join(','));
    p.set('at', c.at.map(fmt).join(','));
    p.set('up', c.up.map(fmt).join(','));
    p.set('fov', fmt(c.fov));
  }
  for (const key of ['mode', 'step', 'iso', 'early_termination'])
    if (state.render[key] !== '') p.set(key, state.render[key]);
  const step = state.render.step !== '' ? +state.render.step : state.step;
  if (stride > 1 && step > 0) p.set('step', fmt(step * stride));
  if (spp) p.set('spp', spp);
  return p;
}

// The final frame's URL: exactly what cvg-render renders for this camera and size.
function finalUrl(format) {
  return '/api/frame?' + frameParams(state.size, state.render.spp, format, true);
}

// The passes after a change: 1/8, 1/4 and 1/2 of the size at one sample per pixel (JPEG), the
// full size at one sample (PNG), then the full size at the chosen or the scene's spp.
function passes() {
  const list = [8, 4, 2].map((div) => ({div, spp: 1, format: 'jpeg'}));
  list.push({div: 1, spp: state.render.spp === '' ? 1 : +state.render.spp, format: 'png'});
  const sceneSpp = ((state.scene || {}).camera || {}).spp;
  if (state.render.spp === '' && sceneSpp > 1) list.push({div: 1, spp: '', format: 'png'});
  else if (state.render.spp === '') list[list.length - 1].spp = '';
  return list;
}

let scheduled = false;
function refine() {
  if (scheduled) return;
  scheduled = true;
  requestAnimationFrame(() => { scheduled = false; runPasses(); });
}

async function runPasses() {
  const generation = ++state.generation;
  if (state.controller) state.controller.abort();
  const controller = new AbortController();
  state.controller = controller;
  state.finalCamera = null;
  state.passes = [];
  setStatus('refining', 'rendering…');
  const list = passes();
  for (let i = 0; i < list.length; ++i) {
    const pass = list[i];
    const size = Math.max(1, Math.round(state.size / pass.div));
    const url = '/api/frame?' + frameParams(size, pass.spp, pass.format, state.camera !== null,
                                            Math.max(1, pass.div / 2));
    const start = performance.now();
    let response;
    try {
      response = await fetch(url, {signal: controller.signal, cache: 'no-store'});
    } catch (e) {
      return;  // aborted by a newer change
    }
    if (generation !== state.generation) return;
    if (!response.ok) {
      const body = await response.json().catch(() => ({error: response.statusText}));
      if (response.status !== 409) setStatus('error', body.error);
      return;
    }
    if (state.camera === null) setHome(JSON.parse(response.headers.get('X-Camera')));
    if (pass.div === 1) state.step = +response.headers.get('X-Step');
    let bitmap;
    try {
      bitmap = await createImageBitmap(await response.blob());
    } catch (e) {
      if (e.name === 'AbortError') return;  // aborted by a newer change while the body came
      throw e;
    }
    if (generation !== state.generation) return;
    draw(bitmap, pass.div > 1);
    const ms = performance.now() - start;
    state.passes.push({label: `${size}² ×${pass.spp || 'scene'}`, ms,
                       renderMs: 1000 * +response.headers.get('X-Render-Seconds'),
                       encodeMs: 1000 * +response.headers.get('X-Encode-Seconds')});
    setStatus(i + 1 === list.length ? 'final' : 'refining',
              `pass ${i + 1}/${list.length}: ${size}², ${ms.toFixed(0)} ms`);
  }
  state.finalCamera = JSON.parse(JSON.stringify(state.camera));
  showCamera();
  showStats();
}

function draw(bitmap, smooth) {
  const canvas = $('canvas'), ctx = canvas.getContext('2d');
  if (canvas.width !== state.size) canvas.width = canvas.height = state.size;
  ctx.imageSmoothingEnabled = smooth;
  ctx.drawImage(bitmap, 0, 0, state.size, state.size);
}

function setStatus(pass, text) {
  const s = $('status');
  s.dataset.pass = pass;
  s.textContent = text;
}

function setHome(c) {
  state.home = {eye: c.eye, at: c.at, up: c.up, fov: c.fov};
  state.camera = JSON.parse(JSON.stringify(state.home));
  showCamera();
}

function showCamera() {
  if (!state.camera) return;
  $('camera-yaml').textContent = cameraYaml(state.camera);
  $('fov').value = state.camera.fov;
  $('fov-value').textContent = state.camera.fov.toFixed(1) + '°';
}

async function showStats() {
  const s = await (await fetch('/api/stats', {cache: 'no-store'})).json();
  const rows = state.passes.map((p) => [`pass ${p.label}`,
    `${p.ms.toFixed(0)} ms (render ${p.renderMs.toFixed(0)}, encode ${p.encodeMs.toFixed(1)})`]);
  if (s && s.work) {
    rows.push(['samples', s.work.samples_evaluated.toLocaleString()]);
    rows.push(['kernel evaluations', s.work.kernel_evaluations.toLocaleString()]);
    rows.push(['peak memory', (s.peak_memory_bytes / 2 ** 20).toFixed(0) + ' MiB']);
    rows.push(['step', String(s.render.step)]);
  }
  $('stats').replaceChildren(...rows.map(([k, v]) => {
    const tr = document.createElement('tr');
    tr.append(cell(k), cell(v));
    return tr;
  }));
}

const cell = (text) => Object.assign(document.createElement('td'), {textContent: text});

// ------------------------------------------------------------------ mouse, touch, keys
function bindCamera() {
  const canvas = $('canvas');
  const pointers = new Map();
  let last = null, pinch = 0;
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('pointerdown', (e) => {
    canvas.setPointerCapture(e.pointerId);
    pointers.set(e.pointerId, [e.clientX, e.clientY]);
    last = {x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 || e.button === 1};
    pinch = 0;
  });
  canvas.addEventListener('pointermove', (e) => {
    if (!pointers.has(e.pointerId) || !state.camera) return;
    pointers.set(e.pointerId, [e.clientX, e.clientY]);
    if (pointers.size === 2) {  // two fingers: pinch to zoom
      const [a, b] = [...pointers.values()];
      const d = Math.hypot(a[0] - b[0], a[1] - b[1]);
      if (pinch > 0) zoom(pinch / d);
      pinch = d;
    } else {
      const dx = e.clientX - last.x, dy = e.clientY - last.y;
      if (last.pan) pan(dx, dy);
      else orbit(-dx * Math.PI / canvasCssSize(), dy * Math.PI / canvasCssSize());
    }
    last.x = e.clientX;
    last.y = e.clientY;
    showCamera();
    refine();
  });
  const end = (e) => pointers.delete(e.pointerId);
  canvas.addEventListener('pointerup', end);
  canvas.addEventListener('pointercancel', end);
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    if (!state.camera) return;
    zoom(Math.exp(e.deltaY * (e.ctrlKey ? 0.01 : 0.002)));
    showCamera();
    refine();
  }, {passive: false});
  canvas.addEventListener('keydown', (e) => {
    if (!state.camera) return;
    const step = Math.PI / 36;
    const keys = {
      ArrowLeft: () => orbit(step, 0), ArrowRight: () => orbit(-step, 0),
      ArrowUp: () => orbit(0, step), ArrowDown: () => orbit(0, -step),
      '+': () => zoom(0.9), '=': () => zoom(0.9), '-': () => zoom(1 / 0.9),
      '[': () => { state.camera.fov = Math.max(5, state.camera.fov - 2); },
      ']': () => { state.camera.fov = Math.min(120, state.camera.fov + 2); },
      r: () => { state.camera = JSON.parse(JSON.stringify(state.home)); },
    };
    if (!keys[e.key]) return;
    e.preventDefault();
    keys[e.key]();
    showCamera();
    refine();
  });
}

// ------------------------------------------------------------------ the scene graph
// A CVG term (docs/scene-format.md): an object id or OP(TERM, TERM, ...).
function parseTerm(text) {
  const tokens = text.match(/[A-Za-z_][\w.-]*|[(),]/g) || [];
  let at = 0;
  const term = () => {
    const name = tokens[at++];
    if (tokens[at] !== '(') return {id: name};
    ++at;
    const args = [term()];
    while (tokens[at] === ',') { ++at; args.push(term()); }
    ++at;  // ')'
    return {op: name, args};
  };
  return term();
}

const termText = (t) => t.op ? `${t.op}(${t.args.map(termText).join(', ')})` : t.id;

function buildTree() {
  const root = document.createElement('ul');
  const owner = {get: () => state.scene.scene, set: (v) => { state.scene.scene = v; }};
  root.append(termItem(parseTerm(String(state.scene.scene)), owner, null));
  $('tree').replaceChildren(root);
}

// One node of a term; `owner` reads and writes the text the term came from (the root's
// `scene` or a cvg object's `term`), `top` is the term's root node.
function termItem(node, owner, top) {
  top = top || node;
  const li = document.createElement('li');
  if (node.op) {
    const select = document.createElement('select');
    for (const op of state.registries.operators)
      select.append(new Option(op.name, op.name, false, op.name === node.op));
    select.title = 'the operator of this node';
    select.addEventListener('change', () => {
      node.op = select.value;
      owner.set(termText(top));
      commit();
    });
    const ul = document.createElement('ul');
    for (const a of node.args) ul.append(termItem(a, owner, top));
    li.append(select, ul);
    return li;
  }
  const object = state.scene.objects[node.id] || {};
  if (object.type === 'cvg') {
    const ul = document.createElement('ul');
    const inner = parseTerm(String(object.term));
    ul.append(termItem(inner, {get: () => object.term, set: (v) => { object.term = v; }}, inner));
    li.append(`${node.id} (cvg)`, ul);
    return li;
  }
  const box = Object.assign(document.createElement('input'), {type: 'checkbox'});
  box.checked = !(node.id in state.hidden);
  box.title = 'visible';
  box.dataset.object = node.id;
  box.addEventListener('change', () => setVisible(node.id, box.checked));
  const label = Object.assign(document.createElement('span'),
                              {className: 'terminal', textContent: ` ${node.id} (${object.type})`});
  if (state.selected === node.id) label.classList.add('selected');
  label.addEventListener('click', () => { state.selected = node.id; buildTree(); showObject(); });
  li.append(box, label);
  return li;
}

// Hiding an object makes its opacity 0 for every value (so it is absent under every operator:
// a hidden cylinder no longer cuts its hole); showing it brings its transfer function back.
function setVisible(id, visible) {
  const object = state.scene.objects[id];
  if (!visible && !(id in state.hidden)) {
    state.hidden[id] = object.opacity;
    object.opacity = [[0, 0], [1, 0]];
  } else if (visible && id in state.hidden) {
    if (state.hidden[id] === undefined) delete object.opacity;
    else object.opacity = state.hidden[id];
    delete state.hidden[id];
  }
  commit();
}

// ------------------------------------------------------------------ one object's controls
async function showObject() {
  const id = state.selected, object = state.scene.objects[id], panel = $('object');
  $('object-name').textContent = id ? `'${id}'` : '';
  if (!object) { panel.replaceChildren(); return; }
  const response = await fetch(`/api/histogram?object=${encodeURIComponent(id)}&bins=64`);
  const histogram = response.ok ? await response.json() : null;
  if (state.selected !== id) return;  // another object was chosen meanwhile
  const parts = [];
  const info = document.createElement('div');
  info.className = 'note';
  info.textContent = [object.type, object.file, object.field].filter(Boolean).join(' · ');
  parts.push(info);
  parts.push(heading('opacity'));
  const opacity = id in state.hidden ? state.hidden[id] : object.opacity;
  if (Array.isArray(opacity) && opacity.every((p) => Array.isArray(p) && p.length === 2))
    parts.push(transferEditor(id, opacity, histogram, object.color));
  else parts.push(note('O = clamp(V, 0, 1): no control points to edit (write opacity: [[s, o], ...])'));
  if (histogram) parts.push(note(`over the histogram of V at ${histogram.samples.toLocaleString()} lattice points (log scale)`));
  if (isColorFunction(object.color)) parts.push(heading('colour'), colorPoints(object.color));
  if (object.type === 'points' && object.field !== 'delaunay') parts.push(...pointControls(id, object));
  panel.replaceChildren(...parts);
}

const isColorFunction = (c) => Array.isArray(c) && c.length > 0 &&
                               c.every((p) => Array.isArray(p) && p.length === 4);
const hex = (p) => '#' + p.slice(1).map((v) => Math.round(255 * Math.max(0, Math.min(1, v)))
                                             .toString(16).padStart(2, '0')).join('');

// A colour transfer function's control points: value and a colour picker each.
function colorPoints(points) {
  const div = document.createElement('div');
  for (const p of points) {
    const label = Object.assign(document.createElement('label'), {textContent: ` ${fmt(p[0])} `});
    const input = Object.assign(document.createElement('input'), {type: 'color', value: hex(p)});
    input.addEventListener('change', () => {
      const v = input.value;
      for (let c = 0; c < 3; ++c) p[c + 1] = parseInt(v.slice(1 + 2 * c, 3 + 2 * c), 16) / 255;
      commit();
    });
    label.append(input);
    div.append(label);
  }
  return div;
}

const heading = (text) => Object.assign(document.createElement('h2'), {textContent: text});
const note = (text) => Object.assign(document.createElement('div'), {className: 'note', textContent: text});

// The kernel (by name, its parameters at their defaults) and a scale of the radius: a constant
// radius or the output range of a radius map.
function pointControls(id, object) {
  const parts = [heading('kernel')];
  const select = document.createElement('select');
  select.id = 'kernel';
  const current = typeof object.kernel === 'object' ? object.kernel.name : object.kernel;
  for (const k of state.registries.kernels)
    select.append(new Option(k.name, k.name, false, k.name === (current || 'chen')));
  select.addEventListener('change', () => { object.kernel = select.value; commit(); });
  parts.push(select);
  if (!(id in state.radiusBase)) state.radiusBase[id] = JSON.parse(JSON.stringify(object.radius ?? null));
  const base = state.radiusBase[id];
  const scalable = typeof base === 'number' || (base && Array.isArray(base.map));
  parts.push(heading('radius scale'));
  if (!scalable) {
    parts.push(note('the file\'s radius property: give radius a number or a map to scale it'));
    return parts;
  }
  const slider = Object.assign(document.createElement('input'),
                               {type: 'range', min: -2, max: 2, step: 0.05, value: 0, id: 'radius-scale'});
  const shown = note('×1');
  slider.addEventListener('change', () => {
    const f = 2 ** +slider.value;
    shown.textContent = '×' + f.toFixed(2);
    if (typeof base === 'number') object.radius = base * f;
    else object.radius = {...base, map: [base.map[0], base.map[1], base.map[2] * f, base.map[3] * f]};
    commit();
  });
  parts.push(slider, shown);
  return parts;
}

// A transfer function's control points (s, o) on a canvas: drag a point, double-click to add
// one, shift-click to remove one; the edit is sent when the button is released.
function transferEditor(id, points, histogram, color) {
  const canvas = Object.assign(document.createElement('canvas'), {width: 250, height: 120, className: 'tf'});
  canvas.id = 'tf-' + id;
  const pad = 8;
  const values = points.map((p) => +p[0]);
  if (histogram && histogram.samples > 0) values.push(histogram.lo, histogram.hi);
  let lo = Math.min(...values), hi = Math.max(...values);
  if (hi <= lo) hi = lo + 1;
  const margin = 0.05 * (hi - lo);
  lo -= margin; hi += margin;
  const toX = (s) => pad + (s - lo) / (hi - lo) * (canvas.width - 2 * pad);
  const toY = (o) => canvas.height - pad - o * (canvas.height - 2 * pad);
  const fromX = (x) => lo + (x - pad) / (canvas.width - 2 * pad) * (hi - lo);
  const fromY = (y) => Math.max(0, Math.min(1, (canvas.height - pad - y) / (canvas.height - 2 * pad)));
  const paint = () => {
    const ctx = canvas.getContext('2d');
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    if (histogram && histogram.samples > 0) {  // bars of log(1 + count), to the tallest
      const top = Math.log1p(Math.max(...histogram.counts));
      const width = (histogram.hi - histogram.lo) / histogram.counts.length;
      ctx.fillStyle = '#345';
      histogram.counts.forEach((n, b) => {
        const x0 = toX(histogram.lo + b * width), x1 = toX(histogram.lo + (b + 1) * width);
        const h = top > 0 ? Math.log1p(n) / top : 0;
        ctx.fillRect(x0, toY(h), Math.max(1, x1 - x0), toY(0) - toY(h));
      });
    }
    if (isColorFunction(color)) {  // the colour transfer function as a strip along the bottom
      for (let x = pad; x < canvas.width - pad; ++x) {
        const s = fromX(x);
        let i = color.findIndex((p) => p[0] > s);
        if (i < 0) i = color.length;
        const a = color[Math.max(0, i - 1)], b = color[Math.min(color.length - 1, i)];
        const t = b[0] > a[0] ? Math.max(0, Math.min(1, (s - a[0]) / (b[0] - a[0]))) : 0;
        ctx.fillStyle = hex([0, ...[1, 2, 3].map((c) => a[c] + t * (b[c] - a[c]))]);
        ctx.fillRect(x, canvas.height - pad + 2, 1, pad - 2);
      }
    }
    ctx.strokeStyle = '#fc6';
    ctx.beginPath();
    points.forEach((p, i) => (i ? ctx.lineTo : ctx.moveTo).call(ctx, toX(p[0]), toY(p[1])));
    ctx.stroke();
    ctx.fillStyle = '#fff';
    for (const p of points) ctx.fillRect(toX(p[0]) - 3, toY(p[1]) - 3, 6, 6);
    canvas.dataset.points = JSON.stringify(points.map((p) => [toX(p[0]), toY(p[1])]));
  };
  const nearest = (x, y) => {
    let best = -1, bestD = 64;
    points.forEach((p, i) => {
      const d = (toX(p[0]) - x) ** 2 + (toY(p[1]) - y) ** 2;
      if (d < bestD) { best = i; bestD = d; }
    });
    return best;
  };
  const local = (e) => {
    const r = canvas.getBoundingClientRect();
    return [(e.clientX - r.left) * canvas.width / r.width, (e.clientY - r.top) * canvas.height / r.height];
  };
  let dragging = -1, startX = 0, startS = 0;
  canvas.addEventListener('pointerdown', (e) => {
    const [x, y] = local(e);
    const i = nearest(x, y);
    if (i >= 0 && e.shiftKey && points.length > 2) { points.splice(i, 1); paint(); send(); return; }
    dragging = i;
    if (i >= 0) { startX = x; startS = points[i][0]; }
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener('pointermove', (e) => {
    if (dragging < 0) return;
    const [x, y] = local(e);
    const left = dragging > 0 ? points[dragging - 1][0] : -Infinity;
    const right = dragging + 1 < points.length ? points[dragging + 1][0] : Infinity;
    // Within a pixel of where it was taken the value stays exact (a drag straight up or down).
    const s = Math.abs(x - startX) < 1 ? startS : fromX(x);
    points[dragging] = [Math.max(left, Math.min(right, s)), fromY(y)];
    paint();
  });
  canvas.addEventListener('pointerup', () => { if (dragging >= 0) send(); dragging = -1; });
  canvas.addEventListener('dblclick', (e) => {
    const [x, y] = local(e);
    const s = fromX(x);
    let at = points.findIndex((p) => p[0] > s);
    if (at < 0) at = points.length;
    points.splice(at, 0, [s, fromY(y)]);
    paint();
    send();
  });
  const send = () => {
    if (id in state.hidden) state.hidden[id] = points;
    else state.scene.objects[id].opacity = points;
    commit();
  };
  paint();
  return canvas;
}

// ------------------------------------------------------------------ the scene on the server
async function commit() {
  const response = await fetch('/api/scene', {method: 'PUT', body: JSON.stringify(state.scene),
                                              headers: {'Content-Type': 'application/json'}});
  const body = await response.json();
  if (!response.ok) { showErrors(body.errors || [{line: 0, column: 0, text: body.error}]); return false; }
  showErrors([]);
  $('scene-text').value = await (await fetch('/api/scene', {cache: 'no-store'})).text();
  buildTree();
  refine();
  return true;
}

async function loadScene() {
  state.scene = await (await fetch('/api/scene?format=json', {cache: 'no-store'})).json();
  $('scene-text').value = await (await fetch('/api/scene', {cache: 'no-store'})).text();
  state.hidden = {};
  state.radiusBase = {};
  buildTree();
  showObject();
}

// The errors of a refused scene, each at its line of the text box (a click selects the line).
function showErrors(errors) {
  state.errors = errors;
  $('scene-errors').replaceChildren(...errors.map((e) => {
    const div = document.createElement('div');
    div.className = 'error';
    div.dataset.line = e.line;
    div.textContent = e.line ? `line ${e.line}, column ${e.column}: ${e.message}` : e.text;
    div.addEventListener('click', () => selectLine(e.line));
    return div;
  }));
  if (errors.length && errors[0].line) selectLine(errors[0].line);
}

function selectLine(line) {
  const area = $('scene-text'), lines = area.value.split('\n');
  if (!line || line > lines.length) return;
  const start = lines.slice(0, line - 1).reduce((n, l) => n + l.length + 1, 0);
  area.focus();
  area.setSelectionRange(start, start + lines[line - 1].length);
}

async function applyText() {
  const response = await fetch('/api/scene', {method: 'PUT', body: $('scene-text').value});
  const body = await response.json();
  if (!response.ok) { showErrors(body.errors || [{line: 0, column: 0, text: body.error}]); return; }
  showErrors([]);
  await loadScene();
  refine();
}

function download(blob, name) {
  const a = Object.assign(document.createElement('a'), {href: URL.createObjectURL(blob), download: name});
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

// The scene as cvg-render needs it for this view: this camera and the render settings chosen
// here written into it, sent to the server (so that it is validated) and fetched back as YAML.
async function saveScene() {
  const c = state.camera;
  state.scene.camera = {...(state.scene.camera || {}), type: 'perspective', eye: c.eye, at: c.at,
                        up: c.up, fov: c.fov, width: state.size, height: state.size};
  delete state.scene.camera.view_height;
  const render = {...(state.scene.render || {})};
  for (const key of ['mode', 'step', 'iso', 'early_termination'])
    if (state.render[key] !== '') render[key] = isNaN(+state.render[key]) ? state.render[key] : +state.render[key];
  if (state.render.spp !== '') state.scene.camera.spp = +state.render.spp;
  state.scene.render = render;
  if (await commit()) download(await (await fetch('/api/scene')).blob(), 'scene.yaml');
}

// ------------------------------------------------------------------ start
async function start() {
  state.registries = await (await fetch('/api/registries')).json();
  const mode = $('mode');
  mode.append(new Option('scene', ''));
  for (const m of state.registries.modes) mode.append(new Option(m.name, m.name));
  for (const [id, key] of [['mode', 'mode'], ['step', 'step'], ['iso', 'iso'],
                           ['early', 'early_termination'], ['spp', 'spp']])
    $(id).addEventListener('change', () => { state.render[key] = $(id).value; refine(); });
  $('size').addEventListener('change', () => { state.size = +$('size').value; refine(); });
  $('fov').addEventListener('input', () => { state.camera.fov = +$('fov').value; showCamera(); refine(); });
  $('reset').addEventListener('click', () => { state.camera = JSON.parse(JSON.stringify(state.home)); showCamera(); refine(); });
  $('apply-scene').addEventListener('click', applyText);
  $('reload-scene').addEventListener('click', async () => { await loadScene(); refine(); });
  $('save-image').addEventListener('click', async () => download(await (await fetch(finalUrl('png'))).blob(), 'frame.png'));
  $('save-exr').addEventListener('click', async () => download(await (await fetch(finalUrl('exr'))).blob(), 'frame.exr'));
  $('save-scene').addEventListener('click', saveScene);
  bindCamera();
  await loadScene();
  refine();
}

start();
