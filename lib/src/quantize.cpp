#include "morphpack/quantize.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace morphpack {

namespace {
constexpr double kMaxQuantized = 1 << 30;  // |q| limit, leaves headroom for prediction
constexpr double kInf = std::numeric_limits<double>::infinity();
// Adding and subtracting 1.5 * 2^52 rounds a double with |x| < 2^51 to the nearest integer,
// ties to even, in the default rounding mode (as nearbyint does, without the libm call).
constexpr double kRoundMagic = 6755399441055744.0;

std::string text(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

/// The smallest double >= a + b (b >= 0): error bounds must never be rounded down.
double addUp(double a, double b) {
  double s = a + b;
  return b > 0 ? std::nextafter(s, kInf) : s;
}

/// `sqrt(x)` rounded up (x >= 0), so that a length computed from it is an upper bound.
double sqrtUp(double x) { return x > 0 ? std::nextafter(std::sqrt(x), kInf) : 0.0; }

/// Quantizes `v` (entries of `k` components) with `step` the way readers reconstruct it,
/// float(q) * step in float32, and returns the largest squared Euclidean error of an entry.
/// Stops early with +inf as soon as an entry exceeds `limit2` or a value does not fit the
/// integer range. Writes the integers to `q` when given.
double measureSquared(const std::vector<float>& v, uint32_t k, float step, double limit2,
                      int32_t* q) {
  const double inv = 1.0 / static_cast<double>(step);
  double worst2 = 0;
  for (size_t i = 0; i < v.size(); i += k) {
    double err2 = 0;
    for (uint32_t j = 0; j < k; ++j) {
      double x = static_cast<double>(v[i + j]) * inv;
      if (!(std::fabs(x) <= kMaxQuantized)) return kInf;
      double r = (x + kRoundMagic) - kRoundMagic;
      int32_t qi = static_cast<int32_t>(r);
      float rec = static_cast<float>(qi) * step;
      double d = static_cast<double>(rec) - static_cast<double>(v[i + j]);
      err2 += d * d;
      if (q) q[i + j] = qi;
    }
    if (err2 > worst2) {
      if (err2 > limit2) return kInf;
      worst2 = err2;
    }
  }
  return worst2;
}

/// Measured error (rounded up) of `step`, or +inf when some entry exceeds `bound`.
double measure(const std::vector<float>& v, uint32_t k, float step, double bound) {
  double e2 = measureSquared(v, k, step, bound * bound * (1 + 1e-9), nullptr);
  double e = std::isfinite(e2) ? sqrtUp(e2) : kInf;
  return e <= bound ? e : kInf;
}

double maxAbsComponent(const std::vector<float>& v) {
  double m = 0;
  for (float x : v) m = std::fmax(m, std::fabs(static_cast<double>(x)));
  return m;
}

/// A large step whose measured error stays within `bound`. Rounding every component to the
/// nearest multiple of s errs by at most s/2 per component, so s0 = 2 * bound / sqrt(k) always
/// works in exact arithmetic; s0 is shrunk a little when float32 reconstruction rounding
/// pushes an entry over. The measured error is not monotonic in the step, so a bisection
/// between s0 and 2 * bound (the largest step that can work for a non-zero entry) then
/// looks for a larger step that is still measured within the bound. Every step returned has
/// been measured.
Result<float> stepForBound(const std::vector<float>& v, uint32_t k, double bound,
                           const std::string& where) {
  const double hi_limit = 2.0 * bound;
  double s = 2.0 * bound / std::sqrt(static_cast<double>(k));
  float good = 0;
  for (int i = 0; i < 64 && good == 0; ++i) {
    float f = static_cast<float>(s);
    if (!(f > 0) || !std::isfinite(f)) break;
    if (std::isfinite(measure(v, k, f, bound))) good = f;
    else s *= i < 16 ? 0.999 : 0.9;
  }
  if (good == 0)
    return invalidInput("quantize: " + where + " cannot be held within max error " + text(bound) +
                        " (deltas too large for float32 steps and the integer range)");
  double lo = good, hi = hi_limit;
  for (int i = 0; i < 10 && hi > lo * (1 + 1e-4); ++i) {
    double mid = 0.5 * (lo + hi);
    float f = static_cast<float>(mid);
    if (f <= good) break;
    if (std::isfinite(measure(v, k, f, bound))) {
      lo = mid;
      good = f;
    } else {
      hi = mid;
    }
  }
  return good;
}

/// The step for `bits`: the largest absolute component `m` maps to at most 2^(bits-1)-1.
float stepForBits(const std::vector<float>& v, int bits) {
  double m = maxAbsComponent(v);
  if (!(m > 0)) return 1.0f;
  double levels = std::ldexp(1.0, bits - 1) - 1;
  float step = static_cast<float>(m / levels);
  if (!(step >= std::numeric_limits<float>::min())) step = std::numeric_limits<float>::min();
  // Make sure rounding to float does not push the largest value past the budget.
  while (std::nearbyint(m / step) > levels) step = std::nextafter(step, 1e30f);
  return step;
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
    return usageError("quantize: --max-error must be finite and > 0, got " + text(options.max_error));
  if (options.bits != 0 && (options.bits < 2 || options.bits > 24))
    return usageError("quantize: --bits must be in 2..24, got " + std::to_string(options.bits));
  if (options.relative && !by_error)
    return usageError("quantize: --relative applies to --max-error only");
  for (double b : {options.normal_max_error, options.tangent_max_error, options.other_max_error})
    if (!(b >= 0) || !std::isfinite(b))
      return usageError("quantize: channel bounds must be >= 0, got " + text(b));

  TargetSet out;
  out.bases = in.bases;
  out.targets.reserve(in.targets.size());
  for (const Target& t : in.targets) {
    Target nt;
    nt.name = t.name;
    nt.base = t.base;
    const BaseFingerprint& base = in.bases[t.base];
    uint32_t vc = base.vertex_count;
    for (const Channel& c : t.channels) {
      if (c.storage == Storage::kSparseQuantized) {
        nt.channels.push_back(c);
        continue;
      }
      std::string where = "target '" + t.name + "' channel " + c.label();
      const std::vector<float>& v = c.values;
      float step = 0;
      if (c.semantic == Semantic::kPosition && !by_error) {
        step = stepForBits(v, options.bits);
      } else {
        double bound = boundFor(c, options, base.diagonal());
        if (bound <= 0) {
          if (c.semantic == Semantic::kPosition)  // only --relative on a flat base gets here
            return invalidInput("quantize: " + where +
                                ": --relative needs a base with a non-empty bounding box");
          nt.channels.push_back(c);
          continue;
        }
        MORPHPACK_ASSIGN_OR_RETURN(step, stepForBound(v, c.components, bound, where));
      }
      std::vector<int32_t> q(v.size());
      double err2 = measureSquared(v, c.components, step, kInf, q.data());
      if (!std::isfinite(err2))
        return invalidInput("quantize: " + where +
                            ": deltas too large for the integer range at step " + text(step));
      Channel n;
      n.semantic = c.semantic;
      n.set = c.set;
      n.name = c.name;
      n.components = c.components;
      n.storage = Storage::kSparseQuantized;
      n.step = step;
      n.error_bound = addUp(c.error_bound, sqrtUp(err2));
      size_t entries = c.entryCount(vc);
      for (size_t e = 0; e < entries; ++e) {
        const int32_t* qe = q.data() + e * c.components;
        bool zero = true;
        for (uint32_t k = 0; k < c.components; ++k) zero = zero && qe[k] == 0;
        if (zero) continue;  // reconstructs to 0 whether stored or not
        n.indices.push_back(c.vertexOf(e));
        n.quantized.insert(n.quantized.end(), qe, qe + c.components);
      }
      nt.channels.push_back(std::move(n));
    }
    out.targets.push_back(std::move(nt));
  }
  return out;
}

}  // namespace morphpack
