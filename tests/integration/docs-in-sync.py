#!/usr/bin/env python3
"""Checks that every example embedded in docs/integration.md is the tested file it names.

A block is marked `<!-- file: PATH -->` on the line before its code fence. With --update the
blocks are rewritten from the files. Exit 0 when in sync, 1 when not (with a diff).
"""
import difflib
import os
import re
import sys

root = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
doc_path = os.path.join(root, "docs", "integration.md")
doc = open(doc_path, encoding="utf-8").read()
pattern = re.compile(r"<!-- file: (?P<path>\S+) -->\n(?P<fence>```+)(?P<lang>\w*)\n(?P<body>.*?)(?P=fence)\n", re.S)
update = "--update" in sys.argv[1:]
bad = 0
count = 0


def replace(m):
    global bad, count
    count += 1
    path = m.group("path")
    want = open(os.path.join(root, path), encoding="utf-8").read()
    if not want.endswith("\n"):
        want += "\n"
    if m.group("body") != want:
        if not update:
            bad += 1
            sys.stdout.writelines(difflib.unified_diff(
                m.group("body").splitlines(True), want.splitlines(True),
                "docs/integration.md (" + path + ")", path))
        return "<!-- file: %s -->\n%s%s\n%s%s\n" % (path, m.group("fence"), m.group("lang"), want, m.group("fence"))
    return m.group(0)


new = pattern.sub(replace, doc)
if count == 0:
    print("docs-in-sync: FAIL: no '<!-- file: PATH -->' blocks in docs/integration.md")
    sys.exit(1)
if update:
    if new != doc:
        open(doc_path, "w", encoding="utf-8").write(new)
    print("docs-in-sync: updated %d blocks" % count)
    sys.exit(0)
if bad:
    print("docs-in-sync: FAIL: %d of %d examples differ from their files "
          "(run tests/integration/docs-in-sync.py --update)" % (bad, count))
    sys.exit(1)
print("docs-in-sync: PASS (%d examples)" % count)
