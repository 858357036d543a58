// Wavefront OBJ writer (see mesh_write.h) and the writeMesh dispatch.
#include <algorithm>
#include <cstdio>

#include "morphpack/formats/file_io.h"
#include "morphpack/formats/mesh_write.h"

namespace morphpack {

namespace {

void appendf(std::string& out, const char* text) { out += text; }

void appendFloat(std::string& out, float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, " %.9g", static_cast<double>(v));
  out += buf;
}

void appendIndex(std::string& out, uint32_t i) { out += std::to_string(static_cast<uint64_t>(i) + 1); }

}  // namespace

Result<MeshWriteResult> writeObj(const Mesh& mesh) {
  MeshWriteResult result;
  const VertexAttribute* normal = nullptr;
  const VertexAttribute* uv = nullptr;
  for (const VertexAttribute& a : mesh.attributes) {
    if (a.semantic == Semantic::kNormal && a.components == 3 && !normal) normal = &a;
    else if (a.semantic == Semantic::kTexCoord && a.set == 0 && a.components == 2 && !uv) uv = &a;
    else result.dropped.push_back(channelLabel(a.semantic, a.set, a.name));
  }
  if (hasNodeTransform(mesh)) result.dropped.push_back("node transforms");
  std::sort(result.dropped.begin(), result.dropped.end());

  const uint32_t vc = mesh.vertexCount();
  std::string out;
  out.reserve(static_cast<size_t>(vc) * 40 + mesh.face_indices.size() * 8);
  for (uint32_t v = 0; v < vc; ++v) {
    appendf(out, "v");
    for (int k = 0; k < 3; ++k) appendFloat(out, mesh.positions[3 * v + k]);
    out += '\n';
  }
  if (uv)
    for (uint32_t v = 0; v < vc; ++v) {
      appendf(out, "vt");
      for (int k = 0; k < 2; ++k) appendFloat(out, uv->values[2 * v + k]);
      out += '\n';
    }
  if (normal)
    for (uint32_t v = 0; v < vc; ++v) {
      appendf(out, "vn");
      for (int k = 0; k < 3; ++k) appendFloat(out, normal->values[3 * v + k]);
      out += '\n';
    }
  size_t k = 0;
  for (uint32_t size : mesh.face_sizes) {
    if (k + size > mesh.face_indices.size()) return invalidInput("obj: face list is truncated");
    out += 'f';
    for (uint32_t i = 0; i < size; ++i) {
      uint32_t idx = mesh.face_indices[k++];
      if (idx >= vc) return invalidInput("obj: face index " + std::to_string(idx) + " out of range");
      out += ' ';
      appendIndex(out, idx);
      if (uv || normal) {
        out += '/';
        if (uv) appendIndex(out, idx);
        if (normal) {
          out += '/';
          appendIndex(out, idx);
        }
      }
    }
    out += '\n';
  }
  result.bytes.assign(out.begin(), out.end());
  return result;
}

Result<MeshWriteResult> writeMesh(const std::string& path, const Mesh& mesh,
                                  const MeshWriteOptions& options, const std::string& format_hint) {
  std::string f = format_hint.empty() ? pathExtension(path) : format_hint;
  if (f == "obj") return writeObj(mesh);
  if (f == "ply") return writePly(mesh, options.ply_binary);
  if (f == "gltf") return writeGltfMesh(mesh, false);
  if (f == "glb") return writeGltfMesh(mesh, true);
  return unsupported(f.empty() ? "cannot tell the output mesh format (no file extension; use .obj, .ply, .gltf or .glb)"
                               : "cannot write mesh format '" + f + "' (use .obj, .ply, .gltf or .glb)");
}

}  // namespace morphpack
