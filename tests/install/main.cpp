// Consumer of an installed morphpack: reads a target file and prints its bases and targets,
// and, given a mesh, reads it and prints its vertex count (which links the formats' Draco and
// tinygltf dependencies). Usage: count-targets FILE.mtf [MESH]
#include <cstdio>
#include <string>
#include <vector>

#include <morphpack/formats/file_io.h>
#include <morphpack/formats/mesh_io.h>
#include <morphpack/formats/target_file.h>
#include <morphpack/status.h>
#include <morphpack/target_set.h>

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: count-targets FILE [MESH]\n");
    return 1;
  }
  morphpack::Result<std::vector<uint8_t>> bytes = morphpack::readInput(argv[1]);
  if (!bytes) {
    std::fprintf(stderr, "count-targets: error: '%s': %s\n", argv[1], bytes.status().message().c_str());
    return static_cast<int>(bytes.status().code());
  }
  morphpack::Result<morphpack::TargetSet> set = morphpack::readTargetFile(bytes->data(), bytes->size());
  if (!set) {
    std::fprintf(stderr, "count-targets: error: '%s': %s\n", argv[1], set.status().message().c_str());
    return static_cast<int>(set.status().code());
  }
  if (morphpack::Status s = morphpack::validateTargetSet(*set); !s) {
    std::fprintf(stderr, "count-targets: error: '%s': %s\n", argv[1], s.message().c_str());
    return static_cast<int>(s.code());
  }
  std::printf("bases=%zu targets=%zu\n", set->bases.size(), set->targets.size());
  for (const morphpack::Target& t : set->targets) std::printf("target '%s'\n", t.name.c_str());
  if (argc == 3) {
    morphpack::Result<std::vector<uint8_t>> mesh_bytes = morphpack::readInput(argv[2]);
    if (!mesh_bytes) return static_cast<int>(mesh_bytes.status().code());
    morphpack::Result<morphpack::Mesh> mesh = morphpack::readMesh(argv[2], *mesh_bytes);
    if (!mesh) {
      std::fprintf(stderr, "count-targets: error: '%s': %s\n", argv[2], mesh.status().message().c_str());
      return static_cast<int>(mesh.status().code());
    }
    std::printf("mesh vertices=%u\n", mesh->vertexCount());
  }
  return 0;
}
