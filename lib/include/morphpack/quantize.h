// morphpack: quantize deltas to integers on a per-channel grid.
#pragma once

#include <vector>

#include "morphpack/prediction_graph.h"
#include "morphpack/progress.h"
#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {

/// How `max_error` picks each entry's integers.
enum class Rounding : uint8_t {
  kNearest,  ///< the nearest lattice point of every component; every entry not all-zero is kept
  kRate,     ///< spend the error ball: drop entries no longer than the bound, and pick, among
             ///< the lattice points within the bound, the one cheapest to code after the
             ///< previous stored entry
};

/// The lattice that `max_error` quantizes channels of 3 or more components on (channels of 1
/// or 2 components, and `bits` and `step`, always use the cubic lattice).
enum class Lattice : uint8_t {
  kCubic,  ///< every component the nearest integer to delta / step (on its own)
  kBcc,    ///< the integers of each stored entry share one parity (all even or all odd): for 3
           ///< components the body-centred cubic lattice, which covers the error ball with
           ///< fewer points (about 1.86 x fewer in a given volume), so the step can be finer by
           ///< sqrt(5)/2 against 2/sqrt(3) of the bound and still hold it; the packed coder
           ///< (format 4.0) codes the components after the first as half residuals. Needs
           ///< format 4.0 readers.
  kAuto,   ///< per channel, whichever of the two gives the smaller order-0 estimate of the coded
           ///< bits (index gaps, and the residuals the rate choice aimed at: the graph aim's, or
           ///< those against the previous stored entry); the coupled lattice pays at fine bounds
           ///< and high rates, the cubic one at coarse bounds where most residuals are 0
};

/// How `max_error` picks each bounded channel's step.
enum class StepRule : uint8_t {
  kLargest,     ///< per channel, the largest step a short search finds still measured within the
                ///< bound for every entry (at least the guaranteed one below)
  kGuaranteed,  ///< the step that bounds every entry's rounding error: E / covering radius of the
                ///< lattice (2E/sqrt(3) on the cubic lattice of 3 components, 2E/sqrt(5) on the
                ///< bcc one), shrunk only where float32 reconstruction would exceed E. Every
                ///< channel of one bound and lattice then has the same step, which the rate
                ///< choice's aims at other targets' integers profit from
  kAuto,        ///< with graphs (Rounding::kRate): the set quantized both ways, the one that packs
                ///< smaller kept (a tie keeps kLargest); without graphs, kLargest
};

/// What quantizeDeltas did with QuantizeOptions::graphs (filled only when a graph was used).
struct QuantizeReport {
  bool graph_aimed = false;                ///< the graph-aimed integers were kept
  uint64_t graph_aimed_bytes = 0;          ///< their packed payloads (format 2.0) plus graph records
  uint64_t aimed_without_graph_bytes = 0;  ///< the encoder's estimate of their 1.0 payloads
  uint64_t previous_bytes = 0;  ///< the previous-entry-aimed integers packed without graphs; 0 when not
                                ///< measured (graph_aimed_bytes <= 7/8 of the estimate above)
  /// Lattice::kAuto with graphs: the packed bytes of the set with each channel's lattice chosen
  /// (auto_bytes) and with the cubic lattice for the whole set (cubic_bytes); cubic_kept when
  /// the second was smaller and kept (the fields above are then the cubic set's). 0 otherwise.
  uint64_t auto_bytes = 0;
  uint64_t cubic_bytes = 0;
  bool cubic_kept = false;
  /// Lattice::kAuto with graphs: no channel kept the coupled lattice, so the set is the cubic
  /// lattice's and the cubic choice above was not repeated (auto_bytes and cubic_bytes are 0).
  bool all_cubic = false;
  /// StepRule::kAuto with graphs: the packed bytes of the set kept above, at each channel's
  /// largest step (largest_bytes), and of the set at the guaranteed steps (guaranteed_bytes,
  /// on the lattice choice kept above); guaranteed_kept when the second was smaller and kept
  /// (the aim fields above are then its). 0 when every channel's largest step was the
  /// guaranteed one, so that the second set would be the first (same_steps).
  uint64_t largest_bytes = 0;
  uint64_t guaranteed_bytes = 0;
  bool guaranteed_kept = false;
  bool same_steps = false;
  /// Rounding::kRate with a bound: the packed bytes of the rate choice's set (rate_bytes, after
  /// the choices above) and of the nearest integers' set (nearest_bytes, the smaller of with and
  /// without the graphs); nearest_kept when the second was smaller and kept.
  uint64_t rate_bytes = 0;
  uint64_t nearest_bytes = 0;
  bool nearest_kept = false;
  /// With graphs and QuantizeOptions::data_grid, where some channel's deltas lie on a data grid:
  /// the packed bytes of the rate choice with the grids (grid_bytes) and without them
  /// (no_grid_bytes); grid_kept when the first was no larger and kept. 0 otherwise.
  uint64_t grid_bytes = 0;
  uint64_t no_grid_bytes = 0;
  bool grid_kept = false;
  /// With graphs and QuantizeOptions::data_grid, where the set kept above left some channel's
  /// data grid out: the packed bytes of that set (weighed_grid_bytes) and of the set made with
  /// every such channel on its grid (every_grid_bytes; see QuantizeOptions::data_grid_everywhere);
  /// every_grid_kept when the second was smaller and kept (the fields above but the grid ones
  /// are then its). 0 otherwise.
  uint64_t weighed_grid_bytes = 0;
  uint64_t every_grid_bytes = 0;
  bool every_grid_kept = false;
};

/// What to quantize and how finely. Exactly one of `max_error`, `bits` and `step` drives positions.
struct QuantizeOptions {
  double max_error = 0.0;     ///< > 0: every reconstructed position delta lies within this
                              ///< Euclidean distance of its input (model units, or a fraction
                              ///< of the base diagonal when `relative`)
  bool relative = false;      ///< `max_error` is relative to the base diagonal
  int bits = 0;               ///< 2..24: a fixed budget; the largest delta component of each
                              ///< channel maps to +/-(2^(bits-1)-1)
  double step = 0.0;          ///< > 0: positions use exactly this step (float32), rounding to
                              ///< nearest; for deltas already on a grid (e.g. from
                              ///< KHR_mesh_quantization) the error is what float32 gives
  double normal_step = 0.0;   ///< > 0: normal deltas use exactly this step (nearest rounding;
                              ///< e.g. 1/127 for KHR_mesh_quantization byte normals); excludes
                              ///< `normal_max_error`
  double normal_max_error = 0.0;   ///< > 0: quantize normal deltas to this bound as well
  double tangent_max_error = 0.0;  ///< > 0: quantize tangent deltas to this bound as well
  double other_max_error = 0.0;    ///< > 0: quantize colour/texcoord/custom deltas as well
  unsigned threads = 1;       ///< targets quantized at once (0 = one per hardware thread, at
                              ///< most 1024); the result is the same for any count
  Rounding rounding = Rounding::kNearest;  ///< how bounded channels choose their integers;
                                           ///< `bits` always rounds to nearest
  Lattice lattice = Lattice::kCubic;       ///< the lattice of bounded channels of >= 3 components
  StepRule step_rule = StepRule::kAuto;    ///< how bounded channels choose their step
  /// The data grid: a bounded channel (`max_error` and the other bounds) whose deltas all lie,
  /// to float32 noise, on a grid whose step exceeds the bound (e.g. positions written with one
  /// decimal, whose deltas are multiples of 0.1, or byte normals, multiples of 1/127) may take
  /// that grid's step, on the cubic lattice, which keeps its deltas exactly (see quantizeDeltas).
  /// `morph-quantize --no-data-grid` clears it.
  bool data_grid = true;
  /// With `data_grid`: every channel whose deltas lie on a data grid takes that grid's step,
  /// without weighing it against the bound's lattices. quantizeDeltas with graphs makes this set
  /// too where the per-channel estimates left some grid out, and keeps it where it packs smaller
  /// (the estimates do not see the graph predictions across channels of different steps).
  bool data_grid_everywhere = false;
  /// With Rounding::kRate only: per base of the set (indexed like TargetSet::bases, i.e. by
  /// Target::base; a missing or null entry means none), the prediction graph that packed
  /// encoding 2.0 will predict that base's channels from (buildPredictionGraph of the base
  /// mesh, as `morph-pack --base` builds it; its vertex_count must be the base's). With a graph
  /// the rate choice aims each kept entry at a graph prediction instead of the previous stored
  /// entry (see quantizeDeltas). Not owned; must outlive the call.
  std::vector<const PredictionGraph*> graphs = {};
  /// With graphs: how the packer will store them, so that quantizeDeltas' comparison of the
  /// graph aim with the previous-entry aim counts the bytes the file will hold. true: derived
  /// from the base mesh's faces, only the mirror maps stored (`morph-pack --graph faces`);
  /// false: stored whole (`--graph stored`, the default).
  bool derived_graphs = false;
  /// With graphs: the packer's graph contexts (format 6.0; `morph-pack --no-graph-contexts`
  /// clears it), shared tables (format 7.0; `--no-shared-tables`) and two references (format
  /// 8.0; `--no-two-references`), as that comparison packs.
  bool graph_contexts = true;
  bool shared_tables = true;
  bool two_references = true;
  /// With Rounding::kRate: the packer may store format 9.0's plain payloads where smaller
  /// (`morph-pack --no-plain-payloads` clears it), as the comparisons of the rate choice pack.
  bool plain_payloads = true;
  QuantizeReport* report = nullptr;  ///< when set, quantizeDeltas fills it (not quantizeTarget)
  /// When set, quantizeDeltas tells it each target quantized: step "quantizing" without graphs;
  /// with graphs one step per pass of the rate choice, "quantizing (graph aim, largest steps,
  /// auto)" and the like, then "quantizing (nearest)" for the nearest candidate, and each
  /// packing that compares them (step "packing to compare", one unit per channel).
  Progress progress = {};
  /// When set and quantizeDeltas fails on a target (deltas too large for the integer range at
  /// the step), receives that target's index, so that the caller can name the file it came from.
  size_t* failed_target = nullptr;
};

/// Quantizes the selected channels to sparse-quantized storage with one step per channel of
/// each target (dequantized as float(q) * step in float32).
/// With `max_error` the step starts at 2 * E / sqrt(components), which bounds the rounding
/// error of every entry (the guaranteed step of StepRule::kGuaranteed), and with
/// StepRule::kLargest a short bisection up to 2 * E looks for a larger step that is
/// still *measured* within E for every entry (about 12 passes over the entries; with
/// Rounding::kRate entries no longer than E are not measured, they are dropped); StepRule::kAuto
/// with graphs quantizes the set with both and keeps the one whose packed bytes are smaller
/// (after the choices of aim and lattice below, on the lattice choice kept). Then, with
/// kRate, each entry longer than E takes the lattice point within E (each component the nearest
/// integer to delta/step or one next to it, the error measured in float32) that is closest to
/// the previous stored entry in estimated coded bits. With a graph in `graphs` for the target's
/// base the rate choice aims at packed encoding 2.0 instead: each channel's entries are chosen
/// in vertex order, each closest to a prediction from the integers already chosen for lower
/// vertices (0 for vertices not stored) exactly as the decoder computes it: the neighbour mean
/// of predictor 4, the own mirror of predictor 6, the neighbour mean plus the own mirror's
/// neighbour-mean residual of predictor 5, and, from the chosen integers of earlier targets of
/// the base, predictor 5 on the left/right twin (by name, `_L`/`_R`, `Left`/`Right`) and
/// predictor 7 on the twin and on the 2 nearest earlier targets, with least-squares scales
/// fitted on the nearest integers. Each aim is tried per channel and the one with the smallest
/// order-0 estimate of the residuals' token bits is kept, then rerun once weighing residuals by
/// those token bits. The targets are then quantized one after the other. Unless the graph-aimed
/// set's packed payloads (format 2.0) plus graph records are at most 7/8 of the encoder's
/// estimate of its 1.0 payloads, the whole set is also quantized without the graphs, and the
/// graph-aimed set is kept only when no larger than that set packed without graphs (the file of
/// format 9.0 the writer makes then: shared tables where they pay, plain payloads where smaller,
/// as `shared_tables` and `plain_payloads` allow). Last, the set of kNearest is packed with and
/// without the graphs and kept where smaller than the set chosen, so that with graphs kRate
/// never packs larger than kNearest; see QuantizeReport. With kNearest (and with `bits`, whose
/// step follows from the largest component) q = nearest integer to delta/step and entries
/// whose integers are all 0 are dropped.
/// With `data_grid`, a bounded channel whose deltas lie on a grid whose step exceeds the bound by
/// twice their distance from it (so that every rounding keeps them exactly) also tries that
/// step on the cubic lattice, kept where its order-0 estimate is no larger than the lattice
/// chosen otherwise, or where no step of the bound holds the deltas at all; with graphs the
/// whole choice is also made without grids and the set that packs smaller kept (QuantizeReport).
/// With `step` every position channel uses that step and nearest rounding.
/// The channel error bound grows by the measured quantization error (rounded up), so it stays
/// sound. Channels already quantized are left as they are, and so are channels whose bound is
/// 0. Fails with kUsage on options out of range (or a graph whose vertex count is not its
/// base's) and kInvalidInput when a delta cannot be
/// represented (|delta / step| > 2^30, or float32 cannot reach the bound).
Result<TargetSet> quantizeDeltas(const TargetSet& in, const QuantizeOptions& options);

/// The checks quantizeDeltas makes of its options first: kUsage naming the option
/// ("quantize: --bits must be in 2..24, got 30"), ok otherwise. For callers that quantize
/// target by target (quantizeTarget) and want to reject bad options before any work.
Status checkQuantizeOptions(const QuantizeOptions& options);

/// Quantizes one target of `base` exactly as quantizeDeltas quantizes each target of a set
/// (quantizeDeltas is this, over the targets in parallel); `options.threads` is not used and
/// the options are not checked (see checkQuantizeOptions). Errors as quantizeDeltas.
Result<Target> quantizeTarget(const Target& target, const BaseFingerprint& base,
                              const QuantizeOptions& options);

}  // namespace morphpack
