#!/usr/bin/python3
# SPDX-License-Identifier: MIT
# Writes the benchmarks' large AMC: an AMC's frames repeated COPIES times under its own header,
# numbered 1, 2, 3, ... throughout (so that no AMC305 warning is reported per copy). The default
# input, CMU 01_01 (2.2 MB, 2751 frames) x 23, is 51 MB (63273 frames); it pairs with CMU's 01.asf. The
# source's line endings (CRLF for CMU) are kept. As with make_large_bvh.py, the motion jumps
# back to its first frame at every copy.
#   bench/make_large_amc.py OUT.amc [COPIES [SOURCE.amc]]
import os
import sys


def main():
    if len(sys.argv) < 2:
        sys.exit("usage: make_large_amc.py OUT.amc [COPIES [SOURCE.amc]]")
    out = sys.argv[1]
    copies = int(sys.argv[2]) if len(sys.argv) > 2 else 23
    here = os.path.dirname(os.path.abspath(__file__))
    source = sys.argv[3] if len(sys.argv) > 3 else os.path.join(here, "..", "..", "shared", "data", "asf_amc", "cmu", "01_01.amc")
    with open(source, "rb") as f:
        lines = f.read().split(b"\n")
    first = next((i for i, l in enumerate(lines) if l.strip().isdigit()), None)
    if first is None:
        sys.exit("%s: no frame number line" % source)
    # Each frame: its bone lines, without the number line.
    frames = []
    for l in lines[first:]:
        if l.strip().isdigit():
            frames.append([])
        elif l.strip():
            frames[-1].append(l)
    cr = b"\r" if lines[first].endswith(b"\r") else b""
    tmp = out + ".tmp"
    label = 0
    with open(tmp, "wb") as f:
        f.write(b"\n".join(lines[:first]) + b"\n")
        for _ in range(copies):
            for bones in frames:
                label += 1
                f.write(b"%d%s\n" % (label, cr) + b"\n".join(bones) + b"\n")
    os.replace(tmp, out)
    print("%s: %d frames, %.1f MB" % (out, label, os.path.getsize(out) / 1e6))


if __name__ == "__main__":
    main()
