// The demo page in real Chromium (Debian's, driven by playwright-core): fixture images loaded
// through the page's own file input for every method must give the native detector's record
// (bit-identical corners); a bad file shows `error:` and the page keeps working; the camera loop
// runs on a fake device; the page reloads and detects offline; a screenshot is saved; the time of
// a 1280x720 detection is compared with the native single-thread time.
// Usage: node web/test/browser.mjs (after web/build.sh). SEAMARK_BIN: the native binary
// (default target/release/seamark); CHROMIUM: the browser (default /usr/bin/chromium);
// SCREENSHOT: where to save the screenshot (default web/dist/screenshot.png).
import { execFileSync } from 'node:child_process';
import { createServer } from 'node:http';
import { mkdtempSync, readFileSync, rmSync, writeFileSync, existsSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import assert from 'node:assert/strict';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const top = path.resolve(here, '..', '..');
const dist = path.join(top, 'web', 'dist');
const bin = process.env.SEAMARK_BIN || path.join(top, 'target', 'release', 'seamark');
const screenshot = process.env.SCREENSHOT || path.join(dist, 'screenshot.png');

// A static server for web/dist on 127.0.0.1.
const types = { '.html': 'text/html', '.js': 'text/javascript', '.css': 'text/css', '.wasm': 'application/wasm', '.png': 'image/png' };
const server = createServer((req, res) => {
  const rel = decodeURIComponent(new URL(req.url, 'http://x').pathname).replace(/^\/+/, '') || 'index.html';
  const file = path.join(dist, rel);
  if (!file.startsWith(dist) || !existsSync(file)) { res.writeHead(404); res.end(); return; }
  res.writeHead(200, { 'content-type': types[path.extname(file)] || 'application/octet-stream' });
  res.end(readFileSync(file));
});
await new Promise((r) => server.listen(0, '127.0.0.1', r));
const url = `http://127.0.0.1:${server.address().port}/`;

const profile = mkdtempSync(path.join(tmpdir(), 'seamark-chromium-'));
const context = await chromium.launchPersistentContext(profile, {
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  viewport: { width: 1400, height: 1000 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync',
    // The camera: Chromium's fake capture device playing the sample clip (3D markers 3 and 7).
    '--use-fake-device-for-media-stream', '--use-fake-ui-for-media-stream',
    `--use-file-for-fake-video-capture=${path.join(top, 'samples', 'clip.y4m')}`],
});
const page = context.pages()[0] || await context.newPage();
const logs = [];
page.on('console', (m) => logs.push(m.text()));
page.on('pageerror', (e) => logs.push(`pageerror: ${e.message}`));

let checks = 0;
try {
  await page.goto(url);
  await page.waitForFunction(() => document.getElementById('status').textContent === 'ready', null, { timeout: 60000 });

  /** Sets the controls, loads `file` through the file input, clicks Detect, waits. */
  async function detectIn(file, dict, method, inverted) {
    await page.selectOption('#dict', dict);
    await page.selectOption('#method', method);
    await page.setChecked('#inverted', inverted);
    await page.evaluate(() => {
      document.getElementById('status').textContent = '';
      document.getElementById('result').textContent = '';
    });
    await page.setInputFiles('#file', file);
    await page.click('#detect');
    await page.waitForFunction(() => {
      const s = document.getElementById('status').textContent;
      return s === 'done' || s.startsWith('error:');
    }, null, { timeout: 120000 });
    return {
      status: await page.textContent('#status'),
      result: await page.textContent('#result'),
    };
  }

  const manifest = JSON.parse(readFileSync(path.join(top, 'tests', 'fixtures', 'manifest.json'), 'utf8'));
  const byName = (n) => manifest.fixtures.find((f) => f.name === n);
  const cases = [
    ['samples/frames/dive_0001.jpg', '4x4_50'],
    ...['mixed_normal_inverted', 'real_opencv_contrib_singlemarkersoriginal', 'dict_5x5_250', 'exif_orientation_6', 'fmt_pgm']
      .map((n) => [byName(n).file, byName(n).dictionary]),
  ];
  const FIELDS = ['width', 'height', 'method', 'dictionary', 'threshold', 'markers'];
  const pick = (r) => JSON.stringify(Object.fromEntries(FIELDS.map((k) => [k, r[k]])));
  for (const [method, inverted] of [['none', false], ['clahe', true], ['normalize', true], ['iterative', true], ['underwater', false]]) {
    for (const [rel, dict] of cases) {
      const file = path.join(top, rel);
      const args = ['detect', '--dict', dict, '--method', method, '--quiet', ...(inverted ? ['--inverted'] : []), file];
      const want = JSON.parse(execFileSync(bin, args, { encoding: 'utf8' }));
      const got = await detectIn(file, dict.toLowerCase().replace(/^dict_/, ''), method, inverted);
      assert.equal(got.status, 'done', `${rel} ${method}: ${got.status}`);
      assert.equal(pick(JSON.parse(got.result)), pick(want), `${rel} ${method}`);
      checks++;
    }
  }

  // A bad file: an error status, then the page still works.
  const bad = path.join(profile, 'not_an_image.png');
  writeFileSync(bad, 'this is not an image');
  const failed = await detectIn(bad, '4x4_50', 'none', false);
  assert.match(failed.status, /^error: /);
  const again = await detectIn(path.join(top, cases[0][0]), '4x4_50', 'underwater', false);
  assert.equal(again.status, 'done');
  assert.ok(JSON.parse(again.result).markers.length > 0);
  checks += 2;

  // The camera: continuous detection with the frame rate shown, then stopped.
  await page.selectOption('#method', 'none');
  await page.setChecked('#inverted', true);
  await page.click('#camera');
  await page.waitForFunction(() => /frames\/s/.test(document.getElementById('fps').textContent)
    && document.getElementById('status').textContent === 'done', null, { timeout: 60000 });
  const live = JSON.parse(await page.textContent('#result'));
  assert.equal(live.width, 320);
  const liveIds = live.markers.map((m) => m.id).sort((a, b) => a - b);
  // The result is of whichever frame of the looping clip was current, so it is compared with
  // the native binary's ids on every frame of the clip (it misses marker 3 on the last one).
  const clipIds = execFileSync(bin, ['detect', '--dict', '4x4_50', '--method', 'none', '--inverted', '--quiet',
    path.join(top, 'samples', 'clip.y4m')], { encoding: 'utf8' })
    .trim().split('\n').map((l) => JSON.stringify(JSON.parse(l).markers.map((m) => m.id).sort((a, b) => a - b)));
  assert.ok(clipIds.length > 1 && clipIds.filter((ids) => ids === '[3,7]').length > clipIds.length / 2,
    `native ids on clip.y4m: ${clipIds}`);
  assert.ok(clipIds.includes(JSON.stringify(liveIds)), `camera frame markers: ${liveIds}, not those of any frame of the clip (${[...new Set(clipIds)]})`);
  const fps = await page.textContent('#fps');
  await page.click('#camera');
  assert.equal(await page.textContent('#camera'), 'Start camera');
  console.log(`camera: ${fps} on Chromium's fake device playing samples/clip.y4m, markers ${liveIds}`);
  checks += 1;

  // Offline once loaded: with the network gone, a reload comes from the service worker's cache
  // and detection still works.
  await page.evaluate(() => navigator.serviceWorker.ready.then(() => true));
  await page.reload();
  await page.waitForFunction(() => navigator.serviceWorker.controller !== null, null, { timeout: 30000 });
  await context.setOffline(true);
  await page.reload();
  await page.waitForFunction(() => document.getElementById('status').textContent === 'ready', null, { timeout: 60000 });
  const offline = await detectIn(path.join(top, cases[0][0]), '4x4_50', 'iterative', true);
  assert.equal(offline.status, 'done', 'detection offline');
  await context.setOffline(false);
  checks += 1;

  await detectIn(path.join(top, cases[0][0]), '4x4_50', 'underwater', false);
  await page.screenshot({ path: screenshot, fullPage: true });

  // Time of a 1280x720 detection with default parameters, browser (worker: decode + detect)
  // against native single thread (`--jobs 1`: decode + detect), alternating rounds.
  const frame = path.join(top, cases[0][0]);
  const browser = [];
  const native = [];
  const rounds = 15;
  for (let round = 0; round < rounds; round++) {
    await detectIn(frame, '4x4_50', 'none', false);
    const t = await page.evaluate(() => window.seamarkLast.timings);
    browser.push(t.decode_ms + t.detect_ms);
    const r = JSON.parse(execFileSync(bin, ['detect', '--dict', '4x4_50', '--jobs', '1', '--quiet', frame], { encoding: 'utf8' }));
    native.push(r.elapsed_ms);
  }
  const median = (v) => [...v].sort((a, b) => a - b)[v.length >> 1];
  const ratio = median(browser) / median(native);
  const bench = { frame: cases[0][0], browser_ms: median(browser), native_ms: median(native), ratio, rounds,
    browser_min_ms: Math.min(...browser), native_min_ms: Math.min(...native) };
  writeFileSync(path.join(dist, 'bench.json'), JSON.stringify(bench, null, 1));
  console.log(`1280x720, default parameters: Chromium ${bench.browser_ms.toFixed(1)} ms, native single thread ${bench.native_ms.toFixed(1)} ms: ${ratio.toFixed(2)}x (budget 2x; medians of ${rounds} alternating rounds; fastest ${bench.browser_min_ms.toFixed(1)} and ${bench.native_min_ms.toFixed(1)} ms)`);
  console.log(`web/test/browser.mjs: ${checks} checks passed; screenshot ${path.relative(top, screenshot)}`);
} catch (e) {
  console.error('browser log:\n' + logs.join('\n'));
  throw e;
} finally {
  await context.close();
  server.close();
  rmSync(profile, { recursive: true, force: true });
}
