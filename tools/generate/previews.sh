#!/usr/bin/env bash
# Regenerates the enclosure previews shown in the README (tools/generate/previews/*.png):
# DICT_4X4_50 id 0 (one island, bridged by a rib), the paper's dimensions, each shape with the triangular relief and mount holes.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=tools/generate/previews
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for shape in square circle hexagon; do
  cargo run --release --quiet -- generate enclosure --dict 4x4_50 --id 0 --shape "$shape" \
    --pattern triangles --mount-holes --preview "$out/enclosure_$shape.png" "$tmp/m.3mf"
done
