#!/usr/bin/env bash
# Serves web/dist/ on 127.0.0.1 (default port 8000): seamark serve.sh [PORT]. Any static server
# works; module workers and WebAssembly need http(s), not file://.
set -euo pipefail
cd "$(dirname "$0")/dist"
port=${1:-8000}
echo "seamark demo: http://127.0.0.1:$port/"
exec python3 -m http.server "$port" --bind 127.0.0.1
