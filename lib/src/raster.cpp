#include "morphpack/raster.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "morphpack/normals.h"

namespace morphpack {

const HeatStop kHeatStops[6] = {
    {0.0, {0.80f, 0.80f, 0.82f}},   // light grey: unchanged
    {0.2, {0.25f, 0.45f, 0.95f}},   // blue
    {0.45, {0.10f, 0.80f, 0.85f}},  // cyan
    {0.65, {0.35f, 0.85f, 0.25f}},  // green
    {0.82, {1.00f, 0.85f, 0.10f}},  // yellow
    {1.0, {0.90f, 0.10f, 0.10f}},   // red
};

namespace {

// Screen coordinates of a position for a view: right, up, depth (larger = nearer the camera).
void project(ViewAxis view, const float* p, double out[3]) {
  const double x = p[0], y = p[1], z = p[2];
  switch (view) {
    case ViewAxis::kPosZ: out[0] = x; out[1] = y; out[2] = z; break;
    case ViewAxis::kNegZ: out[0] = -x; out[1] = y; out[2] = -z; break;
    case ViewAxis::kPosX: out[0] = -z; out[1] = y; out[2] = x; break;
    case ViewAxis::kNegX: out[0] = z; out[1] = y; out[2] = -x; break;
    case ViewAxis::kPosY: out[0] = x; out[1] = -z; out[2] = y; break;
    case ViewAxis::kNegY: out[0] = x; out[1] = z; out[2] = -y; break;
  }
}

int axisIndex(ViewAxis view) {
  switch (view) {
    case ViewAxis::kPosX: case ViewAxis::kNegX: return 0;
    case ViewAxis::kPosY: case ViewAxis::kNegY: return 1;
    default: return 2;
  }
}

float clamp01(float v) { return v < 0 ? 0.0f : v > 1 ? 1.0f : v; }

}  // namespace

const char* viewAxisName(ViewAxis axis) {
  switch (axis) {
    case ViewAxis::kPosX: return "+x";
    case ViewAxis::kNegX: return "-x";
    case ViewAxis::kPosY: return "+y";
    case ViewAxis::kNegY: return "-y";
    case ViewAxis::kPosZ: return "+z";
    case ViewAxis::kNegZ: return "-z";
  }
  return "?";
}

ViewAxis thinnestAxis(const Mesh& mesh) {
  const uint32_t n = mesh.vertexCount();
  if (n == 0) return ViewAxis::kPosZ;
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) lo[k] = hi[k] = mesh.positions[k];
  for (uint32_t v = 0; v < n; ++v)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], double(mesh.positions[size_t(v) * 3 + k]));
      hi[k] = std::max(hi[k], double(mesh.positions[size_t(v) * 3 + k]));
    }
  double ex = hi[0] - lo[0], ey = hi[1] - lo[1], ez = hi[2] - lo[2];
  if (ez <= ey && ez <= ex) return ViewAxis::kPosZ;
  if (ey <= ex) return ViewAxis::kPosY;
  return ViewAxis::kPosX;
}

void heatColor(double t, float rgb[3]) {
  if (!(t > 0)) t = 0;  // also NaN
  if (t > 1) t = 1;
  size_t i = 1;
  while (i + 1 < 6 && t > kHeatStops[i].t) ++i;
  const HeatStop& a = kHeatStops[i - 1];
  const HeatStop& b = kHeatStops[i];
  const double f = (t - a.t) / (b.t - a.t);
  for (int k = 0; k < 3; ++k) rgb[k] = static_cast<float>(a.rgb[k] + (b.rgb[k] - a.rgb[k]) * f);
}

std::vector<float> heatColors(const std::vector<double>& values, double scale) {
  std::vector<float> out(values.size() * 3);
  for (size_t v = 0; v < values.size(); ++v) heatColor(scale > 0 ? values[v] / scale : 0.0, &out[v * 3]);
  return out;
}

Result<Image> rasterizeMesh(const Mesh& mesh, const std::vector<float>& colors, const RasterOptions& options) {
  if (options.size < 16 || options.size > 4096)
    return usageError("raster: size must be in 16..4096, got " + std::to_string(options.size));
  if (options.supersample < 1 || options.supersample > 4)
    return usageError("raster: supersample must be in 1..4, got " + std::to_string(options.supersample));
  const uint32_t n = mesh.vertexCount();
  if (colors.size() != size_t(n) * 3)
    return invalidInput("raster: " + std::to_string(colors.size()) + " colour values for " + std::to_string(n) +
                        " vertices (3 per vertex expected)");
  size_t corners = 0;
  for (uint32_t s : mesh.face_sizes) corners += s;
  if (corners != mesh.face_indices.size())
    return invalidInput("raster: the face sizes do not add up to the face index count");
  std::vector<bool> used(n, false);
  for (uint32_t i : mesh.face_indices) {
    if (i >= n) return invalidInput("raster: face index " + std::to_string(i) + " out of range");
    used[i] = true;
  }
  for (float p : mesh.positions)
    if (!std::isfinite(p)) return invalidInput("raster: a position is not finite");

  // Screen coordinates and the fitted frame (over the vertices faces use).
  std::vector<double> scr(size_t(n) * 3);
  double lo[2] = {0, 0}, hi[2] = {0, 0};
  bool any = false;
  for (uint32_t v = 0; v < n; ++v) {
    project(options.view, &mesh.positions[size_t(v) * 3], &scr[size_t(v) * 3]);
    if (!used[v]) continue;
    for (int k = 0; k < 2; ++k) {
      double c = scr[size_t(v) * 3 + k];
      if (!any || c < lo[k]) lo[k] = c;
      if (!any || c > hi[k]) hi[k] = c;
    }
    any = true;
  }
  const double ew = hi[0] - lo[0], eh = hi[1] - lo[1];
  const double longer = std::max(ew, eh);
  const uint32_t margin = static_cast<uint32_t>(std::lround(options.size * 0.04));
  const double inner = double(options.size - 2 * margin);
  const double scale = longer > 0 ? inner / longer : 0.0;
  auto side = [&](double extent) {
    if (!(longer > 0)) return options.size;
    long px = std::lround(extent * scale) + 2 * long(margin);
    return uint32_t(std::clamp(px, 16L, long(options.size)));
  };
  Image img;
  img.width = side(ew);
  img.height = side(eh);
  const uint32_t ss = options.supersample;
  const uint32_t W = img.width * ss, H = img.height * ss;
  // Pixel placement: centre the fitted box in the picture.
  const double ox = (double(img.width) - ew * scale) / 2, oy = (double(img.height) - eh * scale) / 2;

  // Shade per vertex: head-on light with area-weighted normals.
  Mesh geometry;
  geometry.positions = mesh.positions;
  geometry.face_sizes = mesh.face_sizes;
  geometry.face_indices = mesh.face_indices;
  recomputeNormals(geometry);
  const std::vector<float>& normals = geometry.findAttribute(Semantic::kNormal)->values;
  const int axis = axisIndex(options.view);
  std::vector<float> shaded(size_t(n) * 3);
  for (uint32_t v = 0; v < n; ++v) {
    const float light = 0.35f + 0.65f * std::fabs(normals[size_t(v) * 3 + axis]);
    for (int k = 0; k < 3; ++k) shaded[size_t(v) * 3 + k] = clamp01(colors[size_t(v) * 3 + k]) * light;
  }
  // Vertex positions in supersampled pixels (y down).
  std::vector<double> px(size_t(n) * 3);
  for (uint32_t v = 0; v < n; ++v) {
    px[size_t(v) * 3 + 0] = ((scr[size_t(v) * 3 + 0] - lo[0]) * scale + ox) * ss;
    px[size_t(v) * 3 + 1] = ((hi[1] - scr[size_t(v) * 3 + 1]) * scale + oy) * ss;
    px[size_t(v) * 3 + 2] = scr[size_t(v) * 3 + 2];
  }

  std::vector<double> depth(size_t(W) * H, -std::numeric_limits<double>::infinity());
  std::vector<float> color(size_t(W) * H * 3, 0.0f);
  std::vector<bool> covered(size_t(W) * H, false);
  auto drawTriangle = [&](uint32_t a, uint32_t b, uint32_t c) {
    const double* A = &px[size_t(a) * 3];
    const double* B = &px[size_t(b) * 3];
    const double* C = &px[size_t(c) * 3];
    const double area = (B[0] - A[0]) * (C[1] - A[1]) - (B[1] - A[1]) * (C[0] - A[0]);
    if (!(std::fabs(area) > 1e-12)) return;
    const double x0 = std::min({A[0], B[0], C[0]}), x1 = std::max({A[0], B[0], C[0]});
    const double y0 = std::min({A[1], B[1], C[1]}), y1 = std::max({A[1], B[1], C[1]});
    const long ix0 = std::max(0L, long(std::floor(x0 - 0.5))), ix1 = std::min(long(W) - 1, long(std::ceil(x1 - 0.5)));
    const long iy0 = std::max(0L, long(std::floor(y0 - 0.5))), iy1 = std::min(long(H) - 1, long(std::ceil(y1 - 0.5)));
    for (long y = iy0; y <= iy1; ++y) {
      const double sy = double(y) + 0.5;
      for (long x = ix0; x <= ix1; ++x) {
        const double sx = double(x) + 0.5;
        // Barycentric weights of the sample, by edge functions normalized by the area.
        double wa = ((B[0] - sx) * (C[1] - sy) - (B[1] - sy) * (C[0] - sx)) / area;
        double wb = ((C[0] - sx) * (A[1] - sy) - (C[1] - sy) * (A[0] - sx)) / area;
        double wc = 1.0 - wa - wb;
        if (wa < 0 || wb < 0 || wc < 0) continue;
        const double z = wa * A[2] + wb * B[2] + wc * C[2];
        const size_t i = size_t(y) * W + size_t(x);
        if (!(z > depth[i])) continue;
        depth[i] = z;
        covered[i] = true;
        for (int k = 0; k < 3; ++k)
          color[i * 3 + k] = static_cast<float>(wa * shaded[size_t(a) * 3 + k] + wb * shaded[size_t(b) * 3 + k] +
                                                wc * shaded[size_t(c) * 3 + k]);
      }
    }
  };
  size_t k = 0;
  for (uint32_t s : mesh.face_sizes) {
    const uint32_t* f = &mesh.face_indices[k];
    for (uint32_t i = 1; i + 1 < s; ++i) drawTriangle(f[0], f[i], f[i + 1]);
    k += s;
  }

  // Box-filter the samples down to pixels.
  img.rgb.resize(size_t(img.width) * img.height * 3);
  const double inv = 1.0 / double(ss * ss);
  for (uint32_t y = 0; y < img.height; ++y)
    for (uint32_t x = 0; x < img.width; ++x)
      for (int c = 0; c < 3; ++c) {
        double sum = 0;
        for (uint32_t sy = 0; sy < ss; ++sy)
          for (uint32_t sx = 0; sx < ss; ++sx) {
            const size_t i = size_t(y * ss + sy) * W + (x * ss + sx);
            sum += covered[i] ? double(color[i * 3 + c]) * 255.0 : double(options.background[c]);
          }
        double v = std::floor(sum * inv + 0.5);
        img.rgb[(size_t(y) * img.width + x) * 3 + c] = static_cast<uint8_t>(std::clamp(v, 0.0, 255.0));
      }
  return img;
}

}  // namespace morphpack
