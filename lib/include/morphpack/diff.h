// morphpack: diff a target mesh against its base.
#pragma once

#include <string>
#include <vector>

#include "morphpack/mesh.h"
#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {

/// Options of diffMeshes.
struct DiffOptions {
  bool positions = true;  ///< diff the position channel
  bool attributes = true; ///< diff every attribute both meshes carry (normals, colours, ...)
  /// When not empty, only the attributes whose channel label ("normal", "texcoord0",
  /// "custom:_NAME", see channelLabel) is listed are diffed (and each must exist in the base);
  /// empty = every attribute. Ignored when `attributes` is false.
  std::vector<std::string> attribute_labels;
  /// How messages name the base: "the base" when empty, else "the base 'NAME'". The tool sets
  /// it to the base's path so that one message names both files.
  std::string base_name;
};

/// Sets `options` from a comma-separated channel list: "all" (every channel, the default),
/// "position", and attribute labels ("normal", "tangent", "texcoordN", "colorN",
/// "custom:_NAME"). kUsage naming the first unknown or repeated item.
Status parseDiffChannels(const std::string& list, DiffOptions& options);

/// Checks that every attribute listed in `options.attribute_labels` exists in `base`:
/// kInvalidInput "has no normal attribute (asked for by the channel list)" otherwise.
Status checkDiffChannels(const Mesh& base, const DiffOptions& options);

/// Diffs `target` against `base`: one sparse-float channel per diffed attribute (position
/// first, then the attributes in the base's order) holding the vertices whose float32 delta
/// `target - base` is non-zero in some component (exactly equal values give no entry); error
/// bound 0. The topology must match, otherwise kInvalidInput naming the first mismatch
/// (vertex and face numbers are 0-based):
///   "has 100 vertices, the base has 101", "has 10 faces, the base has 12",
///   "face 17 differs: the base has 3 vertices (1 2 3), the target has (1 2 4)".
/// An attribute present in only one mesh, or with other component counts, is an error naming
/// it ("has no normal attribute, the base has one"). NaN or Inf in either mesh, or a delta that
/// overflows float32, is an error naming the vertex ("vertex 5 has a non-finite position",
/// "vertex 5 position delta overflows float32").
Result<Target> diffMeshes(const Mesh& base, const Mesh& target, const std::string& name,
                          const DiffOptions& options);

}  // namespace morphpack
