#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Whole-process BVH -> FBX against its peers, on CMU 01_01 and on the 56 MB file of
# bench/make_large_bvh.py: `mocap convert IN.bvh OUT.fbx`, `assimp export IN.bvh OUT.glb` (the
# nearest working peer) and, when `blender` is installed, Blender 3.4's FBX export after its BVH
# import (bench/blender_fbx_export.py; its export time alone is what is compared). Fastest of
# REPS runs (default 3; Blender once) with /usr/bin/time's peak memory. Not part of ctest or CI.
#   bench/fbx_peers.sh BUILD_DIR [REPS]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
build="${1:?usage: bench/fbx_peers.sh BUILD_DIR [REPS]}"
reps="${2:-3}"
shared="${MOCAP_SHARED_DIR:-../shared}"
work="$build/fbx_peers"
mkdir -p "$work"
[ -f "$work/large.bvh" ] || /usr/bin/python3 bench/make_large_bvh.py "$work/large.bvh" 27 "$shared/data/bvh/cmu_cgspeed/01_01.bvh"

# Fastest wall time of $reps runs of "$@" and the peak RSS of that run: "SECONDS MIB".
fastest() {
  local best="" best_kb=0
  for _ in $(seq "$reps"); do
    /usr/bin/time -f '%e %M' -o "$work/time.txt" "$@" > /dev/null 2>&1
    read -r s kb < "$work/time.txt"
    if [ -z "$best" ] || awk "BEGIN{exit !($s < $best)}"; then best=$s; best_kb=$kb; fi
  done
  echo "$best $((best_kb / 1024))"
}

printf '%-12s %-22s %10s %9s\n' input tool seconds peak_MiB
for name in 01_01 large; do
  if [ "$name" = 01_01 ]; then in="$shared/data/bvh/cmu_cgspeed/01_01.bvh"; else in="$work/large.bvh"; fi
  read -r s m <<< "$(fastest "$build/bin/mocap" convert "$in" "$work/$name.fbx")"
  printf '%-12s %-22s %10s %9s\n' "$name" "mocap convert .fbx" "$s" "$m"
  ours=$s
  read -r s m <<< "$(fastest assimp export "$in" "$work/$name.glb")"
  printf '%-12s %-22s %10s %9s   (%sx ours)\n' "$name" "assimp export .glb" "$s" "$m" "$(awk "BEGIN{printf \"%.1f\", $s / $ours}")"
  if command -v blender > /dev/null; then
    line=$(blender -b --factory-startup --python-exit-code 3 --python bench/blender_fbx_export.py -- "$in" "$work/${name}_blender.fbx" 2>/dev/null | grep '^{' || true)
    echo "$name blender: $line"
  fi
done
