"""Prints each base NORMAL of a .gltf written by morph-gltf or morph-apply (one primitive, the
buffer a base64 data URI; json.load fails on JSON that is not valid UTF-8 JSON): one line per
vertex, "x y z |n|", %.6g."""
import base64
import json
import math
import struct
import sys

with open(sys.argv[1], "rb") as f:
    doc = json.loads(f.read().decode("utf-8"))
buf = base64.b64decode(doc["buffers"][0]["uri"].split(",", 1)[1])
acc = doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"]]
view = doc["bufferViews"][acc["bufferView"]]
off = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
for v in range(acc["count"]):
    x, y, z = struct.unpack_from("<3f", buf, off + 12 * v)
    print("%.6g %.6g %.6g %.6g" % (x, y, z, math.sqrt(x * x + y * y + z * z)))
