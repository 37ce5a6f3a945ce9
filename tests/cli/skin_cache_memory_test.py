#!/usr/bin/python3
# SPDX-License-Identifier: MIT
# `mocap skin` to .pc2, .mdd, .exr (with its normals texture) and an OBJ sequence skins and writes
# frame by frame: its peak RSS on a motion of 8 N frames exceeds that on N frames by far less
# than holding the 7 N further frames would take (vertices x 7 N x 12 bytes per stream). The
# motion is CMU 01_01 retargeted onto the MakeHuman body (13,380 vertices), cut to N and 8 N
# frames; the vertex count is read from the PC2 header. Peak RSS comes from wait4, per run.
#   skin_cache_memory_test.py MOCAP SHARED_DIR
# Exit status: 0 pass, 1 fail, 77 skip (no shared data: ctest's SKIP_RETURN_CODE).
import os
import struct
import subprocess
import sys
import tempfile

# What the longer run may add, as a share of what holding its further frames would take. The
# motion itself grows with the frames too (its text, document and clip of the MakeHuman
# skeleton: 12 KB a frame measured, 8% of a frame of vertices), and the allocator's pages vary
# by a few MB.
ALLOWED_SHARE = 0.25


def run(args):
    """Runs `args`; returns its peak RSS in bytes, failing on a non-zero exit."""
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    stderr = proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        sys.exit("FAIL: %s exited %d: %s" % (" ".join(args), proc.returncode, stderr.decode(errors="replace")))
    return usage.ru_maxrss * 1024  # KiB on Linux


def cut_bvh(source, out, frames):
    with open(source, "rb") as f:
        lines = f.read().split(b"\n")
    motion = next(i for i, l in enumerate(lines) if l.strip() == b"MOTION")
    rows = [l for l in lines[motion + 3:] if l.strip()]
    if len(rows) < frames:
        sys.exit("FAIL: %s has %d frames, the test needs %d" % (source, len(rows), frames))
    with open(out, "wb") as f:
        f.write(b"\n".join(lines[:motion + 1] + [b"Frames: %d" % frames, lines[motion + 2]]) + b"\n")
        f.write(b"\n".join(rows[:frames]) + b"\n")


def main():
    mocap, shared = sys.argv[1], sys.argv[2]
    source = os.path.join(shared, "data", "bvh", "cmu_cgspeed", "01_01.bvh")
    makehuman = os.path.join(shared, "data", "body_models", "makehuman")
    if not os.path.exists(source) or not os.path.isdir(makehuman):
        print("skip: needs the shared data (%s and %s)" % (source, makehuman))
        return 77
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        cmu = os.path.join(tmp, "cmu.bvh")
        cut_bvh(source, cmu, 960)
        walk = os.path.join(tmp, "walk.bvh")
        run([mocap, "-q", "retarget", cmu, "-o", walk, "--to", os.path.join(makehuman, "default.mhskel")])
        # (output, options, N, streams): an OBJ frame is ~2 MB of text, so its sequences are short.
        cases = [("c.pc2", [], 60, 1), ("c.mdd", [], 60, 1), ("c.exr", ["--vat-normals"], 60, 2),
                 ("c.obj", [], 12, 2)]
        vertices = None
        for out, options, n, streams in cases:
            rss = []
            for frames in (n, 8 * n):
                motion = os.path.join(tmp, "walk_%d.bvh" % frames)
                cut_bvh(walk, motion, frames)
                folder = os.path.join(tmp, "out_%d" % frames)
                os.mkdir(folder)
                rss.append(run([mocap, "-q", "skin", motion, "--mesh", makehuman, "-o", os.path.join(folder, out)]
                               + options))
                if out == "c.pc2" and vertices is None:
                    with open(os.path.join(folder, out), "rb") as f:
                        vertices = struct.unpack("<i", f.read(32)[16:20])[0]
                subprocess.run(["rm", "-rf", folder], check=True)
            hold_all = vertices * 7 * n * 12 * streams
            grown = rss[1] - rss[0]
            verdict = "ok" if grown < ALLOWED_SHARE * hold_all else "FAIL"
            print("%s %s: %d frames %.1f MB, %d frames %.1f MB peak RSS: +%.1f MB (holding the frames: %.1f MB)" %
                  (verdict, out, n, rss[0] / 1e6, 8 * n, rss[1] / 1e6, grown / 1e6, hold_all / 1e6))
            if verdict != "ok":
                failures.append(out)
    if failures:
        print("FAIL: grows with the frame count: " + ", ".join(failures))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
