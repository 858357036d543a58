// PLY writer (see mesh_write.h).
#include <algorithm>
#include <cstdio>
#include <cstring>

#include "morphpack/formats/mesh_write.h"

namespace morphpack {

namespace {

/// PLY property names of one attribute.
std::vector<std::string> propertyNames(const VertexAttribute& a) {
  static const char* const kXyzw[] = {"x", "y", "z", "w"};
  static const char* const kColor[] = {"red", "green", "blue", "alpha"};
  static const char* const kSt[] = {"s", "t"};
  std::vector<std::string> names;
  std::string suffix = a.set == 0 ? std::string() : std::to_string(a.set);
  for (uint32_t k = 0; k < a.components; ++k) {
    switch (a.semantic) {
      case Semantic::kNormal:
        names.push_back(std::string("n") + kXyzw[k]);
        break;
      case Semantic::kTangent:
        names.push_back(std::string("t") + kXyzw[k]);
        break;
      case Semantic::kColor:
        names.push_back(kColor[k] + suffix);
        break;
      case Semantic::kTexCoord:
        names.push_back(k < 2 ? kSt[k] + suffix : "texcoord" + std::to_string(a.set) + "_" + std::to_string(k));
        break;
      default: {
        std::string base = a.name.empty() ? "custom" : a.name;
        names.push_back(a.components == 1 ? base : base + "_" + std::to_string(k));
      }
    }
  }
  return names;
}

void putU32(std::vector<uint8_t>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void putF32(std::vector<uint8_t>& out, float f) {
  uint32_t v;
  std::memcpy(&v, &f, 4);
  putU32(out, v);
}

}  // namespace

Result<MeshWriteResult> writePly(const Mesh& mesh, bool binary) {
  MeshWriteResult result;
  const uint32_t vc = mesh.vertexCount();
  std::vector<const VertexAttribute*> attrs;
  for (const VertexAttribute& a : mesh.attributes) {
    bool ok = a.components >= 1 && a.components <= 4 &&
              a.values.size() == static_cast<size_t>(vc) * a.components &&
              !(a.semantic == Semantic::kNormal && a.components != 3);
    if (ok) attrs.push_back(&a);
    else result.dropped.push_back(channelLabel(a.semantic, a.set, a.name));
  }
  if (hasNodeTransform(mesh)) result.dropped.push_back("node transforms");
  std::sort(result.dropped.begin(), result.dropped.end());
  uint32_t largest_face = 0;
  for (uint32_t s : mesh.face_sizes) largest_face = std::max(largest_face, s);
  if (mesh.face_indices.size() < [&] { size_t n = 0; for (uint32_t s : mesh.face_sizes) n += s; return n; }())
    return invalidInput("ply: face list is truncated");
  for (uint32_t i : mesh.face_indices)
    if (i >= vc) return invalidInput("ply: face index " + std::to_string(i) + " out of range");

  std::string header = "ply\nformat ";
  header += binary ? "binary_little_endian 1.0\n" : "ascii 1.0\n";
  header += "element vertex " + std::to_string(vc) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  for (const VertexAttribute* a : attrs)
    for (const std::string& n : propertyNames(*a)) header += "property float " + n + "\n";
  header += "element face " + std::to_string(mesh.faceCount()) + "\n";
  header += largest_face > 255 ? "property list uint uint vertex_indices\n"
                               : "property list uchar uint vertex_indices\n";
  header += "end_header\n";
  std::vector<uint8_t>& out = result.bytes;
  out.assign(header.begin(), header.end());

  if (binary) {
    for (uint32_t v = 0; v < vc; ++v) {
      for (int k = 0; k < 3; ++k) putF32(out, mesh.positions[3 * v + k]);
      for (const VertexAttribute* a : attrs)
        for (uint32_t k = 0; k < a->components; ++k) putF32(out, a->values[static_cast<size_t>(v) * a->components + k]);
    }
    size_t k = 0;
    for (uint32_t s : mesh.face_sizes) {
      if (largest_face > 255) putU32(out, s);
      else out.push_back(static_cast<uint8_t>(s));
      for (uint32_t i = 0; i < s; ++i) putU32(out, mesh.face_indices[k++]);
    }
    return result;
  }
  std::string text;
  char buf[32];
  for (uint32_t v = 0; v < vc; ++v) {
    for (int k = 0; k < 3; ++k) {
      std::snprintf(buf, sizeof buf, k ? " %.9g" : "%.9g", static_cast<double>(mesh.positions[3 * v + k]));
      text += buf;
    }
    for (const VertexAttribute* a : attrs)
      for (uint32_t k = 0; k < a->components; ++k) {
        std::snprintf(buf, sizeof buf, " %.9g",
                      static_cast<double>(a->values[static_cast<size_t>(v) * a->components + k]));
        text += buf;
      }
    text += '\n';
  }
  size_t k = 0;
  for (uint32_t s : mesh.face_sizes) {
    text += std::to_string(s);
    for (uint32_t i = 0; i < s; ++i) text += " " + std::to_string(mesh.face_indices[k++]);
    text += '\n';
  }
  out.insert(out.end(), text.begin(), text.end());
  return result;
}

}  // namespace morphpack
