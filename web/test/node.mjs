// The exported functions of the WebAssembly build (web/dist/pkg), run in Node against the native
// command line on the same files: detection records for every method, poses, pre-processed
// images, RGBA input, the helpers and the errors. Usage: node web/test/node.mjs (after
// web/build.sh); SEAMARK_BIN names the native binary (default target/release/seamark).
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import assert from 'node:assert/strict';

const here = path.dirname(fileURLToPath(import.meta.url));
const top = path.resolve(here, '..', '..');
const bin = process.env.SEAMARK_BIN || path.join(top, 'target', 'release', 'seamark');
const pkg = path.join(top, 'web', 'dist', 'pkg');
const wasm = await import(path.join(pkg, 'seamark_web.js'));
wasm.initSync({ module: readFileSync(path.join(pkg, 'seamark_web_bg.wasm')) });
const { Frame, detect, preprocessed, pose_axes, dictionaries, version } = wasm;

const manifest = JSON.parse(readFileSync(path.join(top, 'tests', 'fixtures', 'manifest.json'), 'utf8'));
// TIFF is left out of the browser build (size); every other fixture with a dictionary is used.
const fixtures = manifest.fixtures.filter((f) => f.dictionary && !/\.tiff?$/i.test(f.file));
const file = (f) => path.join(top, f.file);
const FIELDS = ['width', 'height', 'method', 'dictionary', 'threshold', 'markers'];
const pick = (r) => JSON.stringify(Object.fromEntries(FIELDS.map((k) => [k, r[k]])));

/** Native records of `seamark detect` for many files at once, by path. */
function native(files, args) {
  const out = execFileSync(bin, ['detect', ...args, '--jobs', '2', '--quiet', ...files], {
    encoding: 'utf8', maxBuffer: 1 << 28,
  });
  return new Map(out.trim().split('\n').map((l) => { const r = JSON.parse(l); return [r.path, r]; }));
}

let checks = 0;
const start = performance.now();

// 1. Detection records, every method: all fixtures for none and iterative, a spread for the rest.
const byDict = new Map();
for (const f of fixtures) {
  if (!byDict.has(f.dictionary)) byDict.set(f.dictionary, []);
  byDict.get(f.dictionary).push(f);
}
const methods = [
  ['none', false, 1], ['iterative', true, 1], ['clahe', true, 3], ['normalize', true, 3], ['underwater', false, 3],
];
const frames = new Map(fixtures.map((f) => [f.file, Frame.fromBytes(readFileSync(file(f)))]));
for (const [method, inverted, every] of methods) {
  for (const [dict, list] of byDict) {
    const chosen = list.filter((_, i) => i % every === 0);
    const args = ['--dict', dict, '--method', method, ...(inverted ? ['--inverted'] : [])];
    const want = native(chosen.map(file), args);
    for (const f of chosen) {
      const got = JSON.parse(detect(frames.get(f.file), JSON.stringify({ dict, method, inverted })));
      const w = want.get(file(f));
      assert.ok(w && !w.error, `${f.file}: native run failed: ${w && w.error}`);
      assert.equal(pick(got), pick(w), `${f.file} ${method}${inverted ? ' --inverted' : ''}`);
      checks++;
    }
  }
}

// 2. Poses with a camera, and the axes drawn from them.
{
  const f = fixtures.find((x) => x.name === 'air_1080p_10');
  const cameraFile = path.join(top, 'tests', 'fixtures', 'cameras', 'opencv', 'fixture_1920x1080.yml');
  const w = native([file(f)], ['--dict', f.dictionary, '--camera', cameraFile, '--marker-length', '0.1']).get(file(f));
  const cam = readFileSync(cameraFile, 'utf8');
  const numbers = (key) => cam.split(key)[1].split('data:')[1].split(']')[0].replace('[', '').split(',').map(Number);
  const k = numbers('camera_matrix');
  const camera = { fx: k[0], fy: k[4], cx: k[2], cy: k[5], dist: numbers('distortion_coefficients') };
  const options = JSON.stringify({ dict: f.dictionary, camera, marker_length: 0.1 });
  const got = JSON.parse(detect(frames.get(f.file), options));
  assert.ok(got.markers.length > 3 && got.markers.every((m) => m.pose));
  assert.equal(JSON.stringify(got.markers), JSON.stringify(w.markers), 'poses equal the native ones');
  // Without distortion the axes' origin is the pinhole projection of tvec.
  const plain = JSON.stringify({ dict: f.dictionary, camera: { ...camera, dist: [] }, marker_length: 0.1 });
  const m0 = JSON.parse(detect(frames.get(f.file), plain)).markers[0];
  const axes = pose_axes(plain, m0.pose.rvec, m0.pose.tvec, 0.1);
  assert.equal(axes.length, 8);
  const [tx, ty, tz] = m0.pose.tvec;
  const origin = [camera.fx * tx / tz + camera.cx, camera.fy * ty / tz + camera.cy];
  assert.ok(Math.hypot(axes[0] - origin[0], axes[1] - origin[1]) < 1e-6, `axes origin ${Array.from(axes)} vs ${origin}`);
  assert.throws(() => pose_axes(JSON.stringify({ dict: '4x4_50' }), [0, 0, 0], [0, 0, 1], 0.1), /camera/);
  checks += 3;
}

// 3. Pre-processed images equal `seamark preprocess`.
{
  const dir = mkdtempSync(path.join(tmpdir(), 'seamark-web-'));
  for (const f of fixtures.filter((_, i) => i % 10 === 0)) {
    for (const [op, method] of [['method-clahe', 'clahe'], ['method-normalize', 'normalize'], ['gray', 'none']]) {
      const out = path.join(dir, `${op}.pgm`);
      execFileSync(bin, ['preprocess', op, file(f), out]);
      const want = Frame.fromBytes(readFileSync(out)).gray();
      const got = preprocessed(frames.get(f.file), method, undefined);
      assert.ok(Buffer.from(got).equals(Buffer.from(want)), `${f.file}: ${op}`);
      checks++;
    }
  }
  rmSync(dir, { recursive: true, force: true });
}

// 4. RGBA input (a canvas's ImageData) gives the gray image of the same pixels' file.
{
  const f = fixtures.find((x) => /\.ppm$/i.test(x.file));
  const bytes = readFileSync(file(f));
  const header = bytes.toString('latin1', 0, 64).match(/^P6\s+(\d+)\s+(\d+)\s+(\d+)\s/);
  const [w, h] = [Number(header[1]), Number(header[2])];
  const rgb = bytes.subarray(header[0].length);
  const rgba = new Uint8Array(w * h * 4);
  for (let i = 0; i < w * h; i++) {
    rgba.set(rgb.subarray(3 * i, 3 * i + 3), 4 * i);
    rgba[4 * i + 3] = 255;
  }
  const a = Frame.fromRgba(rgba, w, h);
  assert.ok(Buffer.from(a.gray()).equals(Buffer.from(frames.get(f.file).gray())), 'RGBA → gray as cvtColor');
  assert.throws(() => Frame.fromRgba(rgba.subarray(4), w, h), /does not hold/);
  checks += 2;
}

// 5. Helpers and errors.
{
  const list = JSON.parse(dictionaries());
  assert.equal(list.length, 22);
  assert.deepEqual(list[0], { name: 'DICT_4X4_50', short: '4x4_50', markers: 50 });
  assert.match(version(), /^\d+\.\d+\.\d+/);
  assert.throws(() => Frame.fromBytes(new Uint8Array([1, 2, 3])), /not an image/);
  const any = frames.values().next().value;
  assert.throws(() => detect(any, JSON.stringify({ dict: 'nope' })), /dictionary/i);
  assert.throws(() => detect(any, '{'), /bad options/);
  assert.throws(() => detect(any, JSON.stringify({ dict: '4x4_50', method: 'fast' })), /unknown method/);
  assert.throws(() => detect(any, JSON.stringify({ dict: '4x4_50', marker_length: 0.1 })), /camera/);
  checks += 7;
}

for (const f of frames.values()) f.free();
console.log(`web/test/node.mjs: ${checks} checks passed (${fixtures.length} fixtures) in ${((performance.now() - start) / 1000).toFixed(1)} s`);
