// The page: controls, drawing, camera loop. Detection itself runs in worker.js (seamark in
// WebAssembly); nothing here computes a result.
const $ = (id) => document.getElementById(id);
const status = (text) => { $('status').textContent = text; };

const worker = new Worker('worker.js', { type: 'module' });
let ready = null;
const readyPromise = new Promise((resolve) => { ready = resolve; });
let nextId = 1;
const pending = new Map();

worker.onmessage = (event) => {
  const m = event.data;
  if (m.type === 'ready') {
    $('version').textContent = `v${m.version}`;
    status('ready');
    ready();
    return;
  }
  const done = pending.get(m.id);
  pending.delete(m.id);
  if (done) done(m);
};
worker.onerror = (e) => status(`error: the detector could not start (${e.message || 'worker error'})`);

function run(message, transfer) {
  return readyPromise.then(() => new Promise((resolve) => {
    const id = nextId++;
    pending.set(id, resolve);
    worker.postMessage({ ...message, id }, transfer || []);
  }));
}

function options() {
  const o = {
    dict: $('dict').value,
    method: $('method').value,
    select: $('select').value,
    inverted: $('inverted').checked,
    refine: $('refine').value,
  };
  const num = (id) => { const v = parseFloat($(id).value); return Number.isFinite(v) ? v : null; };
  const [fx, fy, cx, cy, length] = ['fx', 'fy', 'cx', 'cy', 'length'].map(num);
  if (fx && fy && cx !== null && cy !== null && length) {
    const dist = $('dist').value.split(/[\s,]+/).filter((s) => s !== '').map(Number);
    o.camera = { fx, fy, cx, cy, dist };
    o.marker_length = length;
  }
  return o;
}

// ----- drawing

function drawGrayTo(canvas, pixels, width, height) {
  canvas.width = width;
  canvas.height = height;
  const ctx = canvas.getContext('2d');
  const img = ctx.createImageData(width, height);
  for (let i = 0, j = 0; i < pixels.length; i++, j += 4) {
    img.data[j] = img.data[j + 1] = img.data[j + 2] = pixels[i];
    img.data[j + 3] = 255;
  }
  ctx.putImageData(img, 0, 0);
}

function drawOverlay(ctx, record, axes) {
  const scale = Math.max(1, Math.round(Math.max(record.width, record.height) / 640));
  ctx.lineWidth = 2 * scale;
  ctx.font = `${14 * scale}px sans-serif`;
  record.markers.forEach((m, k) => {
    // OpenCV's corners are pixel centres: +0.5 puts them on the canvas's pixel grid.
    const c = m.corners.map(([x, y]) => [x + 0.5, y + 0.5]);
    ctx.strokeStyle = '#00e060';
    ctx.beginPath();
    c.forEach(([x, y], i) => (i ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
    ctx.closePath();
    ctx.stroke();
    ctx.fillStyle = '#ff3030';
    ctx.fillRect(c[0][0] - 3 * scale, c[0][1] - 3 * scale, 6 * scale, 6 * scale);
    const cxm = c.reduce((s, p) => s + p[0], 0) / 4;
    const cym = c.reduce((s, p) => s + p[1], 0) / 4;
    ctx.fillStyle = '#ffff40';
    ctx.strokeStyle = '#000';
    ctx.lineWidth = 3 * scale;
    ctx.strokeText(String(m.id), cxm, cym);
    ctx.fillText(String(m.id), cxm, cym);
    ctx.lineWidth = 2 * scale;
    const a = axes && axes[k];
    if (a) {
      const colours = ['#ff2020', '#20d020', '#3060ff'];
      for (let i = 0; i < 3; i++) {
        ctx.strokeStyle = colours[i];
        ctx.beginPath();
        ctx.moveTo(a[0] + 0.5, a[1] + 0.5);
        ctx.lineTo(a[2 + 2 * i] + 0.5, a[3 + 2 * i] + 0.5);
        ctx.stroke();
      }
    }
  });
}

let lastResult = null;

async function show(reply, source, bitmap) {
  const record = JSON.parse(reply.json);
  const view = $('view');
  view.width = reply.width;
  view.height = reply.height;
  const ctx = view.getContext('2d');
  if (bitmap && bitmap.width === reply.width && bitmap.height === reply.height) {
    ctx.drawImage(bitmap, 0, 0);
  } else if (reply.gray) {
    // Formats the browser cannot show (PGM, TIFF, 16-bit) or EXIF-rotated files: seamark's gray.
    drawGrayTo(view, new Uint8Array(reply.gray), reply.width, reply.height);
  }
  drawOverlay(view.getContext('2d'), record, reply.axes);
  if (reply.pre) {
    drawGrayTo($('pre'), new Uint8Array(reply.pre), reply.width, reply.height);
    const method = record.method;
    $('pre-caption').textContent = method === 'iterative'
      ? `Inverse threshold at t = ${record.threshold}, 3×3 blur (the iterative method's choice)`
      : method === 'underwater'
        ? 'The input (the underwater method fuses many thresholded views of it)'
        : method === 'none' ? 'The input (no pre-processing)' : `After ${method}`;
  }
  $('result').textContent = reply.json;
  const t = reply.timings;
  $('timings').textContent = `(decode ${t.decode_ms.toFixed(1)} ms, detect ${t.detect_ms.toFixed(1)} ms, ${record.markers.length} markers)`;
  lastResult = { source, options: options(), result: record, timings: t };
  window.seamarkLast = lastResult; // for tests and the console
  $('download').disabled = false;
}

// ----- images

let fileBytes = null;
let fileName = null;

async function detectFile() {
  if (!fileBytes) {
    status('error: choose an image first');
    return;
  }
  status('working…');
  const bytes = fileBytes.slice(0);
  let bitmap = null;
  try {
    bitmap = await createImageBitmap(new Blob([bytes]), { imageOrientation: 'from-image' });
  } catch (_) {
    bitmap = null; // the browser cannot decode it; seamark's gray image is shown instead
  }
  const reply = await run({
    kind: 'bytes', data: bytes, options: JSON.stringify(options()),
    wantPreprocessed: true, wantGray: true,
  }, [bytes]);
  if (reply.error) {
    status(`error: ${reply.error}`);
    return;
  }
  await show(reply, fileName, bitmap);
  status('done');
}

async function loadFile(file) {
  if (!file) return;
  fileBytes = await file.arrayBuffer();
  fileName = file.name;
}

$('file').addEventListener('change', () => {
  fileBytes = null;
  loadFile($('file').files[0]);
});
$('detect').addEventListener('click', async () => {
  // A file chosen just before the click may still be loading.
  if (!fileBytes && $('file').files[0]) await loadFile($('file').files[0]);
  await detectFile();
});
const drop = $('drop');
drop.addEventListener('dragover', (e) => { e.preventDefault(); drop.classList.add('over'); });
drop.addEventListener('dragleave', () => drop.classList.remove('over'));
drop.addEventListener('drop', async (e) => {
  e.preventDefault();
  drop.classList.remove('over');
  const file = e.dataTransfer.files[0];
  if (file) {
    await loadFile(file);
    await detectFile();
  }
});
$('download').addEventListener('click', () => {
  if (!lastResult) return;
  const blob = new Blob([JSON.stringify(lastResult, null, 2)], { type: 'application/json' });
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = 'seamark-result.json';
  a.click();
  URL.revokeObjectURL(a.href);
});

// ----- camera: continuous detection, one frame in flight (newer frames replace waiting ones)

let stream = null;
async function cameraLoop() {
  const video = $('video');
  const grab = document.createElement('canvas');
  const ctx = grab.getContext('2d', { willReadFrequently: true });
  let frames = 0;
  let since = performance.now();
  while (stream) {
    if (video.readyState < 2) {
      await new Promise((r) => setTimeout(r, 30));
      continue;
    }
    grab.width = video.videoWidth;
    grab.height = video.videoHeight;
    ctx.drawImage(video, 0, 0);
    const bitmap = await createImageBitmap(grab);
    const rgba = ctx.getImageData(0, 0, grab.width, grab.height).data.buffer;
    const reply = await run({
      kind: 'rgba', data: rgba, width: grab.width, height: grab.height,
      options: JSON.stringify(options()), wantPreprocessed: true,
    }, [rgba]);
    if (!stream) break;
    if (reply.error) {
      status(`error: ${reply.error}`);
    } else {
      await show(reply, 'camera', bitmap);
      status('done');
    }
    frames++;
    const now = performance.now();
    if (now - since > 1000) {
      $('fps').textContent = `${(frames * 1000 / (now - since)).toFixed(1)} frames/s`;
      frames = 0;
      since = now;
    }
  }
}

$('camera').addEventListener('click', async () => {
  const video = $('video');
  if (stream) {
    stream.getTracks().forEach((t) => t.stop());
    stream = null;
    $('camera').textContent = 'Start camera';
    $('fps').textContent = '';
    return;
  }
  try {
    stream = await navigator.mediaDevices.getUserMedia({ video: { width: 1280, height: 720 } });
  } catch (e) {
    status(`error: no camera (${e.message})`);
    return;
  }
  video.srcObject = stream;
  await video.play();
  $('camera').textContent = 'Stop camera';
  cameraLoop();
});

// Offline after the first visit: the service worker keeps the page and the module.
if ('serviceWorker' in navigator) {
  navigator.serviceWorker.register('sw.js').catch(() => {});
}
