#!/usr/bin/env bash
# Release binaries for the vehicle computers: builds seamark for x86_64-unknown-linux-musl and
# aarch64-unknown-linux-musl with the `dist` profile (Cargo.toml: fat LTO, one codegen unit,
# stripped, unwinding kept), checks that each is fully static and at most 6 MB, and writes
#
#   dist/seamark-VERSION-TARGET.tar.gz   seamark, README.md, LICENSE, THIRD-PARTY-LICENSES.txt
#   dist/SHA256SUMS                      sha256sum of each archive (`sha256sum -c SHA256SUMS`)
#
# The archives are reproducible (sorted names, the commit's time, no owners). Needs rustup's musl
# targets (installed here when missing); no C toolchain (aarch64 links with rust-lld, see
# .cargo/config.toml). With qemu-aarch64 installed, the aarch64 binary is also started once.
#
#   tools/dist.sh [TARGET...]     default: both targets
set -euo pipefail
cd "$(dirname "$0")/.."
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(x86_64-unknown-linux-musl aarch64-unknown-linux-musl)
max_bytes=6000000
version=$(sed -n 's/^version = "\(.*\)"/\1/p' Cargo.toml | head -1)
epoch=$(git log -1 --format=%ct 2>/dev/null || echo 0)
rustup target add "${targets[@]}" >/dev/null
mkdir -p dist
rm -f dist/SHA256SUMS
archives=()
# One cargo run for all targets: the crates of both build side by side, and so do the two
# single-threaded steps at the end (fat LTO and one codegen unit each), which one after the
# other left a core idle for minutes.
start=$(date +%s)
cargo build --locked --profile dist "${targets[@]/#/--target=}"
echo "dist: ${targets[*]} built in $(( $(date +%s) - start )) s"
for target in "${targets[@]}"; do
  bin=target/$target/dist/seamark
  # Static: no program interpreter (PT_INTERP) and no NEEDED shared library.
  if readelf -lW "$bin" | grep -q INTERP; then echo "$bin: has a program interpreter (not static)"; exit 1; fi
  if readelf -dW "$bin" | grep -q NEEDED; then echo "$bin: needs shared libraries (not static)"; exit 1; fi
  size=$(stat -c %s "$bin")
  if [ "$size" -gt "$max_bytes" ]; then echo "$bin: $size bytes, over the $max_bytes-byte limit"; exit 1; fi
  if [ "$target" = aarch64-unknown-linux-musl ] && command -v qemu-aarch64 >/dev/null; then
    qemu-aarch64 "$bin" --version
  elif [ "$target" = x86_64-unknown-linux-musl ]; then
    "$bin" --version
  fi
  name=seamark-$version-$target
  stage=target/dist-stage/$name
  rm -rf "$stage"
  mkdir -p "$stage"
  cp "$bin" README.md "$stage/"
  cp tools/dist/LICENSE "$stage/LICENSE"
  {
    tools/dist/third_party_licenses.py "$target"
    printf '\n%s\nDejaVu Sans (a subset is embedded for the report plots)\n\n' "$(printf '=%.0s' {1..78})"
    cat src/report/fonts/LICENSE-DejaVu.txt
  } > "$stage/THIRD-PARTY-LICENSES.txt"
  tar --sort=name --mtime="@$epoch" --owner=0 --group=0 --numeric-owner -C target/dist-stage -cf - "$name" \
    | gzip -9n > "dist/$name.tar.gz"
  archives+=("$name.tar.gz")
  awk -v t="$target" -v s="$size" -v a="$(stat -c %s "dist/$name.tar.gz")" \
    'BEGIN { printf "%s: binary %d bytes (%.2f MB), archive %d bytes\n", t, s, s / 1e6, a }'
done
(cd dist && sha256sum -- "${archives[@]}" > SHA256SUMS && cat SHA256SUMS)
