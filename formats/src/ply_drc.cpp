#include "morphpack/formats/ply_drc.h"

#include "ply_layout.h"

#include <draco/compression/decode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/io/ply_decoder.h>
#include <draco/io/ply_property_reader.h>
#include <draco/io/ply_reader.h>
#include <draco/mesh/mesh.h>
#include <draco/point_cloud/point_cloud.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "draco_decode.h"

namespace morphpack {

namespace {

// Reads one attribute for every point; false when Draco cannot convert a value.
Status readAttribute(const draco::PointAttribute& att, uint32_t points, uint32_t components,
                     const std::string& label, std::vector<float>* out) {
  out->assign(size_t(points) * components, 0.0f);
  float divisor = 1.0f;
  // Draco keeps PLY colours as unnormalized integers; we want them in [0, 1].
  if (att.attribute_type() == draco::GeometryAttribute::COLOR && !att.normalized()) {
    if (att.data_type() == draco::DT_UINT8) divisor = 255.0f;
    if (att.data_type() == draco::DT_UINT16) divisor = 65535.0f;
  }
  float value[4] = {0, 0, 0, 0};
  for (uint32_t p = 0; p < points; ++p) {
    draco::AttributeValueIndex avi = att.mapped_index(draco::PointIndex(p));
    if (avi.value() >= att.size() ||
        !att.ConvertValue<float>(avi, static_cast<int8_t>(components), value))
      return invalidInput("vertex " + std::to_string(p) + ": cannot read its " + label);
    for (uint32_t c = 0; c < components; ++c) {
      float v = divisor != 1.0f ? value[c] / divisor : value[c];
      if (!std::isfinite(v))
        return invalidInput("vertex " + std::to_string(p) + ": " + label + " is not finite");
      (*out)[size_t(p) * components + c] = v;
    }
  }
  return Status::ok();
}

Result<Mesh> convertPointCloud(const draco::PointCloud& pc, const draco::Mesh* dm) {
  Mesh mesh;
  const uint32_t points = pc.num_points();
  const draco::PointAttribute* pos = pc.GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (!pos) return invalidInput("draco: the geometry has no POSITION attribute");
  if (pos->num_components() != 3)
    return unsupported("draco: POSITION has " + std::to_string(pos->num_components()) + " components, only 3 are supported");
  MORPHPACK_RETURN_IF_ERROR(readAttribute(*pos, points, 3, "position", &mesh.positions));
  if (dm) {
    mesh.face_sizes.assign(dm->num_faces(), 3);
    mesh.face_indices.reserve(size_t(dm->num_faces()) * 3);
    for (uint32_t f = 0; f < dm->num_faces(); ++f) {
      const draco::Mesh::Face& face = dm->face(draco::FaceIndex(f));
      for (int k = 0; k < 3; ++k) {
        uint32_t v = face[k].value();
        if (v >= points) return invalidInput("draco: face " + std::to_string(f) + " refers to point " + std::to_string(v) + " of " + std::to_string(points));
        mesh.face_indices.push_back(v);
      }
    }
  }
  uint32_t colors = 0, texcoords = 0, generics = 0;
  bool have_normal = false;
  for (int i = 0; i < pc.num_attributes(); ++i) {
    const draco::PointAttribute* att = pc.attribute(i);
    if (!att || att == pos) continue;
    VertexAttribute va;
    uint32_t n = att->num_components();
    switch (att->attribute_type()) {
      case draco::GeometryAttribute::NORMAL:
        if (have_normal || n != 3) continue;  // a second normal set has no place in a Mesh
        have_normal = true;
        va.semantic = Semantic::kNormal;
        break;
      case draco::GeometryAttribute::COLOR:
        if (n != 3 && n != 4) return unsupported("draco: colour attribute with " + std::to_string(n) + " components");
        va.semantic = Semantic::kColor;
        va.set = colors++;
        break;
      case draco::GeometryAttribute::TEX_COORD:
        if (n != 2) return unsupported("draco: texture coordinate with " + std::to_string(n) + " components");
        va.semantic = Semantic::kTexCoord;
        va.set = texcoords++;
        break;
      case draco::GeometryAttribute::GENERIC:
        if (n < 1 || n > 4) return unsupported("draco: generic attribute with " + std::to_string(n) + " components");
        va.semantic = Semantic::kCustom;
        va.name = "_GENERIC" + std::to_string(generics++);
        break;
      default:
        continue;  // tangents, joints, weights, materials: not read
    }
    va.components = n;
    MORPHPACK_RETURN_IF_ERROR(readAttribute(*att, points, n, channelLabel(va.semantic, va.set, va.name), &va.values));
    mesh.attributes.push_back(std::move(va));
  }
  return mesh;
}

}  // namespace

// draco::PlyDecoder trusts the face lists (an index past the vertex count makes it read out of
// bounds), so tokenize the file with draco::PlyReader first and check every face corner.
Status checkPlyFaces(const std::vector<uint8_t>& bytes) {
  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  draco::PlyReader reader;
  draco::Status s = reader.Read(&buffer);
  if (!s.ok()) return invalidInput(dracoMessage(s));
  const draco::PlyElement* vertex = reader.GetElementByName("vertex");
  if (!vertex) return invalidInput("ply: no vertex element");
  const int64_t vertices = vertex->num_entries();
  const draco::PlyElement* face = reader.GetElementByName("face");
  if (!face) return Status::ok();
  const draco::PlyProperty* list = face->GetPropertyByName("vertex_indices");
  if (!list) list = face->GetPropertyByName("vertex_index");
  if (!list || !list->is_list()) return Status::ok();
  draco::PlyPropertyReader<int64_t> values(list);
  for (int f = 0; f < face->num_entries(); ++f) {
    int64_t offset = list->GetListEntryOffset(f), count = list->GetListEntryNumValues(f);
    if (offset < 0 || count < 0) return invalidInput("ply: face " + std::to_string(f) + " has a bad vertex list");
    for (int64_t k = 0; k < count; ++k) {
      int64_t v = values.ReadValue(static_cast<int>(offset + k));
      if (v < 0 || v >= vertices)
        return invalidInput("ply: face " + std::to_string(f) + " refers to vertex " + std::to_string(v) + " of " + std::to_string(vertices));
    }
  }
  return Status::ok();
}

Result<Mesh> readPly(const std::vector<uint8_t>& file) {
  MORPHPACK_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, canonicalizePly(file));
  MORPHPACK_RETURN_IF_ERROR(checkPlyFaces(bytes));
  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  draco::Mesh dm;
  draco::PlyDecoder decoder;
  draco::Status s = decoder.DecodeFromBuffer(&buffer, &dm);
  if (!s.ok()) return invalidInput(dracoMessage(s));
  return convertPointCloud(dm, &dm);
}

namespace {

// Draco's decoders size their tables by the counts in the connectivity header before reading
// the data behind them (a 353-byte file can claim 790 million faces: a 6 GB reserve). Read the
// header the way Draco does (bitstream versions 1.x and 2.x; the metadata block, if flagged, is
// skipped) and refuse counts no file of this size can hold: Draco needs far more than one byte
// per 1024 faces or vertices even for the most regular mesh.
constexpr uint64_t kMaxElementsPerByte = 1024;

struct DracoCursor {
  const uint8_t* p;
  const uint8_t* end;
  bool ok = true;
  size_t remaining() const { return size_t(end - p); }
  uint32_t byte() {
    if (p == end) { ok = false; return 0; }
    return *p++;
  }
  uint32_t u32() {  // little-endian
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= byte() << (8 * i);
    return v;
  }
  uint32_t varint() {  // LEB128, at most 5 bytes
    uint32_t v = 0;
    for (int shift = 0; shift < 35; shift += 7) {
      uint32_t b = byte();
      v |= (b & 0x7f) << shift;
      if (!(b & 0x80)) return v;
    }
    ok = false;
    return 0;
  }
  void skip(size_t n) {
    if (n > remaining()) { ok = false; p = end; } else { p += n; }
  }
};

Status checkDracoCounts(const uint8_t* data, size_t size) {
  DracoCursor c{data, data + size};
  c.skip(5);  // "DRACO"; the decoder checks the magic and the version itself
  uint32_t major = c.byte(), minor = c.byte();
  uint32_t type = c.byte(), method = c.byte();
  uint32_t flags = c.byte();
  flags |= c.byte() << 8;
  if (!c.ok || type != 1) return Status::ok();  // point clouds: no connectivity to size
  const uint32_t version = major * 256 + minor;
  auto field = [&](uint32_t varint_from) { return version < varint_from ? c.u32() : c.varint(); };
  if (flags & 0x8000) {
    // Geometry metadata: per attribute (id + tree), then the geometry's own tree.
    uint32_t attributes = c.varint();
    auto skipTree = [&]() {
      uint64_t nodes = 1;
      bool root = true;
      while (nodes > 0 && c.ok) {
        --nodes;
        if (!root) c.skip(c.byte());
        root = false;
        uint32_t entries = c.varint();
        for (uint32_t e = 0; e < entries && c.ok; ++e) {
          c.skip(c.byte());
          c.skip(c.varint());
        }
        uint32_t children = c.varint();
        if (children > c.remaining()) c.ok = false;
        nodes += children;
      }
    };
    for (uint32_t a = 0; a < attributes && c.ok; ++a) {
      c.varint();
      skipTree();
    }
    skipTree();
  }
  uint64_t faces = 0, vertices = 0;
  if (method == 0) {  // sequential
    faces = field(0x0202);
    vertices = field(0x0202);
  } else if (method == 1) {  // edgebreaker: traversal decoder type, then the counts
    c.byte();
    if (version < 0x0202) vertices = field(0x0200);  // new vertices (older streams)
    vertices = std::max<uint64_t>(vertices, field(0x0200));
    faces = field(0x0200);
  }
  if (!c.ok) return Status::ok();  // too short to say: Draco reports it
  const uint64_t cap = kMaxElementsPerByte * size;
  if (faces > cap || vertices > cap)
    return invalidInput("draco: the connectivity header claims " + std::to_string(faces) +
                        " faces and " + std::to_string(vertices) + " vertices, more than a " +
                        std::to_string(size) + "-byte file can hold");
  return Status::ok();
}

}  // namespace

Result<std::unique_ptr<draco::Mesh>> decodeDracoMesh(const uint8_t* data, size_t size) {
  MORPHPACK_RETURN_IF_ERROR(checkDracoCounts(data, size));
  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(data), size);
  auto type = draco::Decoder::GetEncodedGeometryType(&buffer);
  if (!type.ok()) return invalidInput(dracoMessage(type.status()));
  if (type.value() != draco::TRIANGULAR_MESH) return invalidInput("draco: the geometry is not a triangle mesh");
  draco::Decoder decoder;
  auto m = decoder.DecodeMeshFromBuffer(&buffer);
  if (!m.ok()) return invalidInput(dracoMessage(m.status()));
  return std::move(m).value();
}

Result<Mesh> readDrc(const std::vector<uint8_t>& bytes) {
  MORPHPACK_RETURN_IF_ERROR(checkDracoCounts(bytes.data(), bytes.size()));
  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  auto type = draco::Decoder::GetEncodedGeometryType(&buffer);
  if (!type.ok()) return invalidInput(dracoMessage(type.status()));
  draco::Decoder decoder;
  if (type.value() == draco::TRIANGULAR_MESH) {
    auto m = decoder.DecodeMeshFromBuffer(&buffer);
    if (!m.ok()) return invalidInput(dracoMessage(m.status()));
    const std::unique_ptr<draco::Mesh>& dm = m.value();
    return convertPointCloud(*dm, dm.get());
  }
  if (type.value() == draco::POINT_CLOUD) {
    auto pc = decoder.DecodePointCloudFromBuffer(&buffer);
    if (!pc.ok()) return invalidInput(dracoMessage(pc.status()));
    return convertPointCloud(*pc.value(), nullptr);
  }
  return unsupported("draco: unknown encoded geometry type " + std::to_string(int(type.value())));
}

}  // namespace morphpack
