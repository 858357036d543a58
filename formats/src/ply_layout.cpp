#include "ply_layout.h"

#include <cctype>
#include <cstring>
#include <string>

#include "morphpack/mesh.h"  // quotedName

namespace morphpack {

namespace {

struct Property {
  std::string line;      // canonical "property ..." line
  uint32_t size = 0;     // bytes of one value (binary)
  uint32_t count_size = 0;  // bytes of the list count; 0 for a scalar property
  bool integer = false;  // values are integers (ASCII: no fraction)
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> properties;
};

// Bytes of a PLY scalar type, 0 when the name is not one.
uint32_t typeSize(const std::string& t, bool* integer) {
  *integer = true;
  if (t == "char" || t == "int8" || t == "uchar" || t == "uint8") return 1;
  if (t == "short" || t == "int16" || t == "ushort" || t == "uint16") return 2;
  if (t == "int" || t == "int32" || t == "uint" || t == "uint32") return 4;
  *integer = false;
  if (t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

std::vector<std::string> splitWords(const std::string& line) {
  std::vector<std::string> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
    if (j > i) words.push_back(line.substr(i, j - i));
    i = j;
  }
  return words;
}

Status headerError(size_t line, const std::string& what) {
  return invalidInput("ply: header line " + std::to_string(line) + ": " + what);
}

bool isDigits(const std::string& s) {
  if (s.empty() || s.size() > 12) return false;
  for (char c : s)
    if (c < '0' || c > '9') return false;
  return true;
}

// Reads one ASCII token at `p`; false at the end of the data.
bool nextToken(const uint8_t*& p, const uint8_t* end, const uint8_t** begin) {
  while (p < end && (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r' || *p == '\v' || *p == '\f')) ++p;
  if (p == end) return false;
  *begin = p;
  while (p < end && !(*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r' || *p == '\v' || *p == '\f')) ++p;
  return true;
}

// A signed decimal integer (for integer properties and list counts), or any number.
bool isNumber(const uint8_t* b, const uint8_t* e, bool integer) {
  const uint8_t* p = b;
  if (p < e && (*p == '-' || *p == '+')) ++p;
  size_t digits = 0;
  while (p < e && *p >= '0' && *p <= '9') ++p, ++digits;
  if (integer) return digits > 0 && digits <= 10 && p == e;
  // nan and inf pass here so that the reader names the element that is not finite.
  std::string word(p, e);
  for (char& c : word) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (digits == 0 && (word == "nan" || word == "inf" || word == "infinity")) return true;
  if (p < e && *p == '.') {
    ++p;
    while (p < e && *p >= '0' && *p <= '9') ++p, ++digits;
  }
  if (digits == 0) return false;
  if (p < e && (*p == 'e' || *p == 'E')) {
    ++p;
    if (p < e && (*p == '-' || *p == '+')) ++p;
    size_t exp = 0;
    while (p < e && *p >= '0' && *p <= '9') ++p, ++exp;
    if (exp == 0) return false;
  }
  return p == e;
}

std::string where(const Element& el, uint64_t entry) {
  return "element " + quotedName(el.name) + " entry " + std::to_string(entry);
}

}  // namespace

Result<std::vector<uint8_t>> canonicalizePly(const std::vector<uint8_t>& bytes) {
  const uint8_t* p = bytes.data();
  const uint8_t* end = p + bytes.size();
  std::string format;
  std::vector<Element> elements;
  bool ended = false;
  // Lines end at a run of CR and LF bytes (Rhino writes CR alone), as Draco's reader splits
  // them; so the data also starts after the whole run that follows end_header.
  for (size_t number = 1; !ended; ++number) {
    const uint8_t* eol = p;
    while (eol < end && *eol != '\n' && *eol != '\r') ++eol;
    if (eol == end)
      return invalidInput(number == 1 ? std::string("ply: not a PLY file (no header line)")
                                      : "ply: the header has no end_header line");
    std::string line(reinterpret_cast<const char*>(p), size_t(eol - p));
    p = eol;
    while (p < end && (*p == '\n' || *p == '\r')) ++p;
    const std::vector<std::string> w = splitWords(line);
    if (number == 1) {
      if (w.size() != 1 || w[0] != "ply") return invalidInput("ply: not a PLY file (the first line is not 'ply')");
      continue;
    }
    if (number == 2) {
      if (w.size() != 3 || w[0] != "format")
        return headerError(number, "expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
      if (w[1] != "ascii" && w[1] != "binary_little_endian" && w[1] != "binary_big_endian")
        return headerError(number, "unknown format " + quotedName(w[1].substr(0, 40)));
      if (w[2] != "1.0") return headerError(number, "unsupported version " + quotedName(w[2].substr(0, 40)));
      format = w[1];
      continue;
    }
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    // Words are split at spaces and tabs only; Draco's reader splits at every isspace byte, so a
    // vertical tab or form feed would make it read another header than this walk checked.
    for (char c : line)
      if ((static_cast<unsigned char>(c) < 0x20 && c != '\t') || c == 0x7f)
        return headerError(number, "control character in the header");
    if (w[0] == "end_header" && w.size() == 1) {
      ended = true;
    } else if (w[0] == "element") {
      if (w.size() != 3 || !isDigits(w[2])) return headerError(number, "expected 'element <name> <count>'");
      elements.push_back({w[1], std::stoull(w[2]), {}});
    } else if (w[0] == "property") {
      if (elements.empty()) return headerError(number, "a property before any element");
      Property prop;
      bool integer = false;
      if (w.size() == 5 && w[1] == "list") {
        prop.count_size = typeSize(w[2], &integer);
        if (prop.count_size == 0 || !integer) return headerError(number, "bad list count type " + quotedName(w[2].substr(0, 40)));
        prop.size = typeSize(w[3], &prop.integer);
        if (prop.size == 0) return headerError(number, "unknown type " + quotedName(w[3].substr(0, 40)));
        prop.line = "property list " + w[2] + " " + w[3] + " " + w[4];
      } else if (w.size() == 3 && w[1] != "list") {
        prop.size = typeSize(w[1], &prop.integer);
        if (prop.size == 0) return headerError(number, "unknown type " + quotedName(w[1].substr(0, 40)));
        prop.line = "property " + w[1] + " " + w[2];
      } else {
        return headerError(number, "expected 'property <type> <name>' or 'property list <type> <type> <name>'");
      }
      elements.back().properties.push_back(prop);
    } else {
      return headerError(number, "unexpected " + quotedName(w[0].substr(0, 40)));
    }
  }

  // Walk the data with every count checked against what is left.
  const uint8_t* data = p;
  const bool binary = format != "ascii";
  const bool big = format == "binary_big_endian";
  for (const Element& el : elements) {
    if (el.properties.empty()) continue;
    if (el.count > uint64_t(end - p))
      return invalidInput("ply: element " + quotedName(el.name) + " claims " + std::to_string(el.count) +
                          " entries, more than the " + std::to_string(end - data) + " bytes of data hold");
    for (uint64_t entry = 0; entry < el.count; ++entry) {
      for (const Property& prop : el.properties) {
        uint64_t values = 1;
        if (binary) {
          if (prop.count_size) {
            if (uint64_t(end - p) < prop.count_size)
              return invalidInput("ply: the data ends inside " + where(el, entry));
            values = 0;
            for (uint32_t i = 0; i < prop.count_size; ++i)
              values |= uint64_t(p[big ? prop.count_size - 1 - i : i]) << (8 * i);
            p += prop.count_size;
          }
          if (values > uint64_t(end - p) / prop.size)
            return invalidInput("ply: the data ends inside " + where(el, entry));
          p += values * prop.size;
        } else {
          const uint8_t* tok = nullptr;
          if (prop.count_size) {
            if (!nextToken(p, end, &tok)) return invalidInput("ply: the data ends inside " + where(el, entry));
            if (!isNumber(tok, p, true) || *tok == '-')
              return invalidInput("ply: bad list count in " + where(el, entry));
            values = std::stoull(std::string(tok, p));
            if (values > uint64_t(end - p)) return invalidInput("ply: the data ends inside " + where(el, entry));
          }
          for (uint64_t v = 0; v < values; ++v) {
            if (!nextToken(p, end, &tok)) return invalidInput("ply: the data ends inside " + where(el, entry));
            if (!isNumber(tok, p, prop.integer))
              return invalidInput("ply: " + quotedName(std::string(tok, p).substr(0, 32)) + " is not " +
                                  (prop.integer ? "an integer" : "a number") + ", in " + where(el, entry));
          }
        }
      }
    }
  }

  std::string header = "ply\nformat " + format + " 1.0\n";
  for (const Element& el : elements) {
    if (el.properties.empty()) continue;
    header += "element " + el.name + " " + std::to_string(el.count) + "\n";
    for (const Property& prop : el.properties) header += prop.line + "\n";
  }
  header += "end_header\n";
  std::vector<uint8_t> out(header.begin(), header.end());
  out.insert(out.end(), data, binary ? p : end);
  return out;
}

}  // namespace morphpack
