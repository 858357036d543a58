// morphpack: the base/target mesh model (positions, polygons, per-vertex attributes).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace morphpack {

/// What a per-vertex channel means. The numeric values are stored in target files.
enum class Semantic : uint8_t {
  kPosition = 0,  ///< xyz, model units
  kNormal = 1,    ///< xyz delta of the normal (blended, then renormalized)
  kTangent = 2,   ///< xyz delta of the tangent (w is not morphed)
  kColor = 3,     ///< 3 or 4 components, signed deltas, never clamped
  kTexCoord = 4,  ///< 2 components, signed deltas
  kCustom = 5,    ///< a named attribute (glTF `_NAME`), 1..4 components
};

/// Lower-case name of a semantic ("position", "normal", ...).
const char* semanticName(Semantic semantic);

/// Channel label used in text output and error messages: "position", "normal",
/// "texcoord1", "color0", "custom:_PRESSURE". Set 0 of texcoord/color prints as "texcoord0".
std::string channelLabel(Semantic semantic, uint32_t set, const std::string& name);

/// `s` with every control byte (below 0x20, and 0x7f) and every byte that is not part of a
/// well-formed UTF-8 sequence written as \xNN: names read from files may hold any bytes, and
/// messages stay on one line and UTF-8.
std::string printableText(const std::string& s);

/// A name for messages and text output: in single quotes, with quote and backslash escaped by
/// a backslash and control bytes as \xNN ("'jaw\x0aOpen'").
std::string quotedName(const std::string& s);

/// One per-vertex attribute of a mesh (anything beyond the position).
struct VertexAttribute {
  Semantic semantic = Semantic::kNormal;
  uint32_t set = 0;             ///< TEXCOORD_n / COLOR_n index; 0 otherwise
  std::string name;             ///< custom attributes only, e.g. "_PRESSURE"
  uint32_t components = 3;      ///< 1..4
  std::vector<float> values;    ///< vertexCount() * components
};

/// A node of the scene a glTF mesh was read from, as the file gives it: what places the mesh in
/// the scene. A node has either a matrix or any of translation, rotation and scale (each empty
/// when the file leaves it out).
struct SceneNode {
  std::string name;
  std::vector<double> matrix;       ///< 16 values, column-major
  std::vector<double> translation;  ///< x, y, z
  std::vector<double> rotation;     ///< unit quaternion x, y, z, w
  std::vector<double> scale;        ///< x, y, z
};

/// A polygon mesh. A vertex is a position index; attributes are per vertex.
struct Mesh {
  std::vector<float> positions;         ///< 3 floats per vertex
  std::vector<uint32_t> face_sizes;     ///< vertices per face (3 = triangle, 4 = quad, ...)
  std::vector<uint32_t> face_indices;   ///< position indices of all faces, concatenated
  std::vector<VertexAttribute> attributes;
  /// glTF: the name of the mesh in the file ("" when it has none). Unset for other formats.
  std::optional<std::string> name;
  /// glTF: the nodes from a root of the scene down to the first node that instances the mesh,
  /// which may carry the dequantization of KHR_mesh_quantization positions. Never applied to the
  /// geometry (it stays in mesh space, where morph targets are defined); the glTF writers write
  /// it back. Empty for other formats, when no node instances the mesh, or when that node is
  /// skinned (glTF ignores a skinned node's transform).
  std::vector<SceneNode> nodes;
  /// glTF: the mesh's default morph weights (mesh.weights), each with the name its target gets
  /// when the targets are read from the same file; empty when the file gives none. The glTF
  /// export of targets of this mesh writes them for the targets of those names.
  std::vector<std::pair<std::string, double>> target_weights;
  /// glTF: the mesh and primitive read (0 for other formats); fingerprintMesh records them, so
  /// that a tool given the same file as a base mesh reads that primitive again.
  uint32_t mesh_index = 0;
  uint32_t primitive_index = 0;

  uint32_t vertexCount() const { return static_cast<uint32_t>(positions.size() / 3); }
  uint32_t faceCount() const { return static_cast<uint32_t>(face_sizes.size()); }
  /// The attribute with this identity, or nullptr.
  const VertexAttribute* findAttribute(Semantic semantic, uint32_t set = 0,
                                       const std::string& name = {}) const;
};

/// True when some node of mesh.nodes gives a matrix, translation, rotation or scale (the mesh
/// sits in its scene otherwise than in mesh space; a format without nodes loses that).
bool hasNodeTransform(const Mesh& mesh);

/// Identity of a base mesh, stored in every target file so that tools refuse a mismatched base.
/// Hashes are FNV-1a 64 as specified in docs/format.md.
struct BaseFingerprint {
  std::string name;              ///< "" for a single-mesh source; "mesh/primitive" for glTF
  uint32_t mesh_index = 0;       ///< source mesh index (glTF), 0 otherwise
  uint32_t primitive_index = 0;  ///< source primitive index (glTF), 0 otherwise
  uint32_t vertex_count = 0;
  uint64_t position_hash = 0;    ///< FNV-1a 64 over the little-endian float32 positions
  uint64_t topology_hash = 0;    ///< FNV-1a 64 over (face_count, then per face: size, indices) as u32 LE
  float bbox_min[3] = {0, 0, 0};
  float bbox_max[3] = {0, 0, 0};

  /// Length of the bounding-box diagonal (model units); 0 for an empty mesh.
  double diagonal() const;
  /// True when vertex count and both hashes agree (names and indices are not compared).
  bool sameGeometry(const BaseFingerprint& other) const;
};

/// FNV-1a 64-bit hash of `size` bytes, continuing from `seed` (the offset basis by default).
uint64_t fnv1a64(const void* data, size_t size, uint64_t seed = 0xcbf29ce484222325ull);

/// Computes the fingerprint of `mesh` (positions, topology, bounding box).
BaseFingerprint fingerprintMesh(const Mesh& mesh);

}  // namespace morphpack
