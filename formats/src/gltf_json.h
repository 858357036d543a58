// morphpack: a small JSON reader used by the glTF reader to inspect `buffers` before tinygltf
// loads the file (tinygltf refuses meshopt fallback buffers that have no data of their own).
// Internal to formats/src.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "morphpack/status.h"

namespace morphpack {
namespace gltf_json {

/// A parsed JSON value (numbers are kept as double).
struct Value {
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };
  Type type = Type::kNull;
  bool boolean = false;
  double number = 0;
  std::string string;
  std::vector<Value> array;
  std::vector<std::pair<std::string, Value>> object;

  /// The member called `key` of an object, or nullptr.
  const Value* find(const std::string& key) const;
  bool isObject() const { return type == Type::kObject; }
  bool isArray() const { return type == Type::kArray; }
  bool isString() const { return type == Type::kString; }
  bool isNumber() const { return type == Type::kNumber; }
};

/// Parses a complete JSON document (RFC 8259; nesting limited to 256 levels). kInvalidInput
/// naming the byte offset on malformed text.
Result<Value> parseJson(const char* data, size_t size);

/// Writes `value` as compact JSON text that parseJson reads back to an equal Value (numbers that
/// are integers below 2^53 without a fraction, others with 17 significant digits; strings keep
/// their UTF-8 bytes, with '"', '\\' and control characters escaped).
std::string writeJson(const Value& value);

}  // namespace gltf_json
}  // namespace morphpack
