// morph-stats --html: one self-contained page (inline CSS, PNGs as data: URIs, an inline SVG
// bar chart; nothing fetched from the network). Deterministic like the other renderers.
#include "html.h"

#include <algorithm>
#include <cstdio>

#include "morphpack/formats/base64.h"
#include "morphpack/raster.h"
#include "tool.h"

namespace morphpack {

namespace {

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string fmt(const char* format, double v) {
  char b[64];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

std::string cssColor(const float rgb[3]) {
  char b[16];
  std::snprintf(b, sizeof b, "#%02x%02x%02x", int(rgb[0] * 255 + 0.5f), int(rgb[1] * 255 + 0.5f),
                int(rgb[2] * 255 + 0.5f));
  return b;
}

std::string table(const Table& t) {
  std::string out = "<table>\n";
  const auto& rows = t.rows();
  for (size_t r = 0; r < rows.size(); ++r) {
    out += "<tr>";
    for (size_t i = 0; i < rows[r].size(); ++i) {
      const char* cell = r == 0 ? "th" : "td";
      out += std::string("<") + cell + (t.numeric(i) ? " class=\"n\"" : "") + ">" + escape(rows[r][i]) + "</" +
             cell + ">";
    }
    out += "</tr>\n";
  }
  return out + "</table>\n";
}

// Horizontal bars: each target's payload bytes, over its sparse float32 baseline (lighter).
std::string sizeChart(const StatsView& v) {
  const SizeReport& s = *v.sizes;
  uint64_t top = 1;
  for (const TargetSize& t : s.targets) top = std::max({top, t.payload_bytes, t.sparse_float_bytes});
  const double label_w = 220, bar_w = 480, row_h = 18, width = label_w + bar_w + 110;
  const double height = row_h * double(s.targets.size()) + 30;
  std::string out = "<svg class=\"chart\" width=\"" + fmt("%.0f", width) +
                    "\" height=\"" + fmt("%.0f", height) + "\" viewBox=\"0 0 " + fmt("%.0f", width) + " " +
                    fmt("%.0f", height) + "\" role=\"img\" aria-label=\"payload bytes per target\">\n";
  for (size_t i = 0; i < s.targets.size(); ++i) {
    const TargetSize& t = s.targets[i];
    const double y = row_h * double(i);
    const double wp = bar_w * double(t.payload_bytes) / double(top);
    const double wb = bar_w * double(t.sparse_float_bytes) / double(top);
    std::string name = v.set->targets[i].name;
    if (v.set->bases.size() > 1) name += " (base " + std::to_string(t.base) + ")";
    out += "<text x=\"" + fmt("%.1f", label_w - 6) + "\" y=\"" + fmt("%.1f", y + 13) +
           "\" text-anchor=\"end\">" + escape(name) + "</text>";
    out += "<rect class=\"base\" x=\"" + fmt("%.1f", label_w) + "\" y=\"" + fmt("%.1f", y + 3) + "\" width=\"" +
           fmt("%.2f", wb) + "\" height=\"" + fmt("%.1f", row_h - 6) + "\"/>";
    out += "<rect class=\"bar\" x=\"" + fmt("%.1f", label_w) + "\" y=\"" + fmt("%.1f", y + 3) + "\" width=\"" +
           fmt("%.2f", wp) + "\" height=\"" + fmt("%.1f", row_h - 6) + "\"/>";
    out += "<text x=\"" + fmt("%.1f", label_w + std::max(wp, wb) + 6) + "\" y=\"" + fmt("%.1f", y + 13) + "\">" +
           std::to_string(t.payload_bytes) + " B</text>\n";
  }
  const double ly = row_h * double(s.targets.size()) + 18;
  out += "<rect class=\"bar\" x=\"" + fmt("%.1f", label_w) + "\" y=\"" + fmt("%.1f", ly - 10) +
         "\" width=\"12\" height=\"12\"/><text x=\"" + fmt("%.1f", label_w + 18) + "\" y=\"" + fmt("%.1f", ly) +
         "\">payload bytes</text>";
  out += "<rect class=\"base\" x=\"" + fmt("%.1f", label_w + 140) + "\" y=\"" + fmt("%.1f", ly - 10) +
         "\" width=\"12\" height=\"12\"/><text x=\"" + fmt("%.1f", label_w + 158) + "\" y=\"" + fmt("%.1f", ly) +
         "\">sparse float32 baseline</text>\n";
  return out + "</svg>\n";
}

const char kStyle[] =
    "body{font:14px/1.4 system-ui,sans-serif;margin:16px 24px;color:#222;background:#fff}"
    "h1{font-size:20px;margin:0 0 4px}h2{font-size:16px;margin:20px 0 6px}"
    ".gallery{display:flex;flex-wrap:wrap;gap:12px}"
    "figure{margin:0;border:1px solid #ddd;padding:6px;background:#fafafa}"
    "figure img{display:block;width:256px;height:auto;image-rendering:auto}"
    "figcaption{font-weight:600;margin-bottom:4px}"
    ".pair{display:flex;gap:6px}.pair>div{width:256px}.cap{font-size:12px;color:#555}"
    ".legend{display:inline-block;width:240px;height:12px;vertical-align:middle;border:1px solid #999}"
    "table{border-collapse:collapse;font-size:13px}th,td{border:1px solid #ccc;padding:2px 6px;text-align:left}"
    "th{background:#eee}td.n,th.n{text-align:right;font-variant-numeric:tabular-nums}"
    ".pass{color:#060}.fail{color:#a00;font-weight:600}"
    ".chart text{font:12px system-ui,sans-serif;fill:#222}.chart .bar{fill:#3b6fd6}.chart .base{fill:#c8d4ee}";

}  // namespace

std::string renderHtml(const StatsView& v, const PictureSet& pictures) {
  std::string out = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>morph-stats: " +
                    escape(v.path) + "</title>\n<style>" + kStyle + "</style>\n</head>\n<body>\n";
  out += "<h1>morph-stats report</h1>\n<p>" + escape(fileSummary(v)) + "</p>\n";
  std::vector<std::string> gate = gateLines(v);
  if (!gate.empty()) {
    out += std::string("<p class=\"") + (v.failures.empty() ? "pass" : "fail") + "\">" + escape(gate[0]) + "</p>\n";
    if (gate.size() > 1) {
      out += "<ul>\n";
      for (size_t i = 1; i < gate.size(); ++i) out += "<li>" + escape(gate[i]) + "</li>\n";
      out += "</ul>\n";
    }
  }

  out += "<h2>Heatmaps</h2>\n";
  if (pictures.pictures.empty()) {
    out += "<p>" + escape(pictures.note) + "</p>\n";
  } else {
    std::string gradient;
    for (const HeatStop& s : kHeatStops)
      gradient += "," + cssColor(s.rgb) + " " + fmt("%.0f", s.t * 100) + "%";
    out += "<p>The base mesh seen from " + escape(pictures.view) +
           ", coloured per vertex: <span class=\"legend\" style=\"background:linear-gradient(to right" + gradient +
           ")\"></span> 0 &rarr; scale. <b>error</b>: |file delta &minus; reference delta| of the position, one "
           "scale for every target; <b>delta</b>: the length of the position delta, scaled to each target's own "
           "maximum.</p>\n";
    if (!pictures.note.empty()) out += "<p>" + escape(pictures.note) + "</p>\n";
    out += "<div class=\"gallery\">\n";
    for (size_t i = 0; i < pictures.pictures.size();) {
      const uint32_t target = pictures.pictures[i].target;
      out += "<figure id=\"target-" + std::to_string(target) + "\">\n<figcaption>" +
             escape(v.set->targets[target].name) + "</figcaption>\n<div class=\"pair\">\n";
      for (; i < pictures.pictures.size() && pictures.pictures[i].target == target; ++i) {
        const Picture& p = pictures.pictures[i];
        out += "<div><div class=\"cap\"><b>" + p.kind + "</b> max " + escape(formatFloat(p.max)) + ", scale " +
               escape(formatFloat(p.scale)) + "</div>\n<img alt=\"" +
               escape(v.set->targets[target].name + " " + p.kind) + "\" width=\"" + std::to_string(p.width) +
               "\" height=\"" + std::to_string(p.height) + "\" src=\"data:image/png;base64," + encodeBase64(p.png) +
               "\">\n</div>\n";
      }
      out += "</div>\n</figure>\n";
    }
    out += "</div>\n";
  }

  ReportTables t = buildTables(v);
  out += "<h2>Payload bytes per target</h2>\n" + sizeChart(v);
  out += "<h2>Where the bytes go</h2>\n" + table(t.parts);
  out += "<h2>Baselines</h2>\n" + table(t.baselines) + "<p>ratio = baseline bytes / file bytes</p>\n";
  out += "<h2>Sizes per target and channel</h2>\n" + table(t.sizes);
  if (v.sizes->packed) out += "<p>Packed payloads: the codec does not separate index and value bytes.</p>\n";
  if (t.errors) {
    out += "<h2>Errors</h2>\n<p>" + escape(errorsTitle(v)) + "</p>\n" + table(*t.errors);
    const ErrorReport& e = *v.errors;
    out += "<p>" + escape(e.angles_measured ? "Angles in degrees, blended normals at weight 1."
                                            : "Angle errors not measured: " + e.angles_note + ".") + "</p>\n";
    if (!e.reference_only.empty()) {
      std::string names;
      for (const std::string& n : e.reference_only) names += " '" + n + "'";
      out += "<p>Reference targets not in the file:" + escape(names) + "</p>\n";
    }
  }
  if (t.blends) out += "<h2>Blends</h2>\n<p>" + escape(blendsTitle(v)) + "</p>\n" + table(*t.blends);
  out += "</body>\n</html>\n";
  return out;
}

}  // namespace morphpack
