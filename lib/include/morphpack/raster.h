// morphpack: a small software rasterizer for pictures of a base mesh (morph-stats heatmaps).
// Computation only: no I/O. Deterministic: the same mesh, colours and options give the same
// pixels (fixed triangle order, strict depth test, double arithmetic, no libm transcendentals).
#pragma once

#include <cstdint>
#include <vector>

#include "morphpack/mesh.h"
#include "morphpack/status.h"

namespace morphpack {

/// An 8-bit RGB image, rows top to bottom, 3 bytes per pixel.
struct Image {
  uint32_t width = 0;
  uint32_t height = 0;
  std::vector<uint8_t> rgb;  ///< width * height * 3
};

/// Where the orthographic camera looks from: kPosZ sits on the +Z side looking toward -Z.
/// Screen axes (right, up): ±Z views (+X or -X, +Y); ±X views (-Z or +Z, +Y);
/// +Y (+X, -Z); -Y (+X, +Z). Every view is what a viewer on that side sees, unmirrored.
enum class ViewAxis : uint8_t { kPosX, kNegX, kPosY, kNegY, kPosZ, kNegZ };

/// "+x", "-x", "+y", "-y", "+z" or "-z".
const char* viewAxisName(ViewAxis axis);

/// The positive axis along which the mesh's bounding box is thinnest (ties: Z, then Y, then X),
/// e.g. +Z for a face mask modelled facing +Z. kPosZ for an empty mesh.
ViewAxis thinnestAxis(const Mesh& mesh);

/// Options of rasterizeMesh.
struct RasterOptions {
  ViewAxis view = ViewAxis::kPosZ;
  uint32_t size = 512;  ///< pixels along the longer side of the picture, 16..4096
  uint8_t background[3] = {255, 255, 255};
  /// Samples per pixel along each axis (1..4); the picture is their box-filtered average.
  uint32_t supersample = 2;
};

/// Draws every face of `mesh` (polygons as triangle fans) seen orthographically from
/// `options.view`, fitted to the picture with a margin of 4% of its longer side; the other side
/// follows the mesh's aspect ratio (at least 16 pixels). `colors` gives 3 floats in [0, 1] per
/// vertex, interpolated across each triangle (clamped). Hidden surfaces are removed with a
/// depth buffer (nearest wins, the first face drawn on ties); both sides of a face are drawn.
/// Each vertex colour is scaled by a head-on light, 0.35 + 0.65 |n . view| with n the
/// area-weighted vertex normal, so the shape reads. Pixels no face covers have the background.
/// Fails with kUsage for options out of range, kInvalidInput when `colors` does not have 3
/// values per vertex, a face index is out of range or a position is not finite.
Result<Image> rasterizeMesh(const Mesh& mesh, const std::vector<float>& colors,
                            const RasterOptions& options = {});

/// The heat-map colour of `t` (clamped to [0, 1]) as RGB in [0, 1]: light grey at 0 (no
/// change), then blue, cyan, green, yellow and red at 1. Piecewise linear between the stops of
/// kHeatStops. NaN maps to 0.
void heatColor(double t, float rgb[3]);

/// One stop of the heat-map ramp: position in [0, 1] and its RGB colour in [0, 1].
struct HeatStop {
  double t;
  float rgb[3];
};
/// The stops of heatColor, increasing in t, from 0 to 1.
extern const HeatStop kHeatStops[6];

/// Per-vertex colours (3 floats each) of `values` on the heat ramp, value / scale clamped to
/// [0, 1]; a scale <= 0 colours every vertex as 0.
std::vector<float> heatColors(const std::vector<double>& values, double scale);

}  // namespace morphpack
