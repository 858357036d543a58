#!/usr/bin/env python3
"""Usage: flip-byte.py FILE OFFSET  -- inverts every bit of the byte at OFFSET, in place."""
import sys

path, offset = sys.argv[1], int(sys.argv[2])
data = bytearray(open(path, "rb").read())
if not 0 <= offset < len(data):
    sys.exit("flip-byte: offset %d is outside the %d-byte file" % (offset, len(data)))
data[offset] ^= 0xFF
open(path, "wb").write(data)
