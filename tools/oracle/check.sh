#!/usr/bin/env bash
# Regenerate every golden file and compare it with the one in this checkout, so the fixtures cannot
# drift from OpenCV. Each CPU setting regenerates into a copy of the checkout (the checkout itself
# is not touched); tools/oracle/compare.py compares exactly what is exact and OpenCV's
# CPU-dependent floating-point outputs within measured bounds (tools/oracle/README.md, section
# "The golden check, and OpenCV across CPUs").
#
# Usage: tools/oracle/check.sh [--all] [--jobs N] [--keep] [--report DIR] [SETTING ...]
#   SETTING   one of the CPU settings below (default: native)
#   --all     every setting: proves the check passes on CPUs other than this one
#   --jobs N  settings regenerated at once (default: the number of cores, at most 2)
#   --keep    keep the regenerated copies (their paths are printed)
#   --report  write each setting's comparison statistics to DIR/SETTING.json
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
here="$top/tools/oracle"

# Each setting switches OpenCV's dispatch (OPENCV_CPU_DISABLE), IPP's code path (OPENCV_IPP) and
# OpenBLAS's kernel (OPENBLAS_CORETYPE; also numpy's) to what a CPU of that kind would run.
# Features this CPU lacks are already off (OpenCV warns that it cannot disable them).
declare -A SETTINGS=(
  [native]=""
  [avx2]="OPENCV_CPU_DISABLE=AVX512F,AVX512-SKX,AVX512-COMMON OPENCV_IPP=avx2 OPENBLAS_CORETYPE=Haswell"
  [sse42]="OPENCV_CPU_DISABLE=AVX,FP16,AVX2,FMA3,AVX512F,AVX512-SKX,AVX512-COMMON OPENCV_IPP=sse42 OPENBLAS_CORETYPE=Nehalem"
  [sse3]="OPENCV_CPU_DISABLE=SSSE3,SSE4.1,SSE4.2,POPCNT,AVX,FP16,AVX2,FMA3,AVX512F,AVX512-SKX,AVX512-COMMON OPENCV_IPP=sse42 OPENBLAS_CORETYPE=Prescott"
  [noipp]="OPENCV_IPP=disabled OPENBLAS_CORETYPE=Sandybridge"
)
ORDER=(native avx2 sse42 sse3 noipp)

jobs=$(nproc 2>/dev/null || echo 1)
[ "$jobs" -gt 2 ] && jobs=2
keep=0
report=""
chosen=()
while [ $# -gt 0 ]; do
  case "$1" in
    --all) chosen=("${ORDER[@]}") ;;
    --jobs) jobs=$2; shift ;;
    --keep) keep=1 ;;
    --report) report=$2; shift ;;
    -h|--help) sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *)
      if [ -z "${SETTINGS[$1]+set}" ]; then
        echo "check.sh: unknown CPU setting '$1' (settings: ${ORDER[*]})" >&2
        exit 2
      fi
      chosen+=("$1") ;;
  esac
  shift
done
[ ${#chosen[@]} -eq 0 ] && chosen=(native)

source "$here/venv.sh"
scratch=$(mktemp -d "${TMPDIR:-/tmp}/seamark-oracle-check.XXXXXX")
[ -n "$report" ] && mkdir -p "$report"
cleanup() { [ "$keep" = 1 ] || rm -rf "$scratch"; }
trap cleanup EXIT

# One setting: copy the checkout's files (tracked and untracked, not ignored), regenerate there
# with the setting's environment, compare with the checkout.
run_setting() {
  local name=$1 copy="$scratch/$1" start
  start=$(date +%s)
  mkdir -p "$copy"
  (cd "$top" && git ls-files -z --cached --others --exclude-standard \
     | tar --null --ignore-failed-read -T - -cf - 2>/dev/null) | tar -x -C "$copy"
  local flags=()
  [[ "${SETTINGS[$name]}" == *OPENCV_IPP=disabled* ]] && flags+=(--without-ipp)
  [ -n "$report" ] && flags+=(--json "$report/$name.json")
  if ! (cd "$copy/tools/oracle" && env ${SETTINGS[$name]} SEAMARK_ORACLE_SETTING="$name" \
          "$oracle_python" generate.py) >"$scratch/$name.log" 2>&1; then
    echo "[$name] regeneration FAILED; its log:" >&2
    cat "$scratch/$name.log" >&2
    return 1
  fi
  grep -E '^oracle: (OpenCV|WARNING)' "$scratch/$name.log" | sed "s/^/[$name] /" || true
  # What made the regenerated files (recorded, not compared).
  "$oracle_python" -c 'import json, sys; b = json.load(open(sys.argv[1]))["build"]
print("[%s] build: %s; OpenBLAS %s" % (sys.argv[2], b.get("ipp"), b.get("openblas_core")))' \
    "$copy/tests/fixtures/golden/refine_subpix.json" "$name" || true
  local status=0
  "$oracle_python" "$here/compare.py" "$top" "$copy" --label "$name" "${flags[@]}" || status=$?
  echo "[$name] ${SETTINGS[$name]:-(this CPU as it is)}: $(( $(date +%s) - start )) s"
  [ "$keep" = 1 ] && echo "[$name] regenerated copy kept in $copy"
  return $status
}

failed=()
pids=()
names=()
wait_one() {
  if ! wait "${pids[0]}"; then failed+=("${names[0]}"); fi
  pids=("${pids[@]:1}")
  names=("${names[@]:1}")
}
for name in "${chosen[@]}"; do
  [ ${#pids[@]} -ge "$jobs" ] && wait_one
  run_setting "$name" > "$scratch/$name.out" 2>&1 &
  pids+=($!)
  names+=("$name")
done
while [ ${#pids[@]} -gt 0 ]; do wait_one; done
for name in "${chosen[@]}"; do cat "$scratch/$name.out"; done

if [ ${#failed[@]} -gt 0 ]; then
  echo "oracle check FAILED under: ${failed[*]}" >&2
  exit 1
fi
echo "oracle check passed under: ${chosen[*]}"
