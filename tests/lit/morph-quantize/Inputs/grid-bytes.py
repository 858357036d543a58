"""Reads morph-stats --json of a packed file: whether every position channel's measured max
error is below MAX_ERROR (default 2e-5), and whether the position payloads plus the file's graph
and table sections (GRPH, TABS) take at most MAX_BYTES (default 5,982) bytes.
Usage: grid-bytes.py STATS.json [MAX_BYTES [MAX_ERROR]]"""
import json
import sys

report = json.load(open(sys.argv[1]))
max_bytes = int(sys.argv[2]) if len(sys.argv) > 2 else 5982
max_error = sys.argv[3] if len(sys.argv) > 3 else "2e-5"
channels = [c for t in report["targets"] for c in t["channels"] if c["channel"] == "position"]
worst = max(c["errors"]["max"] for c in channels)
payloads = sum(c["payload_bytes"] for c in channels)
sections = sum(s["size"] for s in report["sizes"]["sections"] if s["type"] in ("GRPH", "TABS"))
print("max error below %s:" % max_error, worst < float(max_error))
print("position payloads and graph sections at most %d bytes:" % max_bytes, payloads + sections <= max_bytes,
      payloads, sections)
