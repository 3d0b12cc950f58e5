#!/usr/bin/env bash
# Builds the browser demo into web/dist/: the seamark-web crate for wasm32 (release, LTO, one
# codegen unit, no debug info), its JavaScript glue (wasm-bindgen --target web, the exact version
# the crate pins), wasm-opt -O3 from npm's binaryen, and the page (web/www/). Installs what is
# missing: the rustup target, wasm-bindgen-cli, the npm tools. Fails if the optimised .wasm is
# larger than the 1.5 MB budget.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/.." && pwd)
cd "$here"

version=$(sed -n 's/^wasm-bindgen = "=\(.*\)"/\1/p' Cargo.toml)
rustup target add wasm32-unknown-unknown >/dev/null 2>&1 || true
if [ "$(wasm-bindgen --version 2>/dev/null | awk '{print $2}')" != "$version" ]; then
  # --debug: the unoptimised tool builds in 140 s here instead of 211 s, then takes 0.8 s
  # instead of 0.2 s on the demo's module, with byte-identical output.
  echo "build.sh: installing wasm-bindgen-cli $version (about two minutes, once)"
  cargo install --debug wasm-bindgen-cli --version "$version"
fi
[ -x node_modules/.bin/wasm-opt ] || npm ci --no-audit --no-fund

# simd128: WebAssembly's 128-bit SIMD (every current browser), so LLVM vectorises the pixel loops
# as it does natively.
RUSTFLAGS="-C target-feature=+simd128" \
  CARGO_PROFILE_RELEASE_DEBUG=false CARGO_PROFILE_RELEASE_LTO=true CARGO_PROFILE_RELEASE_CODEGEN_UNITS=1 \
  CARGO_PROFILE_RELEASE_PANIC=abort \
  cargo build --manifest-path "$here/Cargo.toml" --release --target wasm32-unknown-unknown \
  --target-dir "$top/target/web"
rm -rf dist && mkdir -p dist/pkg
wasm-bindgen --target web --no-typescript --out-dir dist/pkg \
  "$top/target/web/wasm32-unknown-unknown/release/seamark_web.wasm"
node_modules/.bin/wasm-opt -O3 --enable-bulk-memory --enable-nontrapping-float-to-int \
  --enable-sign-ext --enable-mutable-globals --enable-simd \
  dist/pkg/seamark_web_bg.wasm -o dist/pkg/seamark_web_bg.wasm
cp www/* dist/
size=$(stat -c %s dist/pkg/seamark_web_bg.wasm)
echo "build.sh: dist/pkg/seamark_web_bg.wasm is $size bytes ($(awk "BEGIN {printf \"%.2f\", $size / 1048576}") MiB)"
if [ "$size" -gt 1500000 ]; then
  echo "build.sh: over the budget of 1.5 MB (1 500 000 bytes)" >&2
  exit 1
fi
