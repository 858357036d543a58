// morphpack: quantize deltas to integers on a per-channel grid.
#pragma once

#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {

/// What to quantize and how finely. Exactly one of `max_error` and `bits` drives positions.
struct QuantizeOptions {
  double max_error = 0.0;     ///< > 0: every reconstructed position delta lies within this
                              ///< Euclidean distance of its input (model units, or a fraction
                              ///< of the base diagonal when `relative`)
  bool relative = false;      ///< `max_error` is relative to the base diagonal
  int bits = 0;               ///< 2..24: a fixed budget; the largest delta component of each
                              ///< channel maps to +/-(2^(bits-1)-1)
  double normal_max_error = 0.0;   ///< > 0: quantize normal deltas to this bound as well
  double tangent_max_error = 0.0;  ///< > 0: quantize tangent deltas to this bound as well
  double other_max_error = 0.0;    ///< > 0: quantize colour/texcoord/custom deltas as well
};

/// Quantizes the selected channels to sparse-quantized storage with one step per channel of
/// each target (dequantized as float(q) * step in float32, q = nearest integer to delta/step).
/// With `max_error` the step starts at 2 * E / sqrt(components), which bounds the rounding
/// error of every entry, and a short bisection up to 2 * E looks for a larger step that is
/// still *measured* within E for every entry (about 12 passes over the entries); with `bits`
/// the step follows from the largest component. Entries whose integers are all 0 are dropped.
/// The channel error bound grows by the measured quantization error (rounded up), so it stays
/// sound. Channels already quantized are left as they are, and so are channels whose bound is
/// 0. Fails with kUsage on options out of range and kInvalidInput when a delta cannot be
/// represented (|delta / step| > 2^30, or float32 cannot reach the bound).
Result<TargetSet> quantizeDeltas(const TargetSet& in, const QuantizeOptions& options);

}  // namespace morphpack
