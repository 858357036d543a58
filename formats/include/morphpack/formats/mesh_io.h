// morphpack: read a mesh from any supported file format, chosen by the file extension.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "morphpack/mesh.h"
#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {

/// Options for reading meshes.
/// One primitive of a glTF file, as MeshReadOptions::primitives lists it.
struct PrimitivePositions {
  uint32_t mesh_index = 0;
  uint32_t primitive_index = 0;
  bool read = false;             ///< the primitive readMesh returned (its positions not copied)
  std::vector<float> positions;  ///< 3 floats a vertex, as read (empty for the one read)
};

struct MeshReadOptions {
  bool allow_external = false;  ///< glTF: allow buffers outside the file's own folder
  /// glTF readMesh: the mesh to read (-1 = the first mesh with a primitive that has targets,
  /// else mesh 0). readEmbeddedTargets: only this mesh (-1 = every mesh).
  int mesh_index = -1;
  /// glTF readMesh: the primitive of that mesh (-1 = the first one with targets, else 0).
  /// readEmbeddedTargets: only this primitive (-1 = every primitive).
  int primitive_index = -1;
  /// readEmbeddedTargets: the target channels to keep, by channel label ("position", "normal",
  /// "tangent", "texcoordN", "colorN", "custom:_NAME"; see channelLabel). Empty = every channel.
  /// A listed label that no extracted target carries is kInvalidInput; target attributes not
  /// listed are neither decoded nor checked.
  std::vector<std::string> target_channels;
  /// When set, receives warnings (lowercase, no path), e.g. about renamed duplicate targets.
  std::vector<std::string>* warnings = nullptr;
  /// When set, receives the path of every file the reader opened itself besides the one whose
  /// bytes it was given (glTF: external buffers, as `<folder of path>/<uri>`), each once, in the
  /// order read, also when reading fails later. For build dependency files (--depfile).
  std::vector<std::string>* files_read = nullptr;
  /// OBJ: the text of an OBJ file read before and the mesh readMesh returned for it (a base
  /// whose targets were exported from the same scene). When both are set, an OBJ is read with
  /// readObjLike, which gives the same result and parses only the lines that can differ.
  const std::vector<uint8_t>* like_obj_text = nullptr;
  const Mesh* like_obj_mesh = nullptr;
  /// glTF readMesh: when set, receives every triangle primitive of the file (in mesh and
  /// primitive order, the one read marked `read`) with the positions of the others; primitives
  /// that cannot be read as triangles are left out and fail nothing. So that a caller diffing
  /// shape files whole can tell edits to the primitives it does not read.
  std::vector<PrimitivePositions>* primitives = nullptr;
};

/// Reads one mesh from `bytes` (the content of `path`; "-" = stdin, then `format_hint` names the
/// format: "obj", "gltf", "glb", "ply", "drc"). The format comes from the extension of `path`
/// when `format_hint` is empty. kUnsupported for unknown formats.
Result<Mesh> readMesh(const std::string& path, const std::vector<uint8_t>& bytes,
                      const std::string& format_hint = {}, const MeshReadOptions& options = {});

/// True when the format of `path` (or `format_hint`) can carry morph targets itself (glTF/GLB).
bool formatCarriesTargets(const std::string& path, const std::string& format_hint = {});

/// Extracts the morph targets a glTF/GLB file already carries: every mesh and primitive with
/// `targets`, one base per primitive. Names come from `mesh.extras.targetNames`, else
/// `target_<i>`. kUnsupported for other formats.
Result<TargetSet> readEmbeddedTargets(const std::string& path, const std::vector<uint8_t>& bytes,
                                      const std::string& format_hint = {},
                                      const MeshReadOptions& options = {});

}  // namespace morphpack
