#include "morphpack/formats/mesh_io.h"

#include "morphpack/formats/file_io.h"
#include "morphpack/formats/gltf.h"
#include "morphpack/formats/obj.h"
#include "morphpack/formats/ply_drc.h"

namespace morphpack {

namespace {
std::string formatOf(const std::string& path, const std::string& hint) {
  return hint.empty() ? pathExtension(path) : hint;
}
}  // namespace

Result<Mesh> readMesh(const std::string& path, const std::vector<uint8_t>& bytes,
                      const std::string& format_hint, const MeshReadOptions& options) {
  std::string f = formatOf(path, format_hint);
  if (f == "obj" && options.like_obj_text && options.like_obj_mesh)
    return readObjLike(reinterpret_cast<const char*>(bytes.data()), bytes.size(),
                       reinterpret_cast<const char*>(options.like_obj_text->data()),
                       options.like_obj_text->size(), *options.like_obj_mesh);
  if (f == "obj") return readObj(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  if (f == "gltf" || f == "glb") return readGltfMesh(path, bytes, options);
  if (f == "ply") return readPly(bytes);
  if (f == "drc") return readDrc(bytes);
  return unsupported(f.empty() ? "cannot tell the mesh format (no file extension)"
                               : "unsupported mesh format '" + f + "'");
}

bool formatCarriesTargets(const std::string& path, const std::string& format_hint) {
  std::string f = formatOf(path, format_hint);
  return f == "gltf" || f == "glb";
}

Result<TargetSet> readEmbeddedTargets(const std::string& path, const std::vector<uint8_t>& bytes,
                                      const std::string& format_hint, const MeshReadOptions& options) {
  std::string f = formatOf(path, format_hint);
  if (f == "gltf" || f == "glb") return readGltfTargets(path, bytes, options);
  return unsupported("'" + f + "' files cannot carry morph targets (only glTF/GLB)");
}

}  // namespace morphpack
