#!/usr/bin/env python3
"""Usage: doc-examples.py PAGE.md  -- prints the ```sh blocks of the page's EXAMPLES section as
one shell script (so that a test can run the documented examples exactly as written)."""
import sys

lines = open(sys.argv[1], encoding="utf-8").read().splitlines()
out, in_examples, in_block = [], False, False
for line in lines:
    if line.startswith("## "):
        in_examples = line.strip() == "## EXAMPLES"
        continue
    if in_examples and line.strip() == "```sh":
        in_block = True
    elif in_block and line.strip() == "```":
        in_block = False
    elif in_block:
        out.append(line)
if not out:
    sys.exit("doc-examples: %s has no ```sh block under ## EXAMPLES" % sys.argv[1])
print("\n".join(out))
