// morphpack: PNG encoding of rendered pictures (morph-stats heatmaps), via stb_image_write.
#pragma once

#include <cstdint>
#include <vector>

#include "morphpack/raster.h"
#include "morphpack/status.h"

namespace morphpack {

/// Encodes an 8-bit RGB image as PNG bytes (colour type 2, zlib level 8, stb's filter choice).
/// Deterministic: the same image gives the same bytes. Fails with kInvalidInput when the image
/// is empty or its pixel buffer does not hold width * height * 3 bytes, kInternal when the
/// encoder fails.
Result<std::vector<uint8_t>> encodePng(const Image& image);

}  // namespace morphpack
