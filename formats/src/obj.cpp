#include "morphpack/formats/obj.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <system_error>
#include <vector>

namespace morphpack {

namespace {

constexpr uint32_t kNoNormal = 0xffffffffu;

inline bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

inline const char* skipSpace(const char* p, const char* e) {
  if (p < e && *p == ' ') ++p;  // the usual single separator, then whatever else there is
  while (p < e && isSpace(*p)) ++p;
  return p;
}

inline const char* tokenEnd(const char* p, const char* e) {
  while (p < e && !isSpace(*p)) ++p;
  return p;
}

/// Reads the decimal digits at `p`, adding them to `m` (m = m * 10 + digit, wrapping; callers
/// reject what has too many digits) and counting them in `count`. It needs no end: the end `e`
/// of every statement the parser hands out points at a readable character that is not a digit
/// (the line's '\r' or '\n', or the '\0' after a copied line; see ObjParser::parse), so the
/// digits stop at `e` at the latest.
inline const char* scanDigits(const char* p, uint64_t& m, int& count) {
  const char* b = p;
  while (static_cast<unsigned>(*p - '0') <= 9) {
    m = m * 10 + static_cast<uint64_t>(*p - '0');
    ++p;
  }
  count += static_cast<int>(p - b);
  return p;
}

/// Recognizes [-]DIGITS[.DIGITS] with at most 15 digits in all (leading zeros included),
/// ending at `e` or a space: its digits as one integer `m`, `frac` of them after the point.
/// On success `end` is where it stops; false for anything else (nothing is read then).
inline bool scanDecimal(const char* p, const char* e, bool& neg, uint64_t& m, int& frac,
                        const char*& end) {
  const char* q = p;
  neg = *q == '-';
  if (neg) ++q;
  m = 0;
  int digits = 0;
  q = scanDigits(q, m, digits);
  if (digits == 0) return false;
  frac = 0;
  if (q < e && *q == '.') {
    ++q;
    q = scanDigits(q, m, frac);
    if (frac == 0) return false;
    digits += frac;
  }
  if (digits > 15 || (q != e && !isSpace(*q))) return false;
  end = q;
  return true;
}

/// The correctly rounded float of a number scanDecimal recognizes: false (nothing read) for
/// the rare values this cannot round exactly, which the caller's general path decides.
///
/// m / 10^k in double is one correctly rounded division of exact operands (m < 2^53,
/// 10^k <= 10^15), so it is the double nearest the decimal value x. Rounding that double to
/// float gives the float nearest x unless the double is exactly halfway between two floats
/// (x itself may lie on either side of that tie); ties, and results in float's subnormal
/// range, are left to the general path.
inline bool fastDecimal(const char*& p, const char* e, float& out) {
  static const double kPow10[16] = {1e0, 1e1, 1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                    1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};
  bool neg;
  uint64_t m;
  int frac;
  const char* q;
  if (!scanDecimal(p, e, neg, m, frac, q)) return false;
  double v = static_cast<double>(m) / kPow10[frac];
  uint64_t bits;
  std::memcpy(&bits, &v, 8);
  // Below float precision (the low 29 of double's 52 fraction bits): exactly 1000...0 is a tie.
  if ((bits & 0x1fffffffull) == 0x10000000ull) return false;
  float f = static_cast<float>(v);
  if (m != 0 && f < std::numeric_limits<float>::min()) return false;
  out = neg ? -f : f;
  p = q;
  return true;
}

/// The token as it appears in a message (quoted by the caller, cut when very long).
std::string shown(const char* b, const char* e) {
  constexpr size_t kMax = 40;
  size_t n = static_cast<size_t>(e - b);
  return n <= kMax ? std::string(b, n) : std::string(b, kMax) + "...";
}

std::string at(uint32_t line) { return "line " + std::to_string(line) + ": "; }

/// Kinds of element a face corner refers to.
enum Kind { kVertex = 0, kTexCoord = 1, kNormalKind = 2 };
const char* kKindIndexName[3] = {"face index", "texture coordinate index", "normal index"};
const char* kKindPlural[3] = {"vertices", "texture coordinates", "normals"};

/// A positive index beyond what had been read when its face was parsed; checked at the end.
struct ForwardRef {
  uint32_t line;
  Kind kind;
  int64_t index;  // 1-based, as written
};

class ObjParser {
 public:
  Result<Mesh> parse(const char* data, size_t size);
  /// readObjLike: false when the texts differ beyond their `v` lines (the caller parses then).
  bool parseLike(const char* data, size_t size, const char* like, size_t like_size,
                 const Mesh& like_mesh, Result<Mesh>& out);

 private:
  Status statement(const char* p, const char* e, uint32_t line);
  Status parseFloat(const char*& p, const char* e, uint32_t line, float& out, bool& found);
  Status parseVertex(const char* p, const char* e, uint32_t line);
  Status parseNormal(const char* p, const char* e, uint32_t line);
  Status parseTexCoord(const char* p, const char* e, uint32_t line);
  Status parseFace(const char* p, const char* e, uint32_t line);
  Status resolve(int64_t raw, Kind kind, uint32_t line, uint32_t& out);

  Mesh mesh_;
  std::vector<float> normals_;          // 3 per vn line
  uint32_t texcoord_count_ = 0;
  std::vector<uint32_t> corner_normal_; // per face corner (normal index or kNoNormal), lazily
  bool any_normal_ref_ = false;
  std::vector<uint32_t> face_nrm_;      // scratch: normal indices of the face being parsed
  std::vector<ForwardRef> forward_;
  std::string joined_;                  // scratch for `\` continued lines
};

Status ObjParser::parseFloat(const char*& p, const char* e, uint32_t line, float& out,
                             bool& found) {
  p = skipSpace(p, e);
  found = false;
  if (p >= e || *p == '#') return Status::ok();
  if (*p != '+') {
    // Fast paths, each taken only when it gives exactly what the general path below gives.
    // 1. A plain decimal of at most 15 digits (see fastDecimal).
    if (fastDecimal(p, e, out)) {
      found = true;
      return Status::ok();
    }
    // 2. from_chars straight from p: when the number ends exactly where the token ends it is
    //    the whole token. Anything else (a '+', range errors, trailing junk) takes the general
    //    path, which gives the same value or the same message as before.
    float v = 0.0f;
    std::from_chars_result r = std::from_chars(p, e, v, std::chars_format::general);
    if (r.ec == std::errc() && r.ptr != p && (r.ptr == e || isSpace(*r.ptr))) {
      out = v;
      found = true;
      p = r.ptr;
      return Status::ok();
    }
  }
  const char* te = tokenEnd(p, e);
  const char* b = p;
  if (*b == '+' && te - b > 1 && b[1] != '-' && b[1] != '+') ++b;  // from_chars takes no '+'
  float v = 0.0f;
  std::from_chars_result r = std::from_chars(b, te, v, std::chars_format::general);
  if (r.ec == std::errc::result_out_of_range && r.ptr == te) {
    // Overflow or underflow: let strtof decide (HUGE_VALF, or a denormal / zero).
    std::string copy(b, te);
    v = std::strtof(copy.c_str(), nullptr);
  } else if (r.ec != std::errc() || r.ptr != te) {
    return invalidInput(at(line) + "bad number '" + shown(p, te) + "'");
  }
  out = v;
  found = true;
  p = te;
  return Status::ok();
}

Status ObjParser::parseVertex(const char* p, const char* e, uint32_t line) {
  float xyz[3];
  for (int i = 0; i < 3; ++i) {
    bool found;
    MORPHPACK_RETURN_IF_ERROR(parseFloat(p, e, line, xyz[i], found));
    if (!found)
      return invalidInput(at(line) + "vertex needs 3 coordinates, got " + std::to_string(i));
  }
  // A `w` or vertex colours may follow; they are not kept.
  uint32_t number = mesh_.vertexCount() + 1;
  for (float c : xyz)
    if (!std::isfinite(c))
      return invalidInput(at(line) + "vertex " + std::to_string(number) +
                          " has a non-finite coordinate");
  mesh_.positions.insert(mesh_.positions.end(), xyz, xyz + 3);
  return Status::ok();
}

Status ObjParser::parseNormal(const char* p, const char* e, uint32_t line) {
  float xyz[3];
  for (int i = 0; i < 3; ++i) {
    bool found;
    MORPHPACK_RETURN_IF_ERROR(parseFloat(p, e, line, xyz[i], found));
    if (!found)
      return invalidInput(at(line) + "normal needs 3 components, got " + std::to_string(i));
  }
  uint32_t number = static_cast<uint32_t>(normals_.size() / 3) + 1;
  for (float c : xyz)
    if (!std::isfinite(c))
      return invalidInput(at(line) + "normal " + std::to_string(number) +
                          " has a non-finite component");
  normals_.insert(normals_.end(), xyz, xyz + 3);
  return Status::ok();
}

Status ObjParser::parseTexCoord(const char* p, const char* e, uint32_t line) {
  int n = 0;
  for (; n < 3; ++n) {
    float v;
    bool found;
    MORPHPACK_RETURN_IF_ERROR(parseFloat(p, e, line, v, found));
    if (!found) break;
    if (!std::isfinite(v))
      return invalidInput(at(line) + "texture coordinate " + std::to_string(texcoord_count_ + 1) +
                          " has a non-finite component");
  }
  if (n == 0) return invalidInput(at(line) + "texture coordinate needs at least 1 component");
  ++texcoord_count_;
  return Status::ok();
}

Status ObjParser::resolve(int64_t raw, Kind kind, uint32_t line, uint32_t& out) {
  int64_t count = kind == kVertex     ? mesh_.vertexCount()
                  : kind == kTexCoord ? texcoord_count_
                                      : static_cast<int64_t>(normals_.size() / 3);
  if (raw == 0)
    return invalidInput(at(line) + kKindIndexName[kind] + " 0 is invalid (OBJ indices start at 1)");
  if (raw < 0) {
    if (-raw > count)
      return invalidInput(at(line) + kKindIndexName[kind] + " " + std::to_string(raw) +
                          " out of range (" + std::to_string(count) + " " + kKindPlural[kind] +
                          " precede it)");
    out = static_cast<uint32_t>(count + raw);
    return Status::ok();
  }
  if (raw > count) forward_.push_back(ForwardRef{line, kind, raw});
  if (raw > 0xfffffffell)
    return invalidInput(at(line) + kKindIndexName[kind] + " " + std::to_string(raw) +
                        " is too large");
  out = static_cast<uint32_t>(raw - 1);
  return Status::ok();
}

/// Parses an optionally signed decimal integer in [b, e); false when it is not one.
inline bool parseInt(const char* b, const char* e, int64_t& out) {
  if (b >= e) return false;
  bool neg = false;
  if (*b == '-' || *b == '+') {
    neg = *b == '-';
    ++b;
    if (b >= e) return false;
  }
  if (e - b > 15) return false;
  int64_t v = 0;
  for (; b < e; ++b) {
    unsigned d = static_cast<unsigned>(*b - '0');
    if (d > 9) return false;
    v = v * 10 + d;
  }
  out = neg ? -v : v;
  return true;
}

Status ObjParser::parseFace(const char* p, const char* e, uint32_t line) {
  // The corners go straight into the mesh (an error ends the whole parse, so nothing needs
  // undoing); their normal indices are kept only once a corner of this face has one.
  std::vector<uint32_t>& corners = mesh_.face_indices;
  const size_t start = corners.size();
  face_nrm_.clear();
  bool face_has_normal = false;
  auto addCorner = [&](uint32_t pos, uint32_t nrm) {
    if (nrm != kNoNormal && !face_has_normal) {
      face_has_normal = true;
      face_nrm_.assign(corners.size() - start, kNoNormal);
    }
    corners.push_back(pos);
    if (face_has_normal) face_nrm_.push_back(nrm);
  };
  for (;;) {
    p = skipSpace(p, e);
    if (p >= e || *p == '#') break;
    // Fast path: V, V/T, V//N or V/T/N of plain decimal indices already read (1..count), up
    // to a space or the line end. It has no side effects until it commits, and anything else
    // (signs, 0, forward or out-of-range references, junk) takes the general path below.
    {
      const char* q = p;
      uint32_t idx[3] = {0, 0, 0};
      bool has[3] = {false, false, false};
      bool ok = true;
      for (int part = 0; part < 3 && ok; ++part) {
        uint64_t v = 0;
        int nd = 0;
        q = scanDigits(q, v, nd);
        if (nd > 9) {
          ok = false;  // the general path gives the message
          break;
        }
        if (nd > 0) {
          has[part] = true;
          idx[part] = static_cast<uint32_t>(v);
        } else if (part != 1) {
          ok = false;  // V and N must have digits (an empty T is "V//N")
          break;
        }
        if (q < e && *q == '/' && part < 2) {
          ++q;
          continue;
        }
        if (part == 1 && !has[1]) ok = false;  // "V/" with nothing after it
        break;
      }
      if (ok && (q == e || isSpace(*q)) && has[0] && idx[0] >= 1 &&
          idx[0] <= mesh_.vertexCount() &&
          (!has[1] || (idx[1] >= 1 && idx[1] <= texcoord_count_)) &&
          (!has[2] || (idx[2] >= 1 && idx[2] <= normals_.size() / 3))) {
        addCorner(idx[0] - 1, has[2] ? idx[2] - 1 : kNoNormal);
        p = q;
        continue;
      }
    }
    const char* te = tokenEnd(p, e);
    // Split the corner at up to two slashes: v, v/vt, v//vn, v/vt/vn.
    const char* s1 = static_cast<const char*>(std::memchr(p, '/', static_cast<size_t>(te - p)));
    const char* s2 = s1 ? static_cast<const char*>(std::memchr(s1 + 1, '/', static_cast<size_t>(te - s1 - 1)))
                        : nullptr;
    const char* ve = s1 ? s1 : te;
    int64_t raw;
    if (!parseInt(p, ve, raw) ||
        (s2 && std::memchr(s2 + 1, '/', static_cast<size_t>(te - s2 - 1))))
      return invalidInput(at(line) + "bad face corner '" + shown(p, te) + "'");
    uint32_t pos;
    MORPHPACK_RETURN_IF_ERROR(resolve(raw, kVertex, line, pos));
    if (s1) {
      const char* tb = s1 + 1;
      const char* tend = s2 ? s2 : te;
      if (tb < tend) {
        uint32_t ignored;
        if (!parseInt(tb, tend, raw))
          return invalidInput(at(line) + "bad face corner '" + shown(p, te) + "'");
        MORPHPACK_RETURN_IF_ERROR(resolve(raw, kTexCoord, line, ignored));
      } else if (!s2) {
        return invalidInput(at(line) + "bad face corner '" + shown(p, te) + "'");
      }
    }
    uint32_t nrm = kNoNormal;
    if (s2) {
      if (!parseInt(s2 + 1, te, raw))
        return invalidInput(at(line) + "bad face corner '" + shown(p, te) + "'");
      MORPHPACK_RETURN_IF_ERROR(resolve(raw, kNormalKind, line, nrm));
    }
    addCorner(pos, nrm);
    p = te;
  }
  const size_t count = corners.size() - start;
  if (count < 3)
    return invalidInput(at(line) + "face has " + std::to_string(count) +
                        " vertices, at least 3 are needed");
  if (face_has_normal && !any_normal_ref_) {
    any_normal_ref_ = true;
    corner_normal_.assign(start, kNoNormal);
  }
  mesh_.face_sizes.push_back(static_cast<uint32_t>(count));
  if (any_normal_ref_) {
    if (face_has_normal) corner_normal_.insert(corner_normal_.end(), face_nrm_.begin(), face_nrm_.end());
    else corner_normal_.resize(corner_normal_.size() + count, kNoNormal);
  }
  return Status::ok();
}

Status ObjParser::statement(const char* p, const char* e, uint32_t line) {
  p = skipSpace(p, e);
  if (p >= e || *p == '#') return Status::ok();
  const char* ke = tokenEnd(p, e);
  size_t n = static_cast<size_t>(ke - p);
  if (n == 1 && p[0] == 'v') return parseVertex(ke, e, line);
  if (n == 1 && p[0] == 'f') return parseFace(ke, e, line);
  if (n == 2 && p[0] == 'v' && p[1] == 't') return parseTexCoord(ke, e, line);
  if (n == 2 && p[0] == 'v' && p[1] == 'n') return parseNormal(ke, e, line);
  // o, g, s, usemtl, mtllib, l, p and everything else: not geometry morphpack keeps.
  return Status::ok();
}

Result<Mesh> ObjParser::parse(const char* data, size_t size) {
  const char* cur = data;
  const char* end = data + size;
  uint32_t line_no = 0;
  while (cur < end) {
    ++line_no;
    uint32_t stmt_line = line_no;
    const char* nl = static_cast<const char*>(std::memchr(cur, '\n', static_cast<size_t>(end - cur)));
    const char* le = nl ? nl : end;
    const char* next = nl ? nl + 1 : end;
    const char* s = cur;
    const char* e = le;
    if (e > s && e[-1] == '\r') --e;
    if (e > s && e[-1] == '\\') {
      // Continuation: join the physical lines, each `\` becoming a space.
      joined_.assign(s, e - 1);
      joined_.push_back(' ');
      while (next < end) {
        ++line_no;
        const char* nl2 = static_cast<const char*>(std::memchr(next, '\n', static_cast<size_t>(end - next)));
        const char* le2 = nl2 ? nl2 : end;
        const char* e2 = le2;
        if (e2 > next && e2[-1] == '\r') --e2;
        bool more = e2 > next && e2[-1] == '\\';
        joined_.append(next, more ? e2 - 1 : e2);
        joined_.push_back(' ');
        next = nl2 ? nl2 + 1 : end;
        if (!more) break;
      }
      s = joined_.data();
      e = s + joined_.size();
    } else if (le == end && e == end) {
      // The last line has no line break: copy it, so that a readable non-digit follows it (the
      // string's '\0'), as scanDigits needs.
      joined_.assign(s, e);
      s = joined_.data();
      e = s + joined_.size();
    }
    cur = next;
    MORPHPACK_RETURN_IF_ERROR(statement(s, e, stmt_line));
  }

  uint32_t vc = mesh_.vertexCount();
  if (vc == 0) return invalidInput("has no vertices");
  uint32_t nc = static_cast<uint32_t>(normals_.size() / 3);
  for (const ForwardRef& f : forward_) {
    int64_t count = f.kind == kVertex ? vc : f.kind == kTexCoord ? texcoord_count_ : nc;
    if (f.index > count)
      return invalidInput(at(f.line) + kKindIndexName[f.kind] + " " + std::to_string(f.index) +
                          " out of range (file has " + std::to_string(count) + " " +
                          kKindPlural[f.kind] + ")");
  }

  if (any_normal_ref_) {
    VertexAttribute normal;
    normal.semantic = Semantic::kNormal;
    normal.components = 3;
    normal.values.assign(static_cast<size_t>(vc) * 3, 0.0f);
    std::vector<bool> assigned(vc, false);
    for (size_t k = 0; k < corner_normal_.size(); ++k) {
      uint32_t n = corner_normal_[k];
      uint32_t v = mesh_.face_indices[k];
      if (n == kNoNormal || assigned[v]) continue;
      assigned[v] = true;
      std::memcpy(&normal.values[3 * static_cast<size_t>(v)], &normals_[3 * static_cast<size_t>(n)],
                  3 * sizeof(float));
    }
    mesh_.attributes.push_back(std::move(normal));
  }
  return std::move(mesh_);
}

/// One physical line of `[cur, end)`: the statement [s, e) without its '\r', and where the
/// next line starts. False for a line the lockstep comparison does not take: one continued
/// with `\`, or the last line when it has no line break (scanDigits needs a readable character
/// after the statement).
bool splitLine(const char* cur, const char* end, const char*& s, const char*& e, const char*& next) {
  const char* nl = static_cast<const char*>(std::memchr(cur, '\n', static_cast<size_t>(end - cur)));
  if (!nl) return false;
  s = cur;
  e = nl;
  next = nl + 1;
  if (e > s && e[-1] == '\r') --e;
  return !(e > s && e[-1] == '\\');
}

/// Whether [s, e) is a `v` statement; `args` is where its numbers start.
bool isVertexLine(const char* s, const char* e, const char*& args) {
  const char* p = skipSpace(s, e);
  const char* ke = tokenEnd(p, e);
  args = ke;
  return ke - p == 1 && *p == 'v';
}

bool ObjParser::parseLike(const char* data, size_t size, const char* like, size_t like_size,
                          const Mesh& like_mesh, Result<Mesh>& out) {
  // Every line of `data` that is not a `v` statement is byte for byte the line of `like` at
  // the same place, and every `v` line stands where `like` has one. Then every statement
  // other than a `v` line sees the same counts as it did in `like`, so it gives the same
  // faces, normals and checks; only the `v` lines need parsing, and the first error, if any,
  // is in one of them, on the same line number as readObj would report.
  const char* cur = data;
  const char* end = data + size;
  const char* lcur = like;
  const char* lend = like + like_size;
  mesh_.positions.reserve(like_mesh.positions.size());
  uint32_t line_no = 0;
  while (cur < end || lcur < lend) {
    const char *s, *e, *next, *ls, *le, *lnext;
    if (cur >= end || lcur >= lend || !splitLine(cur, end, s, e, next) ||
        !splitLine(lcur, lend, ls, le, lnext))
      return false;
    ++line_no;
    const char *args, *largs;
    bool v = isVertexLine(s, e, args);
    if (v != isVertexLine(ls, le, largs)) return false;
    if (v) {
      Status st = parseVertex(args, e, line_no);
      if (!st) {
        out = st;
        return true;
      }
    } else if (e - s != le - ls || std::memcmp(s, ls, static_cast<size_t>(e - s)) != 0) {
      return false;
    }
    cur = next;
    lcur = lnext;
  }
  if (mesh_.positions.size() != like_mesh.positions.size()) return false;  // cannot happen
  mesh_.face_sizes = like_mesh.face_sizes;
  mesh_.face_indices = like_mesh.face_indices;
  mesh_.attributes = like_mesh.attributes;
  out = std::move(mesh_);
  return true;
}

}  // namespace

Result<Mesh> readObj(const char* data, size_t size) {
  ObjParser parser;
  return parser.parse(data, size);
}

Result<Mesh> readObjLike(const char* data, size_t size, const char* like, size_t like_size,
                         const Mesh& like_mesh) {
  {
    ObjParser parser;
    Result<Mesh> out(Mesh{});
    if (parser.parseLike(data, size, like, like_size, like_mesh, out)) return out;
  }
  return readObj(data, size);
}

}  // namespace morphpack
