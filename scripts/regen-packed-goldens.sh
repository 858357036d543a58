#!/bin/sh
# Regenerates the packed golden files testdata/golden/face.*.v1.mtp (and the format 2.0
# face.{diff,quantize}.v2.mtp, packed with --base testdata/face/base.obj, the format 3.0
# face.quantize.v3.mtp, packed with --layout block, the format 5.0 face.quantize.v5.mtp, packed
# with --base testdata/face/base.obj --graph faces, the format 6.0 face.quantize.v6.mtp, packed
# with --base testdata/face/base.obj --no-shared-tables (graph contexts; 2.0 and 5.0 are packed
# with --no-graph-contexts --no-shared-tables), the format 7.0 face.diff.v7.mtp, packed with
# --base testdata/face/base.obj (the default: shared tables), and the format 4.0
# face.quantize.v4.mtp, packed from face.quantize.v1.mtf moved onto the parity lattice by scripts/make-parity-input.py,
# the format 8.0 flag.quantize.v8.mtp, packed with --base testdata/flag/base.obj, and the format
# 9.0 face.quantize.v9.mtp, face.threshold.v9.mtp and face.diff.v9.mtp, packed with the defaults but
# --no-compact-framing, and the format 10.0 face.diff.v10.mtp and flag.quantize.v10.mtp, packed with the
# defaults but --no-short-plain (flag: --base testdata/flag/base.obj; neither has a plain payload,
# so the defaults write the same), and the format 11.0 face.quantize.v11.mtp, packed with the
# defaults; every file of an earlier format is packed with
# --no-plain-payloads --no-compact-framing) from the plain goldens beside them (morph-pack of one file each) and prints their sizes. Review
# `git diff --stat testdata/golden` before committing: a changed .mtp means the packed
# encoding the tools write has changed (tests/lit/morph-pack/golden.test and the unit test
# Codec.GoldenPackedFilesDecodeExactly check both directions).
#
# Usage: scripts/regen-packed-goldens.sh [BIN_DIR]   (default: $MORPHPACK_BIN, else build/bin)
set -eu
export LC_ALL=C
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-${MORPHPACK_BIN:-$root/build/bin}}
if [ ! -x "$bin/morph-pack" ]; then
  echo "regen-packed-goldens: error: '$bin/morph-pack' is missing (build first, or pass BIN_DIR)" >&2
  exit 2
fi
cd "$root/testdata/golden"
for name in diff threshold quantize; do
  "$bin/morph-pack" face.$name.v1.mtf --no-plain-payloads --no-compact-framing -o face.$name.v1.mtp
  printf '%-24s %7s -> %7s bytes\n' face.$name.v1.mtp "$(wc -c < face.$name.v1.mtf | tr -d ' ')" \
    "$(wc -c < face.$name.v1.mtp | tr -d ' ')"
done
# Format 2.0: the same rigs packed with the prediction graph of the base mesh (morph-pack --base;
# --force-v2 because on rigs this small the 2.0 file is larger and --base alone writes 1.0).
for name in diff quantize; do
  "$bin/morph-pack" face.$name.v1.mtf --base ../face/base.obj --force-v2 --no-graph-contexts --no-shared-tables --no-plain-payloads --no-compact-framing -o face.$name.v2.mtp
  printf '%-24s %7s -> %7s bytes (--base)\n' face.$name.v2.mtp "$(wc -c < face.$name.v1.mtf | tr -d ' ')" \
    "$(wc -c < face.$name.v2.mtp | tr -d ' ')"
done
# Format 3.0: the quantized rig in the block layout (morph-pack --layout block).
"$bin/morph-pack" face.quantize.v1.mtf --layout block -o face.quantize.v3.mtp
printf '%-24s %7s -> %7s bytes (--layout block)\n' face.quantize.v3.mtp "$(wc -c < face.quantize.v1.mtf | tr -d ' ')" \
  "$(wc -c < face.quantize.v3.mtp | tr -d ' ')"
# Format 4.0: the quantized rig with every entry's integers of one parity (make-parity-input.py;
# the input is not kept: tests/lit/morph-pack/parity.test makes it again). Its channels of 16
# or more entries use the parity bit, the two of 9 entries do not.
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
python3 "$root/scripts/make-parity-input.py" face.quantize.v1.mtf -o "$tmp/face.parity.mtf"
"$bin/morph-pack" "$tmp/face.parity.mtf" --no-plain-payloads --no-compact-framing -o face.quantize.v4.mtp
printf '%-24s %7s -> %7s bytes (parity lattice)\n' face.quantize.v4.mtp "$(wc -c < "$tmp/face.parity.mtf" | tr -d ' ')" \
  "$(wc -c < face.quantize.v4.mtp | tr -d ' ')"
# Format 5.0: the quantized rig with its prediction graph derived from the base mesh's faces
# (morph-pack --graph faces; only the mirror map is stored; forced as for 2.0).
"$bin/morph-pack" face.quantize.v1.mtf --base ../face/base.obj --graph faces --force-v2 --no-graph-contexts --no-shared-tables --no-plain-payloads --no-compact-framing -o face.quantize.v5.mtp
printf '%-24s %7s -> %7s bytes (--base --graph faces)\n' face.quantize.v5.mtp "$(wc -c < face.quantize.v1.mtf | tr -d ' ')" \
  "$(wc -c < face.quantize.v5.mtp | tr -d ' ')"
# Format 6.0: the quantized rig with its stored prediction graph and graph contexts (the
# default of morph-pack --base but for the shared tables; forced as for 2.0).
"$bin/morph-pack" face.quantize.v1.mtf --base ../face/base.obj --force-v2 --no-shared-tables --no-plain-payloads --no-compact-framing -o face.quantize.v6.mtp
printf '%-24s %7s -> %7s bytes (--base, graph contexts)\n' face.quantize.v6.mtp "$(wc -c < face.quantize.v1.mtf | tr -d ' ')" \
  "$(wc -c < face.quantize.v6.mtp | tr -d ' ')"
# Format 7.0: the float rig as morph-pack --base writes it by default (its 6 channels share
# frequency tables; not forced: the 7.0 file is smaller than 1.0). The quantized rig is too
# small for shared tables to pay: --base writes 1.0 for it.
"$bin/morph-pack" face.diff.v1.mtf --base ../face/base.obj --no-plain-payloads --no-compact-framing -o face.diff.v7.mtp
printf '%-24s %7s -> %7s bytes (--base, shared tables)\n' face.diff.v7.mtp "$(wc -c < face.diff.v1.mtf | tr -d ' ')" \
  "$(wc -c < face.diff.v7.mtp | tr -d ' ')"
# Format 8.0: the flag's frames as morph-pack --base writes them by default (each frame predicts
# from the two before it; not forced).
"$bin/morph-pack" flag.quantize.v1.mtf --base ../flag/base.obj --no-plain-payloads --no-compact-framing -o flag.quantize.v8.mtp
printf '%-24s %7s -> %7s bytes (--base, two references)\n' flag.quantize.v8.mtp "$(wc -c < flag.quantize.v1.mtf | tr -d ' ')" \
  "$(wc -c < flag.quantize.v8.mtp | tr -d ' ')"
# Format 9.0: the quantized, thresholded and float rigs as morph-pack writes them by default (no
# --base): the quantized rig's small channels are plain payloads, stored without tables or rANS
# states; the float channels of the other two share tables (TABS without GRPH).
for name in quantize threshold diff; do
  "$bin/morph-pack" face.$name.v1.mtf --no-compact-framing -o face.$name.v9.mtp
  printf '%-24s %7s -> %7s bytes (defaults)\n' face.$name.v9.mtp "$(wc -c < face.$name.v1.mtf | tr -d ' ')" \
    "$(wc -c < face.$name.v9.mtp | tr -d ' ')"
done
# Format 10.0: the float rig as morph-pack writes it by default (TABS without GRPH, its payloads in
# the compact framing: one rANS state, one shared-table flag) and the flag's frames as morph-pack
# --base writes them by default (predictor 8, graph contexts, shared tables, compact framing).
"$bin/morph-pack" face.diff.v1.mtf --no-short-plain -o face.diff.v10.mtp
printf '%-24s %7s -> %7s bytes (defaults)\n' face.diff.v10.mtp "$(wc -c < face.diff.v1.mtf | tr -d ' ')" \
  "$(wc -c < face.diff.v10.mtp | tr -d ' ')"
"$bin/morph-pack" flag.quantize.v1.mtf --base ../flag/base.obj --no-short-plain -o flag.quantize.v10.mtp
printf '%-24s %7s -> %7s bytes (--base, defaults)\n' flag.quantize.v10.mtp "$(wc -c < flag.quantize.v1.mtf | tr -d ' ')" \
  "$(wc -c < flag.quantize.v10.mtp | tr -d ' ')"
# Format 11.0: the quantized rig as morph-pack writes it by default: its small channels are plain
# payloads in the short form (the mode byte holds their first bits), the jaw entropy-coded in the
# compact framing.
"$bin/morph-pack" face.quantize.v1.mtf -o face.quantize.v11.mtp
printf '%-24s %7s -> %7s bytes (defaults)\n' face.quantize.v11.mtp "$(wc -c < face.quantize.v1.mtf | tr -d ' ')" \
  "$(wc -c < face.quantize.v11.mtp | tr -d ' ')"
