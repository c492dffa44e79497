// cvg-view in a real browser: Debian's Chromium, headless, driven by playwright-core (from npm,
// pointed at /usr/bin/chromium; it downloads no browser). Starts cvg-view on Plate II(c), then:
// the page's final frame is not blank and equals GET /api/frame for the camera the page reports;
// a drag orbits (the camera moved, the image changed); a moved control point changes the frame;
// an object switched off is gone (the frame equals cvg-render of the scene without it); a bad
// scene's error is shown at its line. Prints the latencies the page measured.
//
// Environment: CVG_VIEW, CVG_RENDER (the tools), PBVO_SOURCE_DIR, PBVO_NODE_MODULES (the folder
// playwright-core was installed into), OUT (a scratch folder; the screenshots go there).
// Exit status 77 (ctest: skipped) when Chromium or playwright-core is missing, saying why.
import {spawn, spawnSync} from 'node:child_process';
import {createRequire} from 'node:module';
import fs from 'node:fs';
import path from 'node:path';

const env = process.env;
const skip = (why) => { console.log(`SKIPPED: ${why}`); process.exit(77); };
const chromiumPath = '/usr/bin/chromium';
if (!fs.existsSync(chromiumPath)) skip(`${chromiumPath} is missing (apt-get install chromium)`);
let chromium;
try {
  ({chromium} = createRequire(path.join(env.PBVO_NODE_MODULES || '.', 'x.js'))('playwright-core'));
} catch (e) {
  skip(`playwright-core is not installed in ${env.PBVO_NODE_MODULES} (scripts/test installs it with npm): ${e.message}`);
}

let failures = 0;
const check = (ok, what) => {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures++;
};

const out = env.OUT;
fs.mkdirSync(out, {recursive: true});
const scene = path.join(env.PBVO_SOURCE_DIR, 'scenes/plate2c.yaml');

// cvg-view on a free port; its URL from its first line. Its stderr is piped, not inherited, so
// that it cannot hold ctest's output open after this script ends.
const server = spawn(env.CVG_VIEW, [scene, '--port', '0'], {stdio: ['ignore', 'pipe', 'pipe']});
server.stderr.on('data', (d) => process.stderr.write(d));
let browser = null;
// Any failure (a check's exception, a timeout) ends the browser and the server too, at once.
const abort = async (why) => {
  console.log(`FAIL ${why}`);
  server.kill('SIGKILL');
  if (browser) await browser.close().catch(() => {});
  process.exit(1);
};
process.on('uncaughtException', (e) => abort(e.stack || String(e)));
process.on('unhandledRejection', (e) => abort((e && e.stack) || String(e)));
setTimeout(() => abort('the browser test did not end in 480 s'), 480000).unref();
const url = await new Promise((resolve, reject) => {
  let text = '';
  server.stdout.on('data', (d) => {
    text += d;
    const m = text.match(/http:\/\/127\.0\.0\.1:\d+\//);
    if (m) resolve(m[0]);
  });
  server.on('exit', (code) => reject(new Error(`cvg-view exited with ${code}`)));
  setTimeout(() => reject(new Error('cvg-view printed no URL in 60 s')), 60000);
});
console.log(`cvg-view at ${url}`);

browser = await chromium.launch({executablePath: chromiumPath, args: ['--no-sandbox']});
const page = await browser.newPage({viewport: {width: 1300, height: 900}});
page.on('pageerror', (e) => check(false, `no error in the page: ${e.message}`));

// Waits for the final pass of the change made by `act` (the generation counter moves on).
async function finalAfter(act) {
  const before = await page.evaluate(() => window.pbvoViewer ? window.pbvoViewer.generation : 0);
  await act();
  await page.waitForFunction((g) => window.pbvoViewer.generation > g &&
                             document.getElementById('status').dataset.pass === 'final',
                             before, {timeout: 120000, polling: 50});
  return page.evaluate(() => ({camera: window.pbvoViewer.finalCamera,
                               passes: window.pbvoViewer.passes}));
}

const canvasPixels = () => page.evaluate(() => {
  const c = document.getElementById('canvas');
  return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data);
});

// Pixels of a PNG decoded by the browser itself (the same decoder as the page's frames).
const decodedPng = (bytes) => page.evaluate(async (b64) => {
  const blob = await (await fetch('data:image/png;base64,' + b64)).blob();
  const bitmap = await createImageBitmap(blob);
  const c = new OffscreenCanvas(bitmap.width, bitmap.height);
  const ctx = c.getContext('2d');
  ctx.drawImage(bitmap, 0, 0);
  return Array.from(ctx.getImageData(0, 0, bitmap.width, bitmap.height).data);
}, Buffer.from(bytes).toString('base64'));

const differing = (a, b) => {
  if (a.length !== b.length) return Infinity;
  let n = 0;
  for (let i = 0; i < a.length; i += 4)
    if (a[i] !== b[i] || a[i + 1] !== b[i + 1] || a[i + 2] !== b[i + 2]) ++n;
  return n;
};

// 1. Load: the final frame is not blank and is GET /api/frame of the camera the page reports.
const first = await finalAfter(() => page.goto(url));
const pixels = await canvasPixels();
const colours = new Set();
for (let i = 0; i < pixels.length; i += 4) colours.add((pixels[i] << 16) | (pixels[i + 1] << 8) | pixels[i + 2]);
check(colours.size > 1000, `the canvas is not blank: ${colours.size} distinct colours`);
const reported = await page.evaluate(() => document.getElementById('camera-yaml').textContent);
check(reported.includes(`fov: ${first.camera.fov}`) && reported.includes(String(first.camera.eye[0])),
      `the page reports its camera: ${reported}`);
const apiBytes = await page.evaluate(async () => {
  const r = await fetch(finalUrl('png'));
  return Array.from(new Uint8Array(await r.arrayBuffer()));
});
check(differing(pixels, await decodedPng(apiBytes)) === 0,
      'the canvas equals GET /api/frame for that camera, pixel for pixel');
await page.screenshot({path: path.join(out, 'viewer-before-orbit.png')});

// 2. Drag to orbit: the camera moved and the image changed.
const box = await page.locator('#canvas').boundingBox();
const cx = box.x + box.width / 2, cy = box.y + box.height / 2;
const orbited = await finalAfter(async () => {
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  for (let i = 1; i <= 10; ++i) await page.mouse.move(cx + 14 * i, cy - 3 * i);
  await page.mouse.up();
});
const moved = Math.hypot(...orbited.camera.eye.map((v, i) => v - first.camera.eye[i]));
check(moved > 0.05, `the drag moved the eye by ${moved.toFixed(4)} (at stays ${JSON.stringify(orbited.camera.at)})`);
const afterOrbit = await canvasPixels();
const changed = differing(pixels, afterOrbit);
check(changed > pixels.length / 4 / 20, `the orbit changed ${changed} of ${pixels.length / 4} pixels`);
await page.screenshot({path: path.join(out, 'viewer-after-orbit.png')});

// 3. The latency of one camera change (an arrow key): the first coarse frame, the final one.
await page.locator('#canvas').focus();
const key = await finalAfter(() => page.keyboard.press('ArrowLeft'));
const p0 = key.passes[0], last = key.passes[key.passes.length - 1];
console.log(`latency: first coarse frame ${p0.label} ${p0.ms.toFixed(0)} ms (render ${p0.renderMs.toFixed(0)} ms, ` +
            `encode ${p0.encodeMs.toFixed(1)} ms); final ${last.label} ${last.ms.toFixed(0)} ms ` +
            `(render ${last.renderMs.toFixed(0)} ms, encode ${last.encodeMs.toFixed(1)} ms)`);
console.log(`passes: ${key.passes.map((p) => `${p.label} ${p.ms.toFixed(0)} ms`).join(', ')}`);

// 4. Move a control point of the bunny's opacity: the frame changes, the scene has the point.
await page.locator('#tree .terminal', {hasText: 'bunny'}).click();
const tf = page.locator('#tf-bunny');
await tf.waitFor();
const tfBox = await tf.boundingBox();
const tfPoints = JSON.parse(await tf.getAttribute('data-points'));
const scale = tfBox.width / 250;
const beforeTf = await canvasPixels();
await finalAfter(async () => {
  const [x, y] = tfPoints[tfPoints.length - 1];
  await page.mouse.move(tfBox.x + x * scale, tfBox.y + y * scale);
  await page.mouse.down();
  await page.mouse.move(tfBox.x + x * scale, tfBox.y + 20 * scale, {steps: 5});
  await page.mouse.up();
});
const afterTf = await canvasPixels();
const opacity = await page.evaluate(async () =>
  (await (await fetch('/api/scene?format=json')).json()).objects.bunny.opacity);
check(opacity[opacity.length - 1][1] > 0.5, `the scene's last control point is now ${JSON.stringify(opacity[opacity.length - 1])}`);
check(differing(beforeTf, afterTf) > 1000, `the control point changed ${differing(beforeTf, afterTf)} pixels`);

// 4b. Save the scene: cvg-render renders the saved YAML to the canvas, pixel for pixel.
const [download] = await Promise.all([page.waitForEvent('download'),
                                      page.locator('#save-scene').click()]);
const saved = path.join(out, 'saved-scene.yaml');
await download.saveAs(saved);
const savedPng = path.join(out, 'saved-scene.png');
const savedRun = spawnSync(env.CVG_RENDER, [saved, '-o', savedPng, '--quiet'],
                           {env: {...env, PBVO_DATA_PATH: path.join(env.PBVO_SOURCE_DIR, 'data')}});
check(savedRun.status === 0, `cvg-render renders the saved scene ${savedRun.stderr}`);
if (savedRun.status === 0) {
  const d = differing(afterTf, await decodedPng(fs.readFileSync(savedPng)));
  check(d === 0, `the saved scene renders to the canvas (${d} pixels differ)`);
}

await page.screenshot({path: path.join(out, 'viewer-transfer-function.png')});

// 5. Switch the head off: the frame is cvg-render's of the scene without it, pixel for pixel.
const hidden = await finalAfter(() => page.locator('input[data-object=head]').uncheck());
const withoutHead = await canvasPixels();
const sceneJson = await page.evaluate(async () => (await fetch('/api/scene?format=json')).json());
sceneJson.objects.head.opacity = [[0, 0], [1, 1]];
sceneJson.scene = 'hollow';
sceneJson.data_path = [path.join(env.PBVO_SOURCE_DIR, 'data')];
const alone = path.join(out, 'without-head.json');
fs.writeFileSync(alone, JSON.stringify(sceneJson));
const c = hidden.camera;
const rendered = path.join(out, 'without-head.png');
const run = spawnSync(env.CVG_RENDER, [alone, '-o', rendered, '--quiet', '--width', '512', '--height', '512',
  '--eye', c.eye.join(','), '--at', c.at.join(','), '--up', c.up.join(','), '--fov', String(c.fov)]);
check(run.status === 0, `cvg-render of the scene without the head: ${run.stderr}`);
const reference = await decodedPng(fs.readFileSync(rendered));
check(differing(withoutHead, reference) === 0,
      `with 'head' switched off the canvas is cvg-render's 'scene: hollow' (${differing(withoutHead, reference)} pixels differ)`);

// 6. A bad scene: the error is shown at its line, and the text box selects that line.
const text = await page.locator('#scene-text').inputValue();
const lines = text.split('\n');
const badLine = lines.findIndex((l) => l.trim().startsWith('opacity:')) + 1;
lines[badLine - 1] = lines[badLine - 1].replace('opacity:', 'opactiy:');
await page.locator('#scene-text').fill(lines.join('\n'));
await page.locator('#apply-scene').click();
const error = page.locator('#scene-errors .error').first();
await error.waitFor();
const shownLine = +(await error.getAttribute('data-line'));
const message = await error.textContent();
check(shownLine === badLine && message.includes("did you mean 'opacity'"),
      `the error is shown at line ${shownLine} (expected ${badLine}): ${message}`);
const selection = await page.evaluate(() => {
  const a = document.getElementById('scene-text');
  return a.value.slice(0, a.selectionStart).split('\n').length;
});
check(selection === badLine, `the text box selects line ${selection}`);

await browser.close();
server.kill('SIGINT');
const code = await new Promise((resolve) => server.on('exit', resolve));
check(code === 0, `cvg-view stopped on SIGINT with status ${code}`);
console.log(failures ? `${failures} check(s) failed` : 'all browser checks passed');
process.exit(failures ? 1 : 0);
