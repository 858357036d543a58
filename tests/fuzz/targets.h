// The bodies of the fuzz targets, shared by the libFuzzer entry points (fuzz_*.cpp) and the
// replay of testdata/fuzz-regressions/ in tests/unit/corruption_test.cpp. Each returns normally
// on a clean result and aborts (check.h, fail) on a violation. Header-only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "check.h"
#include "morphpack/formats/file_io.h"
#include "morphpack/formats/mesh_io.h"
#include "morphpack/formats/obj.h"
#include "morphpack/formats/target_file.h"
#if __has_include("morphpack/runtime.h")
#include "morphpack/runtime.h"
#define MORPHPACK_HAVE_RUNTIME 1
#endif

namespace morphpack {
namespace fuzzcheck {

/// The base mesh of the format 5.0 seeds (testdata/face/base.obj, the golden
/// face.quantize.v5.mtp), given to the readers for derived prediction graphs; null when the
/// build names no testdata folder or the file cannot be read.
inline const Mesh* derivedGraphMesh() {
#ifdef MORPHPACK_TESTDATA
  static const Mesh* const mesh = []() -> const Mesh* {
    const std::string path = std::string(MORPHPACK_TESTDATA) + "/face/base.obj";
    Result<std::vector<uint8_t>> bytes = readInput(path);
    if (!bytes) return nullptr;
    Result<Mesh> m = readMesh(path, *bytes);
    return m ? new Mesh(std::move(m).value()) : nullptr;
  }();
  return mesh;
#else
  return nullptr;
#endif
}

/// ReadOptions with derivedGraphMesh().
inline ReadOptions fuzzReadOptions() {
  ReadOptions ro;
  if (const Mesh* m = derivedGraphMesh()) ro.base_meshes = {m};
  return ro;
}

/// A derived graph whose base is not the mesh given is a clean usage error.
inline bool isMissingBaseMesh(const Status& status) {
  return status.code() == ErrorCode::kUsage &&
         status.message().find("has a prediction graph derived from its mesh's faces (format 5.0 and later)") != std::string::npos;
}

/// readTargetFile: a clean error, or a valid set that survives a write/read round trip in both
/// layouts bit for bit. `fix_crc`: recompute sizes and checksums first (fixChecksums).
inline void fuzzTargetFile(const uint8_t* data, size_t size, bool fix_crc) {
  std::vector<uint8_t> fixed;
  if (fix_crc) {
    fixed.assign(data, data + size);
    fixChecksums(fixed);
    data = fixed.data();
  }
  TargetFileInfo info;
  Result<TargetSet> set = readTargetFile(data, size, &info, fuzzReadOptions());
  if (!set) {
    if (!isMissingBaseMesh(set.status())) requireCleanError(set.status());
    return;
  }
  if (Status s = validateTargetSet(*set); !s) fail("read set is invalid: " + s.message());
  if (info.channel_sections.size() != set->targets.size()) fail("layout/target mismatch");
  for (bool packed : {false, true}) {
    Result<std::vector<uint8_t>> bytes = writeTargetFile(*set, WriteOptions{packed});
    if (!bytes) fail("cannot rewrite a set that was read: " + bytes.status().message());
    Result<TargetSet> back = readTargetFile(bytes->data(), bytes->size());
    if (!back) fail("cannot reread a rewritten set: " + back.status().message());
    std::string d = targetSetDifference(*set, *back);
    if (!d.empty()) fail(std::string(packed ? "packed" : "plain") + " round trip differs: " + d);
  }
}

#ifdef MORPHPACK_HAVE_RUNTIME
/// The runtime reader: never crashes, every failure has a message, and it agrees bit for bit
/// with readTargetFile wherever readTargetFile accepts the file.
inline void fuzzRuntime(const uint8_t* data, size_t size, bool fix_crc) {
  constexpr size_t kMaxScratchBytes = size_t(256) << 20;

  std::vector<uint8_t> fixed;
  if (fix_crc) {
    fixed.assign(data, data + size);
    fixChecksums(fixed);
    data = fixed.data();
  }
  Result<TargetSet> lib = readTargetFile(data, size, nullptr, fuzzReadOptions());
  rt::TargetFile file;
  std::string error;
  {
    // Opened here, decoded below through a copy once this one is gone: a copy must not read the
    // original's memory (its prediction graphs).
    rt::TargetFile original;
    if (!original.open(data, size, &error)) {
      if (error.empty()) fail("runtime open failed without a message");
      if (lib) fail("the library reads the file but the runtime refuses it: " + error);
      if (original.baseCount() || original.targetCount() || original.channelCount() || original.scratchBytes())
        fail("a failed open left a half-read file: " + error);
      return;
    }
    // Derived graphs (format 5.0): the mesh the library was given, where it is the base.
    if (const Mesh* m = derivedGraphMesh())
      for (uint32_t b = 0; b < original.baseCount(); ++b)
        if (original.needsBaseMesh(b) &&
            !original.setBaseMesh(b, m->positions.data(), m->vertexCount(), m->face_sizes.data(),
                                  m->face_sizes.size(), m->face_indices.data(), m->face_indices.size(), &error) &&
            error.empty())
          fail("runtime setBaseMesh failed without a message");
    file = original;
  }
  if (file.scratchBytes() > kMaxScratchBytes) {
    if (lib) fail("runtime wants " + std::to_string(file.scratchBytes()) + " bytes of scratch");
    return;
  }
  std::vector<uint64_t> scratch((file.scratchBytes() + 7) / 8);
  if (lib && (file.targetCount() != lib->targets.size() || file.baseCount() != lib->bases.size()))
    fail("runtime and library disagree on the counts");
  for (size_t o = 0; o < file.channelCount(); ++o) {
    const rt::ChannelInfo& c = file.channel(o);
    std::vector<uint32_t> indices(c.entries);
    std::vector<float> deltas(size_t(c.entries) * c.components);
    bool ok = file.decodeChannel(o, indices.data(), deltas.data(), scratch.data(), scratch.size() * 8, &error);
    if (!ok && error.empty()) fail("runtime decodeChannel failed without a message");
    if (!lib) continue;
    if (!ok)
      fail("the library reads the file but the runtime cannot decode channel " + std::to_string(o) +
           ": " + error);
    const Target& t = lib->targets[c.target];
    const Channel& lc = t.channels[o - file.target(c.target).first_channel];
    uint32_t vc = lib->bases[t.base].vertex_count;
    if (lc.entryCount(vc) != c.entries || lc.components != c.components)
      fail("runtime and library disagree on channel " + std::to_string(o));
    for (size_t e = 0; e < c.entries; ++e) {
      if (indices[e] != lc.vertexOf(e)) fail("index differs in channel " + std::to_string(o));
      for (uint32_t k = 0; k < c.components; ++k)
        if (!sameFloat(deltas[e * c.components + k], lc.delta(e, k)))
          fail("delta differs in channel " + std::to_string(o));
    }
  }
  // Accumulate every semantic of every base with weights 1, 0.5, 0, 0.5, 1, ...
  std::vector<float> weights(file.targetCount());
  for (size_t t = 0; t < weights.size(); ++t) weights[t] = t % 4 == 2 ? 0.0f : (t % 2 ? 0.5f : 1.0f);
  for (size_t b = 0; b < file.baseCount(); ++b) {
    size_t vc = file.base(b).vertex_count;
    if (vc > (size_t(1) << 22)) continue;  // keep the output buffer small
    for (uint8_t s = 0; s <= rt::kTexCoord; ++s) {
      std::vector<float> out(vc * 4, 0.0f);
      if (!file.accumulate(uint32_t(b), s, weights.data(), out.data(), scratch.data(), scratch.size() * 8, &error) &&
          error.empty())
        fail("runtime accumulate failed without a message");
    }
  }
}

#endif

/// readObj: a clean error or a consistent mesh.
inline void fuzzObj(const uint8_t* data, size_t size) {
  Result<Mesh> mesh = readObj(reinterpret_cast<const char*>(data), size);
  if (!mesh) {
    requireCleanError(mesh.status());
    return;
  }
  std::string p = meshProblem(*mesh);
  if (!p.empty()) fail("readObj returned an inconsistent mesh: " + p);
  (void)fingerprintMesh(*mesh);
}

/// readMesh (and readEmbeddedTargets where the format carries targets) for `format`.
inline void fuzzMesh(const std::string& format, const uint8_t* data, size_t size) {
  // A path in a folder that does not exist: relative buffer URIs resolve to nothing.
  const std::string path = "/nonexistent-morphpack-fuzz/input." + format;
  std::vector<uint8_t> bytes(data, data + size);
  Result<Mesh> mesh = readMesh(path, bytes, format);
  if (!mesh) {
    requireCleanError(mesh.status(), /*allow_io=*/true);
  } else {
    std::string p = meshProblem(*mesh);
    if (!p.empty()) fail("readMesh returned an inconsistent mesh: " + p);
    (void)fingerprintMesh(*mesh);
  }
  if (formatCarriesTargets(path, format)) {
    Result<TargetSet> set = readEmbeddedTargets(path, bytes, format);
    if (!set) {
      requireCleanError(set.status(), /*allow_io=*/true);
    } else if (Status s = validateTargetSet(*set); !s) {
      fail("readEmbeddedTargets returned an invalid set: " + s.message());
    }
  }
}

}  // namespace fuzzcheck
}  // namespace morphpack
