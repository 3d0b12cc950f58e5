#!/usr/bin/env -S node --single-threaded
// Runs a wasm32-wasip1 program under Node's built-in WASI (node:wasi, preview1): the cargo runner
// for that target (.cargo/config.toml), so `cargo test --target wasm32-wasip1` runs the test
// binaries and doc tests here.
//
//   tools/wasi/run.mjs PROGRAM.wasm [ARGS...]
//
// The program sees the arguments, the whole environment (PROPTEST_CASES, RUST_BACKTRACE, ...) and
// one directory: the repository, preopened at its own absolute path, so the paths the tests build
// from CARGO_MANIFEST_DIR (an absolute host path compiled in) open the same files as natively.
// Relative paths resolve against the repository too (WASI has no working directory; wasi-libc
// starts at "/", so the repository is also preopened as "."). Nothing else of the host file system
// is visible: no temporary directory, and WASI preview 1 has no processes or threads either. The
// exit status is the program's (a Rust panic aborts the wasm instance: status 134 as natively).
//
// `--single-threaded` (no background GC or compiler threads): Node 20's V8 otherwise crashes at
// random (SIGSEGV or SIGBUS, or "Check failed: concurrent_marking_handle_ ...") when a
// `memory.grow` from running wasm code reports external memory and that finalises a concurrent
// GC under the wasm frames (tests/pyramid_parity.rs: about one run in two, 0 of 16 with the flag).
import { readFile } from 'node:fs/promises';
import path from 'node:path';
import process from 'node:process';
import { fileURLToPath } from 'node:url';

// node:wasi prints an ExperimentalWarning when loaded; it would end up in every test's output.
process.removeAllListeners('warning');
process.on('warning', (w) => {
  if (w.name !== 'ExperimentalWarning') console.error(w.toString());
});
const { WASI } = await import('node:wasi');

const [program, ...args] = process.argv.slice(2);
if (!program) {
  console.error('usage: tools/wasi/run.mjs PROGRAM.wasm [ARGS...]');
  process.exit(2);
}
const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
const wasi = new WASI({
  version: 'preview1',
  args: [program, ...args],
  env: process.env,
  preopens: { [root]: root, '.': root },
  returnOnExit: true,
});
let status;
try {
  const module = await WebAssembly.compile(await readFile(program));
  const instance = await WebAssembly.instantiate(module, wasi.getImportObject());
  status = wasi.start(instance);
} catch (e) {
  // A trap: `unreachable` is how a panic (panic=abort) or `abort()` ends a wasm program.
  console.error(`${program}: ${e instanceof WebAssembly.RuntimeError ? 'trap' : 'error'}: ${e.message}`);
  status = e instanceof WebAssembly.RuntimeError ? 134 : 1;
}
process.exitCode = status;
