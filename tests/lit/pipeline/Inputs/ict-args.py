#!/usr/bin/env python3
"""Usage: ict-args.py DIR  -- prints a morph-diff response file (one argument per line) for the
ICT-FaceKit expressions unpacked in DIR: the neutral mesh first, then every other .obj in
byte order of the file names (so that the target order does not depend on the filesystem)."""
import os
import sys

folder = os.path.join(sys.argv[1], "FaceXModel")
names = sorted(n for n in os.listdir(folder) if n.endswith(".obj"))
base = "generic_neutral_mesh.obj"
if base not in names:
    sys.exit("ict-args: %s has no %s" % (folder, base))
for name in [base] + [n for n in names if n != base]:
    print(os.path.join(folder, name))
