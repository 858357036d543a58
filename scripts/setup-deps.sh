#!/usr/bin/env bash
# Installs the Debian packages morphpack needs to build and test, only those missing.
# Says what it installs; does nothing (and needs no root) when everything is there.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libdraco-dev libtinygltf-dev libglm-dev libcli11-dev libmeshoptimizer-dev libstb-dev
  libgtest-dev libbenchmark-dev llvm-14-tools python3 xz-utils time
)
# Optional extras for the fuzz and sanitizer runs (clang's runtime), the glTF client tests and
# the morph-stats HTML report test (headless chromium).
if [[ "${MORPHPACK_WITH_EXTRAS:-1}" == 1 ]]; then
  packages+=(clang libclang-rt-14-dev nodejs npm chromium)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
# node may come from outside Debian (e.g. a preinstalled Node.js); accept it.
if command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1; then
  filtered=()
  for p in "${missing[@]}"; do [[ "$p" == nodejs || "$p" == npm ]] || filtered+=("$p"); done
  missing=("${filtered[@]}")
fi

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "setup-deps: all build and test packages are installed"
  exit 0
fi
echo "setup-deps: installing missing Debian packages: ${missing[*]}"
if [[ $(id -u) -ne 0 ]]; then
  SUDO=sudo
else
  SUDO=
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup-deps: done"
