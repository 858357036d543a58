#!/usr/bin/env bash
# Runs examples/make/Makefile on a face rig with make -j2 and checks the incremental build:
#  1. a clean build runs every step once (a diff, threshold and quantize per target, two packs,
#     one gate) and a second make runs nothing;
#  2. touching one OBJ into the future reruns exactly that target's three steps, the two packs
#     and the gate, and every output stays byte-identical;
#  3. changing one OBJ's content reruns the same set for that target, and the result is
#     byte-identical to a clean build of the changed sources in another folder;
#  4. changing one target's --max-error on the command line reruns only its quantize step,
#     the pack and the gate.
# Usage: make-incremental.sh --bin BIN_DIR (--src DIR [--base NAME] | --ict ARCHIVE)
# Exit 77 (skipped) when --ict's archive is absent.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
bin= src= base=base ict=
while [[ $# -gt 0 ]]; do
  case $1 in
    --bin) bin=$2; shift 2 ;;
    --src) src=$2; shift 2 ;;
    --base) base=$2; shift 2 ;;
    --ict) ict=$2; shift 2 ;;
    *) echo "make-incremental: unknown argument $1" >&2; exit 1 ;;
  esac
done
[[ -n "$bin" ]] || { echo "make-incremental: --bin is required" >&2; exit 1; }
bin=$(cd "$bin" && pwd)/

work=$(mktemp -d "${TMPDIR:-/tmp}/morphpack-make.XXXXXX")
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/src"
if [[ -n "$ict" ]]; then
  if [[ ! -f "$ict" ]]; then
    echo "make-incremental: SKIPPED: corpus archive $ict is absent" >&2
    exit 77
  fi
  tar xJf "$ict" -C "$work/src"
  src=$work/src/FaceXModel
  base=generic_neutral_mesh
else
  cp "$src"/*.obj "$work/src/"
  src=$work/src
fi
# Sources an hour old: every output is newer than them, whatever the mtime granularity.
touch -d '-1 hour' "$src"/*.obj
targets=$(cd "$src" && ls *.obj | sed 's/\.obj$//' | grep -vx "$base" | sort)
ntargets=$(echo "$targets" | wc -l)
first=$(echo "$targets" | sed -n 1p)
second=$(echo "$targets" | sed -n 2p)
third=$(echo "$targets" | sed -n 3p)
echo "make-incremental: $ntargets targets in $src (base $base)"

# The stats gate needs morph-stats; fall back to the dump-based gate while it is not built.
gate=stats
[[ -x "${bin}morph-stats" ]] || { gate=dump; echo "make-incremental: morph-stats is not built: using GATE=dump"; }

log=$work/steps.log
run_make() {  # run_make DIR [make args...]: make -j2 in DIR, steps logged to $log
  local dir=$1; shift
  : > "$log"
  make -j2 --no-print-directory -C "$dir" -f "$root/examples/make/Makefile" \
    SRC="$src" BASE_NAME="$base" OUT=out GATE=$gate MORPH_BIN="$bin" \
    MORPH_RUN="$here/log-run.sh" MORPH_LOG="$log" "$@" > "$work/make.out" 2>&1 \
    || { cat "$work/make.out" >&2; echo "make-incremental: FAIL: make failed" >&2; exit 1; }
}
expect_steps() {  # expect_steps WHAT "expected lines": the logged steps, in any order
  local what=$1 want=$2
  if ! diff <(printf '%s\n' "$want" | sed '/^$/d' | sort) <(sort "$log") > "$work/steps.diff"; then
    echo "make-incremental: FAIL: $what: the steps that ran differ (< expected, > ran):" >&2
    cat "$work/steps.diff" >&2
    exit 1
  fi
  echo "make-incremental: ok: $what ($(wc -l < "$log") steps)"
}
chain() {  # the steps one target's change must rerun
  printf 'morph-diff out/diff/%s.mtf\nmorph-threshold out/thr/%s.mtf\nmorph-quantize out/q/%s.mtf\n' "$1" "$1" "$1"
}
tail_steps="morph-pack out/face.mtp"
[[ $gate == stats ]] && tail_steps+="
morph-pack out/reference.mtp
morph-stats out/face.stats.txt"
snapshot() { (cd "$1/out" && find . -type f ! -name '*.rsp' | sort | xargs sha256sum); }

# 1. Clean build, then a no-op build.
mkdir -p "$work/a"
run_make "$work/a"
all=$(for t in $targets; do chain "$t"; done; echo "$tail_steps")
expect_steps "clean build" "$all"
[[ -s "$work/a/out/face.mtp" && -s "$work/a/out/face.stats.txt" ]] || { echo "make-incremental: FAIL: no pack or report" >&2; exit 1; }
dumped=$("${bin}morph-dump" "$work/a/out/face.mtp" | sed -n 's/^total: .*targets=\([0-9]*\).*/\1/p')
[[ "$dumped" == "$ntargets" ]] || { echo "make-incremental: FAIL: the pack has $dumped targets, expected $ntargets" >&2; exit 1; }
snapshot "$work/a" > "$work/clean.sums"
run_make "$work/a"
expect_steps "nothing changed" ""
make -q --no-print-directory -C "$work/a" -f "$root/examples/make/Makefile" SRC="$src" BASE_NAME="$base" OUT=out GATE=$gate MORPH_BIN="$bin" \
  || { echo "make-incremental: FAIL: make -q says the build is out of date" >&2; exit 1; }

# 2. Touch one OBJ (into the future: make compares mtimes, some file systems at 1 s).
touch -d "@$(( $(date +%s) + 5 ))" "$src/$first.obj"
run_make "$work/a"
expect_steps "touched $first.obj" "$(chain "$first")
$tail_steps"
snapshot "$work/a" | diff "$work/clean.sums" - >&2 \
  || { echo "make-incremental: FAIL: outputs changed after a touch" >&2; exit 1; }
echo "make-incremental: ok: outputs byte-identical after the touch"
touch -d '-1 hour' "$src/$first.obj"  # back in the past: the build is up to date again
run_make "$work/a"
expect_steps "$first.obj back in the past" ""

# 3. Change one OBJ's content: move its first vertex by 0.25 along x.
python3 - "$src/$second.obj" <<'PY'
import sys
path = sys.argv[1]
lines = open(path, newline="").read().split("\n")
for i, l in enumerate(lines):
    if l.startswith("v "):
        f = l.split()
        f[1] = repr(float(f[1]) + 0.25)
        lines[i] = " ".join(f) + ("\r" if l.endswith("\r") else "")
        break
open(path, "w", newline="").write("\n".join(lines))
PY
touch -d "@$(( $(date +%s) + 10 ))" "$src/$second.obj"
run_make "$work/a"
expect_steps "changed $second.obj" "$(chain "$second")
$tail_steps"
touch -d '-1 hour' "$src/$second.obj"
if grep -q "$(sha256sum < "$work/a/out/diff/$second.mtf" | cut -d' ' -f1)" "$work/clean.sums"; then
  echo "make-incremental: FAIL: the diff of $second did not change with its OBJ" >&2; exit 1
fi
mkdir -p "$work/b"
run_make "$work/b"
expect_steps "clean build of the changed sources" "$all"
diff <(snapshot "$work/a") <(snapshot "$work/b") >&2 \
  || { echo "make-incremental: FAIL: incremental and clean builds differ" >&2; exit 1; }
echo "make-incremental: ok: incremental build byte-identical to a clean build"

# 4. One target's setting: only its quantize step, the pack and the gate.
run_make "$work/a" "MAX_ERROR.$third=7e-4"
want="morph-quantize out/q/$third.mtf
morph-pack out/face.mtp"
[[ $gate == stats ]] && want+="
morph-stats out/face.stats.txt"
expect_steps "MAX_ERROR.$third changed" "$want"
"${bin}morph-dump" "$work/a/out/q/$third.mtf" | grep -q "error-bound=" \
  || { echo "make-incremental: FAIL: no error bound in $third" >&2; exit 1; }
run_make "$work/a" "MAX_ERROR.$third=7e-4"
expect_steps "same setting again" ""
# 5. The gate fails the build when the limit is below the errors, and leaves no report behind.
if [[ $gate == stats ]]; then
  : > "$log"
  if make -j2 --no-print-directory -C "$work/a" -f "$root/examples/make/Makefile" SRC="$src" BASE_NAME="$base" \
       OUT=out GATE=$gate MORPH_BIN="$bin" GATE_MAX_ERROR=1e-5 "MAX_ERROR.$third=7e-4" > "$work/gate.out" 2>&1; then
    cat "$work/gate.out" >&2; echo "make-incremental: FAIL: the gate passed with GATE_MAX_ERROR=1e-5" >&2; exit 1
  fi
  grep -q "^make: \*\*\* .*face.stats.txt\] Error 6" "$work/gate.out" \
    || { cat "$work/gate.out" >&2; echo "make-incremental: FAIL: the gate did not exit 6" >&2; exit 1; }
  grep -q "^morph-stats: error: 'out/face.mtp': target '.*' position max error .* exceeds 1e-05" "$work/gate.out" \
    || { cat "$work/gate.out" >&2; echo "make-incremental: FAIL: no gate message" >&2; exit 1; }
  [[ ! -e "$work/a/out/face.stats.txt" ]] || { echo "make-incremental: FAIL: a failed gate left its report" >&2; exit 1; }
  run_make "$work/a" "MAX_ERROR.$third=7e-4"
  expect_steps "gate limit back" "morph-stats out/face.stats.txt"
fi
echo "make-incremental: PASS"
