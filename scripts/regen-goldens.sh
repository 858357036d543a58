#!/bin/sh
# Regenerates the plain golden target files in testdata/golden/ (*.v1.mtf) from testdata/face
# with the tools of a build, then prints the golden table (file, options, bytes, max/RMS error
# against the morph-diff output) and the git diff summary. Review `git diff testdata/golden`
# before committing: a changed golden means the bytes the tools write have changed.
#
# Usage: scripts/regen-goldens.sh [BIN_DIR]    (default: $MORPHPACK_BIN, else build/bin)
#
# The lit tests (tests/lit/morph-threshold/golden.test, morph-quantize/golden.test,
# pipeline/face-golden.test) rebuild each file the same way and compare with `cmp`; the
# commands here and there must stay the same.
set -eu
export LC_ALL=C
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-${MORPHPACK_BIN:-$root/build/bin}}
for tool in morph-diff morph-threshold morph-quantize morph-stats; do
  if [ ! -x "$bin/$tool" ]; then
    echo "regen-goldens: error: '$bin/$tool' is missing (build first, or pass BIN_DIR)" >&2
    exit 2
  fi
done

face=testdata/face
golden=testdata/golden
tmp_flag=$(mktemp)
trap 'rm -f "$tmp_flag"' EXIT
cd "$root"
mkdir -p "$golden"

# The face rig in a fixed order (the order of testdata/face/README.md).
"$bin/morph-diff" $face/base.obj $face/smile_L.obj $face/smile_R.obj $face/jawOpen.obj \
  $face/blink_L.obj $face/blink_R.obj $face/browUp.obj -o $golden/face.diff.v1.mtf
"$bin/morph-threshold" $golden/face.diff.v1.mtf --position 1e-4 -o $golden/face.threshold.v1.mtf
"$bin/morph-quantize" $golden/face.threshold.v1.mtf --max-error 1e-3 -o $golden/face.quantize.v1.mtf
"$bin/morph-quantize" $golden/face.diff.v1.mtf --bits 12 -o $golden/face.bits12.v1.mtf
# The flag's 8 frames (testdata/flag), quantized within 1e-3 cm: the plain source of the format
# 8.0 golden (scripts/regen-packed-goldens.sh).
flag=testdata/flag
"$bin/morph-diff" $flag/base.obj $flag/frame_1.obj $flag/frame_2.obj $flag/frame_3.obj $flag/frame_4.obj \
  $flag/frame_5.obj $flag/frame_6.obj $flag/frame_7.obj $flag/frame_8.obj -o "$tmp_flag"
"$bin/morph-quantize" "$tmp_flag" --max-error 1e-3 -o $golden/flag.quantize.v1.mtf

printf '%-24s %-38s %7s %12s %12s\n' file options bytes max-error rms-error
row() {
  file=$1
  options=$2
  bytes=$(wc -c < "$golden/$file" | tr -d ' ')
  # The largest max and RMS position error over all targets, from morph-stats --csv.
  errors=$("$bin/morph-stats" "$golden/$file" --reference $golden/face.diff.v1.mtf --csv --samples 0 |
    awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
             $col["channel"] == "position" {
               if ($col["max_error"] + 0 > m) m = $col["max_error"] + 0
               if ($col["rms_error"] + 0 > r) r = $col["rms_error"] + 0 }
             END { printf "%.6g %.6g", m, r }')
  set -- $errors
  printf '%-24s %-38s %7s %12s %12s\n' "$file" "$options" "$bytes" "$1" "$2"
}
row face.diff.v1.mtf "morph-diff (6 targets)"
row face.threshold.v1.mtf "diff | threshold --position 1e-4"
row face.quantize.v1.mtf "... | quantize --max-error 1e-3"
row face.bits12.v1.mtf "diff | quantize --bits 12"
printf '%-24s %-38s %7s\n' flag.quantize.v1.mtf "flag: diff | quantize --max-error 1e-3" \
  "$(wc -c < $golden/flag.quantize.v1.mtf | tr -d ' ')"

if git -C "$root" rev-parse --git-dir >/dev/null 2>&1; then
  git -C "$root" status --short -- $golden
fi
