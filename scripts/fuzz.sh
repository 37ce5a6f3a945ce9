#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Builds the libFuzzer targets (fuzz/) with clang under AddressSanitizer + UBSan in build-fuzz
# and runs each for SECONDS (default 30) from seeds: the project's test inputs, the shared
# samples when present, and small generated caches, maps and MakeHuman triples. Exits non-zero
# when a target finds a crash, a leak, undefined behaviour, a round-trip mismatch or a timeout;
# reproducers go to build-fuzz/artifacts/. Each run appends one line per target to
# build-fuzz/summary.txt: executions, executions per second, edges covered of the edges
# instrumented in the target (its format library and the libraries under it), crashes.
#   scripts/fuzz.sh [SECONDS] [TARGET ...]     (targets: all when none is named)
# With MOCAP_FUZZ_JOBS=N up to N targets run at the same time.
# With MOCAP_FUZZ_RUNS=N each target instead runs N inputs from random seed 1: the same inputs
# every time for the same build and seeds (what CI uses, so a red run is reproducible).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
seconds="${1:-30}"
shift || true
shared="${MOCAP_SHARED_DIR:-../shared}"

# MOCAP_FUZZ_BUILD=DIR reuses a build folder already configured with MOCAP_BUILD_FUZZERS=ON
# (CI's sanitizer build): its fuzz targets are built there and nothing is configured again.
build="${MOCAP_FUZZ_BUILD:-build-fuzz}"
all_targets=(bvh asf_amc gltf cache ply makehuman makehuman_target joint_map vat_sidecar scape camera silhouette body_files bvh_round_trip asf_amc_round_trip gltf_round_trip)
if [ "$#" -gt 0 ]; then targets=("$@"); else targets=("${all_targets[@]}"); fi
scripts/install-deps.sh --fuzz
if [ -z "${MOCAP_FUZZ_BUILD:-}" ]; then
  cmake -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DMOCAP_BUILD_FUZZERS=ON -DMOCAP_SANITIZE=address,undefined \
    -DMOCAP_BUILD_TESTS=OFF -DMOCAP_BUILD_BENCHMARKS=OFF
fi
cmake --build "$build" --target "${targets[@]/#/mocap_fuzz_}"

corpus="$build/corpus"
rm -rf "$corpus"
mkdir -p "${all_targets[@]/#/$corpus/}" "$build/artifacts"
small() { find "$@" -type f -size -256k 2>/dev/null || true; }
for f in $(small tests/data/bvh tests/data/cli "$shared/data/bvh" | grep -i '\.bvh$'); do
  cp "$f" "$corpus/bvh/$(basename "$f")"
done
# ASF, NUL, AMC: the pairs in tests/data and the shared CMU pairs that are small.
for asf in $(small tests/data/asf_amc "$shared/data/asf_amc" | grep -i '\.asf$'); do
  base="${asf%.*}"
  cp "$asf" "$corpus/asf_amc/$(basename "$asf")"
  for amc in $(small "$(dirname "$asf")" | grep -i '\.amc$'); do
    case "$(basename "$amc")" in "$(basename "$base")"*)
      { cat "$asf"; printf '\0'; cat "$amc"; } > "$corpus/asf_amc/$(basename "$amc").pair" ;;
    esac
  done
done
for f in $(small "$shared/data/gltf" | grep -iE '\.(glb|gltf)$'); do
  cp "$f" "$corpus/gltf/$(basename "$f")"
done
# Caches: selector byte (0 PC2, 1 MDD, 2 OBJ) + a two-point, two-frame file.
python3 - "$corpus/cache" <<'PY'
import struct, sys, os
d = sys.argv[1]
pts = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0] * 2
pc2 = b"POINTCACHE2\0" + struct.pack("<iiffi", 1, 2, 0.0, 1.0, 2) + struct.pack("<12f", *pts)
mdd = struct.pack(">ii", 2, 2) + struct.pack(">2f", 0.0, 1.0 / 24) + struct.pack(">12f", *pts)
obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvt 0 0\nf 1/1/1 2/1/1 3/1/1\n"
for name, sel, body in (("a.pc2", 0, pc2), ("a.mdd", 1, mdd), ("a.obj", 2, obj)):
    with open(os.path.join(d, name), "wb") as f:
        f.write(bytes([sel]) + body)
PY

# PLY: the test suite's hostile files and a small mesh in each encoding (one property of each type).
cp tests/data/hostile/ply_*.ply "$corpus/ply/"
python3 - "$corpus/ply" <<'PY'
import os, struct, sys
props = ("property char a\nproperty uchar b\nproperty short c\nproperty ushort d\nproperty int e\n"
         "property uint f\nproperty float x\nproperty double y\nproperty float32 z\nproperty float nx\n"
         "property float ny\nproperty float nz\n")
def header(encoding):
    return ("ply\nformat %s 1.0\ncomment seed\nelement vertex 3\n%selement face 1\n"
            "property list uchar int vertex_indices\nend_header\n" % (encoding, props)).encode()
rows = [(-1, 2, -3, 4, -5, 6, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0), (1, 1, 1, 1, 1, 1, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0),
        (0, 0, 0, 0, 0, 0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)]
ascii = header("ascii") + b"".join((" ".join(map(str, r)) + "\n").encode() for r in rows) + b"3 0 1 2\n"
for name, order in (("le", "<"), ("be", ">")):
    body = b"".join(struct.pack(order + "bBhHiIfdffff", *r) for r in rows) + struct.pack(order + "B3i", 3, 0, 1, 2)
    with open(os.path.join(sys.argv[1], name + ".ply"), "wb") as f:
        f.write(header("binary_%s_endian" % ("little" if name == "le" else "big")) + body)
with open(os.path.join(sys.argv[1], "ascii.ply"), "wb") as f:
    f.write(ascii)
PY
# MakeHuman triples (base.obj NUL .mhskel NUL .mhw): the small hostile folders of the tests.
for dir in tests/data/hostile/mh_*/; do
  { cat "$dir/base.obj"; printf '\0'; cat "$dir/default.mhskel"; printf '\0'; cat "$dir/default_weights.mhw"; } \
    > "$corpus/makehuman/$(basename "$dir").triple"
done
# Targets: the shared ones under 64 KiB and a small one written here.
for f in $(find "$shared/data/body_models/makehuman/targets" -name '*.target' -size -64k 2>/dev/null | head -n 8); do
  cp "$f" "$corpus/makehuman_target/$(basename "$f")"
done
printf '# a target\n0 0.1 -.2 3e-3\n19157 0 0 1\n' > "$corpus/makehuman_target/small.target"
# Joint maps: a retarget map, a diff pair list and a nested one.
printf '%s' '{"source": {"hips": "Hips", "left_hand": null}, "target": {"hips": "mixamorig:Hips"}, "joints": {"Neck1": "Neck", "a/b~c": null}}' \
  > "$corpus/joint_map/retarget.json"
printf '%s' '{"Hips": "hip", "Spine": "abdomen"}' > "$corpus/joint_map/pairs.json"
printf '%s' '{"joint_map": {"LeftUpLeg": "lfemur"}}' > "$corpus/joint_map/nested.json"
# A VAT sidecar as WriteVat writes it (3 vertices, 2 frames), and one with offsets and normals.
printf '%s' '{"format": "mocapkit-vat", "version": 1, "vertex_count": 3, "frame_count": 2, "fps": 30, "width": 3, "height": 2, "rows_per_frame": 1, "content": "absolute", "pixel_type": "float", "bounds_min": [0, 0, 0], "bounds_max": [1, 1, 1], "positions_texture": "a.exr", "normals_texture": null, "times_s": [0, 0.0333]}' \
  > "$corpus/vat_sidecar/absolute.json"
printf '%s' '{"format": "mocapkit-vat", "version": 1, "vertex_count": 5000, "frame_count": 3, "fps": 24, "width": 4096, "height": 6, "rows_per_frame": 2, "content": "offset_from_rest", "pixel_type": "half", "normals_texture": "a_normals.exr"}' \
  > "$corpus/vat_sidecar/offsets.json"
# A .scape body model (layout in body/include/mocap/body/scape_file.h): one joint, one triangle,
# one part, Q = I, S = I plus one shape component.
python3 - "$corpus/scape" <<'PY'
import json, struct, sys, os
counts = {"vertices": 3, "triangles": 1, "parts": 1, "joints": 1, "shape_components": 1}
q = [0.0] * 63
for e in (0, 4, 8): q[7 * e + 6] = 1.0
s = [1.0 if e in (0, 4, 8) else 0.0 for e in range(9)]
arrays = [("template_positions", "<9d", [0, 0, 0, 1, 0, 0, 0, 1, 0]), ("triangles", "<3I", [0, 1, 2]),
          ("triangle_parts", "<I", [0]), ("pose_regression", "<63d", q), ("shape_mean", "<9d", s),
          ("shape_components", "<9d", [0.1] * 9), ("shape_variances", "<d", [1.0])]
joint = {"name": "root", "parent": -1, "translation": [0, 0, 0], "rotation": [0, 0, 0, 1], "scale": [1, 1, 1]}
coords = {"meters_per_unit": 0, "unit_origin": "unknown", "up": "+y", "forward": "+z", "handedness": "right",
          "axes_origin": "unknown"}
header = {"format": "mocap-scape", "version": 2, "counts": counts,
          "skeleton": {"coordinates": coords, "joints": [joint], "end_sites": []},
          "parts": [{"name": "body", "driving_joint": 0, "regression_joints": [0, -1]}], "arrays": {}}
room = 1024  # header bytes, padded with spaces, so the offsets below do not move it
at, blobs = 16 + room, b""
for name, fmt, values in arrays:
    blob = struct.pack(fmt, *values)
    header["arrays"][name] = {"type": "f64" if "d" in fmt else "u32", "offset": at + len(blobs), "length": len(blob)}
    blobs += blob
text = json.dumps(header).encode().ljust(room)
with open(os.path.join(sys.argv[1], "triangle.scape"), "wb") as f:
    f.write(b"MOCSCAPE" + struct.pack("<Q", room) + text + blobs)
PY
# Cameras (body/include/mocap/body/camera.h): an orthographic and a perspective one.
printf '%s' '{"width": 512, "height": 256, "P": [100, 0, 0, 256, 0, -100, 0, 128, 0, 0, 0, 1]}' > "$corpus/camera/ortho.json"
printf '%s' '{"width": 64, "height": 48, "P": [50, 0, 32, 0, 0, 50, 24, 0, 0, 0, 1, -5]}' > "$corpus/camera/perspective.json"
# Silhouettes: small PNGs of each colour type and bit depth stb reads (gray 1/8/16 bits, RGB,
# gray + alpha, RGBA 16 bits, palette), written with zlib.
python3 - "$corpus/silhouette" <<'PY'
import os, struct, sys, zlib
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff)
def png(name, width, height, depth, colour, rows, extra=b""):
    ihdr = struct.pack(">IIBBBBB", width, height, depth, colour, 0, 0, 0)
    raw = b"".join(b"\0" + r for r in rows)
    with open(os.path.join(sys.argv[1], name), "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + extra + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
png("gray1.png", 8, 2, 1, 0, [bytes([0b00111100]), bytes([0b01111110])])
png("gray8.png", 3, 2, 8, 0, [bytes([0, 255, 0]), bytes([7, 0, 0])])
png("gray16.png", 2, 2, 16, 0, [struct.pack(">HH", 0, 1), struct.pack(">HH", 65535, 0)])
png("rgb8.png", 2, 1, 8, 2, [bytes([0, 0, 0, 0, 9, 0])])
png("gray_alpha.png", 2, 1, 8, 4, [bytes([0, 255, 3, 0])])
png("rgba16.png", 1, 2, 16, 6, [struct.pack(">4H", 0, 0, 0, 65535), struct.pack(">4H", 1, 0, 0, 0)])
png("palette.png", 2, 2, 8, 3, [bytes([0, 1]), bytes([1, 0])], chunk(b"PLTE", bytes([0, 0, 0, 255, 255, 255])))
PY
# The body commands' files (body/include/mocap/body/body_files.h): selector byte + file.
{ printf '\0'; printf '%s' '{"shape": [1, -0.5], "placement": {"rotation": [1, 0, 0, 0, 1, 0, 0, 0, 1], "translation": [0, 1, 2], "centre": [0, 0, 0]}, "pose": {"joints": ["root", "arm"], "rotations": [[1, 0, 0, 0], [0, 1, 0, 0]]}}'; } > "$corpus/body_files/coefficients.json"
{ printf '\1'; printf '%s' '{"pairs": [[0, 1], [2, 3]]}'; } > "$corpus/body_files/pairs.json"
{ printf '\2'; printf '2\n0, 1\n2 3\n'; } > "$corpus/body_files/pairs.cons"
{ printf '\3'; printf '%s' '{"makehuman": "../mh", "joints": ["root", "arm"], "poses": [{"file": "pose_000.obj", "rotations": [[1, 0, 0, 0], [0.7071068, 0.7071068, 0, 0]]}, {"file": "pose_001.obj"}]}'; } > "$corpus/body_files/manifest.json"
# Round trips start from the readers' seeds.
for t in bvh asf_amc gltf; do cp "$corpus/$t"/* "$corpus/${t}_round_trip/" 2>/dev/null || true; done

if [ -n "${MOCAP_FUZZ_RUNS:-}" ]; then
  budget=(-runs="$MOCAP_FUZZ_RUNS" -seed=1)
  what="$MOCAP_FUZZ_RUNS runs from seed 1"
else
  budget=(-max_total_time="$seconds")
  what="${seconds} s"
fi
summary="$build/summary.txt"
# One target: its campaign, then its summary line. Returns 1 when it found something.
run_target() {
  local t="$1" log line edges cov execs rate src own crashes ran started=$SECONDS
  echo "=== fuzz: mocap_fuzz_$t for $what ($(ls "$corpus/$t" | wc -l) seeds)"
  log="$build/fuzz-$t.log"
  if ! ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "$build/fuzz/mocap_fuzz_$t" "$corpus/$t" "${budget[@]}" -max_len=262144 -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$build/artifacts/$t-" > "$log" 2>&1; then
    tail -n 40 "$log"
    echo "=== fuzz: mocap_fuzz_$t FAILED (reproducer in $build/artifacts/)" >&2
    crashes=1
  else
    tail -n 12 "$log"
    crashes=0
  fi
  ran=$((SECONDS - started))
  # libFuzzer's own figures: the instrumented edges (counters) and the last coverage line.
  edges=$(grep -o 'Loaded 1 modules *([0-9]*' "$log" | grep -o '[0-9]*$' | head -n 1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -n 1 | grep -o '[0-9]*')
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$')
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$')
  # Edge coverage of the target's own sources: the corpus it grew, run once with libFuzzer's
  # per-function coverage, summed over the functions defined in its library's folder.
  case "$t" in
    bvh*) src=formats/bvh ;; asf_amc*) src=formats/acclaim ;; gltf*) src=formats/gltf ;;
    cache) src=formats/mesh ;; vat_sidecar) src=formats/mesh/src/cache_vat.cpp ;; makehuman) src=formats/makehuman/src/makehuman_import.cpp ;;
    makehuman_target) src=formats/makehuman/src/makehuman_target.cpp ;; joint_map) src=retarget/src/joint_map.cpp ;;
    scape) src=body/src/scape_file_read.cpp ;; camera) src=body/src/camera.cpp ;;
    silhouette) src=body/src/body_image.cpp ;; body_files) src=body/src/body_files.cpp ;; ply) src=formats/mesh/src/ply.cpp ;; *) src="$t" ;;
  esac
  own=$(ASAN_OPTIONS=detect_leaks=0 "$build/fuzz/mocap_fuzz_$t" "$corpus/$t" -runs=0 -print_coverage=1 2>&1 |
    grep -E '^(UN)?COVERED_FUNC' | grep -F "/$src" |
    sed -E 's/.* edges: ([0-9]+)\/([0-9]+) .*/\1 \2/' | awk '{a += $1; b += $2} END {if (b) printf "%d of %d (%.1f%%)", a, b, 100 * a / b}')
  # The time it ran: a campaign that stops at its first crash ends before its budget.
  line="$(date -u +%Y-%m-%dT%H:%MZ) $t: $what (ran $ran s), ${execs:-?} executions, ${rate:-?}/s, ${cov:-?} of ${edges:-?} edges instrumented, $src edges ${own:-?}, crashes $crashes"
  echo "=== fuzz: $line"
  echo "$line" >> "$summary"
  return "$crashes"
}

# MOCAP_FUZZ_JOBS=N runs up to N targets at once (default 1, one after another); each keeps
# its own corpus folder, log and summary line.
jobs="${MOCAP_FUZZ_JOBS:-1}"
status=0
running=0
for t in "${targets[@]}"; do
  if [ "$jobs" -le 1 ]; then run_target "$t" || status=1; continue; fi
  if [ "$running" -ge "$jobs" ]; then wait -n || status=1; running=$((running - 1)); fi
  run_target "$t" &
  running=$((running + 1))
done
while [ "$running" -gt 0 ]; do wait -n || status=1; running=$((running - 1)); done
exit "$status"
