#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Whole-process speed, as a user times it: each row runs a `mocap` command and its Assimp peer
# (`assimp info` for reading, `assimp export -fglb2` for writing a .glb) RUNS times (default 5)
# in the same run, and prints a markdown table of the medians: wall time (process start-up
# included, bash's EPOCHREALTIME around the process) and peak RSS (/usr/bin/time's %M of the
# same runs), and the peer's time over ours. Assimp reads no ASF/AMC: those rows have no peer.
# The large BVH is bench/make_large_bvh.py's 56 MB file (CMU 01_01's rows x 27), written into
# WORK once, as is the large AMC, bench/make_large_amc.py's 51 MB file (CMU 01_01's frames x 23,
# renumbered; read with 01.asf). Builds nothing. Not part of ctest or CI.
#   bench/whole_process.sh [--mocap BIN] [--runs N] [--work DIR] [ROW ...]
# BIN defaults to build/bin/mocap; WORK to a temporary folder removed at the end; ROWs (default:
# all) are names of the first column: info-bvh validate-large info-large convert-bvh
# convert-large info-amc convert-amc info-large-amc validate-large-amc convert-large-amc info-glb
# convert-glb.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

mocap=build/bin/mocap
runs=5
work=""
rows=()
while [ $# -gt 0 ]; do
  case "$1" in
    --mocap) mocap="$2"; shift 2 ;;
    --runs) runs="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    -h|--help) sed -n '3,15p' "$0"; exit 0 ;;
    -*) echo "whole_process.sh: unknown option $1" >&2; exit 2 ;;
    *) rows+=("$1"); shift ;;
  esac
done
[ -x "$mocap" ] || { echo "whole_process.sh: no mocap binary at $mocap (--mocap BIN)" >&2; exit 2; }
command -v assimp > /dev/null || { echo "whole_process.sh: assimp (Debian assimp-utils) is not installed" >&2; exit 2; }
shared="${MOCAP_SHARED_DIR:-../shared}"
[ -d "$shared/data" ] || { echo "whole_process.sh: no shared data at $shared/data (MOCAP_SHARED_DIR)" >&2; exit 2; }
if [ -z "$work" ]; then
  work="$(mktemp -d)"
  trap 'rm -rf "$work"' EXIT
fi
mkdir -p "$work"

bvh="$shared/data/bvh/cmu_cgspeed/01_01.bvh"
asf="$shared/data/asf_amc/cmu/01.asf"
amc="$shared/data/asf_amc/cmu/01_01.amc"
glb="$shared/data/gltf/CesiumMan/CesiumMan.glb"
large="$work/large.bvh"
large_amc="$work/large.amc"

wanted() {
  [ ${#rows[@]} -eq 0 ] && return 0
  local r
  for r in "${rows[@]}"; do [ "$r" = "$1" ] && return 0; done
  return 1
}

# Median of RUNS runs of "$@" (output discarded; a failing run stops the script): "SECONDS KIB".
median_run() {
  local times=() kibs=() start end status
  for _ in $(seq "$runs"); do
    start=$EPOCHREALTIME
    status=0
    /usr/bin/time -f '%M' -o "$work/rss.txt" "$@" > /dev/null 2> "$work/stderr.txt" || status=$?
    end=$EPOCHREALTIME
    if [ "$status" -ne 0 ]; then
      echo "whole_process.sh: exit $status from: $*" >&2
      cat "$work/stderr.txt" >&2
      exit 1
    fi
    times+=("$(awk "BEGIN{printf \"%.4f\", $end - $start}")")
    kibs+=("$(tail -n 1 "$work/rss.txt")")
  done
  local mid=$(((runs + 1) / 2))
  echo "$(printf '%s\n' "${times[@]}" | sort -g | sed -n "${mid}p") $(printf '%s\n' "${kibs[@]}" | sort -g | sed -n "${mid}p")"
}

cell() { awk "BEGIN{printf \"%.3f s, %.0f MiB\", $1, $2 / 1024}"; }

# One table row: NAME, TASK text, then the mocap command, "--", and the peer command (none: no peer).
row() {
  local name="$1" task="$2"
  shift 2
  wanted "$name" || return 0
  local ours=() peer=()
  while [ $# -gt 0 ] && [ "$1" != "--" ]; do ours+=("$1"); shift; done
  [ $# -gt 0 ] && shift
  peer=("$@")
  read -r s kib < <(median_run "${ours[@]}")
  if [ ${#peer[@]} -eq 0 ]; then
    printf '| %s | %s | %s | - | - |\n' "$name" "$task" "$(cell "$s" "$kib")"
    return 0
  fi
  read -r ps pkib < <(median_run "${peer[@]}")
  printf '| %s | %s | %s | %s | %sx |\n' "$name" "$task" "$(cell "$s" "$kib")" "$(cell "$ps" "$pkib")" \
    "$(awk "BEGIN{printf \"%.1f\", $ps / $s}")"
}

if wanted validate-large || wanted info-large || wanted convert-large; then
  [ -f "$large" ] || /usr/bin/python3 bench/make_large_bvh.py "$large" 27 "$bvh" > /dev/null
fi
if wanted info-large-amc || wanted validate-large-amc || wanted convert-large-amc; then
  [ -f "$large_amc" ] || /usr/bin/python3 bench/make_large_amc.py "$large_amc" 23 "$amc" > /dev/null
fi

echo "$(nproc) cores, $runs runs each (the scale rows at least 15), medians; $("$mocap" --version 2>/dev/null | head -n 1); $(assimp version 2>/dev/null | grep -m 1 -i version || echo assimp)"
echo
echo "| row | task | mocap | peer | peer / mocap |"
echo "| --- | --- | --- | --- | --- |"
row info-bvh "\`info\` CMU 01_01.bvh (2 MB) vs \`assimp info\`" \
  "$mocap" info "$bvh" -- assimp info "$bvh"
row validate-large "\`validate\` 56 MB BVH vs \`assimp info\`" \
  "$mocap" validate "$large" -- assimp info "$large"
row info-large "\`info\` 56 MB BVH vs \`assimp info\`" \
  "$mocap" info "$large" -- assimp info "$large"
row convert-bvh "\`convert\` 01_01.bvh -> .glb vs \`assimp export -fglb2\`" \
  "$mocap" convert "$bvh" "$work/ours.glb" -- assimp export "$bvh" "$work/peer.glb" -fglb2
row convert-large "\`convert\` 56 MB BVH -> .glb vs \`assimp export -fglb2\`" \
  "$mocap" convert "$large" "$work/ours.glb" -- assimp export "$large" "$work/peer.glb" -fglb2
row info-amc "\`info\` CMU 01_01.amc (2.2 MB) with 01.asf (no peer)" \
  "$mocap" info "$amc" --skeleton "$asf"
row convert-amc "\`convert\` 01_01.amc -> .glb (no peer)" \
  "$mocap" convert "$amc" "$work/amc.glb" --skeleton "$asf"
row info-large-amc "\`info\` 51 MB AMC with 01.asf (no peer)" \
  "$mocap" info "$large_amc" --skeleton "$asf"
row validate-large-amc "\`validate\` 51 MB AMC with 01.asf (no peer)" \
  "$mocap" validate "$large_amc" --skeleton "$asf"
row convert-large-amc "\`convert\` 51 MB AMC -> .glb (no peer)" \
  "$mocap" convert "$large_amc" "$work/large_amc.glb" --skeleton "$asf"
row info-glb "\`info\` CesiumMan.glb vs \`assimp info\`" \
  "$mocap" info "$glb" -- assimp info "$glb"
row convert-glb "\`convert\` CesiumMan.glb -> .glb vs \`assimp export -fglb2\`" \
  "$mocap" convert "$glb" "$work/cesium.glb" -- assimp export "$glb" "$work/cesium_peer.glb" -fglb2

# Cost against size: medians of each size, and the cost of each further MB from one size to the
# next (the slope; a fixed cost such as the start-up or committing the output cancels out).
scale_row() {
  local name="$1" task="$2" what="$3"
  wanted "$name" || return 0
  local sizes=(4 16 64) cells=() mbs=() secs=() copies file s kib
  # At least 15 runs (median_run reads this `runs`): a slope is the difference of two medians a
  # few ms apart, and with 5 runs one slow run in three (the VM's fresh memory) moved the ratio
  # from 1.04 to 2.8.
  local runs=$((runs > 15 ? runs : 15))
  for copies in "${sizes[@]}"; do
    file="$work/scale_$copies.bvh"
    [ -f "$file" ] || /usr/bin/python3 bench/make_large_bvh.py "$file" "$copies" "$bvh" > /dev/null
    mbs+=("$(awk "BEGIN{print $(stat -c %s "$file") / 1e6}")")
    if [ "$what" = convert ]; then
      read -r s kib < <(median_run "$mocap" convert "$file" "$work/scale.glb")
    else
      read -r s kib < <(median_run "$mocap" validate "$file")
    fi
    secs+=("$s")
    cells+=("$(awk "BEGIN{printf \"%.0f MB: %.3f s, %.0f MiB\", ${mbs[-1]}, $s, $kib / 1024}")")
  done
  local low high
  low=$(awk "BEGIN{printf \"%.2f\", (${secs[1]} - ${secs[0]}) * 1000 / (${mbs[1]} - ${mbs[0]})}")
  high=$(awk "BEGIN{printf \"%.2f\", (${secs[2]} - ${secs[1]}) * 1000 / (${mbs[2]} - ${mbs[1]})}")
  printf '| %s | %s | %s | %s | %s | %s | %s | %.2f |\n' "$name" "$task" "${cells[0]}" "${cells[1]}" "${cells[2]}" \
    "$low" "$high" "$(awk "BEGIN{a = $low; b = $high; print (a > b ? a / b : b / a)}")"
}

if wanted scale-validate || wanted scale-convert; then
  echo
  echo "| row | task | 1x | 4x | 16x | ms per MB 1x -> 4x | ms per MB 4x -> 16x | ratio |"
  echo "| --- | --- | --- | --- | --- | --- | --- | --- |"
  scale_row scale-validate "\`validate\` CMU 01_01.bvh x 4, x 16, x 64" validate
  scale_row scale-convert "\`convert\` to .glb, same inputs" convert
fi
