#include "morphpack/threshold.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>

namespace morphpack {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

double thresholdFor(const Channel& c, const ThresholdOptions& o, double diagonal) {
  switch (c.semantic) {
    case Semantic::kPosition: return o.relative ? o.position * diagonal : o.position;
    case Semantic::kNormal: return o.normal;
    case Semantic::kTangent: return o.tangent;
    default: return o.other;
  }
}

std::string text(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}
}  // namespace

Result<TargetSet> thresholdDeltas(const TargetSet& in, const ThresholdOptions& options) {
  const std::pair<const char*, double> named[] = {{"position", options.position},
                                                  {"normal", options.normal},
                                                  {"tangent", options.tangent},
                                                  {"other", options.other}};
  for (const auto& [name, v] : named)
    if (!(v >= 0) || !std::isfinite(v))
      return usageError(std::string("threshold: ") + name + " must be finite and >= 0, got " +
                        text(v));
  TargetSet out;
  out.bases = in.bases;
  out.targets.reserve(in.targets.size());
  for (const Target& t : in.targets) {
    Target nt;
    nt.name = t.name;
    nt.base = t.base;
    uint32_t vc = in.bases[t.base].vertex_count;
    for (const Channel& c : t.channels) {
      double diagonal = in.bases[t.base].diagonal();
      if (c.semantic == Semantic::kPosition && options.relative && options.position > 0 &&
          !(diagonal > 0))
        return invalidInput("threshold: target '" + t.name + "' channel " + c.label() +
                            ": --relative needs a base with a non-empty bounding box");
      double eps = thresholdFor(c, options, diagonal);
      Channel n;
      n.semantic = c.semantic;
      n.set = c.set;
      n.name = c.name;
      n.components = c.components;
      n.storage = c.storage == Storage::kDenseFloat ? Storage::kSparseFloat : c.storage;
      n.step = c.step;
      double dropped = 0;  // longest dropped delta
      n.indices.reserve(c.entryCount(vc));
      if (c.storage == Storage::kSparseQuantized) n.quantized.reserve(c.quantized.size());
      else n.values.reserve(c.values.size());
      size_t entries = c.entryCount(vc);
      for (size_t e = 0; e < entries; ++e) {
        double len2 = 0;
        for (uint32_t k = 0; k < c.components; ++k) {
          double d = c.delta(e, k);
          len2 += d * d;
        }
        double len = std::sqrt(len2);
        if (len <= eps) {
          if (len > dropped) dropped = len;
          continue;
        }
        n.indices.push_back(c.vertexOf(e));
        for (uint32_t k = 0; k < c.components; ++k) {
          if (c.storage == Storage::kSparseQuantized)
            n.quantized.push_back(c.quantized[e * c.components + k]);
          else
            n.values.push_back(c.values[e * c.components + k]);
        }
      }
      // Round up, so that the recorded bound never undercuts the dropped length.
      n.error_bound = dropped > 0 ? std::nextafter(c.error_bound + std::nextafter(dropped, kInf), kInf)
                                  : c.error_bound;
      nt.channels.push_back(std::move(n));
    }
    out.targets.push_back(std::move(nt));
  }
  return out;
}

}  // namespace morphpack
