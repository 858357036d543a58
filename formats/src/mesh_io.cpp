#include "morphpack/formats/mesh_io.h"

#include "morphpack/formats/file_io.h"
#include "morphpack/formats/obj.h"

namespace morphpack {

namespace {
std::string formatOf(const std::string& path, const std::string& hint) {
  return hint.empty() ? pathExtension(path) : hint;
}
}  // namespace

Result<Mesh> readMesh(const std::string& path, const std::vector<uint8_t>& bytes,
                      const std::string& format_hint, const MeshReadOptions& options) {
  std::string f = formatOf(path, format_hint);
  if (f == "obj") return readObj(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  return unsupported(f.empty() ? "cannot tell the mesh format (no file extension)"
                               : "unsupported mesh format '" + f + "'");
}

bool formatCarriesTargets(const std::string& path, const std::string& format_hint) {
  std::string f = formatOf(path, format_hint);
  return f == "gltf" || f == "glb";
}

Result<TargetSet> readEmbeddedTargets(const std::string& path, const std::vector<uint8_t>& bytes,
                                      const std::string& format_hint, const MeshReadOptions& options) {
  return unsupported("reading morph targets from '" + formatOf(path, format_hint) +
                     "' files is not supported yet");
}

}  // namespace morphpack
