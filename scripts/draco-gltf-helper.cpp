// Test-data helper for scripts/make-gltf-testdata.py (not part of the build): compresses one
// triangle mesh with Draco's encoder API, decodes it again with Draco's decoder, and prints both
// as JSON, so that the script can write a KHR_draco_mesh_compression glTF whose accessors (and
// morph targets) follow the decoded vertex order, as the extension asks of generators.
//
// Input on stdin, whitespace-separated:
//   method sequential|edgebreaker   points N   faces F   attributes A
//   A times: NAME KIND(position|normal|texcoord|generic) COMPONENTS QUANTIZATION_BITS(0 = none)
//            UNIQUE_ID, then N*COMPONENTS float values
//   F*3 point indices
// Output on stdout: {"draco": [bytes...], "points": N', "faces": [indices...],
//                    "attributes": {"NAME": [N'*COMPONENTS decoded values], ...}}
// Build: g++ -std=c++17 draco-gltf-helper.cpp -ldraco   (Debian libdraco-dev)
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/core/encoder_buffer.h>
#include <draco/mesh/mesh.h>

#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

namespace {

struct Attribute {
  std::string name;
  draco::GeometryAttribute::Type type = draco::GeometryAttribute::GENERIC;
  int components = 0;
  int bits = 0;
  uint32_t unique_id = 0;
  std::vector<float> values;
};

int die(const std::string& message) {
  std::fprintf(stderr, "draco-gltf-helper: %s\n", message.c_str());
  return 1;
}

bool expect(const char* word) {
  std::string w;
  return (std::cin >> w) && w == word;
}

}  // namespace

int main() {
  std::string method;
  size_t points = 0, faces = 0, count = 0;
  if (!expect("method") || !(std::cin >> method) || !expect("points") || !(std::cin >> points) ||
      !expect("faces") || !(std::cin >> faces) || !expect("attributes") || !(std::cin >> count))
    return die("malformed header");
  std::vector<Attribute> attributes(count);
  for (Attribute& a : attributes) {
    std::string kind;
    if (!(std::cin >> a.name >> kind >> a.components >> a.bits >> a.unique_id)) return die("malformed attribute");
    if (kind == "position") a.type = draco::GeometryAttribute::POSITION;
    else if (kind == "normal") a.type = draco::GeometryAttribute::NORMAL;
    else if (kind == "texcoord") a.type = draco::GeometryAttribute::TEX_COORD;
    else if (kind != "generic") return die("unknown kind " + kind);
    a.values.resize(points * a.components);
    for (float& v : a.values)
      if (!(std::cin >> v)) return die("short values of " + a.name);
  }
  draco::Mesh mesh;
  mesh.set_num_points(static_cast<uint32_t>(points));
  draco::Encoder encoder;
  for (const Attribute& a : attributes) {
    draco::GeometryAttribute ga;
    ga.Init(a.type, nullptr, static_cast<uint8_t>(a.components), draco::DT_FLOAT32, false,
            sizeof(float) * a.components, 0);
    int id = mesh.AddAttribute(ga, true, static_cast<uint32_t>(points));
    draco::PointAttribute* pa = mesh.attribute(id);
    pa->set_unique_id(a.unique_id);
    for (size_t i = 0; i < points; ++i)
      pa->SetAttributeValue(draco::AttributeValueIndex(static_cast<uint32_t>(i)), &a.values[i * a.components]);
    if (a.bits > 0) encoder.SetAttributeQuantization(a.type, a.bits);
  }
  for (size_t f = 0; f < faces; ++f) {
    draco::Mesh::Face face;
    for (int k = 0; k < 3; ++k) {
      uint32_t v = 0;
      if (!(std::cin >> v) || v >= points) return die("bad face");
      face[k] = draco::PointIndex(v);
    }
    mesh.AddFace(face);
  }
  if (method == "sequential") encoder.SetEncodingMethod(draco::MESH_SEQUENTIAL_ENCODING);
  else if (method == "edgebreaker") encoder.SetEncodingMethod(draco::MESH_EDGEBREAKER_ENCODING);
  else return die("unknown method " + method);
  draco::EncoderBuffer encoded;
  draco::Status s = encoder.EncodeMeshToBuffer(mesh, &encoded);
  if (!s.ok()) return die("encoding failed: " + s.error_msg_string());

  draco::DecoderBuffer in;
  in.Init(encoded.data(), encoded.size());
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&in);
  if (!decoded.ok()) return die("decoding failed: " + decoded.status().error_msg_string());
  const draco::Mesh& dm = *decoded.value();

  std::printf("{\"draco\": [");
  for (size_t i = 0; i < encoded.size(); ++i)
    std::printf("%s%u", i ? "," : "", static_cast<unsigned>(static_cast<uint8_t>(encoded.data()[i])));
  std::printf("],\n \"points\": %u,\n \"faces\": [", dm.num_points());
  for (uint32_t f = 0; f < dm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      std::printf("%s%u", f || k ? "," : "", dm.face(draco::FaceIndex(f))[k].value());
  std::printf("],\n \"attributes\": {");
  for (size_t i = 0; i < attributes.size(); ++i) {
    const Attribute& a = attributes[i];
    const draco::PointAttribute* pa = dm.GetAttributeByUniqueId(a.unique_id);
    if (!pa) return die("the decoded mesh lacks " + a.name);
    std::printf("%s\n  \"%s\": [", i ? "," : "", a.name.c_str());
    for (uint32_t p = 0; p < dm.num_points(); ++p) {
      float v[4] = {0, 0, 0, 0};
      if (!pa->ConvertValue<float>(pa->mapped_index(draco::PointIndex(p)), static_cast<int8_t>(a.components), v))
        return die("cannot read decoded " + a.name);
      for (int c = 0; c < a.components; ++c) std::printf("%s%.9g", p || c ? "," : "", v[c]);
    }
    std::printf("]");
  }
  std::printf("}}\n");
  return 0;
}
