// morph-dump: a stable text view of a target file, for people and golden tests.
// The format is specified in docs/tools/morph-dump.md; golden tests depend on it, so change it
// only together with that page and every golden.
#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "tool.h"

using namespace morphpack;

namespace {
std::string hex64(uint64_t v) {
  char b[32];
  std::snprintf(b, sizeof b, "0x%016" PRIx64, v);
  return b;
}

/// The shortest %.Ng (N = 1..9) that reads back as the same float32: exact and readable.
std::string f32(float v) {
  char b[64];
  for (int p = 1; p <= 9; ++p) {
    std::snprintf(b, sizeof b, "%.*g", p, static_cast<double>(v));
    if (std::strtof(b, nullptr) == v) break;
  }
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  Tool tool("morph-dump", "Print a target file as stable, human-readable text.");
  std::string input;
  bool values = false;
  tool.app().add_option("input", input, "Target file ('-' = stdin)")->required();
  tool.app().add_flag("--values", values, "Also print every stored entry");
  tool.addBaseMeshOption();
  if (int rc = tool.parse(argc, argv); rc >= 0) return rc;

  TargetFileInfo info;
  Result<TargetSet> set = tool.readTargets(input, &info);
  if (!set) return tool.fail(input, set.status());
  if (Status s = tool.checkDepfile("-"); !s) return tool.fail("", s);  // stdout: needs --depfile-target
  errno = 0;  // what a failed write below sets

  std::printf("file: version=%u.%u layout=%s size=%" PRIu64 " sections=%zu\n", info.version_major,
              info.version_minor, info.packed() ? "packed" : "plain", info.file_size,
              info.sections.size());
  for (size_t i = 0; i < info.sections.size(); ++i)
    std::printf("section %zu %s: offset=%" PRIu64 " size=%" PRIu64 "\n", i,
                quotedName(info.sections[i].type).c_str(), info.sections[i].offset,
                info.sections[i].size);
  for (size_t b = 0; b < set->bases.size(); ++b) {
    const BaseFingerprint& fp = set->bases[b];
    std::printf("base %zu %s: mesh=%u primitive=%u vertices=%u position-hash=%s topology-hash=%s\n",
                b, quotedName(fp.name).c_str(), fp.mesh_index, fp.primitive_index, fp.vertex_count,
                hex64(fp.position_hash).c_str(), hex64(fp.topology_hash).c_str());
    std::printf("  bbox-min=%s,%s,%s bbox-max=%s,%s,%s diagonal=%s\n", f32(fp.bbox_min[0]).c_str(),
                f32(fp.bbox_min[1]).c_str(), f32(fp.bbox_min[2]).c_str(),
                f32(fp.bbox_max[0]).c_str(), f32(fp.bbox_max[1]).c_str(),
                f32(fp.bbox_max[2]).c_str(), formatFloat(fp.diagonal()).c_str());
  }
  size_t channels = 0, entries = 0;
  uint64_t payload_bytes = 0;
  for (size_t ti = 0; ti < set->targets.size(); ++ti) {
    const Target& t = set->targets[ti];
    std::printf("target %zu %s: base=%u channels=%zu\n", ti, quotedName(t.name).c_str(), t.base,
                t.channels.size());
    uint32_t vc = set->bases[t.base].vertex_count;
    for (size_t ci = 0; ci < t.channels.size(); ++ci) {
      const Channel& c = t.channels[ci];
      size_t n = c.entryCount(vc);
      uint64_t bytes = info.sections[info.channel_sections[ti][ci]].size;
      ++channels;
      entries += n;
      payload_bytes += bytes;
      std::printf("  channel %s: storage=%s components=%u entries=%zu bytes=%" PRIu64,
                  c.label().c_str(), storageName(c.storage), c.components, n, bytes);
      if (c.storage == Storage::kSparseQuantized) std::printf(" step=%s", f32(c.step).c_str());
      std::printf(" error-bound=%s\n", formatFloat(c.error_bound).c_str());
      if (!values) continue;
      for (size_t e = 0; e < n; ++e) {
        std::printf("    %u:", c.vertexOf(e));
        if (c.storage == Storage::kSparseQuantized) {
          for (uint32_t k = 0; k < c.components; ++k)
            std::printf(" %d", c.quantized[e * c.components + k]);
          std::printf(" =");
        }
        for (uint32_t k = 0; k < c.components; ++k) std::printf(" %s", f32(c.delta(e, k)).c_str());
        std::printf("\n");
      }
    }
  }
  std::printf("total: bases=%zu targets=%zu channels=%zu entries=%zu payload-bytes=%" PRIu64 "\n",
              set->bases.size(), set->targets.size(), channels, entries, payload_bytes);
  // A full disk or a closed stdout: the dump is cut short, which must not pass for success.
  if (Status s = Tool::flushStdout(); !s) return tool.fail("-", s);
  if (Status s = tool.writeDepfile("-"); !s) return tool.fail("", s);
  return 0;
}
