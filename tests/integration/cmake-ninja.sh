#!/usr/bin/env bash
# Builds examples/cmake-ninja with CMake + Ninja (-j2) on a copy of testdata/face and checks:
# a clean build runs every step once, a second build nothing; touching one OBJ reruns only that
# target's diff/threshold/quantize, the pack(s) and the gate, with byte-identical outputs; a
# changed OBJ gives the same bytes as a clean build of the changed sources; CMake handed each
# tool's --depfile to Ninja (its transformed copy names the OBJs the step read).
# Usage: cmake-ninja.sh --bin BIN_DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
[[ "${1:-}" == --bin ]] || { echo "usage: cmake-ninja.sh --bin BIN_DIR" >&2; exit 1; }
bin=$(cd "$2" && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/morphpack-ninja.XXXXXX")
trap 'rm -rf "$work"' EXIT
fail() { echo "cmake-ninja: FAIL: $*" >&2; exit 1; }

mkdir -p "$work/src"
cp "$root"/testdata/face/*.obj "$work/src/"
touch -d '-1 hour' "$work/src"/*.obj
targets=$(cd "$work/src" && ls *.obj | sed 's/\.obj$//' | grep -vx base | sort)
first=$(echo "$targets" | sed -n 1p)
second=$(echo "$targets" | sed -n 2p)

configure() {  # configure DIR
  cmake -S "$root/examples/cmake-ninja" -B "$1" -G Ninja -DMORPHPACK_BIN_DIR="$bin" \
    -DRIG_SOURCE_DIR="$work/src" > "$work/cmake.log" 2>&1 || { cat "$work/cmake.log" >&2; fail "configure"; }
}
steps=$work/steps
build() {  # build DIR: ninja -j2; the steps that ran (their COMMENTs) go to $steps, sorted
  ninja -C "$1" -j2 > "$work/ninja.out" 2>&1 || { cat "$work/ninja.out" >&2; fail "ninja failed"; }
  sed -n 's/^\[[0-9]*\/[0-9]*\] \(diff\|threshold\|quantize\|pack\|gate\) \(.*\)$/\1 \2/p' "$work/ninja.out" | sort > "$steps"
}
expect() {  # expect WHAT "lines"
  diff <(printf '%s\n' "$2" | sed '/^$/d' | sort) "$steps" > "$work/steps.diff" \
    || { cat "$work/steps.diff" >&2; fail "$1: the steps that ran differ (< expected, > ran)"; }
  echo "cmake-ninja: ok: $1 ($(wc -l < "$steps") steps)"
}
chain() { printf 'diff %s\nthreshold %s\nquantize %s\n' "$1" "$1" "$1"; }
snapshot() { (cd "$1" && sha256sum ./*.mtf ./*.mtp ./face.stats.txt | sort -k2); }

configure "$work/a"
gate_tail="pack face
gate face"
grep -q "morph-stats not found" "$work/cmake.log" || gate_tail+="
pack reference"
build "$work/a"
expect "clean build" "$(for t in $targets; do chain "$t"; done; echo "$gate_tail")"
snapshot "$work/a" > "$work/clean.sums"
build "$work/a"
expect "nothing changed" ""

# CMake turned each --depfile into one Ninja reads (paths relative to the build folder).
grep -rqs "jawOpen.obj" "$work/a/CMakeFiles/d/" || fail "no transformed depfile names jawOpen.obj"
grep -q "depfile = .*CMakeFiles/d/" "$work/a/build.ninja" || fail "build.ninja has no depfile bindings"
echo "cmake-ninja: ok: Ninja reads the tools' depfiles"

touch -d "@$(( $(date +%s) + 5 ))" "$work/src/$first.obj"
build "$work/a"
expect "touched $first.obj" "$(chain "$first"; echo "$gate_tail")"
diff "$work/clean.sums" <(snapshot "$work/a") >&2 || fail "outputs changed after a touch"
touch -d '-1 hour' "$work/src/$first.obj"
build "$work/a"
expect "$first.obj back in the past" ""

python3 - "$work/src/$second.obj" <<'PY'
import sys
path = sys.argv[1]
lines = open(path).read().split("\n")
i = next(i for i, l in enumerate(lines) if l.startswith("v "))
f = lines[i].split()
f[2] = repr(float(f[2]) - 0.125)
lines[i] = " ".join(f)
open(path, "w").write("\n".join(lines))
PY
touch -d "@$(( $(date +%s) + 5 ))" "$work/src/$second.obj"
build "$work/a"
expect "changed $second.obj" "$(chain "$second"; echo "$gate_tail")"
touch -d '-1 hour' "$work/src/$second.obj"
configure "$work/b"
build "$work/b"
diff <(snapshot "$work/a") <(snapshot "$work/b") >&2 || fail "incremental and clean builds differ"
echo "cmake-ninja: ok: incremental build byte-identical to a clean build"
echo "cmake-ninja: PASS"
