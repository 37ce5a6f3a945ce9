#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Builds the libFuzzer targets (fuzz/) with clang under AddressSanitizer + UBSan in build-fuzz
# and runs each for SECONDS (default 30) from seeds: the project's test inputs, the shared
# samples when present, and small generated caches. Exits non-zero when a target finds a
# crash, a leak, undefined behaviour or a timeout; reproducers go to build-fuzz/artifacts/.
#   scripts/fuzz.sh [SECONDS]
# With MOCAP_FUZZ_RUNS=N each target instead runs N inputs from random seed 1: the same inputs
# every time for the same build and seeds (what CI uses, so a red run is reproducible).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
seconds="${1:-30}"
shared="${MOCAP_SHARED_DIR:-../shared}"

# MOCAP_FUZZ_BUILD=DIR reuses a build folder already configured with MOCAP_BUILD_FUZZERS=ON
# (CI's sanitizer build): its fuzz targets are built there and nothing is configured again.
build="${MOCAP_FUZZ_BUILD:-build-fuzz}"
targets=(bvh asf_amc gltf cache)
scripts/install-deps.sh --fuzz
if [ -z "${MOCAP_FUZZ_BUILD:-}" ]; then
  cmake -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DMOCAP_BUILD_FUZZERS=ON -DMOCAP_SANITIZE=address,undefined \
    -DMOCAP_BUILD_TESTS=OFF -DMOCAP_BUILD_BENCHMARKS=OFF
fi
cmake --build "$build" --target "${targets[@]/#/mocap_fuzz_}"

corpus="$build/corpus"
rm -rf "$corpus"
mkdir -p "$corpus"/{bvh,asf_amc,gltf,cache} "$build/artifacts"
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

if [ -n "${MOCAP_FUZZ_RUNS:-}" ]; then
  budget=(-runs="$MOCAP_FUZZ_RUNS" -seed=1)
  what="$MOCAP_FUZZ_RUNS runs from seed 1"
else
  budget=(-max_total_time="$seconds")
  what="${seconds} s"
fi
status=0
for t in "${targets[@]}"; do
  echo "=== fuzz: mocap_fuzz_$t for $what ($(ls "$corpus/$t" | wc -l) seeds)"
  if ! ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "$build/fuzz/mocap_fuzz_$t" "$corpus/$t" "${budget[@]}" -max_len=262144 -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$build/artifacts/$t-" 2>&1 | tail -n 25; then
    echo "=== fuzz: mocap_fuzz_$t FAILED (reproducer in $build/artifacts/)" >&2
    status=1
  fi
done
exit "$status"
