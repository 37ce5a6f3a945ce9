#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# `mocap batch` on every shared BVH and ASF/AMC file converted to .glb: the sum of the single
# conversions (one `mocap convert` process each, one after another) against the batch's wall
# time at -j 1 and at -j N (default: the cores), medians of RUNS runs (default 3); then every
# output of the last batch through the Khronos glTF-Validator (0 errors, 0 warnings required)
# and its log checked complete (one successful line per task), and a kill midway: SIGKILL
# of the batch after half the -j 1 time, a restart with the same log, no partial file, only the
# missing tasks run. Prints a markdown table and exits non-zero when a check fails.
# Builds nothing. Not part of ctest or CI.
#   bench/batch_speedup.sh [--mocap BIN] [--runs N] [--jobs N] [--work DIR]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
here="$PWD"

mocap=build/bin/mocap
runs=3
jobs=$(nproc)
work=""
while [ $# -gt 0 ]; do
  case "$1" in
    --mocap) mocap="$2"; shift 2 ;;
    --runs) runs="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    -h|--help) sed -n '3,11p' "$0"; exit 0 ;;
    *) echo "batch_speedup.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
mocap="$(cd "$(dirname "$mocap")" && pwd)/$(basename "$mocap")"
[ -x "$mocap" ] || { echo "batch_speedup.sh: no mocap binary at $mocap (--mocap BIN)" >&2; exit 2; }
shared="$(cd "${MOCAP_SHARED_DIR:-../shared}" 2>/dev/null && pwd || true)"
[ -d "$shared/data" ] || { echo "batch_speedup.sh: no shared data (MOCAP_SHARED_DIR)" >&2; exit 2; }
if [ -z "$work" ]; then
  work="$(mktemp -d)"
  trap 'rm -rf "$work"' EXIT
fi
mkdir -p "$work"

# The job: every .bvh, and every .amc with the .asf of its folder whose name starts its own
# (CMU: 01.asf for 01_01.amc), or the folder's only .asf.
/usr/bin/python3 - "$shared/data" "$work/job.json" <<'PY'
import json, os, sys
data, out = sys.argv[1], sys.argv[2]
tasks = []
for root, _, files in sorted(os.walk(data)):
    for name in sorted(files):
        path = os.path.join(root, name)
        stem, ext = os.path.splitext(name)
        rel = os.path.relpath(path, data).replace(os.sep, "_")
        if ext.lower() == ".bvh":
            tasks.append({"command": "convert", "input": path, "output": "out/" + os.path.splitext(rel)[0] + ".glb"})
        elif ext.lower() == ".amc":
            asfs = sorted(f for f in files if f.lower().endswith(".asf"))
            match = [f for f in asfs if stem.startswith(os.path.splitext(f)[0])] or (asfs if len(asfs) == 1 else [])
            if not match:
                continue
            asf = os.path.join(root, match[0])
            tasks.append({"args": ["convert", path, "out/" + os.path.splitext(rel)[0] + ".glb", "--skeleton", asf],
                          "inputs": [path, asf], "outputs": ["out/" + os.path.splitext(rel)[0] + ".glb"]})
json.dump({"tasks": tasks}, open(out, "w"), indent=1)
print(len(tasks))
PY
count=$(/usr/bin/python3 -c 'import json,sys; print(len(json.load(open(sys.argv[1]))["tasks"]))' "$work/job.json")
echo "batch_speedup: $count conversions to .glb, $runs runs each, -j 1 and -j $jobs" >&2

now() { echo "${EPOCHREALTIME/,/.}"; }
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}'; }

# The single conversions, one process each, one after another.
singles=()
for ((r = 0; r < runs; r++)); do
  rm -rf "$work/single"
  mkdir -p "$work/single/out"
  t0=$(now)
  /usr/bin/python3 - "$work/job.json" "$mocap" "$work/single" <<'PY'
import json, subprocess, sys
job, mocap, base = sys.argv[1], sys.argv[2], sys.argv[3]
for t in json.load(open(job))["tasks"]:
    args = t["args"] if "args" in t else ["convert", t["input"], t["output"]]
    subprocess.run([mocap, "-q"] + args, cwd=base, check=True, stderr=subprocess.DEVNULL)
PY
  t1=$(now)
  singles+=("$(echo "$t1 - $t0" | bc -l)")
done
# The per-process sum is timed by a Python loop: its own start-up (about 20 ms, once) is included.

run_batch() {  # jobs dir -> seconds
  rm -rf "$2"
  mkdir -p "$2"
  cp "$work/job.json" "$2/job.json"
  local t0 t1
  t0=$(now)
  "$mocap" -q batch "$2/job.json" -j "$1" --log "$2/log.jsonl" > /dev/null
  t1=$(now)
  echo "$t1 - $t0" | bc -l
}
one=()
many=()
for ((r = 0; r < runs; r++)); do
  one+=("$(run_batch 1 "$work/j1")")
  many+=("$(run_batch "$jobs" "$work/jn")")
done
s=$(median "${singles[@]}")
b1=$(median "${one[@]}")
bn=$(median "${many[@]}")
echo "| run | wall time (median of $runs) |"
echo "| --- | --- |"
printf '| single conversions, one process each, summed | %.3f s |\n' "$s"
printf '| mocap batch -j 1 | %.3f s (%.2fx the sum) |\n' "$b1" "$(echo "$s / $b1" | bc -l)"
printf '| mocap batch -j %s | %.3f s (%.2fx the sum, %.2fx -j 1) |\n' "$jobs" "$bn" "$(echo "$s / $bn" | bc -l)" "$(echo "$b1 / $bn" | bc -l)"

status=0
# Every output validator-clean; the log complete.
bad=0
for f in "$work/jn/out"/*.glb; do
  line=$(node "$here/scripts/gltf_validate.mjs" "$f")
  errors=$(echo "$line" | /usr/bin/python3 -c 'import json,sys; j=json.load(sys.stdin); print(j["numErrors"] + j["numWarnings"])')
  if [ "$errors" != 0 ]; then echo "batch_speedup: $f: $line" >&2; bad=$((bad + 1)); fi
done
outputs=$(ls "$work/jn/out"/*.glb | wc -l)
logged=$(/usr/bin/python3 -c 'import json,sys; print(len({j["task"] for j in map(json.loads, open(sys.argv[1])) if j["status"] == 0}))' "$work/jn/log.jsonl")
echo "outputs: $outputs of $count; validator errors or warnings in $bad; successful log lines: $logged of $count"
[ "$outputs" = "$count" ] && [ "$bad" = 0 ] && [ "$logged" = "$count" ] || status=1

# Killed midway (SIGKILL: no clean-up of its own), then restarted with the same log.
rm -rf "$work/kill"
mkdir -p "$work/kill"
cp "$work/job.json" "$work/kill/job.json"
"$mocap" -q batch "$work/kill/job.json" -j 1 --log "$work/kill/log.jsonl" > /dev/null 2>&1 &
pid=$!
sleep "$(echo "$b1 / 2" | bc -l)"
kill -KILL "$pid" 2> /dev/null || true
wait "$pid" 2> /dev/null || true
pkill -KILL -P "$pid" 2> /dev/null || true  # the task it was running, if still there
sleep 0.2
done_before=$(ls "$work/kill/out"/*.glb 2> /dev/null | wc -l)
"$mocap" -q batch "$work/kill/job.json" -j "$jobs" --log "$work/kill/log.jsonl" > /dev/null
ran=$(/usr/bin/python3 -c '
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
print(sum(1 for j in lines[-int(sys.argv[2]):] if not j["skipped"]))' "$work/kill/log.jsonl" "$count")
partial=$(find "$work/kill" -name '*.mocap-tmp.*' -o -name '.mocap-commit.*' | wc -l)
different=0
for f in "$work/jn/out"/*.glb; do cmp -s "$f" "$work/kill/out/$(basename "$f")" || different=$((different + 1)); done
echo "kill: $done_before of $count outputs existed after SIGKILL; the restart ran $ran, skipped $((count - ran)); temporaries left: $partial; outputs differing from the uninterrupted batch: $different"
[ "$partial" = 0 ] && [ "$different" = 0 ] && [ "$ran" -le $((count - done_before + 1)) ] || status=1
exit "$status"
