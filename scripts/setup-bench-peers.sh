#!/usr/bin/env bash
# Installs the peers of the rate-distortion benchmark (scripts/bench-rd.py) from the npm registry:
# gltfpack and the glTF-Transform CLI, at pinned versions, into a directory outside the source
# tree (default ~/.cache/morphpack-bench-peers; override with the first argument or
# $MORPHPACK_BENCH_PEERS). Idempotent: does nothing when both are already installed at those
# versions. Prints the directory to pass to `scripts/bench-rd.py --peers DIR`.
set -euo pipefail
dir="${1:-${MORPHPACK_BENCH_PEERS:-$HOME/.cache/morphpack-bench-peers}}"
gltfpack_version=1.3.0
transform_version=4.5.1
if ! command -v npm >/dev/null 2>&1; then
  echo "setup-bench-peers: npm not found; bench-rd.py will leave the peer columns empty" >&2
  exit 1
fi
have() {  # have PACKAGE VERSION: is PACKAGE@VERSION installed in $dir?
  local pj="$dir/node_modules/$1/package.json"
  [ -f "$pj" ] && node -e 'process.exit(require(process.argv[1]).version === process.argv[2] ? 0 : 1)' "$pj" "$2"
}
if ! have gltfpack "$gltfpack_version" || ! have @gltf-transform/cli "$transform_version"; then
  mkdir -p "$dir"
  [ -f "$dir/package.json" ] || echo '{"name": "morphpack-bench-peers", "private": true}' > "$dir/package.json"
  (cd "$dir" && npm install --no-audit --no-fund --loglevel=error --save-exact \
     "gltfpack@$gltfpack_version" "@gltf-transform/cli@$transform_version" >/dev/null)
fi
echo "$dir"
