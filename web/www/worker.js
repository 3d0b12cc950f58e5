// Detection off the main thread: the page posts image bytes (a file) or RGBA pixels (a camera
// frame) with options; this worker runs seamark and posts the record text back, with timings and
// the pre-processed image.
import init, { Frame, detect, preprocessed, pose_axes, version } from './pkg/seamark_web.js';

await init();
postMessage({ type: 'ready', version: version() });

onmessage = (event) => {
  const m = event.data;
  let frame = null;
  try {
    const t0 = performance.now();
    frame = m.kind === 'bytes'
      ? Frame.fromBytes(new Uint8Array(m.data))
      : Frame.fromRgba(new Uint8Array(m.data), m.width, m.height);
    const t1 = performance.now();
    const json = detect(frame, m.options);
    const t2 = performance.now();
    const record = JSON.parse(json);
    const options = JSON.parse(m.options);
    const axes = [];
    if (options.camera && options.marker_length) {
      for (const marker of record.markers) {
        axes.push(marker.pose
          ? Array.from(pose_axes(m.options, marker.pose.rvec, marker.pose.tvec, options.marker_length))
          : null);
      }
    }
    const reply = {
      type: 'result', id: m.id, json, axes,
      width: frame.width, height: frame.height,
      timings: { decode_ms: t1 - t0, detect_ms: t2 - t1 },
    };
    const transfer = [];
    if (m.wantPreprocessed) {
      reply.pre = preprocessed(frame, options.method || 'none', record.threshold ?? undefined).buffer;
      transfer.push(reply.pre);
    }
    if (m.wantGray) {
      reply.gray = frame.gray().buffer;
      transfer.push(reply.gray);
    }
    postMessage(reply, transfer);
  } catch (e) {
    postMessage({ type: 'result', id: m.id, error: String(e && e.message ? e.message : e) });
  } finally {
    if (frame) frame.free();
  }
};
