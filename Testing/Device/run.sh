#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The GPU machine's check (issue 16), one short run: build cuda/ on its own for the H100/H200 (sm_90; CUDA toolkit
# and the C++ standard library only: that machine has no ITK or VTK), run every kernel case on the device against
# the CPU references in Testing/Device/vectors (made here by ./obscura device-vectors, under 60 MiB, carried with
# the tree), time each (CUDA events, median of RUNS after a warm-up) and write one JSON file to $OUT.
#   OUT=... [RUNS=10] [ARCH=90] [VECTORS=Testing/Device/vectors] Testing/Device/run.sh [CASE...]
# Exit status: the kernel check's (0 all pass, 1 a failure, 2 vectors made by other kernels: their STAMP, 77 no
# device), 2 when the vectors are missing. Each case's JSON object sets its ch2better-size time beside its goal.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-out/device}
VECTORS=${VECTORS:-Testing/Device/vectors}
BUILD=${BUILD:-/tmp/obscura-cuda-build}
mkdir -p "$OUT"
if [ ! -f "$VECTORS/gradient.case" ]; then
  echo "run.sh: $VECTORS: no test vectors (run ./obscura device-vectors on the CPU machine first)" >&2
  exit 2
fi
export PATH="/usr/local/cuda/bin:$PATH"
start=$(date +%s)
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
if ! cmake -S cuda -B "$BUILD" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CUDA_ARCHITECTURES="${ARCH:-90}" \
  >"$OUT/configure.log" 2>&1; then
  tail -30 "$OUT/configure.log" >&2
  exit 1
fi
if ! cmake --build "$BUILD" -j "$(nproc)" >"$OUT/build.log" 2>&1; then
  tail -40 "$OUT/build.log" >&2
  exit 1
fi
built=$(date +%s)
nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.max.sm --format=csv >"$OUT/gpu.csv" 2>&1 || true
status=0
"$BUILD/bin/obscura-kernel-check" --backend device --vectors "$VECTORS" --runs "${RUNS:-10}" \
  --json "$OUT/device-check.json" "$@" || status=$?
echo "run.sh: build $((built - start)) s, check $(($(date +%s) - built)) s, status $status; results in $OUT/device-check.json"
exit $status
