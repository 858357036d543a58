"""Reads morph-stats --json of a packed file: whether every position channel's measured max
error is below 2e-5, and whether the position payloads plus the file's graph and table sections
(GRPH, TABS) take at most 5,982 bytes."""
import json
import sys

report = json.load(open(sys.argv[1]))
channels = [c for t in report["targets"] for c in t["channels"] if c["channel"] == "position"]
worst = max(c["errors"]["max"] for c in channels)
payloads = sum(c["payload_bytes"] for c in channels)
sections = sum(s["size"] for s in report["sizes"]["sections"] if s["type"] in ("GRPH", "TABS"))
print("max error below 2e-5:", worst < 2e-5)
print("position payloads and graph sections at most 5982 bytes:", payloads + sections <= 5982, payloads, sections)
