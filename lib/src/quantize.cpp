#include "morphpack/quantize.h"

#include "morphpack/codec.h"
#include "morphpack/progress.h"
#include "morphpack/runtime.h"
#include "morphpack/scale_fit.h"
#include "morphpack/stats.h"
#include "morphpack/twin.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <thread>

namespace morphpack {

namespace {
constexpr double kMaxQuantized = 1 << 30;  // |q| limit, leaves headroom for prediction
constexpr double kInf = std::numeric_limits<double>::infinity();
// How many of the nearest earlier targets of the same base the graph rate choice aims at
// (predictor 7), as many as the packed encoder tries as references with a graph.
constexpr size_t kEarlierReferences = 2;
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

/// Squared Euclidean length of the entry at `v` (k components), in double.
double lengthSquared(const float* v, uint32_t k) {
  double m2 = 0;
  for (uint32_t j = 0; j < k; ++j) m2 += static_cast<double>(v[j]) * static_cast<double>(v[j]);
  return m2;
}

/// Quantizes `v` (entries of `k` components) with `step` the way readers reconstruct it,
/// float(q) * step in float32, and returns the largest squared Euclidean error of an entry.
/// Stops early with +inf as soon as an entry exceeds `limit2` or a value does not fit the
/// integer range. Writes the integers to `q` when given. Entries whose squared length is at
/// most `skip2` are not measured (the rate choice drops them, see chooseEntries).
/// The squared length up to which the rate choice drops an entry (reconstructs it as 0, an
/// error of its own length). Squares and sums of squares in double carry a relative rounding
/// error far below 1e-9, so an entry dropped under bound^2 * (1 - 1e-9) is truly within it.
double dropLimitSquared(double bound) { return bound * bound * (1 - 1e-9); }

/// The nearest lattice point to the entry `x` (k components) at `step` (inv = 1 / step), its
/// squared error measured in float32 reconstruction in `err2`. On the cubic lattice each
/// component is the nearest integer to x / step. On the coupled lattice (`coupled`, the
/// body-centred cubic lattice for k = 3) the integers of an entry share one parity: the
/// nearer (by the measured error; ties to even) of the nearest all-even and the nearest
/// all-odd point. False when a value does not fit the integer range.
bool nearestPoint(const float* x, uint32_t k, float step, double inv, bool coupled, int32_t* q, double* err2) {
  double best = kInf;
  for (int parity = 0; parity < (coupled ? 2 : 1); ++parity) {
    int32_t c[4];
    double e2 = 0;
    for (uint32_t j = 0; j < k; ++j) {
      double xs = static_cast<double>(x[j]) * inv;
      if (!(std::fabs(xs) <= kMaxQuantized)) return false;
      double r = coupled ? 2 * (((xs - parity) * 0.5 + kRoundMagic) - kRoundMagic) + parity
                         : (xs + kRoundMagic) - kRoundMagic;
      c[j] = static_cast<int32_t>(r);
      float rec = static_cast<float>(c[j]) * step;
      double d = static_cast<double>(rec) - static_cast<double>(x[j]);
      e2 += d * d;
    }
    if (e2 < best) {
      best = e2;
      std::copy(c, c + k, q);
    }
  }
  *err2 = best;
  return true;
}

double measureSquared(const std::vector<float>& v, uint32_t k, float step, double limit2,
                      int32_t* q, double skip2 = -1, bool coupled = false) {
  const double inv = 1.0 / static_cast<double>(step);
  double worst2 = 0;
  int32_t point[4];
  for (size_t i = 0; i < v.size(); i += k) {
    if (lengthSquared(&v[i], k) <= skip2) continue;
    double err2 = 0;
    if (!nearestPoint(&v[i], k, step, inv, coupled, point, &err2)) return kInf;
    if (q) std::copy(point, point + k, q + i);
    if (err2 > worst2) {
      if (err2 > limit2) return kInf;
      worst2 = err2;
    }
  }
  return worst2;
}

/// Measured error (rounded up) of `step`, or +inf when some entry exceeds `bound`.
/// With `skip_droppable`, entries no longer than the bound are not measured.
double measure(const std::vector<float>& v, uint32_t k, float step, double bound,
               bool skip_droppable, bool coupled) {
  double e2 = measureSquared(v, k, step, bound * bound * (1 + 1e-9), nullptr,
                             skip_droppable ? dropLimitSquared(bound) : -1, coupled);
  double e = std::isfinite(e2) ? sqrtUp(e2) : kInf;
  return e <= bound ? e : kInf;
}

double maxAbsComponent(const std::vector<float>& v) {
  double m = 0;
  for (float x : v) m = std::fmax(m, std::fabs(static_cast<double>(x)));
  return m;
}

/// The covering radius of the lattice of k components at step 1 (the farthest any point lies
/// from its nearest lattice point): sqrt(k) / 2 for the cubic lattice; for the coupled one
/// (one parity per entry) sqrt(k / 2) for even k and sqrt(2k - 1) / 2 for odd k (the deep hole
/// of the body-centred cubic lattice, k = 3: (1, 1/2, 0), sqrt(5) / 2).
double coveringRadius(uint32_t k, bool coupled) {
  if (!coupled) return std::sqrt(static_cast<double>(k)) / 2;
  return k % 2 == 0 ? std::sqrt(k / 2.0) : std::sqrt(2.0 * k - 1) / 2;
}

/// A large step whose measured error stays within `bound`. Rounding an entry to its nearest
/// lattice point errs by at most the covering radius times s, so s0 = bound / coveringRadius
/// (2 * bound / sqrt(k) on the cubic lattice) always works in exact arithmetic; s0 is shrunk a little when float32 reconstruction rounding
/// pushes an entry over. The measured error is not monotonic in the step, so a bisection
/// between s0 and 2 * bound (the largest step that can work for a non-zero entry) then
/// looks for a larger step that is still measured within the bound (not with
/// StepRule::kGuaranteed, which returns s0). Every step returned has been measured.
Result<float> stepForBound(const std::vector<float>& v, uint32_t k, double bound,
                           bool skip_droppable, bool coupled, const std::string& where, StepRule rule,
                           float* guaranteed = nullptr) {
  const double hi_limit = 2.0 * bound;
  double s = bound / coveringRadius(k, coupled);
  float good = 0;
  for (int i = 0; i < 64 && good == 0; ++i) {
    float f = static_cast<float>(s);
    if (!(f > 0) || !std::isfinite(f)) break;
    if (std::isfinite(measure(v, k, f, bound, skip_droppable, coupled))) good = f;
    else s *= i < 16 ? 0.999 : 0.9;
  }
  if (good == 0)
    return invalidInput("quantize: " + where + " cannot be held within max error " + text(bound) +
                        " (deltas too large for float32 steps and the integer range)");
  if (guaranteed) *guaranteed = good;
  if (rule == StepRule::kGuaranteed) return good;
  double lo = good, hi = hi_limit;
  for (int i = 0; i < 10 && hi > lo * (1 + 1e-4); ++i) {
    double mid = 0.5 * (lo + hi);
    float f = static_cast<float>(mid);
    if (f <= good) break;
    if (std::isfinite(measure(v, k, f, bound, skip_droppable, coupled))) {
      lo = mid;
      good = f;
    } else {
      hi = mid;
    }
  }
  return good;
}

/// A grid the deltas lie on (dataGridStep): its float32 step, and the largest distance of a
/// component from its multiple (float32 noise).
struct DataGrid {
  float step = 0;
  double offgrid = 0;
};

/// The deltas' own grid, when it is coarser than `above`: the largest step g > `above` such
/// that every component of `v` lies within float32 noise of a multiple of g, or step 0 when
/// there is none. Deltas of positions written with a fixed number of decimals lie on such a
/// grid (all of Flamingo's are multiples of 0.1 model units); quantized at g they are kept
/// exactly (up to float32), often on fewer integers than the bound's own step needs. A delta is
/// the difference of two float32 values, so a component d may be off its multiple by
/// 2^-22 (|d| + scale), `scale` being the largest magnitude of those values (for positions the
/// base's largest absolute coordinate). The candidates are m / n (n = 1..64, m the smallest
/// component magnitude above that noise); each is refined by least squares, first over the
/// components within 64 of its steps (whose multiples m / n gives right despite its noise),
/// then over all, and the largest that fits is kept.
DataGrid dataGridStep(const std::vector<float>& v, double scale, double above) {
  auto noise = [scale](double d) { return std::ldexp(d + scale, -22); };
  double m = kInf, largest = 0;
  for (float x : v) {
    const double d = std::fabs(static_cast<double>(x));
    largest = std::fmax(largest, d);
    if (d > noise(d)) m = std::fmin(m, d);
  }
  if (!std::isfinite(m) || !(largest <= kMaxQuantized * m)) return {};
  // The least-squares step over the components whose multiple of g is at most `limit` (all
  // when 0), their multiples taken at g.
  auto fit = [&v](double g, double limit) {
    double qd = 0, qq = 0;
    for (float x : v) {
      const double d = std::fabs(static_cast<double>(x));
      const double q = std::nearbyint(d / g);
      if (limit > 0 && q > limit) continue;
      qd += q * d;
      qq += q * q;
    }
    return qq > 0 ? qd / qq : 0.0;
  };
  for (int n = 1; n <= 64; ++n) {
    const double g0 = m / n;
    if (!(g0 > above) || !(g0 > 8 * noise(largest))) return {};
    // A quick look at the first components first: most candidates that fail, fail there.
    bool near = true;
    for (size_t i = 0, seen = 0; i < v.size() && seen < 64 && near; ++i) {
      const double r = std::fabs(static_cast<double>(v[i])) / g0;
      if (r > 64) continue;
      ++seen;
      near = std::fabs(r - std::nearbyint(r)) <= 0.01;
    }
    if (!near) continue;
    const double g1 = fit(g0, 64);
    const float g = static_cast<float>(g1 > 0 ? fit(g1, 0) : 0.0);
    if (!(g > above)) continue;
    double worst = 0;
    bool fits = true;
    for (size_t i = 0; i < v.size() && fits; ++i) {
      const double d = std::fabs(static_cast<double>(v[i]));
      const double off = std::fabs(d - static_cast<double>(static_cast<float>(std::nearbyint(d / g)) * g));
      fits = off <= noise(d);
      worst = std::fmax(worst, off);
    }
    if (fits) return {g, worst};
  }
  return {};
}

/// The data grid of a bounded channel (QuantizeOptions::data_grid), a candidate beside the
/// bound's step: step 0 unless its deltas lie on a grid whose step exceeds `bound` by more than
/// their distance from it, so that no other multiple lies within the bound and every rounding
/// keeps them exactly. `base`: for the scale of positions (the values of other channels are
/// taken to lie within 1: unit vectors, colours, most texcoords).
DataGrid dataGridFor(const Channel& c, const BaseFingerprint& base, double bound) {
  double scale = c.semantic == Semantic::kPosition ? 0.0 : 1.0;
  for (int j = 0; j < 3 && c.semantic == Semantic::kPosition; ++j)
    scale = std::fmax(scale, std::fmax(std::fabs(double(base.bbox_min[j])), std::fabs(double(base.bbox_max[j]))));
  DataGrid g = dataGridStep(c.values, scale, bound);
  if (g.step > 0 && !(double(g.step) - 2 * g.offgrid > bound * (1 + 1e-9))) return {};
  return g;
}

/// Whether some bounded channel of `in` has a data grid (dataGridFor) under `options`.
bool anyDataGrid(const TargetSet& in, const QuantizeOptions& options);

/// Estimated bits of a residual r (a smooth stand-in for the packed token cost: 0 for r = 0,
/// growing with log2 |r|).
double residualCost(int64_t r) {
  const int64_t a = r < 0 ? -r : r;
  // The costs of the small residuals, looked up (the same values: the rate choice costs each
  // entry's candidates with it, and std::log2 took a sixth of its time).
  static const std::vector<double> small = [] {
    std::vector<double> t(4096);
    for (size_t i = 0; i < t.size(); ++i) t[i] = std::log2(1.0 + 2.0 * static_cast<double>(i));
    return t;
  }();
  return a < int64_t(small.size()) ? small[size_t(a)] : std::log2(1.0 + 2.0 * static_cast<double>(a));
}

/// Bits of a residual under the packed token code, as an order-0 estimate: per component a
/// histogram of the 72 tokens of zigzag(r) and the extra bits.
struct TokenCost {
  std::vector<uint64_t> counts;  // components * 72
  double extra_bits = 0;
  explicit TokenCost(uint32_t k) : counts(size_t(k) * 72, 0) {}
  /// The token of r and its count of extra bits.
  static uint32_t tokenOf(int64_t r, uint32_t* extra) {
    uint32_t z = uint32_t((uint64_t(r) << 1) ^ uint64_t(r >> 63));
    *extra = 0;
    if (z < 16) return z;
    uint32_t n = 31 - uint32_t(__builtin_clz(z));
    *extra = n - 1;
    return 16 + 2 * (n - 4) + ((z >> (n - 1)) & 1);
  }
  void add(uint32_t j, int64_t r) {
    uint32_t extra = 0;
    ++counts[size_t(j) * 72 + tokenOf(r, &extra)];
    extra_bits += extra;
  }
  /// Per component and token, the bits of that token under these counts (smoothed so that
  /// unseen tokens stay finite, and increasing in the token), without the extra bits.
  std::vector<double> table() const {
    std::vector<double> t(counts.size());
    for (size_t base = 0; base < counts.size(); base += 72) {
      uint64_t total = 0;
      for (size_t i = 0; i < 72; ++i) total += counts[base + i];
      for (size_t i = 0; i < 72; ++i) t[base + i] = -std::log2((double(counts[base + i]) + 0.5) / (double(total) + 36.0));
      // Made increasing in the token (so in |r|): a smaller residual never costs more, and the
      // prediction itself stays the cheapest point.
      for (size_t i = 1; i < 72; ++i) t[base + i] = std::fmax(t[base + i], t[base + i - 1] + 1.0 / 64);
    }
    return t;
  }
  double bits() const {
    double b = extra_bits;
    for (size_t base = 0; base < counts.size(); base += 72) {
      uint64_t total = 0;
      for (size_t t = 0; t < 72; ++t) total += counts[base + t];
      for (size_t t = 0; t < 72; ++t)
        if (counts[base + t]) b -= double(counts[base + t]) * std::log2(double(counts[base + t]) / double(total));
    }
    return b;
  }
};

/// What the packed coder codes of residual r of component j: on the coupled lattice the
/// components after the first are coded as half residuals (floor(r / 2); their parity follows
/// from the first component's), see docs/format-packed.md.
inline int64_t codedResidual(int64_t r, uint32_t j, bool coupled) { return coupled && j > 0 ? (r >> 1) : r; }

/// One entry of the rate choice: of the lattice points float(q) * step within the bound
/// (each component q_j is one of nearest - 1, nearest, nearest + 1, its error measured in
/// float32 reconstruction exactly as measureSquared does; on the coupled lattice only the
/// combinations whose integers share one parity), the one closest in estimated coded bits
/// (residualCost per component of the coded residual) to `pred`; ties go to the smaller error,
/// then to the first in lexicographic order. The nearest lattice point is always a candidate
/// (the step was measured with it), so the bound holds. Writes the integers to `out` and their
/// squared error to `err2`; false when a value does not fit the integer range.
bool chooseEntry(const float* x, uint32_t k, float step, double inv, double limit2, double drop2,
                 const int64_t* pred, const double* token_bits, bool coupled, int32_t* out, double* err2_out) {
  int32_t nearest[4];
  double nearest_err2;
  if (!nearestPoint(x, k, step, inv, coupled, nearest, &nearest_err2)) return false;
  // Per component: up to three candidate integers, their squared errors and their costs.
  int32_t cand[4][3];
  double cerr[4][3], ccost[4][3];
  uint32_t count[4];
  for (uint32_t j = 0; j < k; ++j) {
    double xs = static_cast<double>(x[j]) * inv;
    int32_t n = static_cast<int32_t>((xs + kRoundMagic) - kRoundMagic);
    count[j] = 0;
    for (int32_t q : {n, n - 1, n + 1}) {
      float rec = static_cast<float>(q) * step;
      double d = static_cast<double>(rec) - static_cast<double>(x[j]);
      if (d * d > limit2 && q != nearest[j]) continue;
      cand[j][count[j]] = q;
      cerr[j][count[j]] = d * d;
      const int64_t r = codedResidual(int64_t(q) - pred[j], j, coupled);
      if (token_bits) {
        uint32_t extra = 0;
        const uint32_t t = TokenCost::tokenOf(r, &extra);
        ccost[j][count[j]] = token_bits[size_t(j) * 72 + t] + extra;
      } else {
        ccost[j][count[j]] = residualCost(r);
      }
      ++count[j];
    }
  }
  // Enumerate the combinations (at most 3^4); the nearest lattice point is within the bound
  // because the step was measured with it.
  uint32_t pick[4] = {0, 0, 0, 0}, best[4] = {0, 0, 0, 0};
  double best_cost = kInf, best_err2 = kInf;
  for (;;) {
    double err2 = 0, cost = 0;
    bool all_nearest = true, one_parity = true;
    for (uint32_t j = 0; j < k; ++j) {
      const int32_t q = cand[j][pick[j]];
      all_nearest = all_nearest && q == nearest[j];
      one_parity = one_parity && ((q ^ cand[0][pick[0]]) & 1) == 0;
      err2 += cerr[j][pick[j]];
      cost += ccost[j][pick[j]];
    }
    if ((one_parity || !coupled) && (err2 <= drop2 || all_nearest) &&
        (cost < best_cost || (cost == best_cost && err2 < best_err2))) {
      best_cost = cost;
      best_err2 = err2;
      std::copy(pick, pick + k, best);
    }
    uint32_t j = 0;
    while (j < k && ++pick[j] == count[j]) pick[j++] = 0;
    if (j == k) break;
  }
  for (uint32_t j = 0; j < k; ++j) out[j] = cand[j][best[j]];
  *err2_out = best_err2;
  return true;
}

/// The rate choice of `--max-error` (QuantizeOptions::rounding = kRate) without a prediction
/// graph. Any reconstruction within `bound` of the input is valid, so for each entry, in index
/// order:
///  - an entry no longer than the bound is dropped (it reconstructs to 0, an error of its own
///    length);
///  - otherwise chooseEntry picks the lattice point closest to the previous stored entry (what
///    the packed encoding version 1 predicts from, 0 before the first).
/// Returns the largest squared error of any entry, stored or dropped, or +inf when a value
/// does not fit the integer range.
double chooseEntries(const std::vector<float>& v, uint32_t k, float step, double bound, bool coupled,
                     const Channel& c, std::vector<uint32_t>& indices, std::vector<int32_t>& quantized) {
  const double inv = 1.0 / static_cast<double>(step);
  const double drop2 = dropLimitSquared(bound);
  const double limit2 = bound * bound * (1 + 1e-9);
  double worst2 = 0;
  int32_t prev[4] = {0, 0, 0, 0};
  for (size_t e = 0, i = 0; i < v.size(); ++e, i += k) {
    double m2 = lengthSquared(&v[i], k);
    if (m2 <= drop2) {
      worst2 = std::fmax(worst2, m2);
      continue;
    }
    int64_t pred[4] = {prev[0], prev[1], prev[2], prev[3]};
    double err2 = 0;
    if (!chooseEntry(&v[i], k, step, inv, limit2, drop2, pred, nullptr, coupled, prev, &err2)) return kInf;
    bool zero = true;
    for (uint32_t j = 0; j < k; ++j) zero = zero && prev[j] == 0;
    worst2 = std::fmax(worst2, err2);
    if (zero) continue;  // cannot happen for an entry longer than the bound; kept for safety
    indices.push_back(c.vertexOf(e));
    quantized.insert(quantized.end(), prev, prev + k);
  }
  return worst2;
}

/// What the graph rate choice aims each entry at (the predictors of packed encoding 2.0,
/// docs/format-packed.md, computed from the integers already chosen for lower vertices).
enum class Aim : uint8_t {
  kNeighbours,      ///< predictor 4: the neighbour mean NM(D, i)
  kMirror,          ///< predictor 6: S(D(m)) where m = mirror(i) < i, else NM(D, i)
  kMirrorResidual,  ///< predictor 5 on the channel itself: NM(D, i) + S(D(m) - NM(D, m)) where m < i
  kTwinMirror,      ///< predictor 5 on the twin T: NM(D, i) + S(T(m) - NM(T, m)) where m exists
  kTwinVertex,      ///< predictor 7 on the twin T: NM(D, i) + S(T(i) - NM(T, i))
};

/// The per-component scales of the mirror aims, fitted (ScaleFit) on the nearest integers
/// `near` (dense, vertex-major) over the vertices whose mirror is lower.
void mirrorScales(const rt::GraphView& g, const std::vector<int32_t>& near, uint32_t k, Aim aim, int64_t* scale) {
  ScaleFit fit[4];
  int64_t nm_i[4], nm_m[4];
  for (uint32_t i = 0; i < g.vertex_count; ++i) {
    const uint32_t m = g.mirror[i];
    if (m == kNoMirror || m >= i) continue;
    if (aim == Aim::kMirrorResidual) {
      rt::neighbourMean(g, near.data(), k, i, nm_i);
      rt::neighbourMean(g, near.data(), k, m, nm_m);
    }
    for (uint32_t j = 0; j < k; ++j) {
      double x = near[size_t(m) * k + j], y = near[size_t(i) * k + j];
      if (aim == Aim::kMirrorResidual) {
        x -= double(nm_m[j]);
        y -= double(nm_i[j]);
      }
      fit[j].add(x, y);
    }
  }
  for (uint32_t j = 0; j < k; ++j) scale[j] = fit[j].fixedScale();
}

/// The rate choice aimed at the prediction graph: as chooseEntries (entries no longer than the
/// bound are dropped and reconstruct as 0), but each kept entry, in vertex order, takes the
/// lattice point closest to `aim`'s prediction from the integers already chosen for the
/// lower-index vertices of the same channel (0 where an entry was dropped or is not stored),
/// exactly as the packed decoder computes it. `cost` receives the order-0 token estimate of
/// the residuals against that prediction. Returns as chooseEntries.
double chooseEntriesForGraph(const std::vector<float>& v, uint32_t k, float step, double bound, bool coupled,
                             const Channel& c, const rt::GraphView& g, Aim aim, const int64_t* scale,
                             const std::vector<int64_t>& twin_term, const double* token_bits,
                             std::vector<uint32_t>& indices, std::vector<int32_t>& quantized,
                             TokenCost& tokens) {
  const double inv = 1.0 / static_cast<double>(step);
  const double drop2 = dropLimitSquared(bound);
  const double limit2 = bound * bound * (1 + 1e-9);
  std::vector<int32_t> dense(size_t(g.vertex_count) * k, 0);
  double worst2 = 0;
  for (size_t e = 0, x = 0; x < v.size(); ++e, x += k) {
    double m2 = lengthSquared(&v[x], k);
    if (m2 <= drop2) {
      worst2 = std::fmax(worst2, m2);
      continue;
    }
    const uint32_t i = c.vertexOf(e);
    const uint32_t m = g.mirror[i];
    const bool mirror_lower = m != kNoMirror && m < i;
    int64_t pred[4];
    if (aim == Aim::kMirror && mirror_lower) {
      for (uint32_t j = 0; j < k; ++j) pred[j] = rt::scaleValue(scale[j], dense[size_t(m) * k + j]);
    } else {
      rt::neighbourMean(g, dense.data(), k, i, pred);
      if (aim == Aim::kMirrorResidual && mirror_lower) {
        int64_t nm_m[4];
        rt::neighbourMean(g, dense.data(), k, m, nm_m);
        for (uint32_t j = 0; j < k; ++j)
          pred[j] += rt::scaleValue(scale[j], int64_t(dense[size_t(m) * k + j]) - nm_m[j]);
      } else if (aim == Aim::kTwinMirror || aim == Aim::kTwinVertex) {
        for (uint32_t j = 0; j < k; ++j) pred[j] += rt::scaleValue(scale[j], twin_term[size_t(i) * k + j]);
      }
    }
    int32_t* q = &dense[size_t(i) * k];
    double err2 = 0;
    if (!chooseEntry(&v[x], k, step, inv, limit2, drop2, pred, token_bits, coupled, q, &err2)) return kInf;
    bool zero = true;
    for (uint32_t j = 0; j < k; ++j) {
      zero = zero && q[j] == 0;
      tokens.add(j, codedResidual(int64_t(q[j]) - pred[j], j, coupled));
    }
    worst2 = std::fmax(worst2, err2);
    if (zero) continue;  // cannot happen for an entry longer than the bound; kept for safety
    indices.push_back(i);
    quantized.insert(quantized.end(), q, q + k);
  }
  return worst2;
}

/// The per-vertex twin terms of the twin aims (they do not depend on the channel's own
/// choices): T(m) - NM(T, m) for kTwinMirror (0 where i has no mirror), T(i) - NM(T, i) for
/// kTwinVertex, from the twin's chosen integers `twin` (dense, vertex-major).
std::vector<int64_t> twinTerms(const rt::GraphView& g, const std::vector<int32_t>& twin, uint32_t k, Aim aim) {
  std::vector<int64_t> out(size_t(g.vertex_count) * k, 0);
  int64_t nm[4];
  for (uint32_t i = 0; i < g.vertex_count; ++i) {
    const uint32_t at = aim == Aim::kTwinVertex ? i : g.mirror[i];
    if (at == kNoMirror) continue;
    rt::neighbourMean(g, twin.data(), k, at, nm);
    for (uint32_t j = 0; j < k; ++j) out[size_t(i) * k + j] = int64_t(twin[size_t(at) * k + j]) - nm[j];
  }
  return out;
}

/// The scales of the twin aims: the nearest integers' neighbour-mean residual on the twin
/// term, fitted with ScaleFit.
void twinScales(const rt::GraphView& g, const std::vector<int32_t>& near, const std::vector<int64_t>& term,
                uint32_t k, int64_t* scale) {
  ScaleFit fit[4];
  int64_t nm[4];
  for (uint32_t i = 0; i < g.vertex_count; ++i) {
    rt::neighbourMean(g, near.data(), k, i, nm);
    for (uint32_t j = 0; j < k; ++j) fit[j].add(double(term[size_t(i) * k + j]), double(near[size_t(i) * k + j] - nm[j]));
  }
  for (uint32_t j = 0; j < k; ++j) scale[j] = fit[j].fixedScale();
}

/// The dense (vertex-major) integers of a sparse-quantized channel.
std::vector<int32_t> denseOf(const Channel& c, uint32_t vertex_count) {
  std::vector<int32_t> d(size_t(vertex_count) * c.components, 0);
  for (size_t e = 0; e < c.indices.size(); ++e)
    std::copy(&c.quantized[e * c.components], &c.quantized[e * c.components] + c.components,
              &d[size_t(c.indices[e]) * c.components]);
  return d;
}

/// The graph rate choice of one channel: every aim, the one whose residuals the order-0
/// estimate makes cheapest kept (ties to the earlier aim: neighbours, mirror, mirror residual,
/// twin mirror, twin vertex, then predictor 7 on each of `earlier`). The mirror aims are tried
/// only when the graph has a mirror map, the twin aims only with `twin` (the twin target's
/// quantized channel of the same identity, or null); `earlier`: the quantized channels of the
/// same identity of the nearest earlier targets of the base (the twin excluded). The aims run
/// on up to `threads` threads; the result does not depend on the count.
double chooseEntriesForGraph(const std::vector<float>& v, uint32_t k, float step, double bound, bool coupled,
                             const Channel& c, const PredictionGraph& graph, const Channel* twin,
                             const std::vector<const Channel*>& earlier, unsigned threads,
                             std::vector<uint32_t>& indices, std::vector<int32_t>& quantized, double* bits) {
  rt::GraphView g;
  g.vertex_count = graph.vertex_count;
  g.first = graph.first.data();
  g.neighbours = graph.neighbours.data();
  g.mirror = graph.mirror.data();
  bool has_mirror = false;
  for (uint32_t m : graph.mirror) has_mirror = has_mirror || m != kNoMirror;
  // The nearest integers (dense) fit the scales.
  std::vector<int32_t> near;
  if (has_mirror || twin || !earlier.empty()) {
    std::vector<int32_t> q(v.size());
    if (!std::isfinite(measureSquared(v, k, step, kInf, q.data(), -1, coupled))) return kInf;
    near.assign(size_t(g.vertex_count) * k, 0);
    for (size_t e = 0; e * k < v.size(); ++e)
      std::copy(&q[e * k], &q[e * k] + k, &near[size_t(c.vertexOf(e)) * k]);
  }
  // One job per aim: its scales and terms, then its entries.
  struct Job {
    Aim aim = Aim::kNeighbours;
    const Channel* ref = nullptr;  // the twin or earlier channel of the reference aims
    int64_t scale[4] = {0, 0, 0, 0};
    std::vector<int64_t> term;
    std::vector<uint32_t> indices;
    std::vector<int32_t> quantized;
    TokenCost tokens{1};
    double worst2 = kInf;
  };
  std::vector<Job> jobs;
  for (Aim aim : {Aim::kNeighbours, Aim::kMirror, Aim::kMirrorResidual, Aim::kTwinMirror, Aim::kTwinVertex}) {
    const bool twin_aim = aim == Aim::kTwinMirror || aim == Aim::kTwinVertex;
    if ((aim == Aim::kMirror || aim == Aim::kMirrorResidual || aim == Aim::kTwinMirror) && !has_mirror) continue;
    if (twin_aim && !twin) continue;
    jobs.emplace_back();
    jobs.back().aim = aim;
    jobs.back().ref = twin_aim ? twin : nullptr;
  }
  for (const Channel* r : earlier) {
    jobs.emplace_back();
    jobs.back().aim = Aim::kTwinVertex;
    jobs.back().ref = r;
  }
  auto run = [&](Job& j) {
    if (j.ref) {
      j.term = twinTerms(g, denseOf(*j.ref, g.vertex_count), k, j.aim);
      twinScales(g, near, j.term, k, j.scale);
    } else if (j.aim != Aim::kNeighbours) {
      mirrorScales(g, near, k, j.aim, j.scale);
    }
    j.tokens = TokenCost(k);
    j.worst2 = chooseEntriesForGraph(v, k, step, bound, coupled, c, g, j.aim, j.scale, j.term, nullptr, j.indices,
                                     j.quantized, j.tokens);
  };
  std::atomic<size_t> next{0};
  auto work = [&]() {
    for (size_t i; (i = next.fetch_add(1)) < jobs.size();) run(jobs[i]);
  };
  std::vector<std::thread> pool;
  for (size_t w = 1; w < std::min<size_t>(threads, jobs.size()); ++w) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
  Job* best = nullptr;
  for (Job& j : jobs) {
    if (!std::isfinite(j.worst2)) return kInf;
    if (!best || j.tokens.bits() < best->tokens.bits()) best = &j;
  }
  double best_worst2 = best->worst2;
  indices = std::move(best->indices);
  quantized = std::move(best->quantized);
  // The best aim once more, each entry now weighing its residual by the token bits the first
  // pass produced (an order-0 table per component) instead of the smooth cost; kept when the
  // estimate is lower.
  std::vector<double> token_bits = best->tokens.table();
  std::vector<uint32_t> ind;
  std::vector<int32_t> qu;
  TokenCost tokens(k);
  double worst2 = chooseEntriesForGraph(v, k, step, bound, coupled, c, g, best->aim, best->scale, best->term, token_bits.data(),
                                        ind, qu, tokens);
  if (!std::isfinite(worst2)) return kInf;
  *bits = best->tokens.bits();
  if (tokens.bits() < best->tokens.bits()) {
    best_worst2 = worst2;
    indices = std::move(ind);
    quantized = std::move(qu);
    *bits = tokens.bits();
  }
  return best_worst2;
}

/// The order-0 estimate of the coded bits of a quantized channel's index gaps, plus (unless
/// `values` is false) of its residuals against the previous stored entry (the packed coder's
/// predictor 1; components after the first halved on the coupled lattice). Compares lattices.
double estimatedBits(const Channel& n, bool coupled, bool values) {
  TokenCost gaps(1), residuals(n.components);
  const uint32_t k = n.components;
  for (size_t e = 0; e < n.indices.size(); ++e) {
    gaps.add(0, e == 0 ? int64_t(n.indices[0]) : int64_t(n.indices[e]) - n.indices[e - 1] - 1);
    if (!values) continue;
    for (uint32_t j = 0; j < k; ++j) {
      const int64_t prev = e == 0 ? 0 : n.quantized[(e - 1) * k + j];
      residuals.add(j, codedResidual(int64_t(n.quantized[e * k + j]) - prev, j, coupled));
    }
  }
  return gaps.bits() + (values ? residuals.bits() : 0.0);
}

/// What the channels quantized so far chose, over every set a quantizeDeltas call quantizes.
struct QuantizeCounts {
  std::atomic<size_t> coupled{0};       ///< channels for which Lattice::kAuto kept the coupled lattice
  std::atomic<size_t> larger_steps{0};  ///< step searches that found more than the guaranteed step
};

/// quantizeTarget with, for the graph rate choice, the already quantized left/right twin (or
/// null) and nearest earlier targets of the same base to aim at. `counts` (when given) counts
/// what the channels chose.
Result<Target> quantizeTargetWithReferences(const Target& t, const BaseFingerprint& base,
                                            const QuantizeOptions& options, const Target* twin,
                                            const std::vector<const Target*>& earlier = {},
                                            QuantizeCounts* counts = nullptr);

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

Status checkQuantizeOptions(const QuantizeOptions& options) {
  if (int(options.max_error != 0) + int(options.bits != 0) + int(options.step != 0) != 1)
    return usageError("quantize: give exactly one of --max-error, --bits and --step");
  if (options.step != 0 && !(options.step > 0 && std::isfinite(float(options.step)) && float(options.step) > 0))
    return usageError("quantize: --step must be a finite float32 > 0, got " + text(options.step));
  if (!(options.max_error >= 0) || !std::isfinite(options.max_error))
    return usageError("quantize: --max-error must be finite and > 0, got " + text(options.max_error));
  if (options.bits != 0 && (options.bits < 2 || options.bits > 24))
    return usageError("quantize: --bits must be in 2..24, got " + std::to_string(options.bits));
  if (options.relative && !(options.max_error > 0))
    return usageError("quantize: --relative applies to --max-error only");
  if (options.normal_step != 0 && !(options.normal_step > 0 && std::isfinite(float(options.normal_step)) &&
                                    float(options.normal_step) > 0))
    return usageError("quantize: --normal-step must be a finite float32 > 0, got " + text(options.normal_step));
  if (options.normal_step != 0 && options.normal_max_error != 0)
    return usageError("quantize: give at most one of --normal-step and --normal-max-error");
  for (double b : {options.normal_max_error, options.tangent_max_error, options.other_max_error})
    if (!(b >= 0) || !std::isfinite(b))
      return usageError("quantize: channel bounds must be >= 0, got " + text(b));
  // A step follows from the bound (2E/sqrt(3) and more) and must be a finite float32.
  constexpr double kMaxBound = 1e30;
  for (double b : {options.max_error, options.normal_max_error, options.tangent_max_error, options.other_max_error})
    if (b > kMaxBound)
      return usageError("quantize: error bounds must be at most 1e+30 (float32 steps), got " + text(b));
  if (options.threads > 1024)
    return usageError("quantize: threads must be at most 1024, got " + std::to_string(options.threads));
  return Status::ok();
}

Result<Target> quantizeTarget(const Target& t, const BaseFingerprint& base,
                              const QuantizeOptions& options) {
  return quantizeTargetWithReferences(t, base, options, nullptr);
}

namespace {
Result<Target> quantizeTargetWithReferences(const Target& t, const BaseFingerprint& base,
                                            const QuantizeOptions& options, const Target* twin,
                                            const std::vector<const Target*>& earlier,
                                            QuantizeCounts* counts) {
  const bool by_error = options.max_error > 0;
  Target nt;
  nt.name = t.name;
  nt.base = t.base;
  const uint32_t vc = base.vertex_count;
  const PredictionGraph* graph =
      options.rounding == Rounding::kRate && t.base < options.graphs.size() ? options.graphs[t.base] : nullptr;
  if (graph && graph->vertex_count != vc)
    return usageError("quantize: the prediction graph of base " + std::to_string(t.base) + " has " +
                      std::to_string(graph->vertex_count) + " vertices, the base " + std::to_string(vc));
  for (const Channel& c : t.channels) {
    if (c.storage == Storage::kSparseQuantized) {
      nt.channels.push_back(c);
      continue;
    }
    std::string where = "target " + quotedName(t.name) + " channel " + printableText(c.label());
    const std::vector<float>& v = c.values;
    float step = 0;
    float grid = 0;  // the data grid: a candidate on the cubic lattice, costed against the rest
    bool rate = false, coupled = false, auto_lattice = false;
    double bound = 0;
    if (c.semantic == Semantic::kPosition && options.step > 0) {
      step = float(options.step);
    } else if (c.semantic == Semantic::kNormal && options.normal_step > 0) {
      step = float(options.normal_step);
    } else if (c.semantic == Semantic::kPosition && !by_error) {
      step = stepForBits(v, options.bits);
    } else {
      bound = boundFor(c, options, base.diagonal());
      if (bound <= 0) {
        if (c.semantic == Semantic::kPosition)  // only --relative on a flat base gets here
          return invalidInput("quantize: " + where +
                              ": --relative needs a base with a non-empty bounding box");
        nt.channels.push_back(c);
        continue;
      }
      rate = options.rounding == Rounding::kRate;
      coupled = options.lattice == Lattice::kBcc && c.components >= 3;
      auto_lattice = options.lattice == Lattice::kAuto && c.components >= 3;
      float step0 = 0;
      if (options.data_grid) grid = dataGridFor(c, base, bound).step;
      const bool on_grid = grid > 0 && std::isfinite(measure(v, c.components, grid, bound, rate, false));
      // data_grid_everywhere: the grid alone. Otherwise the bound's step, with the grid costed
      // against it below; where no step of the bound's lattice holds the deltas (too large for
      // float32 steps and the integer range at the bound) but their grid does, exactly, the grid
      // alone too.
      bool grid_alone = on_grid && options.data_grid_everywhere;
      if (!grid_alone) {
        Result<float> found = stepForBound(v, c.components, bound, rate, coupled, where, options.step_rule, &step0);
        if (found) {
          step = *found;
          if (counts && step0 != step) ++counts->larger_steps;
        } else if (on_grid) {
          grid_alone = true;
        } else {
          return found.status();
        }
      }
      if (grid_alone) {
        step = grid;
        grid = 0;
        coupled = false;
        auto_lattice = false;
      }
    }
    // The channel quantized on one lattice, its squared error and its estimated coded bits.
    auto quantizeOn = [&](bool coupled, float step, Channel& n, double& err2, double& bits) {
      n.semantic = c.semantic;
      n.set = c.set;
      n.name = c.name;
      n.components = c.components;
      n.storage = Storage::kSparseQuantized;
      n.step = step;
      err2 = 0;
      bits = 0;
      if (rate && graph) {
        const Channel* twin_channel = nullptr;
        if (twin)
          for (const Channel& tc : twin->channels)
            if (tc.semantic == c.semantic && tc.set == c.set && tc.name == c.name && tc.components == c.components &&
                tc.storage == Storage::kSparseQuantized && !tc.indices.empty())
              twin_channel = &tc;
        std::vector<const Channel*> earlier_channels;
        for (const Target* et : earlier)
          for (const Channel& tc : et->channels)
            if (tc.semantic == c.semantic && tc.set == c.set && tc.name == c.name && tc.components == c.components &&
                tc.storage == Storage::kSparseQuantized && !tc.indices.empty() && &tc != twin_channel)
              earlier_channels.push_back(&tc);
        const unsigned threads =
            options.threads == 0 ? std::max(1u, std::thread::hardware_concurrency()) : options.threads;
        err2 = chooseEntriesForGraph(v, c.components, step, bound, coupled, c, *graph, twin_channel, earlier_channels,
                                     threads, n.indices, n.quantized, &bits);
        if (std::isfinite(err2)) bits += estimatedBits(n, coupled, false);
        return;
      }
      if (rate) {
        err2 = chooseEntries(v, c.components, step, bound, coupled, c, n.indices, n.quantized);
      } else {
        std::vector<int32_t> q(v.size());
        err2 = measureSquared(v, c.components, step, kInf, q.data(), -1, coupled);
        size_t entries = std::isfinite(err2) ? c.entryCount(vc) : 0;
        for (size_t e = 0; e < entries; ++e) {
          const int32_t* qe = q.data() + e * c.components;
          bool zero = true;
          for (uint32_t k = 0; k < c.components; ++k) zero = zero && qe[k] == 0;
          if (zero) continue;  // reconstructs to 0 whether stored or not
          n.indices.push_back(c.vertexOf(e));
          n.quantized.insert(n.quantized.end(), qe, qe + c.components);
        }
      }
      if (std::isfinite(err2) && (auto_lattice || grid > 0)) bits = estimatedBits(n, coupled, true);
    };
    Channel n;
    double err2 = 0, bits = 0;
    quantizeOn(coupled, step, n, err2, bits);
    if (auto_lattice && std::isfinite(err2)) {
      // Lattice::kAuto: the coupled lattice too, kept when its estimate is smaller.
      float coupled_step0 = 0;
      MORPHPACK_ASSIGN_OR_RETURN(
          float coupled_step, stepForBound(v, c.components, bound, rate, true, where, options.step_rule, &coupled_step0));
      if (counts && coupled_step0 != coupled_step) ++counts->larger_steps;
      Channel nb;
      double err2b = 0, bitsb = 0;
      quantizeOn(true, coupled_step, nb, err2b, bitsb);
      if (std::isfinite(err2b) && bitsb < bits) {
        n = std::move(nb);
        err2 = err2b;
        if (counts) ++counts->coupled;
      }
    }
    if (grid > 0 && std::isfinite(err2)) {
      // The data grid, kept where its estimate is no larger (a tie keeps it: it is exact).
      Channel ng;
      double err2g = 0, bitsg = 0;
      quantizeOn(false, grid, ng, err2g, bitsg);
      if (std::isfinite(err2g) && err2g <= bound * bound && bitsg <= bits) {
        n = std::move(ng);
        err2 = err2g;
        step = grid;
      }
    }
    if (!std::isfinite(err2))
      return invalidInput("quantize: " + where +
                          ": deltas too large for the integer range at step " + text(step));
    n.error_bound = addUp(c.error_bound, sqrtUp(err2));
    nt.channels.push_back(std::move(n));
  }
  return nt;
}
}  // namespace

namespace {
/// The step a pass of the rate choice with graphs shows to QuantizeOptions::progress: the aim
/// ("graph", "previous"), with the step rule and lattice of `options` (short enough for one
/// terminal row with the tool's name and the counts).
std::string passName(const QuantizeOptions& options, const char* aim) {
  const char* steps = options.step_rule == StepRule::kGuaranteed ? "guaranteed" : "largest";
  const char* lattice = options.lattice == Lattice::kCubic ? "cubic" : options.lattice == Lattice::kAuto ? "auto" : "bcc";
  return std::string("quantizing (") + aim + " aim, " + steps + " steps, " + lattice + ")";
}

/// quantizeDeltas without the options check and without the final choice between the graph
/// aims and the previous-entry aim. `counts`: quantizeTargetWithReferences'.
/// `what`: the step shown to options.progress, one unit per target.
Result<TargetSet> quantizeSet(const TargetSet& in, const QuantizeOptions& options, const std::string& what,
                              QuantizeCounts* counts = nullptr) {
  for (const Target& t : in.targets)
    if (t.base >= in.bases.size())
      return internalError("quantize: target '" + t.name + "' names a missing base");
  ProgressCount progress(options.progress, what.c_str(), in.targets.size());
  std::vector<Result<Target>> results(in.targets.size(), Result<Target>(Status(ErrorCode::kInternal, "not quantized")));
  bool graphs = false;
  for (size_t b = 0; b < in.bases.size() && b < options.graphs.size(); ++b)
    graphs = graphs || (options.graphs[b] && options.rounding == Rounding::kRate);
  if (graphs) {
    // With graphs a target also aims at the chosen integers of earlier targets of its base (its
    // left/right twin wherever it is, and the kEarlierReferences nearest, as the packed encoder's
    // references), so the targets are quantized one after the other, in set order.
    for (size_t i = 0; i < in.targets.size(); ++i) {
      const Target& t = in.targets[i];
      const std::string twin_name = twinTargetName(t.name);
      const Target* twin = nullptr;
      std::vector<const Target*> earlier;
      for (size_t r = i; r-- > 0;) {
        if (in.targets[r].base != t.base) continue;
        if (!twin && !twin_name.empty() && in.targets[r].name == twin_name) twin = &*results[r];
        if (earlier.size() < kEarlierReferences) earlier.push_back(&*results[r]);
      }
      results[i] = quantizeTargetWithReferences(t, in.bases[t.base], options, twin, earlier, counts);
      // In set order, so the first error is the first target's, whatever its base.
      if (!results[i]) {
        if (options.failed_target) *options.failed_target = i;
        return results[i].status();
      }
      progress.finish();
    }
  } else {
    // Targets are independent: workers take them in turn and each result depends on its target
    // alone, so the set (and the first error, in target order) is the same for any thread count.
    std::atomic<size_t> next{0};
    auto work = [&]() {
      for (size_t i; (i = next.fetch_add(1)) < in.targets.size();) {
        results[i] = quantizeTargetWithReferences(in.targets[i], in.bases[in.targets[i].base], options, nullptr, {},
                                                  counts);
        progress.finish();
      }
    };
    unsigned threads = options.threads == 0 ? std::max(1u, std::thread::hardware_concurrency()) : options.threads;
    size_t workers = std::min<size_t>(threads, in.targets.size());
    std::vector<std::thread> pool;
    for (size_t w = 1; w < workers; ++w) pool.emplace_back(work);
    work();
    for (std::thread& th : pool) th.join();
  }

  TargetSet out;
  out.bases = in.bases;
  out.targets.reserve(in.targets.size());
  for (Result<Target>& r : results) {
    if (!r) {
      if (options.failed_target) *options.failed_target = size_t(&r - results.data());
      return r.status();
    }
    out.targets.push_back(std::move(r).value());
  }
  return out;
}

/// Bytes of the packed payloads of `set` with `graphs` exactly, as the writer stores them: with
/// graphs the payloads of the format options.derived_graphs, graph_contexts, shared_tables and
/// two_references give, plus the GRPH section of the bases that have a graph and the TABS
/// section, each with its section table entry and 8 bytes of alignment, as the writer's rule
/// counts them; without graphs the file of format 9.0 (or 1.0 with neither shared tables nor
/// plain payloads): each channel with its own tables, or with shared tables and the TABS
/// section where that is smaller. Plain payloads (format 9.0) replace the entropy-coded ones
/// where smaller, unless options.plain_payloads is false. With graphs, `without_graph` (when
/// given) receives the encoder's estimate of the same payloads without graph predictors.
Result<uint64_t> packedBytesWith(const TargetSet& set, unsigned threads, const QuantizeOptions& options,
                                 const std::vector<const PredictionGraph*>& used, uint64_t* without_graph) {
  constexpr uint64_t kSectionCost = kTargetFileSectionEntryBytes + 8;
  auto payloadBytes = [](const std::vector<std::vector<uint8_t>>& payloads) {
    uint64_t n = 0;
    for (const std::vector<uint8_t>& p : payloads) n += p.size();
    return n;
  };
  // The packings that decide show as one step each.
  Progress progress;
  if (options.progress)
    progress = [&options](const char*, size_t done, size_t total) { options.progress("packing to compare", done, total); };
  uint64_t total = 0;
  bool any = false;
  size_t records = 0;
  for (const PredictionGraph* g : used)
    if (g) {
      any = true;
      ++records;
      total += 8 + encodePredictionGraph(*g, options.derived_graphs).size();  // base, size, record
    }
  if (!any) {
    // The writer's file without graphs (target_file.cpp): format 9.0 may share tables.
    if (!options.plain_payloads || !options.shared_tables) {
      MORPHPACK_ASSIGN_OR_RETURN(std::vector<std::vector<uint8_t>> payloads,
                                 encodePackedChannels(set, threads, {}, nullptr, false, nullptr, false, nullptr, progress));
      if (options.plain_payloads) usePlainPayloadsWhereSmaller(set, payloads);
      return payloadBytes(payloads);
    }
    std::vector<std::vector<uint8_t>> own;
    std::vector<uint8_t> tables;
    MORPHPACK_ASSIGN_OR_RETURN(std::vector<std::vector<uint8_t>> shared,
                               encodePackedChannels(set, threads, {}, nullptr, false, &tables, false, &own, progress));
    usePlainPayloadsWhereSmaller(set, own);
    if (tables.empty()) return payloadBytes(own);
    usePlainPayloadsWhereSmaller(set, shared);
    if (!sharedTablesPayWithoutGraph(own, shared, tables.size())) return payloadBytes(own);
    return payloadBytes(shared) + tables.size() + kSectionCost;
  }
  std::vector<uint64_t> estimate;
  std::vector<uint8_t> tables;
  MORPHPACK_ASSIGN_OR_RETURN(std::vector<std::vector<uint8_t>> payloads,
                             encodePackedChannels(set, threads, used, &estimate, options.graph_contexts,
                                                  options.shared_tables ? &tables : nullptr, options.two_references,
                                                  nullptr, progress));
  size_t plain = options.plain_payloads ? usePlainPayloadsWhereSmaller(set, payloads, &estimate) : 0;
  // The record count, and from format 5.0 a kind byte each record.
  const bool kinds = options.derived_graphs || !tables.empty() || plain > 0 ||
                     std::any_of(payloads.begin(), payloads.end(), [](const std::vector<uint8_t>& p) {
                       return payloadUsesGraphContexts(p) || payloadUsesTwoReferences(p);
                     });
  total += 4 + (kinds ? records : 0) + kSectionCost;
  if (!tables.empty()) total += tables.size() + kSectionCost;
  total += payloadBytes(payloads);
  if (without_graph) {
    *without_graph = 0;
    for (uint64_t e : estimate) *without_graph += e;
  }
  return total;
}

/// packedBytesWith, and where the writer would also try the graphs without their mirror maps
/// (when the derived records, the mirror maps alone, take more than 1/32 of the bytes; here of
/// these bytes, not of the whole file), the smaller of the two.
Result<uint64_t> packedBytes(const TargetSet& set, unsigned threads, const QuantizeOptions& options,
                             const std::vector<const PredictionGraph*>& graphs, uint64_t* without_graph = nullptr) {
  std::vector<const PredictionGraph*> used(set.bases.size(), nullptr);
  for (size_t b = 0; b < used.size() && b < graphs.size(); ++b) used[b] = graphs[b];
  MORPHPACK_ASSIGN_OR_RETURN(uint64_t with, packedBytesWith(set, threads, options, used, without_graph));
  std::vector<PredictionGraph> plain;
  std::vector<const PredictionGraph*> without;
  if (!mirrorMapsWorthTrying(withoutMirrorMaps(used, plain, without), with)) return with;
  uint64_t estimate = 0;
  MORPHPACK_ASSIGN_OR_RETURN(uint64_t plain_bytes, packedBytesWith(set, threads, options, without, &estimate));
  if (plain_bytes >= with) return with;
  if (without_graph) *without_graph = estimate;
  return plain_bytes;
}
}  // namespace

namespace {

/// The graph rate choice with `options.lattice`: the graph-aimed set, or the previous-entry set
/// where that packs smaller; `*bytes` receives the kept set's packed bytes (packedBytes).
/// `counts`: quantizeTargetWithReferences', over every set quantized.
Result<TargetSet> chooseAim(const TargetSet& in, const QuantizeOptions& options, unsigned threads, uint64_t* bytes,
                            QuantizeReport* report, QuantizeCounts* counts = nullptr) {
  MORPHPACK_ASSIGN_OR_RETURN(TargetSet aimed, quantizeSet(in, options, passName(options, "graph"), counts));
  uint64_t estimate = 0;
  MORPHPACK_ASSIGN_OR_RETURN(uint64_t aimed_bytes, packedBytes(aimed, threads, options, options.graphs, &estimate));
  if (report) {
    report->graph_aimed_bytes = aimed_bytes;
    report->aimed_without_graph_bytes = estimate;
  }
  // Aiming at the graph commits to format 2.0: where the graph does not pay (coarse bounds,
  // small meshes) the previous-entry aim packed as format 1.0 is smaller. When the graph-aimed
  // integers' 2.0 payloads and graphs are smaller than 7/8 of the encoder's estimate of their
  // 1.0 payloads, the graph pays by far more than the previous-entry aim can win back (2.7% on
  // ICT-FaceKit); otherwise the set is also quantized without the graphs, packed as 1.0, and
  // the smaller kept.
  *bytes = aimed_bytes;
  if (aimed_bytes * 8 <= estimate * 7) {
    if (report) report->graph_aimed = true;
    return aimed;
  }
  QuantizeOptions plain = options;
  plain.graphs.clear();
  MORPHPACK_ASSIGN_OR_RETURN(TargetSet previous, quantizeSet(in, plain, passName(options, "previous"), counts));
  MORPHPACK_ASSIGN_OR_RETURN(uint64_t previous_bytes, packedBytes(previous, threads, options, {}));
  if (report) {
    report->graph_aimed = aimed_bytes <= previous_bytes;
    report->previous_bytes = previous_bytes;
  }
  if (aimed_bytes <= previous_bytes) return aimed;
  *bytes = previous_bytes;
  return previous;
}

/// The graph rate choice (chooseAim) with Lattice::kAuto's set-wide cubic alternative; `*bytes`
/// receives the kept set's packed bytes and `*kept` the lattice option that gives it again.
Result<TargetSet> chooseLattice(const TargetSet& in, const QuantizeOptions& options, unsigned threads,
                                uint64_t* bytes, Lattice* kept, QuantizeCounts* counts) {
  *kept = options.lattice;
  MORPHPACK_ASSIGN_OR_RETURN(TargetSet chosen, chooseAim(in, options, threads, bytes, options.report, counts));
  if (options.lattice != Lattice::kAuto) return chosen;
  // Lattice::kAuto picks each channel's lattice by an order-0 estimate that does not see the
  // packed coder's contexts; with the packed bytes at hand, the cubic lattice for the whole set
  // is tried too and kept where it packs smaller (a tie keeps the per-channel choice). Where no
  // channel of any set quantized above kept the coupled lattice, every channel there is exactly
  // what the cubic lattice gives (each one's cubic candidate aims at the same earlier channels),
  // so the cubic choice would repeat the same sets and bytes: it is skipped.
  if (counts->coupled.load() == 0) {
    if (options.report) options.report->all_cubic = true;
    return chosen;
  }
  QuantizeOptions cubic = options;
  cubic.lattice = Lattice::kCubic;
  QuantizeReport cubic_report;
  uint64_t cubic_bytes = 0;
  MORPHPACK_ASSIGN_OR_RETURN(TargetSet cubic_set, chooseAim(in, cubic, threads, &cubic_bytes, &cubic_report, counts));
  if (options.report) {
    options.report->auto_bytes = *bytes;
    options.report->cubic_bytes = cubic_bytes;
    options.report->cubic_kept = cubic_bytes < *bytes;
  }
  if (cubic_bytes < *bytes) {
    if (options.report) {
      const QuantizeReport lattice = *options.report;
      *options.report = cubic_report;
      options.report->auto_bytes = lattice.auto_bytes;
      options.report->cubic_bytes = lattice.cubic_bytes;
      options.report->cubic_kept = true;
    }
    *bytes = cubic_bytes;
    *kept = Lattice::kCubic;
    return cubic_set;
  }
  return chosen;
}

}  // namespace

namespace {

/// The rate choice (Rounding::kRate) with graphs: the aims, lattices and step rules tried as
/// quantizeDeltas describes; `*bytes` receives the kept set's packed bytes.
Result<TargetSet> chooseWithGraphs(const TargetSet& in, const QuantizeOptions& options, unsigned threads,
                                   uint64_t* bytes_out) {
  QuantizeOptions first = options;
  if (options.step_rule == StepRule::kAuto) first.step_rule = StepRule::kLargest;
  uint64_t bytes = 0;
  Lattice kept = options.lattice;
  QuantizeCounts counts;
  MORPHPACK_ASSIGN_OR_RETURN(TargetSet chosen, chooseLattice(in, first, threads, &bytes, &kept, &counts));
  *bytes_out = bytes;
  if (options.step_rule != StepRule::kAuto) return chosen;
  // StepRule::kAuto: the guaranteed steps too, on the lattice choice kept, where some channel's
  // search found a larger step (otherwise the set would be the same). A larger step is not
  // always cheaper under the rate choice: it leaves fewer lattice points within the bound of
  // each entry, and where the steps differ from channel to channel the aims at other targets'
  // integers go through scales (ICT-FaceKit at 1e-3: 283,857 bytes at the guaranteed steps
  // against 289,313 at the largest; Flamingo the other way).
  *bytes_out = bytes;
  if (counts.larger_steps.load() == 0) {
    if (options.report) options.report->same_steps = true;
    return chosen;
  }
  QuantizeOptions guaranteed = first;
  guaranteed.step_rule = StepRule::kGuaranteed;
  guaranteed.lattice = kept;
  QuantizeReport guaranteed_report;
  guaranteed.report = &guaranteed_report;
  uint64_t guaranteed_bytes = 0;
  MORPHPACK_ASSIGN_OR_RETURN(TargetSet second, chooseAim(in, guaranteed, threads, &guaranteed_bytes, &guaranteed_report));
  if (options.report) {
    options.report->largest_bytes = bytes;
    options.report->guaranteed_bytes = guaranteed_bytes;
  }
  if (guaranteed_bytes >= bytes) return chosen;
  if (options.report) {
    QuantizeReport& r = *options.report;
    r.graph_aimed = guaranteed_report.graph_aimed;
    r.graph_aimed_bytes = guaranteed_report.graph_aimed_bytes;
    r.aimed_without_graph_bytes = guaranteed_report.aimed_without_graph_bytes;
    r.previous_bytes = guaranteed_report.previous_bytes;
    r.guaranteed_kept = true;
  }
  *bytes_out = guaranteed_bytes;
  return second;
}

}  // namespace

namespace {
bool anyDataGrid(const TargetSet& in, const QuantizeOptions& options) {
  for (const Target& t : in.targets)
    for (const Channel& c : t.channels) {
      if (c.storage == Storage::kSparseQuantized || t.base >= in.bases.size()) continue;
      if (c.semantic == Semantic::kPosition && (options.step > 0 || options.bits > 0)) continue;
      if (c.semantic == Semantic::kNormal && options.normal_step > 0) continue;
      const double bound = boundFor(c, options, in.bases[t.base].diagonal());
      if (bound > 0 && dataGridFor(c, in.bases[t.base], bound).step > 0) return true;
    }
  return false;
}
/// Whether some bounded channel of `in` whose deltas lie on a data grid has another step in
/// `chosen` (quantizeDeltas' result for it: the same targets, channels in the same order).
bool gridLeftOut(const TargetSet& in, const TargetSet& chosen, const QuantizeOptions& options) {
  for (size_t i = 0; i < in.targets.size() && i < chosen.targets.size(); ++i) {
    const Target& t = in.targets[i];
    for (size_t j = 0; j < t.channels.size() && j < chosen.targets[i].channels.size(); ++j) {
      const Channel& c = t.channels[j];
      if (c.storage == Storage::kSparseQuantized || t.base >= in.bases.size()) continue;
      if (c.semantic == Semantic::kPosition && (options.step > 0 || options.bits > 0)) continue;
      if (c.semantic == Semantic::kNormal && options.normal_step > 0) continue;
      const double bound = boundFor(c, options, in.bases[t.base].diagonal());
      if (!(bound > 0)) continue;
      const float grid = dataGridFor(c, in.bases[t.base], bound).step;
      if (grid > 0 && chosen.targets[i].channels[j].step != grid) return true;
    }
  }
  return false;
}
}  // namespace

Result<TargetSet> quantizeDeltas(const TargetSet& in, const QuantizeOptions& options) {
  MORPHPACK_RETURN_IF_ERROR(checkQuantizeOptions(options));
  bool graphs = false;
  for (size_t b = 0; b < in.bases.size() && b < options.graphs.size(); ++b)
    graphs = graphs || (options.graphs[b] && options.rounding == Rounding::kRate);
  // Without graphs each target is quantized on its own (quantizeTarget gives the same), so that
  // morph-build can quantize targets as they are read.
  if (!graphs) return quantizeSet(in, options, "quantizing");
  const unsigned threads = options.threads == 0 ? std::max(1u, std::thread::hardware_concurrency()) : options.threads;
  uint64_t bytes = 0;
  MORPHPACK_ASSIGN_OR_RETURN(TargetSet chosen, chooseWithGraphs(in, options, threads, &bytes));
  // The whole choice made again with `alt`, kept where it packs smaller (a tie keeps the set
  // chosen); `*alt_bytes` receives its packed bytes. A kept set brings its report, but for the
  // data grid's fields, which say what was compared.
  auto alternative = [&](QuantizeOptions alt, uint64_t* alt_bytes) -> Status {
    QuantizeReport alt_report;
    alt.report = options.report ? &alt_report : nullptr;
    MORPHPACK_ASSIGN_OR_RETURN(TargetSet other, chooseWithGraphs(in, alt, threads, alt_bytes));
    if (*alt_bytes >= bytes) return Status::ok();
    if (options.report) {
      QuantizeReport& r = *options.report;
      alt_report.grid_bytes = r.grid_bytes;
      alt_report.no_grid_bytes = r.no_grid_bytes;
      alt_report.grid_kept = r.grid_kept;
      r = alt_report;
    }
    chosen = std::move(other);
    bytes = *alt_bytes;
    return Status::ok();
  };
  // Each channel weighs its data grid by an order-0 estimate, which does not see the graph
  // predictions across channels (a channel on the grid's step among channels on the bound's
  // step is aimed at through scales): where some channel has a grid, the whole choice is made
  // again without it, and the smaller kept (a tie keeps the grids).
  const bool some_grid = options.data_grid && anyDataGrid(in, options);
  if (some_grid) {
    QuantizeOptions off = options;
    off.data_grid = false;
    const uint64_t with_grids = bytes;
    uint64_t off_bytes = 0;
    MORPHPACK_RETURN_IF_ERROR(alternative(off, &off_bytes));
    if (options.report) {
      options.report->grid_bytes = with_grids;
      options.report->no_grid_bytes = off_bytes;
      options.report->grid_kept = off_bytes >= with_grids;
    }
  }
  // For the same reason, where the set kept leaves some channel's grid out (its estimate against
  // the bound's lattice lost), the set with every grid taken is made too, and kept where it packs
  // smaller (Horse at gltfpack's 13-bit error, 0.0737 units: 15,693 bytes, every frame exact,
  // against 15,744 with five frames' grids left out).
  if (some_grid && gridLeftOut(in, chosen, options)) {
    QuantizeOptions every = options;
    every.data_grid_everywhere = true;
    const uint64_t weighed = bytes;
    uint64_t every_bytes = 0;
    MORPHPACK_RETURN_IF_ERROR(alternative(every, &every_bytes));
    if (options.report) {
      options.report->weighed_grid_bytes = weighed;
      options.report->every_grid_bytes = every_bytes;
      options.report->every_grid_kept = every_bytes < weighed;
    }
  }
  // The rate choice picks each entry by estimates of the bits it costs; where the packed file
  // (its tables, contexts, plain payloads) disagrees, the nearest integers can pack smaller (tiny
  // rigs, by a few bytes). They are a candidate too, packed with and without the graphs, so that
  // with graphs --rounding rate is never larger than --rounding nearest; a tie keeps the rate
  // choice.
  // With Lattice::kAuto the nearest integers on the cubic lattice (what --rounding nearest gives
  // by default) are a candidate as well: the per-channel lattice estimate can miss there too.
  QuantizeOptions nearest = options;
  nearest.rounding = Rounding::kNearest;
  nearest.graphs.clear();
  nearest.report = nullptr;
  TargetSet near;
  uint64_t near_bytes = UINT64_MAX;
  for (int pass = 0; pass < (options.lattice == Lattice::kAuto ? 2 : 1); ++pass) {
    const Lattice lattice = pass == 0 ? options.lattice : Lattice::kCubic;
    nearest.lattice = lattice;
    MORPHPACK_ASSIGN_OR_RETURN(TargetSet candidate,
                               quantizeSet(in, nearest, lattice == Lattice::kAuto ? "quantizing (nearest, auto)"
                                                                                  : "quantizing (nearest)"));
    MORPHPACK_ASSIGN_OR_RETURN(uint64_t without, packedBytes(candidate, threads, options, {}));
    MORPHPACK_ASSIGN_OR_RETURN(uint64_t with_graphs, packedBytes(candidate, threads, options, options.graphs));
    if (std::min(without, with_graphs) < near_bytes) {  // a tie keeps the first
      near_bytes = std::min(without, with_graphs);
      near = std::move(candidate);
    }
  }
  if (options.report) {
    options.report->rate_bytes = bytes;
    options.report->nearest_bytes = near_bytes;
    options.report->nearest_kept = near_bytes < bytes;
  }
  if (near_bytes < bytes) return near;
  return chosen;
}

}  // namespace morphpack
