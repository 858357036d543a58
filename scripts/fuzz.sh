#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz/, clang + ASan + UBSan) in their own build folder and
# runs each for a given time on its seed corpus: generated target files (make_fuzz_seeds), the
# matching files of testdata/, the regression inputs of testdata/fuzz-regressions/<target>/ and,
# when present, the small files of ../shared/corpus (copied into the build folder, never into the
# repository). Prints one table row per target: CPU seconds, executions, corpus size, findings.
#
# Usage: scripts/fuzz.sh [--smoke] [--time SECONDS] [--build DIR] [TARGET...]
#   --smoke        ~5 s per target (for CI); the same as --time 5 --seed 1
#   --seed N       libFuzzer's random seed (default: chosen by libFuzzer)
#   --time S       seconds of fuzzing per target (default 60)
#   --build DIR    build folder (default <repo>/build-fuzz)
#   TARGET         fuzz_target_file, fuzz_target_file_fixcrc, fuzz_obj, fuzz_gltf, fuzz_glb, fuzz_ply, fuzz_drc,
#                  fuzz_runtime, fuzz_runtime_fixcrc (default: every target that was built)
# Exit status: 0 when no target found anything, 1 when one did (crash, leak, timeout, OOM, or a
# regression input failing), 2 when the build failed.
# Findings are kept in <build>/fuzz-artifacts/<target>/; turn each into a regression input in
# testdata/fuzz-regressions/<target>/ (see docs/reliability.md).
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build-fuzz
seconds=60
seed=
targets=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --smoke) seconds=5; seed=${seed:-1} ;;
    --seed) seed=$2; shift ;;
    --time) seconds=$2; shift ;;
    --build) build=$2; shift ;;
    -h|--help) sed -n '2,/^set -uo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fuzz.sh: error: unknown option '$1'" >&2; exit 1 ;;
    *) targets+=("$1") ;;
  esac
  shift
done
[[ $seconds =~ ^[0-9]+$ ]] || { echo "fuzz.sh: error: --time must be a whole number of seconds, got '$seconds'" >&2; exit 1; }

if ! cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DMORPHPACK_FUZZ=ON \
    -DMORPHPACK_SANITIZE=ON -DMORPHPACK_BUILD_TESTS=OFF >"$build.cmake.log" 2>&1; then
  cat "$build.cmake.log" >&2; echo "fuzz.sh: error: configuring $build failed" >&2; exit 2
fi
rm -f "$build.cmake.log"
if ! ninja -C "$build" -j 2 fuzz >"$build/fuzz-build.log" 2>&1; then
  tail -40 "$build/fuzz-build.log" >&2; echo "fuzz.sh: error: building the fuzz targets failed" >&2; exit 2
fi
bin=$build/fuzz
if [[ ${#targets[@]} -eq 0 ]]; then
  for t in fuzz_target_file fuzz_target_file_fixcrc fuzz_runtime fuzz_runtime_fixcrc fuzz_obj fuzz_gltf fuzz_glb fuzz_ply fuzz_drc; do
    [[ -x $bin/$t ]] && targets+=("$t")
  done
fi

corpus_root=$root/../shared/corpus
seed_patterns() {  # the file names that seed each target
  case $1 in
    fuzz_target_file*|fuzz_runtime*) echo '*.mtp' ;;
    fuzz_obj) echo '*.obj' ;;
    fuzz_gltf) echo '*.gltf' ;;
    fuzz_glb) echo '*.glb' ;;
    fuzz_ply) echo '*.ply' ;;
    fuzz_drc) echo '*.drc' ;;
  esac
}

copy_seeds() {  # copy_seeds FROM PATTERN: the files below FROM (under 1 MiB, not the fuzz
  # regressions) named PATTERN into $work, each named by its path below FROM, so that files of
  # one name in two folders (testdata/face/base.obj, testdata/flag/base.obj) both seed
  local from=$1 pat=$2 f rel
  while IFS= read -r -d '' f; do
    rel=${f#"$from"/}
    cp "$f" "$work/${rel//\//_}"
  done < <(find "$from" -path "$from/fuzz-regressions" -prune -o -type f -name "$pat" -size -1024k -print0)
}

seed_formats_missing() {  # the packed formats (" 1.0 2.0 ...") no *.mtp seed in $1 has
  local major f found missing=""
  for major in 1 2 3 4 5 6 7 8 9 10 11; do
    found=0
    for f in "$1"/*.mtp; do
      [[ -f $f && $(od -An -tu2 -j4 -N2 "$f" | tr -d ' ') == "$major" ]] && { found=1; break; }
    done
    [[ $found == 1 ]] || missing+=" $major.0"
  done
  echo "$missing"
}

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
status=0
rows=()
for t in "${targets[@]}"; do
  if [[ ! -x $bin/$t ]]; then echo "fuzz.sh: error: no fuzz target '$t' in $bin" >&2; status=1; continue; fi
  work=$build/fuzz-corpus/$t
  artifacts=$build/fuzz-artifacts/$t
  regress=$root/testdata/fuzz-regressions/$t
  mkdir -p "$work" "$artifacts"
  if [[ $t == fuzz_target_file* || $t == fuzz_runtime* ]]; then
    "$bin/make_fuzz_seeds" "$work" || { echo "fuzz.sh: error: make_fuzz_seeds failed" >&2; exit 2; }
  fi
  for pat in $(seed_patterns "$t"); do
    copy_seeds "$root/testdata" "$pat"
    [[ -d $corpus_root ]] && copy_seeds "$corpus_root" "$pat"
  done
  if [[ $t == fuzz_target_file* || $t == fuzz_runtime* ]]; then
    # Every format the readers read is seeded: 1.0, 3.0, 9.0 and 11.0 (short plain payloads) by
    # make_fuzz_seeds, 2.0, 4.0 (the parity bit), 5.0 (derived graphs),
    # 6.0 (graph contexts), 7.0 (shared tables), 8.0 (two references), 9.0 (plain payloads), 10.0
    # (the compact framing) and 11.0 by the goldens testdata/golden/*.v2.mtp, *.v4.mtp, *.v5.mtp, *.v6.mtp, *.v7.mtp,
    # *.v8.mtp, *.v9.mtp, *.v10.mtp and *.v11.mtp.
    missing=$(seed_formats_missing "$work")
    [[ -z $missing ]] || { echo "fuzz.sh: error: the seeds of $t have no file of format$missing" >&2; exit 2; }
  fi
  # Every regression input must pass before fuzzing starts.
  # Files named xfail-* are findings in code that is not fixed yet: they are expected to fail
  # (reported, not counted); once one passes, rename it.
  regress_files=()
  xfail_files=()
  if [[ -d $regress ]]; then
    while IFS= read -r -d '' f; do
      if [[ $(basename "$f") == xfail-* ]]; then xfail_files+=("$f"); else regress_files+=("$f"); fi
    done < <(find "$regress" -type f ! -name '*.md' -print0 | sort -z)
  fi
  findings=0
  if [[ ${#regress_files[@]} -gt 0 ]]; then
    if ! "$bin/$t" -runs=1 "${regress_files[@]}" >"$build/$t.regress.log" 2>&1; then
      echo "fuzz.sh: $t fails on a regression input (see $build/$t.regress.log)" >&2
      findings=$((findings + 1))
    fi
  fi
  [[ ${#regress_files[@]} -gt 0 ]] && cp "${regress_files[@]}" "$work"
  for f in "${xfail_files[@]}"; do
    if "$bin/$t" -runs=1 "$f" >/dev/null 2>&1; then
      echo "fuzz.sh: $t: known failure $(basename "$f") passes now: rename it (drop 'xfail-')" >&2
    else
      echo "fuzz.sh: $t: known failure $(basename "$f") still fails (not counted)" >&2
    fi
  done
  before=$(find "$artifacts" -type f | wc -l)
  seeds=$(find "$work" -type f | wc -l)
  log=$build/$t.log
  # CPU time of the fuzzing process, measured by the kernel (user + system).
  /usr/bin/time -f '%U %S' -o "$build/$t.time" \
    "$bin/$t" "$work" ${seed:+-seed="$seed"} -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=1048576 \
      -artifact_prefix="$artifacts/" -print_final_stats=1 >"$log" 2>&1
  rc=$?
  after=$(find "$artifacts" -type f | wc -l)
  findings=$((findings + after - before))
  if [[ $rc -ne 0 && $after -eq $before ]]; then findings=$((findings + 1)); fi
  cpu=$(awk 'END { printf "%.1f", $(NF-1) + $NF }' "$build/$t.time")
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  size=$(find "$work" -type f | wc -l)
  rows+=("$(printf '%-24s %8s %10s %7s %7s %9s' "$t" "$cpu" "${execs:-?}" "$seeds" "$size" "$findings")")
  if [[ $findings -ne 0 ]]; then
    status=1
    echo "fuzz.sh: $t found something (exit $rc); log: $log; artifacts: $artifacts" >&2
    grep -m5 -E 'ERROR|SUMMARY|fuzz check failed|runtime error' "$log" >&2
  fi
done
printf '%-24s %8s %10s %7s %7s %9s\n' target cpu-s execs seeds corpus findings
printf '%s\n' "${rows[@]}"
exit $status
