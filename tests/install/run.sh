#!/usr/bin/env bash
# Installs a built morphpack into a temporary prefix with `cmake --install`, checks what is
# there (tools, static libraries, headers, CMake package, pkg-config file, man pages), then
# builds the consumer in this folder against it twice, with find_package(morphpack) and with
# pkg-config, and runs both on a target file the installed morph-diff makes.
# Usage: tests/install/run.sh BUILD_DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build=$(cd "${1:?usage: run.sh BUILD_DIR}" && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/morphpack-install.XXXXXX")
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix
fail() { echo "install-test: FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" > "$work/install.log" || { cat "$work/install.log" >&2; fail "cmake --install"; }
echo "install-test: installed into a temporary prefix ($(grep -c 'Installing:' "$work/install.log") files)"

pc=$(find "$prefix" -name morphpack.pc | head -1)
[[ -n "$pc" ]] || fail "no pkgconfig/morphpack.pc"
libdir=$(sed -n 's/^libdir=\${prefix}\///p' "$pc")
[[ -n "$libdir" ]] || fail "no pkgconfig/morphpack.pc"
for f in bin/morph-diff bin/morph-threshold bin/morph-quantize bin/morph-pack bin/morph-unpack bin/morph-dump bin/morph-build \
         "$libdir/libmorphpack.a" "$libdir/libmorphpack_formats.a" \
         include/morphpack/status.h include/morphpack/target_set.h include/morphpack/formats/target_file.h \
         "$libdir/cmake/morphpack/morphpackConfig.cmake" "$libdir/cmake/morphpack/morphpackConfigVersion.cmake" \
         "$libdir/cmake/morphpack/morphpackTargets.cmake" "$libdir/pkgconfig/morphpack.pc" \
         share/man/man1/morph-dump.1 share/man/man1/morph-pack.1; do
  [[ -e "$prefix/$f" ]] || fail "missing $f"
done
# Every built tool is installed, and every tool page has a man page.
for t in "$build"/bin/morph-*; do [[ -x "$prefix/bin/$(basename "$t")" ]] || fail "tool $(basename "$t") not installed"; done
for p in "$root"/docs/tools/morph-*.md; do
  m=$prefix/share/man/man1/$(basename "$p" .md).1
  [[ -f "$m" ]] || fail "no man page for $(basename "$p")"
  groff -t -man -Tascii -P-cbou -ww "$m" > "$work/man.txt" 2> "$work/man.err" || fail "groff $m"
  grep -q "^NAME" "$work/man.txt" || fail "$m does not render with a NAME section"
  [[ ! -s "$work/man.err" ]] || { cat "$work/man.err" >&2; fail "$m: warnings from groff"; }
done
# No build-tree path leaks into the installed package files.
if grep -rl "$build\|$root" "$prefix/$libdir/cmake" "$prefix/$libdir/pkgconfig" > "$work/leaks"; then
  cat "$work/leaks" >&2; fail "installed package files name the build or source tree"
fi
echo "install-test: ok: tools, libraries, headers, package files and man pages are in place"
# Every public header compiles on its own with only the installed include folder.
for h in $(cd "$prefix/include" && find morphpack -name '*.h' | sort); do
  printf '#include <%s>\n#include <%s>\n' "$h" "$h" > "$work/h.cpp"
  c++ -std=c++17 -fsyntax-only -Wall -Wextra -I"$prefix/include" "$work/h.cpp" 2> "$work/h.err" \
    || { cat "$work/h.err" >&2; fail "installed header $h does not compile on its own"; }
done
echo "install-test: ok: every installed header compiles on its own"

# A target file to read, made by the installed tools (from a copy of the face test data).
cp "$root/testdata/face/base.obj" "$root/testdata/face/jawOpen.obj" "$root/testdata/face/smile_L.obj" "$work/"
"$prefix/bin/morph-diff" "$work/base.obj" "$work/jawOpen.obj" "$work/smile_L.obj" -o "$work/face.mtf"
"$prefix/bin/morph-pack" "$work/face.mtf" -o "$work/face.mtp"
want="bases=1 targets=2
target 'jawOpen'
target 'smile_L'
mesh vertices=770"

# 1. CMake: find_package(morphpack) from the prefix alone (nothing from the build tree).
cmake -S "$here" -B "$work/consumer" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" > "$work/cmake.log" 2>&1 \
  || { cat "$work/cmake.log" >&2; fail "configuring the consumer"; }
cmake --build "$work/consumer" > "$work/build.log" 2>&1 || { cat "$work/build.log" >&2; fail "building the consumer"; }
grep -q "morph-dump (morphpack) " "$work/build.log" || { cat "$work/build.log" >&2; fail "morphpack::morph-dump did not run"; }
got=$("$work/consumer/count-targets" "$work/face.mtp" "$work/base.obj")
[[ "$got" == "$want" ]] || fail "find_package consumer printed:
$got"
echo "install-test: ok: find_package(morphpack) consumer: $(echo "$got" | head -1)"
# A wrong version is refused (SameMinorVersion).
cat > "$work/badver.cmake" <<CM
cmake_minimum_required(VERSION 3.25)
project(v LANGUAGES CXX)
find_package(morphpack 9.0 QUIET)
if(morphpack_FOUND)
  message(FATAL_ERROR "morphpack 9.0 accepted")
endif()
CM
mkdir -p "$work/badver" && cp "$work/badver.cmake" "$work/badver/CMakeLists.txt"
cmake -S "$work/badver" -B "$work/badver/b" -DCMAKE_PREFIX_PATH="$prefix" > "$work/badver.log" 2>&1 \
  || { cat "$work/badver.log" >&2; fail "find_package(morphpack 9.0) was accepted"; }

# 2. pkg-config: the relocated .pc file alone gives the compile and link flags.
flags=$(PKG_CONFIG_PATH="$prefix/$libdir/pkgconfig" pkg-config --cflags --libs morphpack) || fail "pkg-config morphpack"
[[ "$(PKG_CONFIG_PATH="$prefix/$libdir/pkgconfig" pkg-config --modversion morphpack)" == "$(sed -n 's/^project(morphpack VERSION \([0-9.]*\).*/\1/p' "$root/CMakeLists.txt")" ]] \
  || fail "pkg-config --modversion differs from the project version"
# shellcheck disable=SC2086
c++ -std=c++17 "$here/main.cpp" -o "$work/count-targets-pc" $flags || fail "building with pkg-config flags ($flags)"
got=$("$work/count-targets-pc" "$work/face.mtp" "$work/base.obj")
[[ "$got" == "$want" ]] || fail "pkg-config consumer printed:
$got"
# A GLB too: the link order of the .pc file's Requires decides whether tinygltf can read it.
got=$("$work/count-targets-pc" "$work/face.mtp" "$root/testdata/gltf/good-small.glb" 2>&1) \
  || fail "pkg-config consumer cannot read a GLB: $got"
grep -q "^mesh vertices=" <<< "$got" || fail "pkg-config consumer printed for a GLB:
$got"
echo "install-test: ok: pkg-config consumer"
# 3. The CMake + Ninja asset-build example against the installed tools (imported executables,
#    find_package(morphpack COMPONENTS tools) in a project without languages).
cmake -S "$root/examples/cmake-ninja" -B "$work/rig" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" \
  -DRIG_SOURCE_DIR="$root/testdata/face" > "$work/rig.log" 2>&1 || { cat "$work/rig.log" >&2; fail "configuring examples/cmake-ninja"; }
ninja -C "$work/rig" -j2 > "$work/rig-build.log" 2>&1 || { cat "$work/rig-build.log" >&2; fail "building examples/cmake-ninja"; }
grep -q "$prefix/bin/morph-diff " "$work/rig/build.ninja" || fail "the example did not use the installed morph-diff"
got=$("$work/consumer/count-targets" "$work/rig/face.mtp" | head -1)
[[ "$got" == "bases=1 targets=6" ]] || fail "the example's pack: $got"
echo "install-test: ok: examples/cmake-ninja with the installed tools: $got"
# 4. cpack -G TGZ: the same tree as an archive.
(cd "$work" && cpack -G TGZ --config "$build/CPackConfig.cmake" -B "$work/pkg" > "$work/cpack.log" 2>&1) \
  || { cat "$work/cpack.log" >&2; fail "cpack -G TGZ"; }
tgz=$(ls "$work"/pkg/morphpack-*.tar.gz)
tar tzf "$tgz" | sed 's|^[^/]*/||' | sort > "$work/tgz.list"
for f in bin/morph-diff "$libdir/libmorphpack_formats.a" "$libdir/cmake/morphpack/morphpackConfig.cmake" \
         "$libdir/pkgconfig/morphpack.pc" include/morphpack/formats/target_file.h share/man/man1/morph-pack.1; do
  grep -qx "$f" "$work/tgz.list" || fail "$(basename "$tgz") has no $f"
done
echo "install-test: ok: $(basename "$tgz")"
echo "install-test: PASS"
