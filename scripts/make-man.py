#!/usr/bin/env python3
"""Turns the tool pages docs/tools/*.md into roff man pages (section 1).

Usage: make-man.py [--version V] [--check] -o OUTDIR PAGE.md...

Handles the Markdown the tool pages use: '#' title, '##' sections, '###' subsections,
paragraphs, fenced code blocks, '-'/'*' and numbered lists (one level, with continuation
lines), pipe tables, and inline `code`, **bold**, *emphasis* and [text](link). An OPTIONS table
whose first column is the option becomes a tagged list (.TP); other tables go through tbl.
The output depends only on the input text and --version (no date), so repeated builds give
the same bytes. Python 3 standard library only.
"""

import argparse
import os
import re
import sys
import unicodedata

# Characters the pages use that roff spells with a named glyph.
GLYPHS = {
    "\u2014": r"\(em",  # em dash
    "\u2013": r"\(en",  # en dash
    "\u00b7": r"\(md",  # middle dot
    "\u2192": r"\(->",  # right arrow
    "\u2190": r"\(<-",
    "\u00d7": r"\(mu",  # multiplication sign
    "\u2264": r"\(<=",
    "\u2265": r"\(>=",
    "\u2248": r"\(~~",
    "\u00b1": r"\(+-",
    "\u2026": "...",
    "\u2018": r"\(oq",
    "\u2019": r"\(cq",
    "\u201c": r"\(lq",
    "\u201d": r"\(rq",
}


# ASCII stand-ins for terminals without the glyph (groff -Tascii under the C locale): declared
# with .fchar, which applies only where the output device lacks the character.
FALLBACKS = {
    "md": "|", "em": "\\-\\-", "en": "\\-", "->": "\\->", "<-": "<\\-", "mu": "x",
    "<=": "<=", ">=": ">=", "~~": "~", "+-": "+\\-", "oq": "`", "cq": "'", "lq": "\"",
    "rq": "\"",
}


def fallback_for(name):
    """The .fchar stand-in for a glyph name ("md", "u03A3") or None."""
    if name in FALLBACKS:
        return FALLBACKS[name]
    if name.startswith("u"):
        try:
            words = unicodedata.name(chr(int(name[1:], 16))).split()
        except (ValueError, OverflowError):
            return "?"
        return words[-1].capitalize() if words[-1].isalpha() else "?"
    return None


def escape(text):
    """Escapes plain text for roff (no font changes)."""
    out = []
    for ch in text:
        if ch == "\\":
            out.append(r"\e")
        elif ch == "-":
            out.append(r"\-")
        elif ch in GLYPHS:
            out.append(GLYPHS[ch])
        elif ord(ch) > 126:
            # Any other non-ASCII character as a groff Unicode escape (no preconv needed).
            out.append("\\[u%04X]" % ord(ch))
        else:
            out.append(ch)
    return "".join(out)


INLINE = re.compile(
    r"(?P<code>`+)(?P<codetext>.+?)(?P=code)"
    r"|\*\*(?P<bold>.+?)\*\*"
    r"|(?<![\w*])\*(?P<em>[^*\s](?:[^*]*[^*\s])?)\*(?![\w*])"
    r"|(?<![\w_])_(?P<em2>[^_\s](?:[^_]*[^_\s])?)_(?![\w_])"
    r"|\[(?P<linktext>[^\]]+)\]\((?P<url>[^)\s]+)\)"
)


def inline(text):
    """Converts inline Markdown to roff with font escapes."""
    out = []
    pos = 0
    for m in INLINE.finditer(text):
        out.append(escape(text[pos:m.start()]))
        if m.group("code"):
            out.append(r"\fB" + escape(m.group("codetext").strip()) + r"\fR")
        elif m.group("bold") is not None:
            out.append(r"\fB" + inline(m.group("bold")) + r"\fR")
        elif m.group("em") is not None:
            out.append(r"\fI" + inline(m.group("em")) + r"\fR")
        elif m.group("em2") is not None:
            out.append(r"\fI" + inline(m.group("em2")) + r"\fR")
        else:
            label = inline(m.group("linktext"))
            url = m.group("url")
            if re.match(r"^[a-z]+://", url):
                out.append(label + " <" + escape(url) + ">")
            else:
                # Links between pages of the docs: name the page, as man pages do.
                target = os.path.basename(url.split("#")[0])
                stem = target[:-3] if target.endswith(".md") else target
                if stem.startswith("morph-"):
                    out.append(label + "(1)" if label == escape(stem) else label + " (" + escape(stem) + "(1))")
                else:
                    out.append(label)
        pos = m.end()
    out.append(escape(text[pos:]))
    return "".join(out)


def text_line(roff):
    """Protects a line that would start with a control character."""
    if roff.startswith(".") or roff.startswith("'"):
        return r"\&" + roff
    return roff


def split_row(line):
    line = line.strip()
    if line.startswith("|"):
        line = line[1:]
    if line.endswith("|") and not line.endswith("\\|"):
        line = line[:-1]
    cells, cur, i = [], [], 0
    in_code = False
    while i < len(line):
        c = line[i]
        if c == "\\" and i + 1 < len(line) and line[i + 1] == "|":
            cur.append("|")
            i += 2
            continue
        if c == "`":
            in_code = not in_code
        if c == "|" and not in_code:
            cells.append("".join(cur).strip())
            cur = []
        else:
            cur.append(c)
        i += 1
    cells.append("".join(cur).strip())
    return cells


def is_table_rule(line):
    return bool(re.match(r"^\s*\|?\s*:?-{3,}:?\s*(\|\s*:?-{3,}:?\s*)*\|?\s*$", line))


class Converter:
    def __init__(self, path, version):
        self.path = path
        self.version = version
        self.out = []
        self.section = ""
        self.uses_tbl = False

    def emit(self, line):
        self.out.append(line)

    def paragraph(self, lines):
        text = " ".join(l.strip() for l in lines)
        if self.section == "NAME":
            # "tool — what it does" -> "tool \- what it does", the form whatis/apropos read.
            m = re.match(r"^(\S+)\s+(?:\u2014|--|-)\s+(.*)$", text)
            if m:
                self.emit(text_line(escape(m.group(1)) + r" \- " + inline(m.group(2))))
                return
        self.emit(".PP")
        self.emit(text_line(inline(text)))

    def code_block(self, lines):
        self.emit(".PP")
        self.emit(".RS 4")
        self.emit(".nf")
        self.emit(r".ft CR")
        for l in lines:
            self.emit(text_line(escape(l.rstrip())))
        self.emit(".ft R")
        self.emit(".fi")
        self.emit(".RE")

    def table(self, rows):
        header, body = rows[0], rows[1:]
        first = header[0].strip("` ").lower() if header else ""
        if self.section == "OPTIONS" or first in ("option", "flag"):
            cols = [h.strip().lower() for h in header]
            for r in body:
                r = r + [""] * (len(header) - len(r))
                self.emit(".TP")
                self.emit(text_line(inline(r[0])))
                parts = []
                for name, cell in zip(cols[1:], r[1:]):
                    if name == "default":
                        continue
                    parts.append(inline(cell))
                desc = " ".join(p for p in parts if p)
                if "default" in cols:
                    d = r[cols.index("default")].strip()
                    if d.lower() == "required":
                        desc += (" " if desc else "") + "(required)"
                    elif d:
                        desc += (" " if desc else "") + "(default: " + inline(d) + ")"
                self.emit(text_line(desc))
            return
        self.uses_tbl = True
        n = len(header)
        self.emit(".PP")
        self.emit(".TS")
        self.emit("tab(\x1f) allbox;")
        self.emit(" ".join(["lb"] * n))
        self.emit(" ".join(["l"] * n) + ".")
        for r in [header] + body:
            r = (r + [""] * n)[:n]
            cells = []
            for c in r:
                cell = inline(c)
                cells.append("T{\n" + text_line(cell) + "\nT}" if len(c) > 30 else (cell or r"\&"))
            self.emit("\x1f".join(cells))
        self.emit(".TE")

    def list_block(self, items, ordered):
        for i, item in enumerate(items, 1):
            self.emit(".IP " + (f"{i}." if ordered else r"\(bu") + (" 4" if ordered else " 2"))
            self.emit(text_line(inline(" ".join(l.strip() for l in item))))

    def convert(self, text):
        lines = text.split("\n")
        title = None
        i = 0
        para = []

        def flush():
            if para:
                self.paragraph(para)
                para.clear()

        body_start = len(self.out)
        while i < len(lines):
            line = lines[i]
            stripped = line.strip()
            if stripped.startswith("```") or stripped.startswith("~~~"):
                flush()
                fence = stripped[:3]
                block = []
                i += 1
                while i < len(lines) and not lines[i].strip().startswith(fence):
                    block.append(lines[i])
                    i += 1
                i += 1
                self.code_block(block)
                continue
            m = re.match(r"^(#{1,6})\s+(.*?)\s*#*\s*$", line)
            if m:
                flush()
                level, head = len(m.group(1)), m.group(2)
                if level == 1 and title is None:
                    title = head.strip("` ")
                elif level <= 2:
                    self.section = head.upper()
                    self.emit(".SH " + escape(self.section))
                else:
                    self.emit(".SS " + inline(head))
                i += 1
                continue
            if stripped.startswith("|") and i + 1 < len(lines) and is_table_rule(lines[i + 1]):
                flush()
                rows = [split_row(line)]
                i += 2
                while i < len(lines) and lines[i].strip().startswith("|"):
                    rows.append(split_row(lines[i]))
                    i += 1
                self.table(rows)
                continue
            lm = re.match(r"^(\s*)([-*+]|\d+[.)])\s+(.*)$", line)
            if lm and not para:
                ordered = lm.group(2)[0].isdigit()
                items = []
                while i < len(lines):
                    l = lines[i]
                    m2 = re.match(r"^(\s*)([-*+]|\d+[.)])\s+(.*)$", l)
                    if m2 and (m2.group(2)[0].isdigit()) == ordered:
                        items.append([m2.group(3)])
                    elif l.strip() and (l.startswith(" ") or l.startswith("\t")) and items:
                        items[-1].append(l)
                    else:
                        break
                    i += 1
                self.list_block(items, ordered)
                continue
            if not stripped:
                flush()
                i += 1
                continue
            if re.match(r"^\s*(---+|\*\*\*+)\s*$", line):
                flush()
                i += 1
                continue
            para.append(line)
            i += 1
        flush()

        if title is None:
            raise ValueError("no '# title' line")
        name = title.split()[0]
        head = []
        if self.uses_tbl:
            head.append("'\\\" t")
        head.append('.\\" Generated by scripts/make-man.py from ' + os.path.basename(self.path) +
                    "; do not edit.")
        head.append('.TH "' + escape(name.upper()) + '" "1" "" "morphpack ' + escape(self.version) +
                    '" "morphpack manual"')
        body = "\n".join(self.out[body_start:])
        used = sorted(set(re.findall(r"\\\((..)", body)) | set(re.findall(r"\\\[(u[0-9A-F]{4,6})\]", body)))
        for g in used:
            stand_in = fallback_for(g)
            if stand_in is not None:
                head.append(".fchar " + ("\\(" + g if len(g) == 2 else "\\[" + g + "]") + " " + stand_in)
        head.append(".nh")  # no hyphenation: flags must read as typed
        head.append(".ad l")
        self.out[body_start:body_start] = head
        return name, "\n".join(self.out) + "\n"


def main(argv):
    ap = argparse.ArgumentParser(description="Markdown tool pages -> roff man pages")
    ap.add_argument("pages", nargs="+", help="docs/tools/*.md")
    ap.add_argument("-o", "--output-dir", required=True, help="where NAME.1 files go")
    ap.add_argument("--version", default="", help="version printed in the page footer")
    args = ap.parse_args(argv)
    os.makedirs(args.output_dir, exist_ok=True)
    status = 0
    for page in args.pages:
        try:
            with open(page, encoding="utf-8") as f:
                text = f.read()
            name, roff = Converter(page, args.version).convert(text)
        except (OSError, UnicodeDecodeError, ValueError) as e:
            print(f"make-man.py: error: '{page}': {e}", file=sys.stderr)
            status = 2
            continue
        dest = os.path.join(args.output_dir, name + ".1")
        tmp = dest + ".tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(roff)
        os.replace(tmp, dest)
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
