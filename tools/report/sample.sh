#!/usr/bin/env bash
# The README's report figures: the bundled sample through four methods, then `seamark report`
# with the sample's truth. Writes the whole report to ${OUT:-/tmp/seamark-sample-report} and copies
# two of its figures to tools/report/sample/ (the detection figures are deterministic; the times
# in time.csv are this machine's).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${OUT:-/tmp/seamark-sample-report}
cargo build --release --quiet
bin=target/release/seamark
rm -rf "$out" && mkdir -p "$out"
for method in none clahe iterative underwater; do
  "$bin" detect --dict 4x4_50 --method "$method" --inverted samples/frames >> "$out/frames.jsonl"
  "$bin" detect --dict 4x4_50 --method "$method" --inverted samples/clip.y4m >> "$out/clip.jsonl"
done
"$bin" report --truth samples/truth.json --out "$out/report" \
  frames="$out/frames.jsonl" clip="$out/clip.jsonl"
cp "$out/report/figures/average_by_dataset.png" "$out/report/figures/detection_by_marker_none.png" \
  tools/report/sample/
echo "report: $out/report/report.html; figures copied to tools/report/sample/"
