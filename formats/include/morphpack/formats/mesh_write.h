// morphpack: mesh writers (OBJ, PLY, glTF/GLB) and the glTF export of a base with its targets.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "morphpack/mesh.h"
#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {

/// How to write a mesh.
struct MeshWriteOptions {
  bool ply_binary = false;  ///< PLY: binary_little_endian 1.0 instead of ascii 1.0
};

/// The bytes of a written file and what the format could not carry.
struct MeshWriteResult {
  std::vector<uint8_t> bytes;
  /// Labels of attributes (channelLabel) or other parts left out, sorted, for one warning each,
  /// e.g. "color0" (OBJ has no colours), "faces with fewer than 3 vertices" (glTF).
  std::vector<std::string> dropped;
  /// What was written otherwise than the mesh has it, one warning each (glTF: "2 normals not of
  /// unit length, written normalized"; NORMAL must be unit length).
  std::vector<std::string> changed;
  /// writeGltfWithTargets: labels of the target channels left out because the mesh has no such
  /// attribute (glTF morphs only attributes the primitive has), sorted: "normal" for normal
  /// deltas over an OBJ base without `vn`.
  std::vector<std::string> missing_attributes;
};

/// Wavefront OBJ text. `v x y z` per vertex (%.9g), `vt u v` per vertex when the mesh has
/// texcoord0, `vn x y z` per vertex when it has a normal, then one `f` line per face of the base
/// with 1-based indices (`f a/a/a`, `f a//a`, `f a/a` or `f a`); the same index addresses v, vt
/// and vn because the mesh model is per vertex. Deterministic; other attributes are dropped, and
/// so are node transforms ("node transforms" in `dropped`, where hasNodeTransform).
Result<MeshWriteResult> writeObj(const Mesh& mesh);

/// PLY (ascii with %.9g, or binary little endian). Vertex properties, all float: x y z; nx ny nz
/// (normal); s t (texcoord0), sN tN (texcoordN); red green blue [alpha] (color0, float, never
/// clamped), redN... (colorN); tx ty tz [tw] (tangent); custom attributes by name with `_k`
/// appended per component when they have more than one. Faces as `list uchar uint
/// vertex_indices` (`list uint uint` when a face has more than 255 vertices).
Result<MeshWriteResult> writePly(const Mesh& mesh, bool binary);

/// A glTF 2.0 asset with one mesh, one primitive, placed by mesh.nodes as read (one node
/// without a transform when there are none) and named mesh.name: float POSITION (with min/max),
/// NORMAL (unit length as glTF requires: a normal that is not is written normalized, a zero one
/// as the normal from the faces; listed in `changed`), TANGENT (4 components only), TEXCOORD_n, COLOR_n (3 or 4 components) and custom
/// attributes (named `_NAME`), faces fan-triangulated into UNSIGNED_SHORT or UNSIGNED_INT
/// indices (POINTS without faces). `binary` = GLB; otherwise .gltf JSON with the buffer as a
/// base64 data URI (one self-contained file).
Result<MeshWriteResult> writeGltfMesh(const Mesh& mesh, bool binary);

/// Writes `mesh` in the format named by the extension of `path` or by `format_hint`
/// ("obj", "ply", "gltf", "glb"). kUnsupported for others.
Result<MeshWriteResult> writeMesh(const std::string& path, const Mesh& mesh,
                                  const MeshWriteOptions& options = {},
                                  const std::string& format_hint = {});

/// How to export targets to glTF.
struct GltfExportOptions {
  bool sparse = true;    ///< use a sparse accessor where it takes fewer bytes than a dense one
  bool quantize = true;  ///< store quantized POSITION/NORMAL/TANGENT deltas as KHR_mesh_quantization
                         ///< integers where every stored value decodes to exactly the same
                         ///< float32 as the target file's float(q) * step
};

/// What writeGltfWithTargets chose (for --verbose and tests).
struct GltfExportReport {
  uint32_t targets = 0;
  uint32_t dense_accessors = 0;
  uint32_t sparse_accessors = 0;
  uint32_t zero_accessors = 0;     ///< no bufferView, no sparse: all zeros (a channel a target lacks)
  uint32_t integer_accessors = 0;  ///< KHR_mesh_quantization BYTE/SHORT
  uint32_t float_accessors = 0;    ///< of the target accessors with data
};

/// The base mesh with every target of base `base_index` of `set` as standard glTF morph targets
/// (same primitive layout, nodes and name as writeGltfMesh; a mesh without mesh.name, not read
/// from glTF, takes the base's name). mesh.extras.targetNames lists the names in file
/// order and mesh.weights gives each target its weight in mesh.target_weights (by name; 0
/// where there is none). Every target carries the same attributes (the union of
/// its base's channels; a channel a target lacks is a zero accessor). Float deltas are written
/// bit-exact; quantized deltas become integers only when exact (see GltfExportOptions), else
/// float32 of float(q) * step. Channels whose attribute the mesh lacks, or that glTF cannot
/// morph, are dropped and listed. `mesh` must have the base's vertex count (kInvalidInput).
Result<MeshWriteResult> writeGltfWithTargets(const Mesh& mesh, const TargetSet& set,
                                             uint32_t base_index, bool binary,
                                             const GltfExportOptions& options = {},
                                             GltfExportReport* report = nullptr);

}  // namespace morphpack
