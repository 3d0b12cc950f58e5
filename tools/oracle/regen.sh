#!/usr/bin/env bash
# Regenerate seamark's golden files from OpenCV 4.14 (pinned in requirements.txt).
# Creates tools/oracle/.venv on first use. Usage: tools/oracle/regen.sh [STAGE ...]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
venv="$here/.venv"
want_cv=$(sed -n 's/^opencv-contrib-python-headless==//p' "$here/requirements.txt")
want_np=$(sed -n 's/^numpy==//p' "$here/requirements.txt")
have=$("$venv/bin/python" -c 'import cv2, numpy; print(cv2.__version__, numpy.__version__)' 2>/dev/null || true)
if [ "$have" != "${want_cv%.*} $want_np" ]; then
  echo "oracle: creating $venv (OpenCV $want_cv, numpy $want_np)" >&2
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$here/requirements.txt"
fi
cd "$here"
exec "$venv/bin/python" generate.py "$@"
