// morphpack: drop deltas too small to matter.
#pragma once

#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {

/// Per-channel thresholds, all >= 0. 0 drops only deltas that are exactly zero.
struct ThresholdOptions {
  double position = 0.0;   ///< drop position deltas with length <= this (model units, or a
                           ///< fraction of the base bounding-box diagonal when `relative`)
  bool relative = false;   ///< `position` is relative to the base diagonal
  double normal = 0.0;     ///< drop normal deltas with length <= this (unit-vector units)
  double tangent = 0.0;    ///< drop tangent deltas with length <= this
  double other = 0.0;      ///< colour, texcoord and custom channels (Euclidean over components)
  /// Targets thresholded in parallel, 0..1024 (0 = all cores). The result is the same for
  /// any value.
  unsigned threads = 1;
};

/// Returns `in` with every sparse or dense channel entry whose delta length is <= its channel's
/// threshold removed (dense channels become sparse-float; quantized ones stay quantized). The
/// channel's error bound grows by the longest delta removed (rounded up), so it stays sound.
/// Lengths are Euclidean over the components, computed in double from the float32 (or
/// dequantized) deltas. Channels are kept even when every entry is dropped. With `relative`,
/// the position threshold is `position * bases[target.base].diagonal()` (kInvalidInput when
/// that diagonal is 0 and `position` > 0). Fails with kUsage
/// ("threshold: position must be finite and >= 0, got -1") on a negative or non-finite option.
Result<TargetSet> thresholdDeltas(const TargetSet& in, const ThresholdOptions& options);

/// As thresholdDeltas, but changes `set` itself: each channel is compacted where it is and
/// cut to its new size, so no second copy of the deltas is made (what morph-threshold uses
/// on large rigs). Every option and base is checked before anything changes: on failure
/// `set` is as it was.
Status thresholdDeltasInPlace(TargetSet& set, const ThresholdOptions& options);

/// The checks of the options thresholdDeltas makes first: kUsage naming the option, ok
/// otherwise. For callers that threshold target by target (thresholdTargetInPlace).
Status checkThresholdOptions(const ThresholdOptions& options);

/// Thresholds one target of `base` in place exactly as thresholdDeltasInPlace thresholds each
/// target of a set; `options.threads` is not used and the options are not checked (see
/// checkThresholdOptions). kInvalidInput for `relative` on a base whose box is a point, with
/// `target` unchanged.
Status thresholdTargetInPlace(Target& target, const BaseFingerprint& base,
                              const ThresholdOptions& options);

}  // namespace morphpack
