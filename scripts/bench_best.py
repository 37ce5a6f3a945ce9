#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Run a Google Benchmark executable with repetitions and print, per benchmark, the fastest
repetition with its counters.

On a shared or virtual machine other tenants only ever add time, so the fastest of several
repetitions estimates the code's own speed best; Google Benchmark's own aggregates apply one
statistic to times and rates alike (a "min" row would pair the shortest time with the lowest
rate), hence this script. Usage:

    scripts/bench_best.py build/bench/mocap_bench_skin [--repetitions N] [--benchmark_filter=...]
"""
import argparse
import json
import subprocess
import sys


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("executable")
    parser.add_argument("--repetitions", type=int, default=10)
    args, extra = parser.parse_known_args()  # unknown flags go to the benchmark
    extra = [a for a in extra if a != "--"]
    cmd = [args.executable, f"--benchmark_repetitions={args.repetitions}", "--benchmark_format=json", *extra]
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        sys.stderr.write(run.stderr)
        return run.returncode
    report = json.loads(run.stdout)
    best = {}
    for b in report["benchmarks"]:
        if b.get("run_type") != "iteration":
            continue
        name = b["run_name"]
        if name not in best or b["real_time"] < best[name]["real_time"]:
            best[name] = b
    skip = {"name", "run_name", "run_type", "family_index", "per_family_instance_index", "repetitions",
            "repetition_index", "threads", "iterations", "real_time", "cpu_time", "time_unit", "aggregate_name"}
    ctx = report.get("context", {})
    print(f"# {args.executable}: fastest of {args.repetitions} repetitions; "
          f"{ctx.get('num_cpus', '?')} CPUs at {ctx.get('mhz_per_cpu', '?')} MHz")
    for name, b in best.items():
        counters = "  ".join(f"{k}={v:.4g}" for k, v in b.items() if k not in skip and isinstance(v, (int, float)))
        print(f"{name:60s} {b['real_time']:10.1f} {b['time_unit']}  {counters}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
