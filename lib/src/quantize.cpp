#include "morphpack/quantize.h"

#include <cmath>
#include <limits>
#include <string>

namespace morphpack {

namespace {
constexpr double kMaxQuantized = 1 << 30;  // |q| limit, leaves headroom for prediction

std::string text(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

// Quantizes every entry of `c` with `step`; returns the largest measured Euclidean error, or
// +inf when some value does not fit the integer range.
double quantizeWith(const Channel& c, uint32_t vc, float step, std::vector<int32_t>* q) {
  size_t entries = c.entryCount(vc);
  if (q) q->resize(entries * c.components);
  double worst = 0;
  for (size_t e = 0; e < entries; ++e) {
    double err2 = 0;
    for (uint32_t k = 0; k < c.components; ++k) {
      float v = c.delta(e, k);
      double r = std::nearbyint(static_cast<double>(v) / step);
      if (std::fabs(r) > kMaxQuantized) return std::numeric_limits<double>::infinity();
      int32_t qi = static_cast<int32_t>(r);
      float rec = static_cast<float>(qi) * step;
      double d = static_cast<double>(rec) - static_cast<double>(v);
      err2 += d * d;
      if (q) (*q)[e * c.components + k] = qi;
    }
    double err = std::sqrt(err2);
    if (err > worst) worst = err;
  }
  return worst;
}

double maxAbsComponent(const Channel& c, uint32_t vc) {
  double m = 0;
  size_t entries = c.entryCount(vc);
  for (size_t e = 0; e < entries; ++e)
    for (uint32_t k = 0; k < c.components; ++k) m = std::fmax(m, std::fabs(c.delta(e, k)));
  return m;
}

// The largest step (found by bisection) whose measured error stays within `bound`.
Result<float> stepForBound(const Channel& c, uint32_t vc, double bound) {
  double lo = 2.0 * bound / std::sqrt(static_cast<double>(c.components));
  float good = 0;
  for (int i = 0; i < 64 && good == 0; ++i) {
    float s = static_cast<float>(lo);
    if (!(s > 0) || !std::isfinite(s)) break;
    if (quantizeWith(c, vc, s, nullptr) <= bound) good = s;
    else lo *= 0.999;
  }
  if (good == 0)
    return invalidInput("quantize: channel " + c.label() + " cannot be held within max error " +
                        text(bound) + " (deltas too large for the integer range)");
  double hi = 2.0 * bound;
  double glo = good;
  for (int i = 0; i < 12; ++i) {
    double mid = 0.5 * (glo + hi);
    float s = static_cast<float>(mid);
    if (quantizeWith(c, vc, s, nullptr) <= bound) {
      glo = mid;
      good = s;
    } else {
      hi = mid;
    }
  }
  return good;
}

double boundFor(const Channel& c, const QuantizeOptions& o, double diagonal) {
  switch (c.semantic) {
    case Semantic::kPosition: return o.relative ? o.max_error * diagonal : o.max_error;
    case Semantic::kNormal: return o.normal_max_error;
    case Semantic::kTangent: return o.tangent_max_error;
    default: return o.other_max_error;
  }
}
}  // namespace

Result<TargetSet> quantizeDeltas(const TargetSet& in, const QuantizeOptions& options) {
  bool by_error = options.max_error > 0;
  if ((options.max_error != 0) == (options.bits != 0))
    return usageError("quantize: give exactly one of --max-error and --bits");
  if (!(options.max_error >= 0) || !std::isfinite(options.max_error))
    return usageError("quantize: --max-error must be > 0, got " + text(options.max_error));
  if (options.bits != 0 && (options.bits < 2 || options.bits > 24))
    return usageError("quantize: --bits must be in 2..24, got " + std::to_string(options.bits));
  for (double b : {options.normal_max_error, options.tangent_max_error, options.other_max_error})
    if (!(b >= 0) || !std::isfinite(b)) return usageError("quantize: channel bounds must be >= 0");

  TargetSet out;
  out.bases = in.bases;
  for (const Target& t : in.targets) {
    Target nt;
    nt.name = t.name;
    nt.base = t.base;
    uint32_t vc = in.bases[t.base].vertex_count;
    for (const Channel& c : t.channels) {
      if (c.storage == Storage::kSparseQuantized) {
        nt.channels.push_back(c);
        continue;
      }
      float step = 0;
      if (c.semantic == Semantic::kPosition && !by_error) {
        double m = maxAbsComponent(c, vc);
        double levels = std::ldexp(1.0, options.bits - 1) - 1;
        step = m > 0 ? static_cast<float>(m / levels) : 1.0f;
        // Make sure rounding to float does not push the largest value past the budget.
        while (m > 0 && std::nearbyint(m / step) > levels) step = std::nextafter(step, 1e30f);
      } else {
        double bound = boundFor(c, options, in.bases[t.base].diagonal());
        if (bound <= 0) {
          nt.channels.push_back(c);
          continue;
        }
        MORPHPACK_ASSIGN_OR_RETURN(step, stepForBound(c, vc, bound));
      }
      std::vector<int32_t> q;
      double err = quantizeWith(c, vc, step, &q);
      if (!std::isfinite(err))
        return invalidInput("quantize: target '" + t.name + "' channel " + c.label() +
                            ": deltas too large for the integer range at step " + text(step));
      Channel n;
      n.semantic = c.semantic;
      n.set = c.set;
      n.name = c.name;
      n.components = c.components;
      n.storage = Storage::kSparseQuantized;
      n.step = step;
      n.error_bound = c.error_bound + err;
      size_t entries = c.entryCount(vc);
      for (size_t e = 0; e < entries; ++e) {
        bool zero = true;
        for (uint32_t k = 0; k < c.components; ++k) zero = zero && q[e * c.components + k] == 0;
        if (zero) continue;  // reconstructs to 0 whether stored or not
        n.indices.push_back(c.vertexOf(e));
        for (uint32_t k = 0; k < c.components; ++k) n.quantized.push_back(q[e * c.components + k]);
      }
      nt.channels.push_back(std::move(n));
    }
    out.targets.push_back(std::move(nt));
  }
  return out;
}

}  // namespace morphpack
