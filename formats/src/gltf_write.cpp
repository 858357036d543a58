// glTF 2.0 / GLB writer (see mesh_write.h). Hand-written JSON and binary buffer: the output is
// fully determined by the mesh and the targets (fixed key order, %.9g floats, no generator
// version), and float data is copied bit for bit.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <set>

#include "morphpack/formats/base64.h"
#include "morphpack/formats/mesh_write.h"
#include "morphpack/normals.h"
#include "morphpack/runtime.h"

namespace morphpack {

namespace {

constexpr int kByte = 5120;
constexpr int kUnsignedByte = 5121;
constexpr int kShort = 5122;
constexpr int kUnsignedShort = 5123;
constexpr int kUnsignedInt = 5125;
constexpr int kFloat = 5126;
constexpr int kArrayBuffer = 34962;
constexpr int kElementArrayBuffer = 34963;

const char* typeName(uint32_t components) {
  static const char* const kNames[] = {"SCALAR", "VEC2", "VEC3", "VEC4"};
  return kNames[components - 1];
}

std::string jsonFloat(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

/// `s` as a JSON string, quotes included. glTF's JSON must be UTF-8: a byte that is not part of
/// a well-formed UTF-8 sequence (a PLY property name may hold any bytes) is written as the
/// code point of the same value (\u00XX), so the asset stays valid.
std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (size_t i = 0; i < s.size();) {
    if (const size_t len = rt::detail::utf8SequenceAt(s, i)) {  // kept as it is
      out.append(s, i, len);
      i += len;
      continue;
    }
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20 || c >= 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
    ++i;
  }
  return out + "\"";
}

/// The accessor, bufferView and buffer lists of one asset under construction.
class Builder {
 public:
  /// Appends `size` bytes as a new bufferView (start aligned to 4) and returns its index.
  uint32_t addView(const void* data, size_t size, int target, uint32_t stride) {
    while (bin_.size() % 4) bin_.push_back(0);
    std::string v = "{\"buffer\":0,\"byteOffset\":" + std::to_string(bin_.size()) +
                    ",\"byteLength\":" + std::to_string(size);
    if (stride) v += ",\"byteStride\":" + std::to_string(stride);
    if (target) v += ",\"target\":" + std::to_string(target);
    v += "}";
    const auto* p = static_cast<const uint8_t*>(data);
    bin_.insert(bin_.end(), p, p + size);
    views_.push_back(v);
    return static_cast<uint32_t>(views_.size() - 1);
  }
  uint32_t addAccessor(std::string json) {
    accessors_.push_back(std::move(json));
    return static_cast<uint32_t>(accessors_.size() - 1);
  }

  /// A dense float accessor over `values` (count * components floats).
  uint32_t addFloatAccessor(const std::vector<float>& values, uint32_t components, bool min_max,
                            int target = kArrayBuffer) {
    uint32_t count = static_cast<uint32_t>(values.size() / components);
    uint32_t view = addView(values.data(), values.size() * 4, target, 0);
    std::string a = "{\"bufferView\":" + std::to_string(view) + ",\"componentType\":5126,\"count\":" +
                    std::to_string(count) + ",\"type\":\"" + typeName(components) + "\"";
    if (min_max) a += minMax(values, components, false);
    return addAccessor(a + "}");
  }

  /// `,"min":[...],"max":[...]` over values (zeros included when `with_zero`).
  static std::string minMax(const std::vector<float>& values, uint32_t components, bool with_zero) {
    std::vector<double> lo(components, with_zero ? 0.0 : INFINITY);
    std::vector<double> hi(components, with_zero ? 0.0 : -INFINITY);
    for (size_t i = 0; i < values.size(); ++i) {
      double v = values[i];
      lo[i % components] = std::min(lo[i % components], v);
      hi[i % components] = std::max(hi[i % components], v);
    }
    std::string s = ",\"min\":[";
    for (uint32_t k = 0; k < components; ++k) s += (k ? "," : "") + jsonFloat(lo[k]);
    s += "],\"max\":[";
    for (uint32_t k = 0; k < components; ++k) s += (k ? "," : "") + jsonFloat(hi[k]);
    return s + "]";
  }

  std::vector<uint8_t>& bin() { return bin_; }

  std::string json() const {
    std::string s = "\"accessors\":[";
    for (size_t i = 0; i < accessors_.size(); ++i) s += (i ? "," : "") + accessors_[i];
    s += "],\"bufferViews\":[";
    for (size_t i = 0; i < views_.size(); ++i) s += (i ? "," : "") + views_[i];
    return s + "]";
  }

 private:
  std::vector<uint8_t> bin_;
  std::vector<std::string> views_;
  std::vector<std::string> accessors_;
};

/// One base attribute as it appears in the glTF primitive.
struct GltfAttribute {
  std::string name;  ///< "NORMAL", "TEXCOORD_0", "_PRESSURE", ...
  const VertexAttribute* source = nullptr;
};

/// glTF name of a mesh attribute, or "" when glTF cannot carry it as it is.
std::string gltfName(const VertexAttribute& a) {
  switch (a.semantic) {
    case Semantic::kNormal: return a.components == 3 ? "NORMAL" : "";
    case Semantic::kTangent: return a.components == 4 ? "TANGENT" : "";
    case Semantic::kTexCoord: return a.components == 2 ? "TEXCOORD_" + std::to_string(a.set) : "";
    case Semantic::kColor:
      return a.components == 3 || a.components == 4 ? "COLOR_" + std::to_string(a.set) : "";
    case Semantic::kCustom: {
      if (a.name.empty()) return "";
      return a.name[0] == '_' ? a.name : "_" + a.name;
    }
    default: return "";
  }
}

/// Attribute order in the JSON: NORMAL, TANGENT, TEXCOORD_n, COLOR_n, custom; by name inside.
int rank(Semantic s) {
  switch (s) {
    case Semantic::kPosition: return 0;
    case Semantic::kNormal: return 1;
    case Semantic::kTangent: return 2;
    case Semantic::kTexCoord: return 3;
    case Semantic::kColor: return 4;
    default: return 5;
  }
}

/// The mesh part shared by writeGltfMesh and writeGltfWithTargets.
struct PrimitiveLayout {
  std::vector<GltfAttribute> attributes;  ///< besides POSITION
  std::vector<uint32_t> triangles;        ///< fan-triangulated faces
  bool points = false;                    ///< no faces at all
  std::unique_ptr<VertexAttribute> unit_normals;  ///< NORMAL as written, where the mesh's were not unit
  std::vector<std::string> changed;               ///< what was written otherwise than the mesh has it
};

/// glTF's NORMAL must be unit length: the mesh's normals where they are (within float rounding),
/// otherwise a copy with each normal normalized, and each zero or non-finite one replaced by the
/// vertex's area-weighted normal from the faces (recomputeNormals), or (0, 0, 1) where the faces
/// give none. Null when every normal is unit; `changed` receives one line per kind of change.
std::unique_ptr<VertexAttribute> unitNormals(const Mesh& mesh, const VertexAttribute& n,
                                             std::vector<std::string>& changed) {
  const uint32_t vc = mesh.vertexCount();
  auto lengthSquared = [](const float* v) {
    return double(v[0]) * v[0] + double(v[1]) * v[1] + double(v[2]) * v[2];
  };
  auto unit = [&](const float* v) {
    const double l2 = lengthSquared(v);
    return std::isfinite(l2) && std::fabs(l2 - 1.0) <= 1e-4;
  };
  bool all = true;
  for (uint32_t v = 0; v < vc && all; ++v) all = unit(&n.values[size_t(v) * 3]);
  if (all) return nullptr;
  auto out = std::make_unique<VertexAttribute>(n);
  std::unique_ptr<Mesh> faces;  // the normals from the faces, made once if needed
  size_t scaled = 0, replaced = 0, fallback = 0;
  for (uint32_t v = 0; v < vc; ++v) {
    float* x = &out->values[size_t(v) * 3];
    if (unit(x)) continue;
    const double l2 = lengthSquared(x);
    if (std::isfinite(l2) && l2 > 1e-30) {
      const double l = std::sqrt(l2);
      for (int k = 0; k < 3; ++k) x[k] = float(x[k] / l);
      ++scaled;
      continue;
    }
    if (!faces) {
      faces = std::make_unique<Mesh>();
      faces->positions = mesh.positions;
      faces->face_sizes = mesh.face_sizes;
      faces->face_indices = mesh.face_indices;
      recomputeNormals(*faces);
    }
    const VertexAttribute* r = faces->findAttribute(Semantic::kNormal, 0, "");
    const float* f = r ? &r->values[size_t(v) * 3] : nullptr;
    if (f && unit(f)) {
      for (int k = 0; k < 3; ++k) x[k] = f[k];
      ++replaced;
    } else {
      x[0] = 0.0f, x[1] = 0.0f, x[2] = 1.0f;
      ++fallback;
    }
  }
  auto count = [](size_t k, const char* what) { return std::to_string(k) + " " + what + (k == 1 ? "" : "s"); };
  if (scaled) changed.push_back(count(scaled, "normal") + " not of unit length, written normalized");
  if (replaced) changed.push_back(count(replaced, "zero normal") + " written as the normal from the faces");
  if (fallback) changed.push_back(count(fallback, "zero normal") + " of vertices without area written as (0, 0, 1)");
  return out;
}

Result<PrimitiveLayout> layoutPrimitive(const Mesh& mesh, std::vector<std::string>& dropped) {
  PrimitiveLayout p;
  const uint32_t vc = mesh.vertexCount();
  if (vc == 0) return unsupported("gltf: the mesh has no vertices");
  std::set<std::string> used;
  for (const VertexAttribute& a : mesh.attributes) {
    std::string name = gltfName(a);
    if (name.empty() || used.count(name) ||
        a.values.size() != static_cast<size_t>(vc) * a.components) {
      dropped.push_back(channelLabel(a.semantic, a.set, a.name));
      continue;
    }
    used.insert(name);
    if (name == "NORMAL" && (p.unit_normals = unitNormals(mesh, a, p.changed))) {
      p.attributes.push_back({name, p.unit_normals.get()});
      continue;
    }
    p.attributes.push_back({name, &a});
  }
  std::stable_sort(p.attributes.begin(), p.attributes.end(), [](const GltfAttribute& x, const GltfAttribute& y) {
    int rx = rank(x.source->semantic), ry = rank(y.source->semantic);
    return rx != ry ? rx < ry : x.name < y.name;
  });
  size_t k = 0;
  uint32_t small = 0;
  for (uint32_t size : mesh.face_sizes) {
    if (k + size > mesh.face_indices.size()) return invalidInput("gltf: face list is truncated");
    for (uint32_t i = 0; i < size; ++i)
      if (mesh.face_indices[k + i] >= vc)
        return invalidInput("gltf: face index " + std::to_string(mesh.face_indices[k + i]) + " out of range");
    if (size < 3) ++small;
    for (uint32_t i = 2; i < size; ++i) {
      p.triangles.push_back(mesh.face_indices[k]);
      p.triangles.push_back(mesh.face_indices[k + i - 1]);
      p.triangles.push_back(mesh.face_indices[k + i]);
    }
    k += size;
  }
  if (small) dropped.push_back(std::to_string(small) + " faces with fewer than 3 vertices");
  p.points = mesh.face_sizes.empty();
  if (!p.points && p.triangles.empty()) return unsupported("gltf: the mesh has no face with 3 or more vertices");
  return p;
}

/// Writes POSITION, the attributes and the indices; returns the "attributes":{...},"indices"
/// and "mode" members of the primitive.
std::string writePrimitive(Builder& b, const Mesh& mesh, const PrimitiveLayout& p) {
  std::string s = "\"attributes\":{\"POSITION\":" +
                  std::to_string(b.addFloatAccessor(mesh.positions, 3, true));
  for (const GltfAttribute& a : p.attributes)
    s += "," + jsonString(a.name) + ":" + std::to_string(b.addFloatAccessor(a.source->values, a.source->components, false));
  s += "}";
  if (p.points) return s + ",\"mode\":0";
  const bool wide = mesh.vertexCount() > 65535;
  uint32_t view;
  if (wide) {
    view = b.addView(p.triangles.data(), p.triangles.size() * 4, kElementArrayBuffer, 0);
  } else {
    std::vector<uint16_t> narrow(p.triangles.begin(), p.triangles.end());
    view = b.addView(narrow.data(), narrow.size() * 2, kElementArrayBuffer, 0);
  }
  uint32_t acc = b.addAccessor("{\"bufferView\":" + std::to_string(view) + ",\"componentType\":" +
                               std::to_string(wide ? kUnsignedInt : kUnsignedShort) + ",\"count\":" +
                               std::to_string(p.triangles.size()) + ",\"type\":\"SCALAR\"}");
  return s + ",\"indices\":" + std::to_string(acc) + ",\"mode\":4";
}

/// A number of a node's transform: the shortest text that reads back as the same double.
std::string jsonDouble(double v) {
  char buf[32];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, end) : "0";
}

std::string jsonNumbers(const std::vector<double>& values) {
  std::string out = "[";
  for (size_t i = 0; i < values.size(); ++i) out += (i ? "," : "") + jsonDouble(values[i]);
  return out + "]";
}

/// The "nodes" array: the mesh's scene path as read (each node the parent of the next, the
/// last one instancing mesh 0), or one node with the mesh.
std::string nodesJson(const Mesh& mesh) {
  if (mesh.nodes.empty()) return "[{\"mesh\":0}]";
  std::string out = "[";
  for (size_t i = 0; i < mesh.nodes.size(); ++i) {
    const SceneNode& n = mesh.nodes[i];
    std::string fields;
    auto add = [&](const std::string& f) { fields += (fields.empty() ? "" : ",") + f; };
    if (i + 1 < mesh.nodes.size()) add("\"children\":[" + std::to_string(i + 1) + "]");
    if (!n.matrix.empty()) add("\"matrix\":" + jsonNumbers(n.matrix));
    if (i + 1 == mesh.nodes.size()) add("\"mesh\":0");
    if (!n.name.empty()) add("\"name\":" + jsonString(n.name));
    if (!n.rotation.empty()) add("\"rotation\":" + jsonNumbers(n.rotation));
    if (!n.scale.empty()) add("\"scale\":" + jsonNumbers(n.scale));
    if (!n.translation.empty()) add("\"translation\":" + jsonNumbers(n.translation));
    out += (i ? ",{" : "{") + fields + "}";
  }
  return out + "]";
}

Result<MeshWriteResult> finishAsset(Builder& b, const std::string& extensions, const std::string& mesh_json,
                                    const std::string& nodes_json, bool binary, std::vector<std::string> dropped,
                                    std::vector<std::string> changed = {}) {
  std::vector<uint8_t>& bin = b.bin();
  while (bin.size() % 4) bin.push_back(0);
  std::string json = "{\"asset\":{\"generator\":\"morphpack\",\"version\":\"2.0\"}" + extensions +
                     ",\"scene\":0,\"scenes\":[{\"nodes\":[0]}],\"nodes\":" + nodes_json + ",\"meshes\":[" +
                     mesh_json + "]," + b.json() + ",\"buffers\":[{\"byteLength\":" +
                     std::to_string(bin.size());
  if (!binary) json += ",\"uri\":\"data:application/octet-stream;base64," + encodeBase64(bin) + "\"";
  json += "}]}";
  MeshWriteResult result;
  std::sort(dropped.begin(), dropped.end());
  result.dropped = std::move(dropped);
  result.changed = std::move(changed);
  if (!binary) {
    json += "\n";
    result.bytes.assign(json.begin(), json.end());
    return result;
  }
  while (json.size() % 4) json += ' ';
  uint64_t total = 12 + 8 + json.size() + 8 + bin.size();
  if (total > 0xffffffffull) return unsupported("glb: the asset is larger than 4 GiB");
  std::vector<uint8_t>& out = result.bytes;
  auto put32 = [&out](uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
  };
  put32(0x46546C67u);  // "glTF"
  put32(2);
  put32(static_cast<uint32_t>(total));
  put32(static_cast<uint32_t>(json.size()));
  put32(0x4E4F534Au);  // "JSON"
  out.insert(out.end(), json.begin(), json.end());
  put32(static_cast<uint32_t>(bin.size()));
  put32(0x004E4942u);  // "BIN\0"
  out.insert(out.end(), bin.begin(), bin.end());
  return result;
}

/// One integer encoding that KHR_mesh_quantization allows for a morph target attribute.
struct IntEncoding {
  int component_type;
  bool normalized;
  int32_t range;     ///< largest magnitude stored (127 or 32767)
  uint32_t bytes;    ///< bytes per component
};

/// The float32 value a client decodes from the stored integer `raw`.
bool decodesTo(const IntEncoding& enc, int32_t raw, float want) {
  if (!enc.normalized) return static_cast<float>(raw) == want;
  float a = static_cast<float>(static_cast<double>(raw) / enc.range);
  float b = static_cast<float>(raw) / static_cast<float>(enc.range);
  return a == want && b == want;
}

/// Nonzero entries of a channel: (vertex, dequantized floats, integers when quantized).
struct Entries {
  std::vector<uint32_t> vertices;
  std::vector<float> values;
  std::vector<int32_t> quantized;
};

Entries nonzeroEntries(const Channel& c, uint32_t vc) {
  Entries out;
  size_t n = c.entryCount(vc);
  for (size_t e = 0; e < n; ++e) {
    bool any = false;
    for (uint32_t k = 0; k < c.components; ++k) any = any || c.delta(e, k) != 0.0f;
    if (!any) continue;
    out.vertices.push_back(c.vertexOf(e));
    for (uint32_t k = 0; k < c.components; ++k) {
      out.values.push_back(c.delta(e, k));
      if (c.storage == Storage::kSparseQuantized) out.quantized.push_back(c.quantized[e * c.components + k]);
    }
  }
  return out;
}

/// Finds an integer encoding that reproduces every value exactly; sets `raw` to the integers.
bool chooseIntEncoding(const Channel& c, const Entries& entries, bool position, IntEncoding* chosen,
                       std::vector<int32_t>* raw) {
  static const IntEncoding kCandidates[] = {
      {kByte, true, 127, 1}, {kByte, false, 127, 1}, {kShort, true, 32767, 2}, {kShort, false, 32767, 2}};
  for (const IntEncoding& enc : kCandidates) {
    if (!enc.normalized && !position) continue;  // NORMAL/TANGENT deltas: normalized only
    double k_real = enc.normalized ? static_cast<double>(c.step) * enc.range : static_cast<double>(c.step);
    double k_round = std::nearbyint(k_real);
    if (k_round < 1 || k_round > enc.range) continue;
    int32_t k = static_cast<int32_t>(k_round);
    bool ok = true;
    raw->clear();
    for (size_t i = 0; i < entries.quantized.size() && ok; ++i) {
      int64_t r = static_cast<int64_t>(entries.quantized[i]) * k;
      if (r > enc.range || r < -enc.range) ok = false;
      else if (!decodesTo(enc, static_cast<int32_t>(r), entries.values[i])) ok = false;
      else raw->push_back(static_cast<int32_t>(r));
    }
    if (ok) {
      *chosen = enc;
      return true;
    }
  }
  return false;
}

/// The accessor of one target attribute.
uint32_t writeTargetAccessor(Builder& b, const Channel* c, uint32_t components, uint32_t vc, bool position,
                             const GltfExportOptions& options, GltfExportReport& report, bool* used_ints) {
  Entries entries;
  if (c) entries = nonzeroEntries(*c, vc);
  const size_t n = entries.vertices.size();
  const std::string head_count = ",\"count\":" + std::to_string(vc) + ",\"type\":\"" + typeName(components) + "\"";
  if (n == 0) {
    ++report.zero_accessors;
    std::string a = "{\"componentType\":5126" + head_count;
    if (position) a += Builder::minMax({}, components, true);
    return b.addAccessor(a + "}");
  }
  IntEncoding enc{kFloat, false, 0, 4};
  std::vector<int32_t> raw;
  bool ints = options.quantize && c->storage == Storage::kSparseQuantized &&
              (c->semantic == Semantic::kPosition || c->semantic == Semantic::kNormal ||
               c->semantic == Semantic::kTangent) &&
              components == 3 && chooseIntEncoding(*c, entries, position, &enc, &raw);
  const uint32_t packed = enc.bytes * components;
  const uint32_t stride = ints ? (packed + 3) / 4 * 4 : 0;  // vertex attribute elements align to 4
  const uint32_t dense_elem = ints ? stride : packed;
  const uint32_t index_bytes = vc <= 256 ? 1 : vc <= 65536 ? 2 : 4;
  const bool sparse = options.sparse && static_cast<uint64_t>(n) * (index_bytes + packed) <
                                            static_cast<uint64_t>(vc) * dense_elem;

  // Element bytes for the values (dense: every vertex, padded to the stride; sparse: entries).
  auto elementBytes = [&](size_t entry, std::vector<uint8_t>& out, uint32_t pad_to) {
    size_t start = out.size();
    for (uint32_t k = 0; k < components; ++k) {
      if (!ints) {
        float f = entries.values[entry * components + k];
        uint8_t bytes[4];
        std::memcpy(bytes, &f, 4);
        out.insert(out.end(), bytes, bytes + 4);
      } else if (enc.bytes == 1) {
        out.push_back(static_cast<uint8_t>(static_cast<int8_t>(raw[entry * components + k])));
      } else {
        auto v = static_cast<uint16_t>(static_cast<int16_t>(raw[entry * components + k]));
        out.push_back(static_cast<uint8_t>(v));
        out.push_back(static_cast<uint8_t>(v >> 8));
      }
    }
    while (out.size() - start < pad_to) out.push_back(0);
  };

  std::string a = "{";
  std::vector<uint8_t> values;
  if (sparse) {
    ++report.sparse_accessors;
    std::vector<uint8_t> idx;
    for (uint32_t v : entries.vertices)
      for (uint32_t i = 0; i < index_bytes; ++i) idx.push_back(static_cast<uint8_t>(v >> (8 * i)));
    for (size_t e = 0; e < n; ++e) elementBytes(e, values, 0);
    uint32_t iv = b.addView(idx.data(), idx.size(), 0, 0);
    uint32_t vv = b.addView(values.data(), values.size(), 0, 0);
    a += "\"componentType\":" + std::to_string(enc.component_type);
    if (enc.normalized) a += ",\"normalized\":true";
    a += head_count + ",\"sparse\":{\"count\":" + std::to_string(n) + ",\"indices\":{\"bufferView\":" +
         std::to_string(iv) + ",\"componentType\":" +
         std::to_string(index_bytes == 1 ? kUnsignedByte : index_bytes == 2 ? kUnsignedShort : kUnsignedInt) +
         "},\"values\":{\"bufferView\":" + std::to_string(vv) + "}}";
  } else {
    ++report.dense_accessors;
    std::vector<uint8_t> zero_elem;
    size_t e = 0;
    for (uint32_t v = 0; v < vc; ++v) {
      if (e < n && entries.vertices[e] == v) {
        elementBytes(e++, values, dense_elem);
      } else {
        values.insert(values.end(), dense_elem, 0);
      }
    }
    uint32_t vv = b.addView(values.data(), values.size(), kArrayBuffer, ints ? stride : 0);
    a += "\"bufferView\":" + std::to_string(vv) + ",\"componentType\":" + std::to_string(enc.component_type);
    if (enc.normalized) a += ",\"normalized\":true";
    a += head_count;
  }
  if (ints) {
    ++report.integer_accessors;
    *used_ints = true;
  } else {
    ++report.float_accessors;
  }
  if (position) {
    // min/max are in the stored domain (integers for integer accessors), zeros included when
    // some vertex has no entry.
    std::vector<float> stored;
    if (ints) stored.assign(raw.begin(), raw.end());
    else stored = entries.values;
    a += Builder::minMax(stored, components, n < vc);
  }
  return b.addAccessor(a + "}");
}

}  // namespace

Result<MeshWriteResult> writeGltfMesh(const Mesh& mesh, bool binary) {
  std::vector<std::string> dropped;
  MORPHPACK_ASSIGN_OR_RETURN(PrimitiveLayout layout, layoutPrimitive(mesh, dropped));
  Builder b;
  std::string prim = writePrimitive(b, mesh, layout);
  std::string mesh_json = "{";
  if (mesh.name && !mesh.name->empty()) mesh_json += "\"name\":" + jsonString(*mesh.name) + ",";
  mesh_json += "\"primitives\":[{" + prim + "}]}";
  return finishAsset(b, "", mesh_json, nodesJson(mesh), binary, std::move(dropped), std::move(layout.changed));
}

Result<MeshWriteResult> writeGltfWithTargets(const Mesh& mesh, const TargetSet& set, uint32_t base_index,
                                             bool binary, const GltfExportOptions& options,
                                             GltfExportReport* report_out) {
  if (base_index >= set.bases.size()) return invalidInput("gltf: base index out of range");
  const uint32_t vc = set.bases[base_index].vertex_count;
  if (mesh.vertexCount() != vc)
    return invalidInput("gltf: the mesh has " + std::to_string(mesh.vertexCount()) + " vertices, the base has " +
                        std::to_string(vc));
  std::vector<std::string> dropped;
  MORPHPACK_ASSIGN_OR_RETURN(PrimitiveLayout layout, layoutPrimitive(mesh, dropped));

  // The target attributes: the union of the channels of this base's targets that the
  // primitive can morph, in the primitive's attribute order.
  struct TargetAttribute {
    std::string name;
    Semantic semantic;
    uint32_t set;
    std::string channel_name;
    uint32_t components;
  };
  std::vector<const Target*> targets;
  for (const Target& t : set.targets)
    if (t.base == base_index) targets.push_back(&t);
  std::vector<TargetAttribute> attrs;
  std::set<std::string> dropped_channels, missing_channels;
  auto morphable = [&](const Channel& c, TargetAttribute* out) {
    if (c.semantic == Semantic::kPosition) {
      if (c.components != 3) return false;
      *out = {"POSITION", c.semantic, 0, {}, 3};
      return true;
    }
    for (const GltfAttribute& a : layout.attributes) {
      const VertexAttribute& s = *a.source;
      if (s.semantic != c.semantic || s.set != c.set || s.name != c.name) continue;
      uint32_t comps = c.semantic == Semantic::kTangent ? 3 : s.components;
      if (c.components != comps) return false;
      *out = {a.name, c.semantic, c.set, c.name, comps};
      return true;
    }
    return false;
  };
  for (const Target* t : targets)
    for (const Channel& c : t->channels) {
      TargetAttribute ta;
      if (!morphable(c, &ta)) {
        bool in_mesh = c.semantic == Semantic::kPosition || mesh.findAttribute(c.semantic, c.set, c.name);
        (in_mesh ? dropped_channels : missing_channels).insert(c.label());
        continue;
      }
      bool known = false;
      for (const TargetAttribute& x : attrs) known = known || x.name == ta.name;
      if (!known) attrs.push_back(ta);
    }
  for (const std::string& d : dropped_channels) dropped.push_back("target channel " + d);
  std::stable_sort(attrs.begin(), attrs.end(), [](const TargetAttribute& x, const TargetAttribute& y) {
    int rx = rank(x.semantic), ry = rank(y.semantic);
    return rx != ry ? rx < ry : x.name < y.name;
  });

  Builder b;
  GltfExportReport report;
  std::string prim = writePrimitive(b, mesh, layout);
  bool used_ints = false;
  if (!targets.empty() && !attrs.empty()) {
    prim += ",\"targets\":[";
    for (size_t ti = 0; ti < targets.size(); ++ti) {
      prim += ti ? ",{" : "{";
      for (size_t ai = 0; ai < attrs.size(); ++ai) {
        const TargetAttribute& ta = attrs[ai];
        const Channel* c = targets[ti]->findChannel(ta.semantic, ta.set, ta.channel_name);
        if (c && c->components != ta.components) c = nullptr;  // dropped above
        uint32_t acc = writeTargetAccessor(b, c, ta.components, vc, ta.semantic == Semantic::kPosition, options,
                                           report, &used_ints);
        prim += (ai ? "," : "") + jsonString(ta.name) + ":" + std::to_string(acc);
      }
      prim += "}";
    }
    prim += "]";
    report.targets = static_cast<uint32_t>(targets.size());
  }
  std::string mesh_json = "{";
  // The mesh's own name where it came from a glTF file (none when it had none), else the base's.
  const std::string& name = mesh.name ? *mesh.name : set.bases[base_index].name;
  if (!name.empty()) mesh_json += "\"name\":" + jsonString(name) + ",";
  mesh_json += "\"primitives\":[{" + prim + "}]";
  if (report.targets) {
    // The mesh's default weights where it came from a glTF file that gives them, by target name.
    // (A name given twice takes its last weight.)
    std::map<std::string, double> weights;
    for (const auto& [name, weight] : mesh.target_weights) weights[name] = weight;
    mesh_json += ",\"weights\":[";
    for (size_t i = 0; i < targets.size(); ++i) {
      auto w = weights.find(targets[i]->name);
      mesh_json += (i ? "," : "") + jsonDouble(w == weights.end() ? 0.0 : w->second);
    }
    mesh_json += "],\"extras\":{\"targetNames\":[";
    for (size_t i = 0; i < targets.size(); ++i) mesh_json += (i ? "," : "") + jsonString(targets[i]->name);
    mesh_json += "]}";
  }
  mesh_json += "}";
  std::string ext = used_ints ? ",\"extensionsUsed\":[\"KHR_mesh_quantization\"],\"extensionsRequired\":[\"KHR_mesh_quantization\"]"
                              : "";
  if (report_out) *report_out = report;
  Result<MeshWriteResult> out =
      finishAsset(b, ext, mesh_json, nodesJson(mesh), binary, std::move(dropped), std::move(layout.changed));
  if (out) out->missing_attributes.assign(missing_channels.begin(), missing_channels.end());
  return out;
}

}  // namespace morphpack
