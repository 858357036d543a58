#include "morphpack/formats/png.h"

#include <limits>
#include <string>

// stb's implementation, private to this file (static functions). It is third-party code
// compiled with our warning flags, so silence what it trips.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO
#include <stb/stb_image_write.h>
#pragma GCC diagnostic pop

namespace morphpack {

namespace {

void appendBytes(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<uint8_t>*>(context);
  const auto* p = static_cast<const uint8_t*>(data);
  out->insert(out->end(), p, p + size);
}

}  // namespace

Result<std::vector<uint8_t>> encodePng(const Image& image) {
  if (image.width == 0 || image.height == 0)
    return invalidInput("png: empty image (" + std::to_string(image.width) + "x" + std::to_string(image.height) + ")");
  if (image.rgb.size() != size_t(image.width) * image.height * 3)
    return invalidInput("png: " + std::to_string(image.rgb.size()) + " pixel bytes for a " +
                        std::to_string(image.width) + "x" + std::to_string(image.height) + " RGB image");
  const int limit = std::numeric_limits<int>::max() / 4;
  if (image.width > uint32_t(limit) / 3 || image.height > uint32_t(limit))
    return invalidInput("png: image too large");
  std::vector<uint8_t> out;
  const int stride = int(image.width) * 3;
  if (!stbi_write_png_to_func(appendBytes, &out, int(image.width), int(image.height), 3, image.rgb.data(), stride))
    return Status(ErrorCode::kInternal, "png: the encoder failed");
  return out;
}

}  // namespace morphpack
