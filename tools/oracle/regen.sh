#!/usr/bin/env bash
# Regenerate seamark's golden files from OpenCV 4.14 (pinned in requirements.txt), in place.
# Creates tools/oracle/.venv on first use. Usage: tools/oracle/regen.sh [STAGE ...]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
source "$here/venv.sh"
cd "$here"
exec "$oracle_python" generate.py "$@"
