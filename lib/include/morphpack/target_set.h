// morphpack: the in-memory target set (what every target file holds).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "morphpack/mesh.h"
#include "morphpack/status.h"

namespace morphpack {

/// How a channel's deltas are held. The numeric values are stored in target files.
enum class Storage : uint8_t {
  kDenseFloat = 0,       ///< one float delta per vertex and component
  kSparseFloat = 1,      ///< strictly increasing vertex indices + float deltas
  kSparseQuantized = 2,  ///< strictly increasing vertex indices + integers; delta = float(q) * step
};

/// Lower-case name of a storage ("dense-float", "sparse-float", "sparse-quantized").
const char* storageName(Storage storage);

/// The deltas of one channel of one target.
struct Channel {
  Semantic semantic = Semantic::kPosition;
  uint32_t set = 0;           ///< TEXCOORD_n / COLOR_n index; 0 otherwise
  std::string name;           ///< custom attributes only
  uint32_t components = 3;    ///< 1..4
  Storage storage = Storage::kSparseFloat;
  std::vector<uint32_t> indices;  ///< sparse storages: strictly increasing, < vertex_count
  std::vector<float> values;      ///< float storages: entryCount() * components
  std::vector<int32_t> quantized; ///< kSparseQuantized: entryCount() * components
  float step = 0.0f;              ///< kSparseQuantized: > 0 and finite
  /// Sound upper bound (model units, Euclidean over the components) on the distance between
  /// any reconstructed delta and the original delta morph-diff measured. 0 = exact.
  double error_bound = 0.0;

  /// Number of stored entries: vertex count for dense, indices.size() for sparse.
  size_t entryCount(uint32_t vertex_count) const {
    return storage == Storage::kDenseFloat ? vertex_count : indices.size();
  }
  /// The delta component `c` of entry `e` as float32 (dequantized as the spec says).
  float delta(size_t e, uint32_t c) const {
    return storage == Storage::kSparseQuantized
               ? static_cast<float>(quantized[e * components + c]) * step
               : values[e * components + c];
  }
  /// Vertex index of entry `e`.
  uint32_t vertexOf(size_t e) const {
    return storage == Storage::kDenseFloat ? static_cast<uint32_t>(e) : indices[e];
  }
  std::string label() const { return channelLabel(semantic, set, name); }
};

/// One named target shape of one base.
struct Target {
  std::string name;
  uint32_t base = 0;              ///< index into TargetSet::bases
  std::vector<Channel> channels;  ///< at most one per (semantic, set, name)

  const Channel* findChannel(Semantic semantic, uint32_t set = 0,
                             const std::string& name = {}) const;
};

/// A set of named targets over one or more bases (one per glTF primitive).
struct TargetSet {
  std::vector<BaseFingerprint> bases;
  std::vector<Target> targets;
};

/// Checks every invariant a target file must satisfy: names (checkName), base indices,
/// components, index order and range, value counts, finite values, step > 0, unique target
/// names per base, unique channels per target. The message names the target and channel.
Status validateTargetSet(const TargetSet& set);

/// The format's rule for its strings (base, target and channel names): at most
/// rt::kMaxStringBytes (4096) bytes of well-formed UTF-8. kInvalidInput naming `what` ("target
/// name") otherwise.
Status checkName(const std::string& what, const std::string& s);

/// The delta of `channel` for every vertex (zeros where nothing is stored), vertex-major,
/// `vertex_count * components` floats.
std::vector<float> denseDeltas(const Channel& channel, uint32_t vertex_count);

}  // namespace morphpack
