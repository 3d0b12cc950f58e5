#!/usr/bin/env bash
# Writes tests/fixtures/y4m/: tiny YUV4MPEG2 streams from ffmpeg's own yuv4mpegpipe muxer, one per
# colour space it writes, plus each stream's luma planes as ffmpeg extracts them (`.luma`, raw
# 8-bit, frames concatenated) for tests/y4m.rs. Needs ffmpeg (Debian: apt-get install ffmpeg);
# the committed files were made with ffmpeg 5.1.9. Odd size 17x11 so that chroma rounding matters.
set -euo pipefail
out="$(dirname "$0")/../../tests/fixtures/y4m"
mkdir -p "$out"
src=(-f lavfi -i "testsrc=size=17x11:rate=30000/1001")
make() { # name, ffmpeg output options...
  local name=$1; shift
  ffmpeg -nostdin -loglevel error -y "${src[@]}" -frames:v 3 "$@" -f yuv4mpegpipe "$out/$name.y4m"
}
make mono      -pix_fmt gray
make 420jpeg   -pix_fmt yuv420p
make 420mpeg2  -pix_fmt yuv420p -chroma_sample_location left
make 420paldv  -pix_fmt yuv420p -chroma_sample_location topleft -color_range pc
make 411       -pix_fmt yuv411p
make 422       -pix_fmt yuv422p
make 444       -pix_fmt yuv444p
make 444alpha  -pix_fmt yuva444p -strict -1
# Refused by seamark (high bit depth): the reader must name the depth.
make 420p10    -pix_fmt yuv420p10le -strict -1
make mono16    -pix_fmt gray16le -strict -1
for name in mono 420jpeg 420mpeg2 420paldv 411 422 444 444alpha; do
  ffmpeg -nostdin -loglevel error -y -f yuv4mpegpipe -i "$out/$name.y4m" \
    -vf extractplanes=y -f rawvideo -pix_fmt gray "$out/$name.luma"
done
