#include "morphpack/threshold.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <thread>
#include <utility>
#include <vector>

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

/// Drops, in place, the entries of `c` no longer than `eps`: the kept entries move to the
/// front (a dense channel gets its indices and becomes sparse-float), the arrays are cut to
/// size, and the error bound grows by the longest dropped length, rounded up.
void thresholdChannel(Channel& c, uint32_t vertex_count, double eps) {
  const size_t entries = c.entryCount(vertex_count);
  const uint32_t k = c.components;
  const bool dense = c.storage == Storage::kDenseFloat;
  const bool quantized = c.storage == Storage::kSparseQuantized;
  std::vector<uint32_t> dense_indices;  // the kept vertices of a dense channel
  double dropped = 0;                   // longest dropped delta
  size_t kept = 0;
  for (size_t e = 0; e < entries; ++e) {
    double len2 = 0;
    for (uint32_t j = 0; j < k; ++j) {
      double d = c.delta(e, j);
      len2 += d * d;
    }
    double len = std::sqrt(len2);
    if (len <= eps) {
      if (len > dropped) dropped = len;
      continue;
    }
    // kept <= e: moving entry e down to slot `kept` never overwrites an entry still to read.
    if (dense) dense_indices.push_back(static_cast<uint32_t>(e));
    else c.indices[kept] = c.indices[e];
    if (quantized)
      std::copy_n(c.quantized.begin() + e * k, k, c.quantized.begin() + kept * k);
    else
      std::copy_n(c.values.begin() + e * k, k, c.values.begin() + kept * k);
    ++kept;
  }
  if (dense) {
    c.indices = std::move(dense_indices);
    c.storage = Storage::kSparseFloat;
  }
  c.indices.resize(kept);
  c.indices.shrink_to_fit();
  if (quantized) {
    c.quantized.resize(kept * k);
    c.quantized.shrink_to_fit();
  } else {
    c.values.resize(kept * k);
    c.values.shrink_to_fit();
  }
  // Round up, so that the recorded bound never undercuts the dropped length.
  if (dropped > 0) c.error_bound = std::nextafter(c.error_bound + std::nextafter(dropped, kInf), kInf);
}
}  // namespace

Status checkThresholdOptions(const ThresholdOptions& options) {
  const std::pair<const char*, double> named[] = {{"position", options.position},
                                                  {"normal", options.normal},
                                                  {"tangent", options.tangent},
                                                  {"other", options.other}};
  for (const auto& [name, v] : named)
    if (!(v >= 0) || !std::isfinite(v))
      return usageError(std::string("threshold: ") + name + " must be finite and >= 0, got " +
                        text(v));
  if (options.threads > 1024)
    return usageError("threshold: threads must be at most 1024, got " +
                      std::to_string(options.threads));
  return Status::ok();
}

namespace {
/// The check of a target thresholdDeltasInPlace makes before changing anything.
Status checkTarget(const Target& t, const BaseFingerprint& base, const ThresholdOptions& options) {
  for (const Channel& c : t.channels)
    if (c.semantic == Semantic::kPosition && options.relative && options.position > 0 &&
        !(base.diagonal() > 0))
      return invalidInput("threshold: target '" + t.name + "' channel " + c.label() +
                          ": --relative needs a base with a non-empty bounding box");
  return Status::ok();
}

void thresholdTarget(Target& t, const BaseFingerprint& base, const ThresholdOptions& options) {
  for (Channel& c : t.channels)
    thresholdChannel(c, base.vertex_count, thresholdFor(c, options, base.diagonal()));
}
}  // namespace

Status thresholdTargetInPlace(Target& target, const BaseFingerprint& base,
                              const ThresholdOptions& options) {
  MORPHPACK_RETURN_IF_ERROR(checkTarget(target, base, options));
  thresholdTarget(target, base, options);
  return Status::ok();
}

Status thresholdDeltasInPlace(TargetSet& set, const ThresholdOptions& options) {
  MORPHPACK_RETURN_IF_ERROR(checkThresholdOptions(options));
  // Every check before any change, so that a failure leaves `set` as it was.
  for (const Target& t : set.targets) {
    if (t.base >= set.bases.size())
      return internalError("threshold: target '" + t.name + "' names a missing base");
    MORPHPACK_RETURN_IF_ERROR(checkTarget(t, set.bases[t.base], options));
  }

  // Targets are independent: workers take them in turn; each target's result depends on that
  // target alone, so the set is the same for any thread count.
  std::atomic<size_t> next{0};
  auto work = [&]() {
    for (size_t i; (i = next.fetch_add(1)) < set.targets.size();) {
      Target& t = set.targets[i];
      thresholdTarget(t, set.bases[t.base], options);
    }
  };
  unsigned threads = options.threads == 0 ? std::max(1u, std::thread::hardware_concurrency())
                                          : options.threads;
  size_t workers = std::min<size_t>(threads, set.targets.size());
  std::vector<std::thread> pool;
  for (size_t w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
  return Status::ok();
}

Result<TargetSet> thresholdDeltas(const TargetSet& in, const ThresholdOptions& options) {
  TargetSet out = in;
  MORPHPACK_RETURN_IF_ERROR(thresholdDeltasInPlace(out, options));
  return out;
}

}  // namespace morphpack
