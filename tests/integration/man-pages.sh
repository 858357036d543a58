#!/usr/bin/env bash
# Checks the man pages made from docs/tools/*.md: every page converts, renders with groff
# without warnings, has the sections a tool page must have, gives the same bytes twice, and the
# build's man/man1 pages are up to date with the docs.
# Usage: man-pages.sh [--build BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build=
[[ "${1:-}" == --build ]] && build=$2
work=$(mktemp -d "${TMPDIR:-/tmp}/morphpack-man.XXXXXX")
trap 'rm -rf "$work"' EXIT
fail() { echo "man-pages: FAIL: $*" >&2; exit 1; }
version=$(sed -n 's/^project(morphpack VERSION \([0-9.]*\).*/\1/p' "$root/CMakeLists.txt")

pages=("$root"/docs/tools/morph-*.md)
python3 "$root/scripts/make-man.py" --version "$version" -o "$work/a" "${pages[@]}"
python3 "$root/scripts/make-man.py" --version "$version" -o "$work/b" "${pages[@]}"
diff -r "$work/a" "$work/b" > /dev/null || fail "two runs gave different pages"
for p in "${pages[@]}"; do
  name=$(basename "$p" .md)
  m=$work/a/$name.1
  [[ -f "$m" ]] || fail "no $name.1"
  # groff: -t for tables, -ww all warnings, -z no output; any message is a failure.
  groff -t -man -Tutf8 -ww -z "$m" > "$work/groff.err" 2>&1 || true
  groff -t -man -Tascii -ww -z "$m" >> "$work/groff.err" 2>&1 || true  # man under LANG=C
  [[ ! -s "$work/groff.err" ]] || { cat "$work/groff.err" >&2; fail "$name.1: groff warnings"; }
  text=$(groff -t -man -Tascii -P-cbou "$m" 2>/dev/null)
  for section in NAME SYNOPSIS DESCRIPTION OPTIONS "EXIT STATUS" EXAMPLES; do
    grep -qx "$section" <<< "$text" || fail "$name.1 has no $section section"
  done
  # whatis/apropos read "name \- summary" from NAME.
  sed -n '/^\.SH NAME$/{n;p;q}' "$m" | grep -qF "${name//-/\\-} \\- " || fail "$name.1: NAME is not 'name \\- summary'"
  # Every option in the page's OPTIONS table shows up, with its dashes as typed.
  while read -r opt; do
    grep -qF -- "$opt" <<< "$text" || fail "$name.1: option $opt lost"
  done < <(sed -n '/^## OPTIONS/,/^## /p' "$p" | grep -o '^| `--[a-z0-9-]*' | sed 's/^| `//')
  if [[ -n "$build" ]]; then
    cmp -s "$m" "$build/man/man1/$name.1" || fail "$build/man/man1/$name.1 is missing or stale"
  fi
done
echo "man-pages: PASS (${#pages[@]} pages)"
