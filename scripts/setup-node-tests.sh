#!/usr/bin/env bash
# Installs the npm packages of the glTF client tests (Khronos glTF-Validator and three.js) into
# tests/gltf-clients/node_modules with `npm ci`, from the committed package-lock.json.
# Idempotent and quiet: does nothing when the installed packages already match the lock file.
# Without node/npm it says so and exits 0; the lit tests that need them then report UNSUPPORTED.
set -euo pipefail
dir="$(cd "$(dirname "$0")/../tests/gltf-clients" && pwd)"
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  echo "setup-node-tests: node/npm not found; the glTF client tests will be UNSUPPORTED" >&2
  exit 0
fi
stamp="$dir/node_modules/.morphpack-lock.sha256"
want="$(sha256sum "$dir/package-lock.json" | cut -d' ' -f1)"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] &&
   [ -d "$dir/node_modules/three" ] && [ -d "$dir/node_modules/gltf-validator" ]; then
  exit 0
fi
(cd "$dir" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
echo "$want" > "$stamp"
