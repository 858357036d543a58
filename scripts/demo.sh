#!/usr/bin/env bash
# The main job on the bundled face-like example: diff -> threshold -> quantize -> pack -> stats.
# Usage: scripts/demo.sh [BUILD_DIR]   (default: build). Writes into BUILD_DIR/demo/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}

"$root/scripts/setup-deps.sh" >&2
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" -j "$(nproc 2>/dev/null || echo 2)" >/dev/null

bin=$build/bin
out=$build/demo
mkdir -p "$out"
face=$root/testdata/face
targets=()
for f in "$face"/*.obj; do
  [[ $(basename "$f") == base.obj ]] || targets+=("$f")
done

set -x
"$bin/morph-diff" "$face/base.obj" "${targets[@]}" -o "$out/face.diff.mtf"
"$bin/morph-threshold" "$out/face.diff.mtf" --position 1e-4 -o "$out/face.threshold.mtf"
"$bin/morph-quantize" "$out/face.threshold.mtf" --max-error 1e-3 -o "$out/face.quantized.mtf"
"$bin/morph-pack" "$out/face.quantized.mtf" --base "$face/base.obj" -o "$out/face.mtp"
"$bin/morph-stats" "$out/face.mtp" --reference "$out/face.diff.mtf" --max-error 1e-3
