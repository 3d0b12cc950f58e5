# Sourced by regen.sh and check.sh: make sure tools/oracle/.venv holds the pinned OpenCV and numpy
# (requirements.txt), creating it on first use, and set $oracle_python to its interpreter.
oracle_here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
oracle_venv="$oracle_here/.venv"
oracle_python="$oracle_venv/bin/python"
oracle_want_cv=$(sed -n 's/^opencv-contrib-python-headless==//p' "$oracle_here/requirements.txt")
oracle_want_np=$(sed -n 's/^numpy==//p' "$oracle_here/requirements.txt")
oracle_want_xx=$(sed -n 's/^xxhash==//p' "$oracle_here/requirements.txt")
oracle_have=$("$oracle_python" -c 'import cv2, numpy, xxhash; print(cv2.__version__, numpy.__version__, xxhash.VERSION)' 2>/dev/null || true)
if [ "$oracle_have" != "${oracle_want_cv%.*} $oracle_want_np $oracle_want_xx" ]; then
  echo "oracle: creating $oracle_venv (OpenCV $oracle_want_cv, numpy $oracle_want_np, xxhash $oracle_want_xx)" >&2
  rm -rf "$oracle_venv"
  python3 -m venv "$oracle_venv"
  "$oracle_venv/bin/pip" install --quiet --disable-pip-version-check -r "$oracle_here/requirements.txt"
fi
