// morphpack: diff a target mesh against its base.
#pragma once

#include <string>

#include "morphpack/mesh.h"
#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {

/// Options of diffMeshes.
struct DiffOptions {
  bool positions = true;  ///< diff the position channel
  bool attributes = true; ///< diff every attribute both meshes carry (normals, colours, ...)
};

/// Diffs `target` against `base`: one sparse-float channel per diffed attribute holding the
/// vertices whose value differs at all (exactly equal values give no entry). The topology must
/// match: the same vertex count and the same faces; otherwise kInvalidInput naming the first
/// mismatch ("vertex count 10 differs from the base's 12", "face 7 differs: ..."). An attribute
/// present in only one mesh is an error. NaN or Inf in either mesh is an error naming the vertex.
Result<Target> diffMeshes(const Mesh& base, const Mesh& target, const std::string& name,
                          const DiffOptions& options);

}  // namespace morphpack
