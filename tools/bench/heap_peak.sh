#!/bin/bash
# Heap peak of one seamark worker (valgrind massif: allocations in use plus allocator overhead,
# not the resident set) per
# method on the noisy 1080p bench frames, in bytes and in 1080p gray frames (2 073 600 bytes).
# The frames are rendered by tools/bench/noisy_vs_opencv.py (run it once first).
#
# Usage: tools/bench/heap_peak.sh [SEAMARK_BINARY]   (default: target/release/seamark)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bin=$(realpath "${1:-$root/target/release/seamark}")
frames="$root/target/bench-frames/noisy_1080p"
ls "$frames"/*.png > /dev/null || { echo "no bench frames: run tools/bench/noisy_vs_opencv.py first" >&2; exit 1; }
command -v valgrind > /dev/null || { echo "needs valgrind (apt-get install valgrind)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "| method | heap peak (MB) | in 1080p frames | above the decoded frame |"
echo "| --- | ---: | ---: | ---: |"
for m in none normalize clahe iterative; do
  valgrind --tool=massif --massif-out-file="$work/$m.out" "$bin" detect --dict 4x4_50 --jobs 1 \
    --method "$m" "$frames"/*.png > /dev/null 2> "$work/$m.err"
  # per snapshot: heap in use plus the allocator's own overhead
  peak=$(awk -F= '/^mem_heap_B=/{h=$2} /^mem_heap_extra_B=/{print h+$2}' "$work/$m.out" | sort -n | tail -1)
  python3 -c "p=$peak; f=p/2073600; print(f'| {\"$m\"} | {p/1e6:.2f} | {f:.2f} | {f-1:.2f} |')"
done
