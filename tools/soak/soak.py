#!/usr/bin/env python3
"""Soak test: a long y4m stream through `seamark detect -`, resident memory sampled over time.

    tools/soak/soak.py [--frames N] [--clip FILE.y4m] [--fps F] [--mode default|realtime|both]
                       [--max-growth-mb M] [--csv OUT.csv] [--seamark BIN] [-- EXTRA ARGS]

The stream is FILE's frames repeated (default samples/clip.y4m, 320x240, 16 frames) until N
frames have been written (default 108000: one hour at 30 fps), as fast as seamark reads them
or, with --fps, at a camera's pace.
Standard library only. Every 0.5 s it samples seamark's VmRSS (/proc/PID/status) and counts the
records read back. It prints one line per mode:

    mode, frames written, records, dropped, wall time, RSS after warm-up (the first 10 % of
    the frames), RSS peak after warm-up, RSS at the end, growth = end - warm-up

and exits 1 if a run failed, records are missing (default mode: one per frame; realtime:
records + dropped = frames), or the growth after warm-up exceeds --max-growth-mb (default 1).
With --csv the samples are written as `mode,t_s,frames_written,records,rss_kb`.
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import threading
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]


def read_clip(path):
    data = path.read_bytes()
    end = data.index(b"\n") + 1
    header = data[:end]
    fields = {f[:1]: f[1:] for f in header.split()[1:]}
    w, h = int(fields[b"W"]), int(fields[b"H"])
    c = fields.get(b"C", b"420jpeg")
    plane = w * h
    size = {b"mono": plane, b"444": 3 * plane}.get(c, plane + 2 * ((w + 1) // 2) * ((h + 1) // 2))
    frame = len(b"FRAME\n") + size
    body = data[end:]
    if len(body) % frame or not body:
        sys.exit(f"{path}: frames are not {frame} bytes each (only FRAME lines without parameters are supported)")
    return header, [body[i:i + frame] for i in range(0, len(body), frame)]


def rss_kb(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def run(mode, args, header, frames, extra):
    summary = tempfile.NamedTemporaryFile(suffix=".json", delete=False)
    summary.close()
    cmd = [args.seamark, "detect", "--dict", "4x4_50", "-q", "--summary-json", summary.name, *extra]
    if mode == "realtime":
        cmd.append("--realtime")
    cmd.append("-")
    proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    written = [0]
    records = [0]

    def write():
        try:
            proc.stdin.write(header)
            t0 = time.monotonic()
            for k in range(args.frames):
                if args.fps > 0:
                    # A camera: frame k is due at k / fps seconds.
                    delay = t0 + k / args.fps - time.monotonic()
                    if delay > 0:
                        time.sleep(delay)
                proc.stdin.write(frames[k % len(frames)])
                proc.stdin.flush()
                written[0] = k + 1
            proc.stdin.close()
        except BrokenPipeError:
            pass

    def read():
        for _ in proc.stdout:
            records[0] += 1

    threads = [threading.Thread(target=write, daemon=True), threading.Thread(target=read, daemon=True)]
    for t in threads:
        t.start()
    start = time.monotonic()
    samples = []
    while proc.poll() is None:
        r = rss_kb(proc.pid)
        if r is not None:
            samples.append((time.monotonic() - start, written[0], records[0], r))
        time.sleep(0.5)
    for t in threads:
        t.join()
    wall = time.monotonic() - start
    status = proc.returncode
    try:
        s = json.loads(pathlib.Path(summary.name).read_text())
    except (OSError, ValueError):
        s = {}
    os.unlink(summary.name)
    warm = [x for x in samples if x[1] >= args.frames // 10]
    if not warm:
        warm = samples[-1:]
    rss_warm, rss_end = warm[0][3], warm[-1][3]
    peak = max(x[3] for x in warm) if warm else 0
    growth_mb = (rss_end - rss_warm) / 1024
    dropped = s.get("dropped", 0)
    ok = status == 0 and growth_mb <= args.max_growth_mb
    if mode == "default":
        ok = ok and records[0] == args.frames and dropped == 0
    else:
        ok = ok and records[0] + dropped == args.frames
    print(f"{mode:>8}: {written[0]} frames written, {records[0]} records, {dropped} dropped, "
          f"{wall:.1f} s; RSS after warm-up {rss_warm / 1024:.1f} MB, peak {peak / 1024:.1f} MB, "
          f"end {rss_end / 1024:.1f} MB: growth {growth_mb:+.2f} MB (limit {args.max_growth_mb} MB)"
          f"{'' if ok else '  FAILED'} (exit {status})", flush=True)
    return ok, [(mode, *x) for x in samples]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--frames", type=int, default=108_000, help="frames in the stream (default: one hour at 30 fps)")
    p.add_argument("--clip", type=pathlib.Path, default=ROOT / "samples/clip.y4m", help="y4m whose frames are repeated")
    p.add_argument("--fps", type=float, default=0.0,
                   help="write the frames at this rate, as a camera does (default 0: as fast as seamark reads)")
    p.add_argument("--mode", choices=["default", "realtime", "both"], default="both")
    p.add_argument("--max-growth-mb", type=float, default=1.0, help="allowed RSS growth after warm-up")
    p.add_argument("--csv", type=pathlib.Path, help="write the RSS samples here")
    p.add_argument("--seamark", default=str(ROOT / "target/release/seamark"), help="the binary")
    p.add_argument("extra", nargs="*", help="more `seamark detect` arguments (after --)")
    args = p.parse_args()
    header, frames = read_clip(args.clip)
    print(f"soak: {args.frames} frames of {args.clip.name} ({len(frames)} distinct, "
          f"{len(frames[0])} bytes each) through {args.seamark}", flush=True)
    ok, rows = True, []
    for mode in (["default", "realtime"] if args.mode == "both" else [args.mode]):
        good, samples = run(mode, args, header, frames, args.extra)
        ok &= good
        rows += samples
    if args.csv:
        with open(args.csv, "w") as f:
            f.write("mode,t_s,frames_written,records,rss_kb\n")
            for r in rows:
                f.write(",".join(f"{v:.2f}" if isinstance(v, float) else str(v) for v in r) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
