#!/usr/bin/env python3
"""Writes target files byte by byte (docs/format.md), with correct checksums, for the
reliability tests: files whose counts claim more than they hold, and large inputs.

  craft.py small OUT                 a valid 4-vertex file (one sparse position channel)
  craft.py huge-claim OUT [--packed] [--storage dense|sparse|quantized]
                                     a base claiming 2^26 vertices and a channel claiming
                                     2^26 entries, with a 48-byte payload
  craft.py huge-targets OUT          a TGTS section claiming 2^32-1 targets
  craft.py huge-base OUT             a valid file: a base of 2^26 vertices, a 2-entry sparse channel
  craft.py large OUT --vertices N    a valid file with one dense position channel of N vertices
"""
import argparse
import struct
import sys
import zlib

KIND = {"dense": 0, "sparse": 1, "quantized": 2}


def string(s):
    b = s.encode()
    return struct.pack("<I", len(b)) + b


def base_section(vertex_count):
    out = struct.pack("<I", 1)
    out += string("") + struct.pack("<IIIQQ", 0, 0, vertex_count, 1, 2)
    out += struct.pack("<6f", -1, -1, -1, 1, 1, 1)
    return out


def channel_desc(storage, entries, section, step=0.0):
    out = struct.pack("<BBBBI", 0, KIND[storage], 3, 0, 0) + string("")
    out += struct.pack("<Ifd", entries, step, 0.0) + struct.pack("<I", section)
    return out


def targets_section(channels, count=None):
    """channels: list of (storage, entries, step); one target 'smile' holding them."""
    out = struct.pack("<I", 1 if count is None else count)
    out += string("smile") + struct.pack("<II", 0, len(channels))
    for i, (storage, entries, step) in enumerate(channels):
        out += channel_desc(storage, entries, 2 + i, step)
    return out


def container(sections, packed=False):
    """sections: list of (fourcc bytes, payload bytes)."""
    header_size, entry_size = 32, 24
    off = (header_size + entry_size * len(sections) + 7) & ~7
    offsets = []
    for _, data in sections:
        offsets.append(off)
        off = (off + len(data) + 7) & ~7
    file_size = offsets[-1] + len(sections[-1][1])
    head = b"MRPH" + struct.pack("<HHIIQ", 1, 0, 1 if packed else 0, len(sections), file_size)
    table = b"".join(struct.pack("<4sIQQ", t, zlib.crc32(d), o, len(d))
                     for (t, d), o in zip(sections, offsets))
    crc = zlib.crc32(table, zlib.crc32(head))
    out = bytearray(head + struct.pack("<II", crc, 0) + table)
    for (_, d), o in zip(sections, offsets):
        out += b"\0" * (o - len(out))
        out += d
    assert len(out) == file_size
    return bytes(out)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("kind", choices=["small", "huge-claim", "huge-targets", "huge-base", "large"])
    p.add_argument("out")
    p.add_argument("--packed", action="store_true")
    p.add_argument("--storage", choices=sorted(KIND), default="dense")
    p.add_argument("--vertices", type=int, default=1 << 20)
    a = p.parse_args()
    if a.kind == "small":
        payload = struct.pack("<II6f", 1, 3, 0.5, 0, 0, -1, 2, 3)
        data = container([(b"BASE", base_section(4)), (b"TGTS", targets_section([("sparse", 2, 0.0)])),
                          (b"CHAN", payload)], a.packed)
    elif a.kind == "huge-claim":
        n = 1 << 26
        step = 0.5 if a.storage == "quantized" else 0.0
        payload = bytes(48)
        data = container([(b"BASE", base_section(n)), (b"TGTS", targets_section([(a.storage, n, step)])),
                          (b"CHAN", payload)], a.packed)
    elif a.kind == "huge-base":
        payload = struct.pack("<II6f", 1, 3, 0.5, 0, 0, -1, 2, 3)
        data = container([(b"BASE", base_section(1 << 26)), (b"TGTS", targets_section([("sparse", 2, 0.0)])),
                          (b"CHAN", payload)], a.packed)
    elif a.kind == "huge-targets":
        data = container([(b"BASE", base_section(4)),
                          (b"TGTS", targets_section([("sparse", 2, 0.0)], count=0xFFFFFFFF)),
                          (b"CHAN", struct.pack("<II6f", 1, 3, 0.5, 0, 0, -1, 2, 3))], a.packed)
    else:
        n = a.vertices
        # Deltas 1, 2, 3, ... as float32 (all nonzero, all finite); built without a Python loop.
        import array
        values = array.array("f", range(1, 3 * n + 1))
        if sys.byteorder != "little":
            values.byteswap()
        data = container([(b"BASE", base_section(n)), (b"TGTS", targets_section([("dense", n, 0.0)])),
                          (b"CHAN", values.tobytes())], a.packed)
    with open(a.out, "wb") as f:
        f.write(data)


if __name__ == "__main__":
    main()
