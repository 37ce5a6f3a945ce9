#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""What the Python layer costs: mocapkit.read + Motion.fk on CMU 01_01 against the same work in
C++ (bench/python_bench.cpp, BM_ReadAndFk), measured in one run on this machine.

    bench/python_overhead.py [BUILD_DIR]      (default: build)

Prints the median of 20 Python runs, the C++ time (Google Benchmark, mean over >= 1 s) and the
difference. Needs a build with MOCAP_BUILD_PYTHON and MOCAP_BUILD_BENCHMARKS.
"""

import json
import os
import pathlib
import statistics
import subprocess
import sys
import time

root = pathlib.Path(__file__).resolve().parents[1]
build = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else root / "build").resolve()
shared = pathlib.Path(os.environ.get("MOCAP_SHARED_DIR") or root.parent / "shared")
bvh = shared / "data" / "bvh" / "cmu_cgspeed" / "01_01.bvh"
sys.path.insert(0, str(build / "python"))
import mocapkit  # noqa: E402

runs = []
for _ in range(21):
    start = time.perf_counter()
    positions = mocapkit.read(bvh).fk()
    runs.append(time.perf_counter() - start)
python_ms = statistics.median(runs[1:]) * 1e3

out = subprocess.run([str(build / "bench" / "mocap_bench_python"), "--benchmark_format=json"],
                     check=True, capture_output=True, text=True).stdout
cpp_ms = json.loads(out)["benchmarks"][0]["real_time"]
print(f"CMU 01_01.bvh ({positions.shape[0]} frames x {positions.shape[1]} joints): read + fk")
print(f"  Python (mocapkit, median of 20): {python_ms:8.2f} ms")
print(f"  C++ (BM_ReadAndFk):              {cpp_ms:8.2f} ms")
print(f"  Python overhead:                 {python_ms - cpp_ms:8.2f} ms ({python_ms / cpp_ms:.3f}x)")
