#include "base_meshes.h"

namespace morphpack {

int readMeshFiles(const Tool& tool, const std::vector<std::string>& paths, std::vector<Mesh>& out,
                  std::vector<Status>* deferred) {
  for (const std::string& path : paths) {
    Result<Mesh> mesh = tool.readMeshFile(path, MeshReadOptions{});
    // A glTF whose default primitive cannot be read may still hold the primitives its bases
    // name: readBaseMeshes reports the failure where none of them is there.
    if (!mesh && deferred && Tool::isGltfPath(path) && mesh.status().code() != ErrorCode::kIo) {
      deferred->resize(out.size(), Status::ok());
      deferred->push_back(mesh.status());
      out.emplace_back();
      continue;
    }
    if (!mesh) return tool.fail(path, mesh.status());
    out.push_back(std::move(mesh).value());
  }
  if (deferred) deferred->resize(out.size(), Status::ok());
  return -1;
}

int readBaseMeshes(const Tool& tool, const std::vector<std::string>& paths, const std::vector<Mesh>& plain,
                   const std::vector<BaseFingerprint>& bases, std::vector<Mesh>& out,
                   const std::vector<Status>* deferred) {
  auto matches = [&](const Mesh& m) {
    const BaseFingerprint fp = fingerprintMesh(m);
    for (const BaseFingerprint& b : bases)
      if (b.sameGeometry(fp)) return true;
    return false;
  };
  auto taken = [&](const Mesh& m) {
    const BaseFingerprint fp = fingerprintMesh(m);
    for (const Mesh& b : out)
      if (fingerprintMesh(b).sameGeometry(fp)) return true;
    return false;
  };
  for (size_t i = 0; i < paths.size(); ++i) {
    const std::string& path = paths[i];
    const Mesh& mesh = plain[i];
    const bool unread = deferred && i < deferred->size() && !(*deferred)[i];
    bool found = !unread && matches(mesh);
    if (found && !taken(mesh)) out.push_back(mesh);
    if (Tool::isGltfPath(path) && !bases.empty()) {
      std::vector<std::pair<uint32_t, uint32_t>> primitives;
      for (const BaseFingerprint& b : bases) primitives.push_back({b.mesh_index, b.primitive_index});
      std::vector<Result<Mesh>> read = tool.readGltfPrimitives(path, primitives);
      for (size_t k = 0; k < bases.size(); ++k) {
        Result<Mesh>& primitive = read[k];
        if (!primitive || !fingerprintMesh(*primitive).sameGeometry(bases[k])) continue;  // another file's
        found = true;
        if (!taken(*primitive)) out.push_back(std::move(primitive).value());
      }
    }
    if (!found && unread) return tool.fail(path, (*deferred)[i]);
    if (!found)
      return tool.fail(path, invalidInput("base mesh (" + std::to_string(fingerprintMesh(mesh).vertex_count) +
                                          " vertices) matches no base of the targets (vertex count, "
                                          "position and topology hash)"));
  }
  return -1;
}

}  // namespace morphpack
