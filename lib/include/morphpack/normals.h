// morphpack: vertex normals from geometry.
#pragma once

#include <cstddef>

#include "morphpack/mesh.h"

namespace morphpack {

/// Replaces (or adds) the normal attribute of `mesh` with area-weighted vertex normals: each
/// face contributes its Newell normal (length = twice its area, so n-gons and non-planar faces
/// work) to each of its vertices, and each sum is normalized. A vertex whose faces all have zero
/// area (or that no face uses) gets the normal (0, 0, 0). Returns the number of such vertices.
size_t recomputeNormals(Mesh& mesh);

}  // namespace morphpack
