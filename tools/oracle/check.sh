#!/usr/bin/env bash
# Regenerate every golden file and fail if anything differs from what is committed, so the
# fixtures cannot drift from OpenCV.
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
"$top/tools/oracle/regen.sh"
cd "$top"
changes=$(git status --porcelain --untracked-files=all -- tests/fixtures dictionaries samples)
if [ -n "$changes" ]; then
  echo "oracle check FAILED: regenerating the goldens changed these files:" >&2
  echo "$changes" >&2
  git --no-pager diff --stat -- tests/fixtures dictionaries samples >&2 || true
  exit 1
fi
echo "oracle check: regenerated goldens are identical to the committed ones" >&2
