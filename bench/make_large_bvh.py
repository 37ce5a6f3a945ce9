#!/usr/bin/python3
# SPDX-License-Identifier: MIT
# Writes the benchmarks' large BVH: a BVH's motion rows repeated COPIES times under its own
# hierarchy, with Frames: updated. The default input, CMU 01_01 (cgspeed, 2 MB) x 27, is 56 MB:
# the size of the "55 MB file" the issues measure with (CMU 01_03 x 16, which the shared data
# does not hold). The motion jumps back to its first frame at every copy, as a file of
# concatenated takes does; nothing in a parser or writer depends on continuity.
#   bench/make_large_bvh.py OUT.bvh [COPIES [SOURCE.bvh]]
import os
import sys


def main():
    if len(sys.argv) < 2:
        sys.exit("usage: make_large_bvh.py OUT.bvh [COPIES [SOURCE.bvh]]")
    out = sys.argv[1]
    copies = int(sys.argv[2]) if len(sys.argv) > 2 else 27
    here = os.path.dirname(os.path.abspath(__file__))
    source = sys.argv[3] if len(sys.argv) > 3 else os.path.join(here, "..", "..", "shared", "data", "bvh", "cmu_cgspeed", "01_01.bvh")
    with open(source, "rb") as f:
        lines = f.read().split(b"\n")
    motion = next(i for i, l in enumerate(lines) if l.strip() == b"MOTION")
    frames = lines[motion + 1]
    if not frames.strip().startswith(b"Frames:") or not lines[motion + 2].strip().startswith(b"Frame Time:"):
        sys.exit("%s:%d: expected Frames: and Frame Time: after MOTION" % (source, motion + 2))
    rows = [l for l in lines[motion + 3:] if l.strip()]
    head = lines[:motion + 1] + [b"Frames: %d" % (len(rows) * copies), lines[motion + 2]]
    tmp = out + ".tmp"
    with open(tmp, "wb") as f:
        f.write(b"\n".join(head) + b"\n")
        block = b"\n".join(rows) + b"\n"
        for _ in range(copies):
            f.write(block)
    os.replace(tmp, out)
    print("%s: %d frames, %.1f MB" % (out, len(rows) * copies, os.path.getsize(out) / 1e6))


if __name__ == "__main__":
    main()
