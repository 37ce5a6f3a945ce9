#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""What the Python layer costs: mocapkit.read + Motion.fk on CMU 01_01 against the same work in
C++ (bench/python_bench.cpp, BM_ReadAndFk), measured in one run on this machine; and whether the
GIL is released: two threads skinning at once against one alone.

    bench/python_overhead.py [BUILD_DIR]      (default: build)

Prints the median of 20 Python runs, the C++ time (Google Benchmark, mean over >= 1 s) and the
difference; then the medians of 5 single and 5 two-thread skinning runs (the MakeHuman body
driven by CMU 01_01 retargeted onto it, one kernel thread per call). Needs a build with
MOCAP_BUILD_PYTHON and MOCAP_BUILD_BENCHMARKS.
"""

import json
import os
import pathlib
import statistics
import subprocess
import sys
import threading
import time
import warnings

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

warnings.simplefilter("ignore", mocapkit.MocapWarning)
body = mocapkit.read_mesh(shared / "data" / "body_models" / "makehuman")
motion = mocapkit.retarget(mocapkit.read(bvh, units="auto"), body)


def skin_once():
    mocapkit.skin(motion, body, threads=1)


def timed(run):
    start = time.perf_counter()
    run()
    return time.perf_counter() - start


def two_at_once():
    threads = [threading.Thread(target=skin_once) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()


one = statistics.median(timed(skin_once) for _ in range(5))
two = statistics.median(timed(two_at_once) for _ in range(5))
vertices = motion.frame_count * body.vertex_count
print(f"skin, {motion.frame_count} frames x {body.vertex_count} vertices, one kernel thread per call:")
print(f"  one call alone:          {one * 1e3:8.1f} ms ({vertices / one / 1e6:.1f} M vertices/s)")
print(f"  two calls on 2 threads:  {two * 1e3:8.1f} ms ({two / one:.2f}x the time of one; 2x if the GIL were held)")
