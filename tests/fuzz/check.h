// morphpack fuzzing and corruption checks shared by tests/fuzz/ and tests/unit/corruption_test.cpp:
// what "a clean error" and "the identical result" mean. Header-only; aborts on a violation so
// that libFuzzer records the input.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <vector>

#include "morphpack/formats/target_file.h"
#include "morphpack/mesh.h"
#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {
namespace fuzzcheck {

[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "morphpack fuzz check failed: %s\n", what.c_str());
  std::abort();
}

/// Empty when `status` is a clean reader error: kInvalidInput or kUnsupported (or kIo when
/// `allow_io`, for formats that may name other files), with a non-empty, single-line message
/// that starts in lower case (or with a quote, digit or symbol) and has no trailing full stop.
inline std::string cleanErrorProblem(const Status& status, bool allow_io = false) {
  ErrorCode c = status.code();
  if (c != ErrorCode::kInvalidInput && c != ErrorCode::kUnsupported &&
      !(allow_io && c == ErrorCode::kIo))
    return "error code " + std::to_string(int(c)) + " (" + status.message() + ")";
  const std::string& m = status.message();
  if (m.empty()) return "empty error message";
  if (m.find('\n') != std::string::npos) return "multi-line error message: " + m;
  if (m[0] >= 'A' && m[0] <= 'Z' && !(m.size() > 1 && m[1] >= 'A' && m[1] <= 'Z'))
    return "error message starts with a capital: " + m;
  if (m.back() == '.') return "error message ends with a full stop: " + m;
  return {};
}

inline void requireCleanError(const Status& status, bool allow_io = false) {
  std::string p = cleanErrorProblem(status, allow_io);
  if (!p.empty()) fail(p);
}

inline bool sameFloat(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }
inline bool sameDouble(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Empty when `a` and `b` are identical (floats compared bit for bit), else the first difference.
inline std::string targetSetDifference(const TargetSet& a, const TargetSet& b) {
  if (a.bases.size() != b.bases.size()) return "base count";
  for (size_t i = 0; i < a.bases.size(); ++i) {
    const BaseFingerprint &x = a.bases[i], &y = b.bases[i];
    if (x.name != y.name || x.mesh_index != y.mesh_index || x.primitive_index != y.primitive_index ||
        x.vertex_count != y.vertex_count || x.position_hash != y.position_hash ||
        x.topology_hash != y.topology_hash)
      return "base " + std::to_string(i);
    for (int k = 0; k < 3; ++k)
      if (!sameFloat(x.bbox_min[k], y.bbox_min[k]) || !sameFloat(x.bbox_max[k], y.bbox_max[k]))
        return "base " + std::to_string(i) + " bounding box";
  }
  if (a.targets.size() != b.targets.size()) return "target count";
  for (size_t t = 0; t < a.targets.size(); ++t) {
    const Target &x = a.targets[t], &y = b.targets[t];
    std::string where = "target " + std::to_string(t);
    if (x.name != y.name || x.base != y.base || x.channels.size() != y.channels.size()) return where;
    for (size_t c = 0; c < x.channels.size(); ++c) {
      const Channel &p = x.channels[c], &q = y.channels[c];
      std::string cw = where + " channel " + std::to_string(c);
      if (p.semantic != q.semantic || p.set != q.set || p.name != q.name ||
          p.components != q.components || p.storage != q.storage || p.indices != q.indices ||
          p.quantized != q.quantized || !sameFloat(p.step, q.step) ||
          !sameDouble(p.error_bound, q.error_bound) || p.values.size() != q.values.size())
        return cw;
      for (size_t v = 0; v < p.values.size(); ++v)
        if (!sameFloat(p.values[v], q.values[v])) return cw + " value " + std::to_string(v);
    }
  }
  return {};
}

/// Empty when `mesh` is internally consistent: whole positions, face indices in range and
/// matching the face sizes, every attribute sized to the vertex count.
inline std::string meshProblem(const Mesh& mesh) {
  if (mesh.positions.size() % 3 != 0) return "position array is not a multiple of 3";
  size_t vc = mesh.positions.size() / 3;
  size_t total = 0;
  for (uint32_t s : mesh.face_sizes) total += s;
  if (total != mesh.face_indices.size()) return "face sizes do not add up to the index count";
  for (uint32_t i : mesh.face_indices)
    if (i >= vc) return "face index " + std::to_string(i) + " out of range";
  for (const VertexAttribute& a : mesh.attributes) {
    if (a.components < 1 || a.components > 4) return "attribute component count";
    if (a.values.size() != vc * a.components) return "attribute '" + a.name + "' size";
  }
  return {};
}

/// Makes a mutated target file self-consistent where it can: the header's file size becomes the
/// real size and every checksum (each section's whose range lies in the file, then the header's)
/// is recomputed. The *_fixcrc fuzz targets read inputs through this, so that mutations reach
/// the section parsers and the packed decoder instead of stopping at a checksum.
inline void fixChecksums(std::vector<uint8_t>& b) {
  auto get32 = [&](size_t o) {
    return uint32_t(b[o]) | uint32_t(b[o + 1]) << 8 | uint32_t(b[o + 2]) << 16 | uint32_t(b[o + 3]) << 24;
  };
  auto get64 = [&](size_t o) { return uint64_t(get32(o)) | uint64_t(get32(o + 4)) << 32; };
  auto put32 = [&](size_t o, uint32_t v) {
    for (int i = 0; i < 4; ++i) b[o + i] = uint8_t(v >> (8 * i));
  };
  if (b.size() < 32 || std::memcmp(b.data(), "MRPH", 4) != 0) return;
  uint64_t size = b.size();
  put32(16, uint32_t(size));
  put32(20, uint32_t(size >> 32));
  uint64_t n = get32(12);
  if (n > (size - 32) / 24) return;
  for (uint64_t i = 0; i < n; ++i) {
    size_t e = 32 + 24 * size_t(i);
    uint64_t off = get64(e + 8), len = get64(e + 16);
    if (off <= size && len <= size - off) put32(e + 4, crc32(b.data() + off, size_t(len)));
  }
  put32(24, crc32(b.data() + 32, 24 * size_t(n), crc32(b.data(), 24)));
}

}  // namespace fuzzcheck
}  // namespace morphpack
