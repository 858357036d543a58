// morph-stats --html: the report as one self-contained HTML page.
#pragma once

#include <string>
#include <vector>

#include "heatmap.h"
#include "render.h"

namespace morphpack {

/// The pictures the page shows, and what to say about them.
struct HtmlPictures {
  std::vector<Picture> pictures;  ///< grouped by target, file order
  std::string view;               ///< the view axis, e.g. "+z"
  std::string note;               ///< why there are none, or which targets have none
};

/// The page: summary, gate, heatmaps (PNG data: URIs with a colour legend), a bar chart of the
/// payload bytes per target (inline SVG) and the text report's tables. Needs no network.
std::string renderHtml(const StatsView& view, const HtmlPictures& pictures);

}  // namespace morphpack
