#include "gltf_json.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace morphpack {
namespace gltf_json {

const Value* Value::find(const std::string& key) const {
  if (type != Type::kObject) return nullptr;
  for (const auto& kv : object)
    if (kv.first == key) return &kv.second;
  return nullptr;
}

namespace {

constexpr int kMaxDepth = 256;

class Parser {
 public:
  Parser(const char* data, size_t size) : p_(data), begin_(data), end_(data + size) {}

  Status parseDocument(Value* out) {
    skipSpace();
    MORPHPACK_RETURN_IF_ERROR(parseValue(out, 0));
    skipSpace();
    if (p_ != end_) return error("unexpected text after the JSON document");
    return Status::ok();
  }

 private:
  Status error(const std::string& what) const {
    return invalidInput("json: " + what + " at byte " + std::to_string(p_ - begin_));
  }

  void skipSpace() {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\n' || *p_ == '\r')) ++p_;
  }

  bool literal(const char* word) {
    size_t n = std::strlen(word);
    if (static_cast<size_t>(end_ - p_) < n || std::memcmp(p_, word, n) != 0) return false;
    p_ += n;
    return true;
  }

  Status parseValue(Value* out, int depth) {
    if (depth > kMaxDepth) return error("nesting too deep");
    if (p_ == end_) return error("unexpected end of text");
    char c = *p_;
    if (c == '{') return parseObject(out, depth);
    if (c == '[') return parseArray(out, depth);
    if (c == '"') {
      out->type = Value::Type::kString;
      return parseString(&out->string);
    }
    if (c == '-' || (c >= '0' && c <= '9')) return parseNumber(out);
    if (literal("true")) {
      out->type = Value::Type::kBool;
      out->boolean = true;
      return Status::ok();
    }
    if (literal("false")) {
      out->type = Value::Type::kBool;
      return Status::ok();
    }
    if (literal("null")) return Status::ok();
    return error("unexpected character");
  }

  Status parseObject(Value* out, int depth) {
    out->type = Value::Type::kObject;
    ++p_;
    skipSpace();
    if (p_ < end_ && *p_ == '}') {
      ++p_;
      return Status::ok();
    }
    for (;;) {
      skipSpace();
      if (p_ == end_ || *p_ != '"') return error("expected a member name");
      std::string key;
      MORPHPACK_RETURN_IF_ERROR(parseString(&key));
      skipSpace();
      if (p_ == end_ || *p_ != ':') return error("expected ':'");
      ++p_;
      skipSpace();
      out->object.emplace_back(std::move(key), Value());
      MORPHPACK_RETURN_IF_ERROR(parseValue(&out->object.back().second, depth + 1));
      skipSpace();
      if (p_ < end_ && *p_ == ',') {
        ++p_;
        continue;
      }
      if (p_ < end_ && *p_ == '}') {
        ++p_;
        return Status::ok();
      }
      return error("expected ',' or '}'");
    }
  }

  Status parseArray(Value* out, int depth) {
    out->type = Value::Type::kArray;
    ++p_;
    skipSpace();
    if (p_ < end_ && *p_ == ']') {
      ++p_;
      return Status::ok();
    }
    for (;;) {
      skipSpace();
      out->array.emplace_back();
      MORPHPACK_RETURN_IF_ERROR(parseValue(&out->array.back(), depth + 1));
      skipSpace();
      if (p_ < end_ && *p_ == ',') {
        ++p_;
        continue;
      }
      if (p_ < end_ && *p_ == ']') {
        ++p_;
        return Status::ok();
      }
      return error("expected ',' or ']'");
    }
  }

  static int hexDigit(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  }

  Status parseHex4(uint32_t* out) {
    if (end_ - p_ < 4) return error("short \\u escape");
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) {
      int d = hexDigit(p_[i]);
      if (d < 0) return error("bad \\u escape");
      v = v * 16 + static_cast<uint32_t>(d);
    }
    p_ += 4;
    *out = v;
    return Status::ok();
  }

  static void appendUtf8(std::string* s, uint32_t cp) {
    if (cp < 0x80) {
      s->push_back(static_cast<char>(cp));
    } else if (cp < 0x800) {
      s->push_back(static_cast<char>(0xC0 | (cp >> 6)));
      s->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    } else if (cp < 0x10000) {
      s->push_back(static_cast<char>(0xE0 | (cp >> 12)));
      s->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      s->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    } else {
      s->push_back(static_cast<char>(0xF0 | (cp >> 18)));
      s->push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
      s->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      s->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    }
  }

  Status parseString(std::string* out) {
    ++p_;  // opening quote
    for (;;) {
      if (p_ == end_) return error("unterminated string");
      char c = *p_++;
      if (c == '"') return Status::ok();
      if (static_cast<unsigned char>(c) < 0x20) return error("control character in string");
      if (c != '\\') {
        out->push_back(c);
        continue;
      }
      if (p_ == end_) return error("unterminated string");
      char e = *p_++;
      switch (e) {
        case '"': out->push_back('"'); break;
        case '\\': out->push_back('\\'); break;
        case '/': out->push_back('/'); break;
        case 'b': out->push_back('\b'); break;
        case 'f': out->push_back('\f'); break;
        case 'n': out->push_back('\n'); break;
        case 'r': out->push_back('\r'); break;
        case 't': out->push_back('\t'); break;
        case 'u': {
          uint32_t cp = 0;
          MORPHPACK_RETURN_IF_ERROR(parseHex4(&cp));
          if (cp >= 0xD800 && cp < 0xDC00 && end_ - p_ >= 6 && p_[0] == '\\' && p_[1] == 'u') {
            p_ += 2;
            uint32_t lo = 0;
            MORPHPACK_RETURN_IF_ERROR(parseHex4(&lo));
            if (lo < 0xDC00 || lo > 0xDFFF) return error("bad surrogate pair");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          }
          appendUtf8(out, cp);
          break;
        }
        default:
          return error("bad escape in string");
      }
    }
  }

  Status parseNumber(Value* out) {
    const char* start = p_;
    if (*p_ == '-') ++p_;
    if (p_ == end_ || !(*p_ >= '0' && *p_ <= '9')) return error("bad number");
    while (p_ < end_ && ((*p_ >= '0' && *p_ <= '9') || *p_ == '.' || *p_ == 'e' || *p_ == 'E' ||
                         *p_ == '+' || *p_ == '-'))
      ++p_;
    std::string text(start, p_);
    char* stop = nullptr;
    out->type = Value::Type::kNumber;
    out->number = std::strtod(text.c_str(), &stop);
    if (stop != text.c_str() + text.size()) return error("bad number");
    return Status::ok();
  }

  const char* p_;
  const char* begin_;
  const char* end_;
};

}  // namespace

Result<Value> parseJson(const char* data, size_t size) {
  Value v;
  Parser parser(data, size);
  MORPHPACK_RETURN_IF_ERROR(parser.parseDocument(&v));
  return v;
}

namespace {

void writeString(const std::string& s, std::string* out) {
  out->push_back('"');
  for (char ch : s) {
    unsigned char c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out->push_back('\\');
      out->push_back(ch);
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      *out += buf;
    } else {
      out->push_back(ch);
    }
  }
  out->push_back('"');
}

void writeValue(const Value& v, std::string* out) {
  switch (v.type) {
    case Value::Type::kNull: *out += "null"; break;
    case Value::Type::kBool: *out += v.boolean ? "true" : "false"; break;
    case Value::Type::kNumber: {
      char buf[40];
      if (v.number == std::floor(v.number) && std::fabs(v.number) < 9007199254740992.0)
        std::snprintf(buf, sizeof buf, "%.0f", v.number);
      else
        std::snprintf(buf, sizeof buf, "%.17g", v.number);
      *out += buf;
      break;
    }
    case Value::Type::kString: writeString(v.string, out); break;
    case Value::Type::kArray:
      out->push_back('[');
      for (size_t i = 0; i < v.array.size(); ++i) {
        if (i) out->push_back(',');
        writeValue(v.array[i], out);
      }
      out->push_back(']');
      break;
    case Value::Type::kObject:
      out->push_back('{');
      for (size_t i = 0; i < v.object.size(); ++i) {
        if (i) out->push_back(',');
        writeString(v.object[i].first, out);
        out->push_back(':');
        writeValue(v.object[i].second, out);
      }
      out->push_back('}');
      break;
  }
}

}  // namespace

std::string writeJson(const Value& value) {
  std::string out;
  writeValue(value, &out);
  return out;
}

}  // namespace gltf_json
}  // namespace morphpack
