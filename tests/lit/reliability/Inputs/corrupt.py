#!/usr/bin/env python3
"""Writes a corrupted copy of a file: corrupt.py IN OUT (--truncate N | --flip-bit B |
--xor-byte OFFSET VALUE | --section-byte INDEX DELTA VALUE). --section-byte XORs VALUE into the
byte DELTA bytes into section INDEX (found through the file's own section table)."""
import argparse
import struct

p = argparse.ArgumentParser()
p.add_argument("input")
p.add_argument("output")
g = p.add_mutually_exclusive_group(required=True)
g.add_argument("--truncate", type=int)
g.add_argument("--flip-bit", type=int)
g.add_argument("--xor-byte", type=int, nargs=2)
g.add_argument("--section-byte", type=int, nargs=3)
a = p.parse_args()
data = bytearray(open(a.input, "rb").read())
if a.truncate is not None:
    data = data[:a.truncate]
elif a.flip_bit is not None:
    data[a.flip_bit // 8] ^= 1 << (a.flip_bit % 8)
elif a.xor_byte is not None:
    data[a.xor_byte[0]] ^= a.xor_byte[1]
else:
    index, delta, value = a.section_byte
    _, _, offset, size = struct.unpack_from("<4sIQQ", data, 32 + 24 * index)
    assert 0 <= delta < size, "offset outside the section"
    data[offset + delta] ^= value
open(a.output, "wb").write(bytes(data))
