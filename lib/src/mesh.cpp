#include "morphpack/mesh.h"

#include "morphpack/runtime.h"

#include <cmath>
#include <cstring>
#include <limits>

namespace morphpack {

const char* semanticName(Semantic semantic) {
  switch (semantic) {
    case Semantic::kPosition: return "position";
    case Semantic::kNormal: return "normal";
    case Semantic::kTangent: return "tangent";
    case Semantic::kColor: return "color";
    case Semantic::kTexCoord: return "texcoord";
    case Semantic::kCustom: return "custom";
  }
  return "unknown";
}

std::string channelLabel(Semantic semantic, uint32_t set, const std::string& name) {
  switch (semantic) {
    case Semantic::kColor:
    case Semantic::kTexCoord:
      return std::string(semanticName(semantic)) + std::to_string(set);
    case Semantic::kCustom:
      return "custom:" + name;
    default:
      return semanticName(semantic);
  }
}

std::string printableText(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size();) {
    if (const size_t len = rt::detail::utf8SequenceAt(s, i)) {  // a well-formed sequence is kept
      out.append(s, i, len);
      i += len;
      continue;
    }
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c >= 0x7f) {
      static const char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
    ++i;
  }
  return out;
}

std::string quotedName(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'' || c == '\\') out += '\\';
    out += c;
  }
  return printableText(out) + "'";
}

const VertexAttribute* Mesh::findAttribute(Semantic semantic, uint32_t set,
                                           const std::string& name) const {
  for (const VertexAttribute& a : attributes)
    if (a.semantic == semantic && a.set == set && a.name == name) return &a;
  return nullptr;
}

double BaseFingerprint::diagonal() const {
  double s = 0;
  for (int i = 0; i < 3; ++i) {
    double d = static_cast<double>(bbox_max[i]) - static_cast<double>(bbox_min[i]);
    s += d * d;
  }
  return std::sqrt(s);
}

bool BaseFingerprint::sameGeometry(const BaseFingerprint& other) const {
  return vertex_count == other.vertex_count && position_hash == other.position_hash &&
         topology_hash == other.topology_hash;
}

uint64_t fnv1a64(const void* data, size_t size, uint64_t seed) {
  const auto* p = static_cast<const unsigned char*>(data);
  uint64_t h = seed;
  for (size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ull;
  }
  return h;
}


BaseFingerprint fingerprintMesh(const Mesh& mesh) {
  BaseFingerprint fp;
  fp.mesh_index = mesh.mesh_index;
  fp.primitive_index = mesh.primitive_index;
  fp.vertex_count = mesh.vertexCount();
  fp.position_hash = rt::positionHash(mesh.positions.data(), fp.vertex_count);
  fp.topology_hash = rt::topologyHash(mesh.face_sizes.data(), mesh.face_sizes.size(), mesh.face_indices.data());
  if (fp.vertex_count > 0) {
    for (int c = 0; c < 3; ++c) {
      fp.bbox_min[c] = std::numeric_limits<float>::infinity();
      fp.bbox_max[c] = -std::numeric_limits<float>::infinity();
    }
    for (uint32_t v = 0; v < fp.vertex_count; ++v)
      for (int c = 0; c < 3; ++c) {
        float x = mesh.positions[3 * v + c];
        if (x < fp.bbox_min[c]) fp.bbox_min[c] = x;
        if (x > fp.bbox_max[c]) fp.bbox_max[c] = x;
      }
  }
  return fp;
}

bool hasNodeTransform(const Mesh& mesh) {
  for (const SceneNode& n : mesh.nodes)
    if (!n.matrix.empty() || !n.translation.empty() || !n.rotation.empty() || !n.scale.empty()) return true;
  return false;
}

}  // namespace morphpack
