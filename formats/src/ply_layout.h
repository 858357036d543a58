// Internal to formats/: a strict PLY header parser and data walker run before Draco sees a file.
#pragma once

#include <cstdint>
#include <vector>

#include "morphpack/status.h"

namespace morphpack {

/// Checks a PLY file's header and data layout without trusting any count in it, and returns the
/// same file with a canonical header: "\n" line ends, no comments, elements without properties
/// dropped, and (binary files) the data cut to exactly the bytes the header describes.
/// Draco's PLY reader reads list data without checking it against the end of the buffer (a
/// fuzzer find), so it only ever gets files this function has walked completely.
/// Errors are kInvalidInput ("ply: ..."), naming the header line or the element and entry.
Result<std::vector<uint8_t>> canonicalizePly(const std::vector<uint8_t>& bytes);

}  // namespace morphpack
