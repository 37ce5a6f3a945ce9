#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A real Slurm farm of one node: munged, slurmctld and slurmd on localhost, configured in a
# temporary folder, run scripts/slurm-array.sh as an array job of 3 shards over a job of shared
# BVH and ASF/AMC files. Passes when every shard exits 0, every output exists and equals, byte for
# byte, the output of a local `mocap batch JOB.json -j 2` of the same job, and the shards' logs
# together equal the local log as a set of tasks (every field but the excluded ones, below);
# then one shard alone, resubmitted after one of its outputs was lost, runs only that task again.
# Every daemon is stopped and the folder removed on any exit.
#
# Exit status: 0 pass, 1 fail, 77 skip (Slurm or munge not installed, or no shared data: ctest's
# SKIP_RETURN_CODE).
# Environment: MOCAP (the CLI, default: mocap on PATH), MOCAP_SHARED_DIR (default: ctest's
# MOCAP_SHARED_DIR_DEFAULT, else ../shared from the repository root), MOCAP_SLURM_TIMEOUT_S
# (seconds the local batch and the array job may take each, default 180).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
mocap="${MOCAP:-mocap}"
shared="${MOCAP_SHARED_DIR:-${MOCAP_SHARED_DIR_DEFAULT:-$here/../shared}}"
job_timeout_s="${MOCAP_SLURM_TIMEOUT_S:-180}"
shards=3
# Log fields that differ between two runs of the same task: its wall time. (The log has no host
# or date field.) Every other field must be equal.
excluded_fields="time_s"

say() { echo "slurm_test: $*"; }
fail() {
  echo "slurm_test: FAIL: $*" >&2
  exit 1
}
skip() {
  echo "slurm_test: SKIP: $*" >&2
  exit 77
}

for tool in slurmctld slurmd sbatch sinfo scontrol scancel munged munge; do
  command -v "$tool" >/dev/null 2>&1 || skip "$tool is not installed (scripts/install-deps.sh installs Slurm and munge)"
done
command -v python3 >/dev/null 2>&1 || skip "python3 is not installed (scripts/install-deps.sh installs it)"
[ -d "$shared/data/bvh" ] || skip "no shared data at $shared/data (set MOCAP_SHARED_DIR)"
command -v "$mocap" >/dev/null 2>&1 || fail "the mocap CLI '$mocap' is not found (set MOCAP)"
mocap="$(command -v "$mocap")"

# Run from inside another Slurm job or with sbatch defaults set, these would reach this cluster.
while read -r name; do unset "$name"; done < <(compgen -v | grep -E '^(SLURM|SBATCH|SALLOC|SRUN)_' || true)

tmp="$(mktemp -d "${TMPDIR:-/tmp}/mocap-slurm.XXXXXX")"
export SLURM_CONF="$tmp/etc/slurm.conf"
# munged, the Slurm daemons and sbatch are started with this variable, and the job steps and the
# job's processes inherit it: it finds every process of this test's cluster and no other.
tag="MOCAP_SLURM_TEST=$tmp"
any_alive() {
  for pid; do kill -0 "$pid" 2>/dev/null && return 0; done
  return 1
}
# On any exit: cancel the job, stop every process of the cluster (munged too), remove the folder.
cleanup() {
  local status=$?
  trap - EXIT
  # sbatch --parsable prints the job's id as soon as it is submitted.
  job_id="${job_id:-$(cut -d';' -f1 "$tmp/farm/sbatch.out" 2>/dev/null || true)}"
  if [ -n "$job_id" ]; then scancel "$job_id" >/dev/null 2>&1 || true; fi
  local pids=()
  for pid in $(grep -lzxF "$tag" /proc/[0-9]*/environ 2>/dev/null | cut -d/ -f3); do pids+=("$pid"); done
  if [ ${#pids[@]} -gt 0 ]; then
    kill "${pids[@]}" 2>/dev/null || true
    for _ in $(seq 50); do
      any_alive "${pids[@]}" || break
      sleep 0.1
    done
    kill -9 "${pids[@]}" 2>/dev/null || true
  fi
  if [ "$status" -ne 0 ] && [ "$status" -ne 77 ]; then
    for log in "$tmp"/log/* "$tmp"/farm/slurm-*.out; do
      if [ -f "$log" ]; then echo "--- $log (last 20 lines)" && tail -n 20 "$log"; fi >&2
    done
  fi
  rm -rf "$tmp"
  exit "$status"
}
trap cleanup EXIT
trap 'fail "interrupted by a signal"' INT TERM HUP

mkdir -p "$tmp"/{etc,munge,state,spool,log,run,local,farm}
chmod 711 "$tmp/munge"  # munged: clients need to reach the socket; the key stays 0400

# Two TCP ports free now on localhost, for slurmctld and slurmd.
read -r ctld_port slurmd_port < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*(x.getsockname()[1] for x in s))')

started=$SECONDS
say "munged on $tmp/munge/socket"
sock="$tmp/munge/socket"
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
env "$tag" munged --foreground --force --socket="$sock" --key-file="$tmp/munge/munge.key" \
  --pid-file="$tmp/run/munged.pid" --log-file="$tmp/log/munged.log" --seed-file="$tmp/munge/seed" \
  >"$tmp/log/munged.out" 2>&1 &
munged_pid=$!
for _ in $(seq 100); do
  munge -n -S "$sock" >/dev/null 2>&1 && break
  kill -0 "$munged_pid" 2>/dev/null || fail "munged exited: $(cat "$tmp/log/munged.out")"
  sleep 0.1
done
munge -n -S "$sock" >/dev/null || fail "munged does not answer on $sock"

# No cgroups, no accounting: processes tracked through /proc, tasks unconfined. Both daemons
# run as the current user (slurmd then starts only that user's jobs), so root is not needed.
cat >"$SLURM_CONF" <<EOF
ClusterName=mocaptest
SlurmctldHost=localhost
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=$(id -un)
SlurmdUser=$(id -un)
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/run/slurmctld.pid
SlurmdPidFile=$tmp/run/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$(nproc)
PartitionName=test Nodes=localhost Default=YES MaxTime=30 State=UP
EOF

say "slurmctld on port $ctld_port, slurmd on port $slurmd_port"
env "$tag" slurmctld -D -i -f "$SLURM_CONF" >"$tmp/log/slurmctld.out" 2>&1 &
daemon_pids=($!)
env "$tag" slurmd -D -N localhost -f "$SLURM_CONF" >"$tmp/log/slurmd.out" 2>&1 &
daemon_pids+=($!)
state=""
for _ in $(seq 120); do
  state="$(sinfo -h -n localhost -o %t 2>/dev/null || true)"
  [ "$state" = idle ] && break
  for pid in "${daemon_pids[@]}"; do kill -0 "$pid" 2>/dev/null || fail "a Slurm daemon exited"; done
  sleep 0.5
done
[ "$state" = idle ] || fail "node localhost is '${state:-not known}', not idle, after 60 s"
say "node idle after $((SECONDS - started)) s"

# The job: a handful of the shared BVH files and one ASF/AMC motion to glTF binary, one task
# with an option; inputs by absolute path, outputs relative to the job's folder. The same job
# file runs locally in local/ and on the farm in farm/.
python3 - "$shared/data" "$tmp/local/job.json" "$tmp/farm/job.json" <<'EOF'
import json, sys
data = sys.argv[1]
tasks = []
for name in ["pybvh/rotation_first_root", "xia_style/rest", "fairmotion/sinusoidal",
             "bandai_namco/dataset-2_wave-left-hand_active_011", "makehuman/walk1", "pybvh/bvh_test2"]:
    tasks.append({"command": "convert", "input": f"{data}/bvh/{name}.bvh",
                  "output": "out/" + name.replace("/", "_") + ".glb"})
tasks[-1]["options"] = ["--fps", "30"]
asf, amc = f"{data}/asf_amc/cmu/backflip.asf", f"{data}/asf_amc/cmu/backflip.amc"
tasks.append({"args": ["convert", amc, "out/cmu_backflip.glb", "--skeleton", asf],
              "inputs": [amc, asf], "outputs": ["out/cmu_backflip.glb"]})
for path in sys.argv[2:]:
    with open(path, "w") as f:
        json.dump({"tasks": tasks}, f, indent=1)
EOF
task_count="$(python3 -c 'import json, sys; print(len(json.load(open(sys.argv[1]))["tasks"]))' "$tmp/local/job.json")"

say "local run: mocap batch job.json -j 2"
local_started=$SECONDS
# The long commands run in the background, waited for: bash runs a trap only when the foreground
# command ends but interrupts `wait` at once, so a signal stops the test without waiting for the
# array job. They carry the tag, so the cleanup stops them too.
env "$tag" timeout "$job_timeout_s" "$mocap" batch "$tmp/local/job.json" -j 2 --log "$tmp/local/log.jsonl" &
wait $! || fail "the local batch exited $? (124: not done within $job_timeout_s s)"
say "local run took $((SECONDS - local_started)) s"

# Submits scripts/slurm-array.sh of farm/job.json as the array $1, with the environment
# assignments that follow, and waits for it; returns sbatch --wait's status (the worst array
# task's) and sets job_id.
submit() {
  local array=$1 status=0
  shift
  env "$tag" MOCAP="$mocap" "$@" timeout "$job_timeout_s" sbatch --wait --parsable --chdir="$tmp/farm" \
    --array="$array" --output="$tmp/farm/slurm-%A_%a.out" "$here/scripts/slurm-array.sh" \
    "$tmp/farm/job.json" "$tmp/farm/logs" >"$tmp/farm/sbatch.out" 2>"$tmp/farm/sbatch.err" &
  wait $! || status=$?
  job_id="$(head -n 1 "$tmp/farm/sbatch.out" | cut -d';' -f1)"
  [ "$status" -ne 124 ] || fail "the array job ${job_id:-?} did not finish within $job_timeout_s s"
  return "$status"
}

say "farm run: sbatch --array=0-$((shards - 1)) scripts/slurm-array.sh"
farm_started=$SECONDS
status=0
submit "0-$((shards - 1))" || status=$?
[ "$status" -eq 0 ] || fail "sbatch --wait exited $status (the worst shard's status): $(cat "$tmp/farm/sbatch.err")"
say "array job $job_id took $((SECONDS - farm_started)) s"

# Slurm's own account of the shards: each array task completed with exit code 0.
scontrol -o show job "$job_id" >"$tmp/farm/jobs.txt" || fail "scontrol show job $job_id failed"
for ((i = 0; i < shards; ++i)); do
  line="$(grep -E "(^| )ArrayTaskId=$i( |$)" "$tmp/farm/jobs.txt" || true)"
  [ -n "$line" ] || fail "Slurm does not know array task $i of job $job_id"
  [[ "$line" == *" JobState=COMPLETED "* && "$line" == *" ExitCode=0:0 "* ]] ||
    fail "array task $i: $(grep -oE 'JobState=[^ ]+|ExitCode=[^ ]+' <<<"$line" | tr '\n' ' ')"
done

python3 - "$tmp" "$shards" "$task_count" "$excluded_fields" <<'EOF' || fail "the farm's logs differ from the local run's"
import json, sys
tmp, shards, task_count, excluded = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4].split()

def lines(path):
    out = []
    with open(path) as f:
        for text in f:
            entry = json.loads(text)
            for field in excluded:
                assert field in entry, f"{path}: a line has no {field}: {text}"
                del entry[field]
            out.append(entry)
    return out

local = lines(f"{tmp}/local/log.jsonl")
farm = []
for i in range(shards):
    shard = lines(f"{tmp}/farm/logs/shard-{i}.jsonl")
    tasks = sorted(e["task"] for e in shard)
    expected = list(range(i, task_count, shards))
    if tasks != expected:
        sys.exit(f"shard {i} ran tasks {tasks}, expected {expected}")
    farm += shard
for name, log in (("local", local), ("farm", farm)):
    bad = [e["task"] for e in log if e["status"] != 0 or e["skipped"]]
    if len(log) != task_count or bad:
        sys.exit(f"{name} log: {len(log)} lines for {task_count} tasks; failed or skipped: {bad}")
key = lambda e: json.dumps(e, sort_keys=True)
local_set, farm_set = sorted(map(key, local)), sorted(map(key, farm))
if local_set != farm_set:
    for line in sorted(set(local_set) - set(farm_set)): print("local only:", line, file=sys.stderr)
    for line in sorted(set(farm_set) - set(local_set)): print("farm only: ", line, file=sys.stderr)
    sys.exit(1)
print(f"slurm_test: logs equal: {task_count} tasks, fields compared: "
      + ", ".join(sorted(local[0])) + "; excluded: " + ", ".join(excluded))
EOF

outputs=0
while read -r out; do
  [ -s "$tmp/local/$out" ] || fail "the local run did not write $out"
  [ -f "$tmp/farm/$out" ] || fail "the farm did not write $out"
  cmp "$tmp/local/$out" "$tmp/farm/$out" || fail "$out differs between the farm and the local run"
  outputs=$((outputs + 1))
done < <(python3 -c '
import json, sys
for t in json.load(open(sys.argv[1]))["tasks"]:
    print("\n".join(t["outputs"]) if "outputs" in t else t["output"])' "$tmp/local/job.json")
[ "$outputs" -ge "$task_count" ] || fail "only $outputs outputs compared for $task_count tasks"

# Resuming one shard, as the README says: shard 1 alone after one of its outputs was lost runs
# that task again and skips the other it logged as done. Without MOCAP_SHARDS the script must
# refuse the array 1, which is not 0-(N-1).
say "resume: shard 1 alone (sbatch --array=1, MOCAP_SHARDS=$shards) after the loss of task 1's output"
lost="$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["tasks"][1]["output"])' "$tmp/farm/job.json")"
rm "$tmp/farm/$lost"
status=0
submit 1 || status=$?
[ "$status" -eq 2 ] || fail "sbatch --array=1 without MOCAP_SHARDS exited $status, not 2 (refused)"
grep -q 'not 0-(N-1): set MOCAP_SHARDS=N' "$tmp/farm/slurm-${job_id}_1.out" ||
  fail "slurm-array.sh did not say why it refused --array=1: $(cat "$tmp/farm/slurm-${job_id}_1.out")"
logged="$(wc -l <"$tmp/farm/logs/shard-1.jsonl")"
status=0
submit 1 MOCAP_SHARDS="$shards" || status=$?
[ "$status" -eq 0 ] || fail "the resumed shard 1 exited $status"
cmp "$tmp/local/$lost" "$tmp/farm/$lost" || fail "the resumed $lost differs from the local run's"
python3 - "$tmp/farm/logs/shard-1.jsonl" "$logged" "$task_count" "$shards" <<'EOF' || fail "the resumed shard's log is wrong"
import json, sys
path, logged, task_count, shards = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
with open(path) as f:
    new = [json.loads(line) for line in f][logged:]
got = sorted((e["task"], e["skipped"], e["status"]) for e in new)
expected = [(k, k != 1, 0) for k in range(1, task_count, shards)]
if got != expected:
    sys.exit(f"{path}: new lines (task, skipped, status) {got}, expected {expected}")
EOF
say "PASS: $shards shards of $task_count tasks on Slurm; $outputs outputs equal the local run byte for byte;" \
  "one shard resumed ($((SECONDS - started)) s in all)"
