#!/usr/bin/env bash
# A MORPH_RUN wrapper for the build-system tests: appends "<tool> <output>" to $MORPH_LOG (one
# line per step that ran), then runs the command. The output is the argument after -o.
set -euo pipefail
tool=$(basename "$1")
out=
prev=
for a in "$@"; do
  [[ "$prev" == -o ]] && out=$a
  prev=$a
done
printf '%s %s\n' "$tool" "$out" >> "${MORPH_LOG:?MORPH_LOG is not set}"
exec "$@"
