// morph-stats --html: the report as one self-contained HTML page.
#pragma once

#include <string>
#include <vector>

#include "heatmap.h"
#include "render.h"

namespace morphpack {

/// The page: summary, gate, heatmaps (PNG data: URIs with a colour legend), a bar chart of the
/// payload bytes per target (inline SVG) and the text report's tables. Needs no network.
std::string renderHtml(const StatsView& view, const PictureSet& pictures);

}  // namespace morphpack
