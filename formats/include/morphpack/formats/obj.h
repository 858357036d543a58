// morphpack: Wavefront OBJ reader.
#pragma once

#include <cstddef>
#include <string>

#include "morphpack/mesh.h"
#include "morphpack/status.h"

namespace morphpack {

/// Parses OBJ text. A vertex is a `v` line; faces index positions (negative = relative).
/// Normals (`vn`) become a normal attribute per position where the file has them.
Result<Mesh> readObj(const char* data, size_t size);

}  // namespace morphpack
