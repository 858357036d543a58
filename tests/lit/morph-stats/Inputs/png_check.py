"""PNG checks for the morph-stats picture tests, with the standard library only (zlib).

  png_check.py info PNG...        one line per file: size, colour type, share of pixels that
                                  differ from the top-left (background) pixel, share of saturated
                                  (heat-coloured, not grey) pixels, distinct colours,
                                  SHA-256 of the decoded pixels; fails unless the file is a valid
                                  PNG (signature, chunk CRCs, IHDR, IDAT inflates to the image)
  png_check.py notblank MIN_SHARE MIN_COLOURS PNG...
                                  also fails when a picture is (nearly) blank
  png_check.py region X0 Y0 X1 Y1 PNG
                                  pixels in the box that are not near-white/grey, i.e. carry
                                  heat-map colour (saturated), and the share that is not white
"""
import hashlib
import struct
import sys
import zlib


def fail(msg):
    sys.exit("png_check: " + msg)


def decode(path):
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        fail("%s: not a PNG signature" % path)
    pos, chunks = 8, []
    while pos < len(data):
        if pos + 8 > len(data):
            fail("%s: truncated chunk header" % path)
        length, ctype = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        crc = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])[0]
        if zlib.crc32(ctype + body) & 0xffffffff != crc:
            fail("%s: bad CRC in chunk %r" % (path, ctype))
        chunks.append((ctype, body))
        pos += 12 + length
        if ctype == b"IEND":
            break
    if chunks[0][0] != b"IHDR" or chunks[-1][0] != b"IEND":
        fail("%s: IHDR must come first and IEND last" % path)
    w, h, depth, ctype, comp, filt, interlace = struct.unpack(">IIBBBBB", chunks[0][1])
    if depth != 8 or ctype not in (2, 6) or comp or filt or interlace:
        fail("%s: unsupported IHDR (depth %d, colour type %d, interlace %d)" % (path, depth, ctype, interlace))
    bpp = 3 if ctype == 2 else 4
    raw = zlib.decompress(b"".join(b for t, b in chunks if t == b"IDAT"))
    stride = w * bpp
    if len(raw) != h * (stride + 1):
        fail("%s: IDAT holds %d bytes, %dx%d needs %d" % (path, len(raw), w, h, h * (stride + 1)))
    rows, prev = [], bytearray(stride)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
            elif f != 0:
                fail("%s: bad filter type %d in row %d" % (path, f, y))
        rows.append(bytes(line))
        prev = line
    pixels = [bytes(r[x * bpp:x * bpp + 3]) for r in rows for x in range(w)]
    return w, h, ctype, pixels


def info(path):
    w, h, ctype, px = decode(path)
    bg = px[0]
    share = sum(1 for p in px if p != bg) / len(px)
    colours = len(set(px))
    heat = sum(1 for p in px if max(p) - min(p) > 60) / len(px)
    digest = hashlib.sha256(b"".join(px)).hexdigest()[:16]
    return w, h, ctype, share, heat, colours, digest


def main():
    cmd, args = sys.argv[1], sys.argv[2:]
    if cmd == "info" or cmd == "notblank":
        min_share = float(args.pop(0)) if cmd == "notblank" else 0
        min_colours = int(args.pop(0)) if cmd == "notblank" else 0
        for path in args:
            w, h, ctype, share, heat, colours, digest = info(path)
            name = path.replace("\\", "/").split("/")[-1]
            print("%s: %dx%d colour-type %d, %.1f%% foreground, %.1f%% heat-coloured, %d colours, pixels %s" %
                  (name, w, h, ctype, 100 * share, 100 * heat, colours, digest))
            if share < min_share or colours < min_colours:
                fail("%s looks blank: %.3f foreground (< %g) or %d colours (< %d)" %
                     (path, share, min_share, colours, min_colours))
    elif cmd == "region":
        x0, y0, x1, y1 = map(int, args[:4])
        w, h, ctype, px = decode(args[4])
        if x1 > w or y1 > h:
            fail("%s is %dx%d, smaller than the box" % (args[4], w, h))
        box = [px[y * w + x] for y in range(y0, y1) for x in range(x0, x1)]
        coloured = sum(1 for p in box if max(p) - min(p) > 60)
        nonwhite = sum(1 for p in box if min(p) < 235)
        print("%dx%d screenshot; box %d,%d-%d,%d: %.1f%% not white, %.1f%% heat-coloured" %
              (w, h, x0, y0, x1, y1, 100 * nonwhite / len(box), 100 * coloured / len(box)))
    else:
        fail("unknown command " + cmd)


main()
