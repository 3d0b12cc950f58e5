#!/usr/bin/env python3
"""Runs a wasm32-wasip1 program under Wasmtime (the `wasmtime` PyPI package, installed on first
use into target/wasi-venv): the cargo runner for that target (.cargo/config.toml), so
`cargo test --target wasm32-wasip1` runs the test binaries and doc tests here.

    tools/wasi/run.py PROGRAM.wasm [ARGS...]

The program sees its arguments, the whole environment and one directory, the repository, preopened
at its own absolute path and as `.`; the exit status is the program's, 134 for a trap (a Rust
panic aborts the instance). `--install` only makes the venv.

Wasmtime rather than Node's WASI (tools/wasi/run.mjs, kept for machines without Python): Node
20's `node:wasi` goes on using the memory it saw at start after the program grows its memory,
and growing it can start a GC under the wasm frames (nodejs/node#46777 and the reports linked
there): Node crashed (SIGSEGV, SIGBUS or a V8 check) during or after test binaries that allocate
a lot, at random, about one run in two, and still now and then with `--single-threaded`.
"""
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
# Wasmtime lives in its own venv under target/ (made on first use; pinned).
VENV = ROOT / "target" / "wasi-venv"
WASMTIME = "wasmtime==51.0.0"

try:
    import wasmtime
except ImportError:
    python = VENV / "bin" / "python"
    if pathlib.Path(sys.prefix).resolve() == VENV.resolve():
        raise  # already in the venv, and it has no wasmtime
    if not python.exists():
        print(f"tools/wasi/run.py: installing {WASMTIME} into {VENV}", file=sys.stderr)
        subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "-q", "--disable-pip-version-check", WASMTIME], check=True)
    os.execv(str(python), [str(python), __file__, *sys.argv[1:]])


def main() -> int:
    if len(sys.argv) < 2:
        print("usage: tools/wasi/run.py PROGRAM.wasm [ARGS...]   (or --install)", file=sys.stderr)
        return 2
    if sys.argv[1] == "--install":
        print(f"wasmtime {WASMTIME.split('==')[1]} in {VENV}")  # imported above: installed
        return 0
    program = sys.argv[1]
    engine = wasmtime.Engine()
    linker = wasmtime.Linker(engine)
    linker.define_wasi()
    module = wasmtime.Module.from_file(engine, program)
    wasi = wasmtime.WasiConfig()
    wasi.argv = [program, *sys.argv[2:]]
    wasi.env = list(os.environ.items())
    wasi.preopen_dir(str(ROOT), str(ROOT))
    wasi.preopen_dir(str(ROOT), ".")
    wasi.inherit_stdin()
    wasi.inherit_stdout()
    wasi.inherit_stderr()
    store = wasmtime.Store(engine)
    store.set_wasi(wasi)
    try:
        instance = linker.instantiate(store, module)
        instance.exports(store)["_start"](store)
    except wasmtime.ExitTrap as e:
        return e.code
    except wasmtime.Trap as e:
        print(f"{program}: trap: {e.message}", file=sys.stderr)
        return 134
    except wasmtime.WasmtimeError as e:
        print(f"{program}: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
