// morphpack: glTF 2.0 / GLB reader (base meshes and the morph targets a file already carries).
//
// Geometry is read in mesh space: node transforms are NOT applied (morph target deltas are
// defined in mesh space, and the KHR_mesh_quantization dequantization a node transform may carry
// is not undone either: quantized integer positions are read as their integer values). A mesh
// read keeps its name and the nodes that place it (Mesh::name, Mesh::nodes) for the writers.
// Accessors may be float or, with KHR_mesh_quantization, (u)int8/(u)int16, normalized or not;
// sparse accessors (with or without a bufferView), interleaved views (byteStride) and
// EXT_meshopt_compression / KHR_meshopt_compression buffer views are decoded, and so are
// KHR_draco_mesh_compression primitives (through Draco's decoder: the attributes the extension
// lists and the triangles come from the decoded geometry, whose vertex count every accessor of the
// primitive, morph targets included, must have; targets are never compressed). Images are never
// decoded. External buffers are read only from the folder of the .gltf file (no absolute path,
// no `..`) unless MeshReadOptions::allow_external; a file read from stdin may not use any.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "morphpack/formats/mesh_io.h"
#include "morphpack/mesh.h"
#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {

/// Reads one primitive of a glTF/GLB file as a Mesh: by default the first primitive with targets
/// of the first mesh that has one, else mesh 0 primitive 0 (MeshReadOptions::mesh_index and
/// primitive_index override). Triangles only (mode 4; other modes are kUnsupported naming the
/// mode); a primitive without indices is 0,1,2,... Attributes: POSITION, NORMAL, TANGENT (xyz),
/// COLOR_n (3 or 4 components), TEXCOORD_n, custom `_NAME` (1..4 components). `path` is used for
/// the folder of external buffers ("-" = stdin: none allowed); `bytes` is the file content.
/// GLB is recognised by its magic, whatever the extension.
Result<Mesh> readGltfMesh(const std::string& path, const std::vector<uint8_t>& bytes,
                          const MeshReadOptions& options = {});

/// readGltfMesh for each (mesh index, primitive index) of `primitives`, in order, parsing the
/// file once: element i is what readGltfMesh gives with options.mesh_index and
/// options.primitive_index set to primitives[i] (every element the same error when the file
/// itself cannot be read). A glTF file holds one base per primitive; this reads many of them.
std::vector<Result<Mesh>> readGltfMeshes(const std::string& path, const std::vector<uint8_t>& bytes,
                                         const std::vector<std::pair<uint32_t, uint32_t>>& primitives,
                                         const MeshReadOptions& options = {});

/// Extracts every morph target of every mesh primitive that has `targets` (or only those
/// MeshReadOptions::mesh_index / primitive_index select): one base per primitive, named
/// "<mesh name>/<primitive index>" ("mesh<i>/<j>" when the mesh has no name), its fingerprint
/// from that primitive's POSITION and triangle list. Target names come from
/// `mesh.extras.targetNames` (else "target_<i>"); a name that repeats within a base gets the
/// suffix "_2", "_3", ... (reported through MeshReadOptions::warnings). Each target attribute
/// becomes a sparse-float channel holding exactly the decoded values of the vertices whose delta
/// is not all zero: POSITION/NORMAL/TANGENT (3 components), TEXCOORD_n, COLOR_n and `_NAME` (as
/// many components as the accessor). kInvalidInput when no primitive has targets.
Result<TargetSet> readGltfTargets(const std::string& path, const std::vector<uint8_t>& bytes,
                                  const MeshReadOptions& options = {});

}  // namespace morphpack
