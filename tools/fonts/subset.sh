#!/usr/bin/env bash
# Rebuilds src/report/fonts/DejaVuSans-subset.ttf: DejaVu Sans (Debian's fonts-dejavu-core) cut
# to printable ASCII, Latin-1 and the few symbols the report's figures use, so the PNG figures
# have real text without embedding the whole 750 KB font. Needs fonttools (pip) — a tool of the
# repository, not of the product.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=${1:-/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf}
venv=${TMPDIR:-/tmp}/seamark-fonttools
[ -x "$venv/bin/pyftsubset" ] || { python3 -m venv "$venv" && "$venv/bin/pip" install -q fonttools==4.61.1; }
"$venv/bin/pyftsubset" "$src" \
  --unicodes="U+0020-007E,U+00A0-00FF,U+2013,U+2014,U+2018,U+2019,U+201C,U+201D,U+2022,U+2026,U+2190-2193,U+2212,U+2264,U+2265,U+00B5,U+03C3,U+0394,U+00D7,U+00B0" \
  --layout-features='' --no-hinting --desubroutinize \
  --output-file="$here/../../src/report/fonts/DejaVuSans-subset.ttf"
echo "wrote src/report/fonts/DejaVuSans-subset.ttf"
