// Unit tests of lib/src/raster.cpp (the heatmap rasterizer) and formats/src/png.cpp (PNG
// encoding), decoding with stb_image, an independent decoder.
#include "morphpack/raster.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "morphpack/formats/base64.h"
#include "morphpack/formats/png.h"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#define STBI_NO_STDIO
#include <stb/stb_image.h>
#pragma GCC diagnostic pop

namespace morphpack {
namespace {

// A quad in z = `z` spanning x, y in [x0, x1] x [y0, y1], as one 4-sided face.
void addQuad(Mesh& m, float x0, float y0, float x1, float y1, float z) {
  uint32_t b = m.vertexCount();
  m.positions.insert(m.positions.end(), {x0, y0, z, x1, y0, z, x1, y1, z, x0, y1, z});
  m.face_sizes.push_back(4);
  m.face_indices.insert(m.face_indices.end(), {b, b + 1, b + 2, b + 3});
}

const uint8_t* pixel(const Image& img, uint32_t x, uint32_t y) { return &img.rgb[(size_t(y) * img.width + x) * 3]; }

TEST(Raster, FitsTheMeshWithAspectAndMargin) {
  Mesh m;
  addQuad(m, 0, 0, 2, 1, 0);  // 2:1
  std::vector<float> red = {1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0};
  RasterOptions o;
  o.size = 100;
  Result<Image> img = rasterizeMesh(m, red, o);
  ASSERT_TRUE(img) << img.status().message();
  // Margin 4 px each side; 92 px for 2 units, so 46 + 8 = 54 px high.
  EXPECT_EQ(img->width, 100u);
  EXPECT_EQ(img->height, 54u);
  EXPECT_EQ(img->rgb.size(), 100u * 54 * 3);
  // Inside: red, lit head-on (normal +z along the view): 255, 0, 0.
  EXPECT_EQ(pixel(*img, 50, 27)[0], 255);
  EXPECT_EQ(pixel(*img, 50, 27)[1], 0);
  EXPECT_EQ(pixel(*img, 50, 27)[2], 0);
  // The margin is background (white).
  for (uint32_t x : {0u, 2u, 97u, 99u}) EXPECT_EQ(pixel(*img, x, 27)[1], 255) << x;
  for (uint32_t y : {0u, 2u, 51u, 53u}) EXPECT_EQ(pixel(*img, 50, y)[1], 255) << y;
  EXPECT_EQ(pixel(*img, 5, 27)[1], 0);
  EXPECT_EQ(pixel(*img, 94, 27)[1], 0);
}

TEST(Raster, DepthBufferKeepsTheNearestFaceInAnyOrder) {
  for (bool near_first : {false, true}) {
    Mesh m;
    std::vector<float> colors;
    auto quad = [&](float z, float r, float g, float b) {
      addQuad(m, 0, 0, 1, 1, z);
      for (int i = 0; i < 4; ++i) colors.insert(colors.end(), {r, g, b});
    };
    if (near_first) {
      quad(1, 0, 0, 1);    // near: blue
      quad(0, 0, 1, 0);    // far: green
    } else {
      quad(0, 0, 1, 0);
      quad(1, 0, 0, 1);
    }
    Result<Image> img = rasterizeMesh(m, colors, {});
    ASSERT_TRUE(img);
    const uint8_t* c = pixel(*img, img->width / 2, img->height / 2);
    EXPECT_EQ(c[0], 0);
    EXPECT_EQ(c[1], 0);
    EXPECT_EQ(c[2], 255);
    // From behind (-z) the other quad is nearer.
    RasterOptions back;
    back.view = ViewAxis::kNegZ;
    img = rasterizeMesh(m, colors, back);
    ASSERT_TRUE(img);
    c = pixel(*img, img->width / 2, img->height / 2);
    EXPECT_EQ(c[1], 255);
    EXPECT_EQ(c[2], 0);
  }
}

TEST(Raster, InterpolatesColoursAndShadesByTheNormal) {
  // A triangle red -> green -> blue: the centre is a mix, the corners near their colours.
  Mesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  m.face_sizes = {3};
  m.face_indices = {0, 1, 2};
  Result<Image> img = rasterizeMesh(m, {1, 0, 0, 0, 1, 0, 0, 0, 1}, {});
  ASSERT_TRUE(img);
  std::set<uint32_t> colours;
  for (size_t i = 0; i < img->rgb.size(); i += 3)
    colours.insert(uint32_t(img->rgb[i]) << 16 | uint32_t(img->rgb[i + 1]) << 8 | img->rgb[i + 2]);
  EXPECT_GT(colours.size(), 1000u);
  // A quad seen edge-on from +x draws nothing; tilted 60 degrees from the view, its light is
  // 0.35 + 0.65 * cos(60) = 0.675 (grey 1.0 -> 172).
  Mesh tilted;
  const float s = std::sqrt(3.0f) / 2;
  tilted.positions = {0, 0, 0, 0.5f, 0, s, 0.5f, 1, s, 0, 1, 0};  // normal (s, 0, -0.5)
  tilted.face_sizes = {4};
  tilted.face_indices = {0, 1, 2, 3};
  std::vector<float> grey(12, 1.0f);
  img = rasterizeMesh(tilted, grey, {});
  ASSERT_TRUE(img);
  EXPECT_EQ(pixel(*img, img->width / 2, img->height / 2)[0], 172);
  RasterOptions side;
  side.view = ViewAxis::kPosY;
  Mesh flat;
  addQuad(flat, 0, 0, 1, 1, 0);
  img = rasterizeMesh(flat, grey, side);  // seen from +y: a line of zero area
  ASSERT_TRUE(img);
  for (uint8_t b : img->rgb) ASSERT_EQ(b, 255);
}

TEST(Raster, ViewsAreUnmirrored) {
  // A marker quad at +x: seen from +z it is on the right, from -z on the left; from +x it is
  // in front of the rest (nearest), so the image is its colour in the middle.
  Mesh m;
  addQuad(m, -1, -1, -0.5f, 1, 0);  // grey, left
  addQuad(m, 0.5f, -1, 1, 1, 0);    // red, right
  std::vector<float> c = {0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f,
                          1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0};
  RasterOptions o;
  o.size = 64;
  Result<Image> front = rasterizeMesh(m, c, o);
  o.view = ViewAxis::kNegZ;
  Result<Image> back = rasterizeMesh(m, c, o);
  ASSERT_TRUE(front && back);
  const uint32_t y = front->height / 2;
  EXPECT_EQ(pixel(*front, front->width - 10, y)[1], 0);   // red on the right
  EXPECT_EQ(pixel(*front, 10, y)[1], 128);                // grey on the left
  EXPECT_EQ(pixel(*back, 10, y)[1], 0);                   // red on the left from behind
  EXPECT_EQ(viewAxisName(ViewAxis::kNegZ), std::string("-z"));
}

TEST(Raster, ThinnestAxis) {
  Mesh m;
  addQuad(m, 0, 0, 1, 1, 0);
  EXPECT_EQ(thinnestAxis(m), ViewAxis::kPosZ);
  Mesh xz;
  xz.positions = {0, 0, 0, 1, 0.1f, 0, 0, 0, 2};
  EXPECT_EQ(thinnestAxis(xz), ViewAxis::kPosY);
  Mesh yz;
  yz.positions = {0, 0, 0, 0.1f, 3, 0, 0, 0, 2};
  EXPECT_EQ(thinnestAxis(yz), ViewAxis::kPosX);
  EXPECT_EQ(thinnestAxis(Mesh{}), ViewAxis::kPosZ);
}

TEST(Raster, RejectsBadInput) {
  Mesh m;
  addQuad(m, 0, 0, 1, 1, 0);
  std::vector<float> ok(12, 0.5f);
  Result<Image> r = rasterizeMesh(m, std::vector<float>(11, 0.5f), {});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(r.status().message(), "raster: 11 colour values for 4 vertices (3 per vertex expected)");
  RasterOptions small;
  small.size = 15;
  r = rasterizeMesh(m, ok, small);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().code(), ErrorCode::kUsage);
  EXPECT_EQ(r.status().message(), "raster: size must be in 16..4096, got 15");
  Mesh bad = m;
  bad.face_indices[2] = 9;
  r = rasterizeMesh(bad, ok, {});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().message(), "raster: face index 9 out of range");
  Mesh nan = m;
  nan.positions[4] = std::nanf("");
  EXPECT_FALSE(rasterizeMesh(nan, ok, {}));
}

TEST(Raster, HeatRamp) {
  float c[3];
  heatColor(0, c);
  EXPECT_FLOAT_EQ(c[0], 0.80f);
  EXPECT_FLOAT_EQ(c[2], 0.82f);
  heatColor(1, c);
  EXPECT_FLOAT_EQ(c[0], 0.90f);
  EXPECT_FLOAT_EQ(c[1], 0.10f);
  heatColor(7, c);  // clamped
  EXPECT_FLOAT_EQ(c[0], 0.90f);
  heatColor(std::nan(""), c);
  EXPECT_FLOAT_EQ(c[0], 0.80f);
  heatColor(0.1, c);  // halfway between grey and blue
  EXPECT_FLOAT_EQ(c[0], (0.80f + 0.25f) / 2);
  std::vector<float> v = heatColors({0, 2, 4}, 4);
  ASSERT_EQ(v.size(), 9u);
  EXPECT_FLOAT_EQ(v[6], 0.90f);
  heatColor(0.5, c);
  EXPECT_FLOAT_EQ(v[3], c[0]);
  EXPECT_EQ(heatColors({5}, 0), heatColors({0}, 1));  // scale 0: everything is 0
}

TEST(Png, RoundTripsThroughAnIndependentDecoder) {
  Mesh m;
  addQuad(m, 0, 0, 1, 2, 0);
  std::vector<float> c = {1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 0};
  RasterOptions o;
  o.size = 80;
  Result<Image> img = rasterizeMesh(m, c, o);
  ASSERT_TRUE(img);
  Result<std::vector<uint8_t>> png = encodePng(*img);
  ASSERT_TRUE(png) << png.status().message();
  ASSERT_GT(png->size(), 33u);
  EXPECT_EQ(std::string(png->begin(), png->begin() + 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(std::string(png->begin() + 12, png->begin() + 16), "IHDR");
  auto be32 = [&](size_t at) {
    return uint32_t((*png)[at]) << 24 | uint32_t((*png)[at + 1]) << 16 | uint32_t((*png)[at + 2]) << 8 | (*png)[at + 3];
  };
  EXPECT_EQ(be32(16), img->width);
  EXPECT_EQ(be32(20), img->height);
  int w = 0, h = 0, n = 0;
  uint8_t* px = stbi_load_from_memory(png->data(), int(png->size()), &w, &h, &n, 3);
  ASSERT_NE(px, nullptr) << stbi_failure_reason();
  EXPECT_EQ(uint32_t(w), img->width);
  EXPECT_EQ(uint32_t(h), img->height);
  EXPECT_EQ(n, 3);
  EXPECT_EQ(std::vector<uint8_t>(px, px + size_t(w) * h * 3), img->rgb);
  stbi_image_free(px);
  // Deterministic: the same image gives the same bytes.
  EXPECT_EQ(*encodePng(*img), *png);
}

TEST(Png, RejectsMalformedImages) {
  Image empty;
  Result<std::vector<uint8_t>> r = encodePng(empty);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
  Image wrong;
  wrong.width = 2;
  wrong.height = 2;
  wrong.rgb.resize(11);
  r = encodePng(wrong);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().message(), "png: 11 pixel bytes for a 2x2 RGB image");
}

TEST(Base64, Rfc4648TestVectors) {
  auto b64 = [](const std::string& s) { return encodeBase64(std::vector<uint8_t>(s.begin(), s.end())); };
  EXPECT_EQ(b64(""), "");
  EXPECT_EQ(b64("f"), "Zg==");
  EXPECT_EQ(b64("fo"), "Zm8=");
  EXPECT_EQ(b64("foo"), "Zm9v");
  EXPECT_EQ(b64("foob"), "Zm9vYg==");
  EXPECT_EQ(b64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(b64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(encodeBase64({0xfb, 0xff, 0xfe}), "+//+");
}

}  // namespace
}  // namespace morphpack
