// morphpack: size and error statistics of a target file (what morph-stats reports).
// Computation only: no I/O, no printing. Every result is deterministic (fixed iteration order,
// double accumulation in vertex order, a seeded generator for blend samples).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "morphpack/mesh.h"
#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {

/// Bytes of the fixed target file header (docs/format.md).
constexpr uint64_t kTargetFileHeaderBytes = 32;
/// Bytes of one section table entry (docs/format.md).
constexpr uint64_t kTargetFileSectionEntryBytes = 24;

/// One section of a file as the reader found it (a copy of the formats layer's SectionInfo, so
/// that lib/ does not depend on formats/).
struct LayoutSection {
  std::string type;  ///< four ASCII characters, e.g. "BASE"
  uint64_t offset = 0;
  uint64_t size = 0;
};

/// The layout of a target file: what measureSizes needs from the reader.
struct FileLayout {
  uint64_t file_size = 0;
  bool packed = false;
  std::vector<LayoutSection> sections;
  /// For each target, for each channel: the index into `sections` of its payload.
  std::vector<std::vector<uint32_t>> channel_sections;
};

/// Sizes of one channel of one target.
struct ChannelSize {
  std::string label;           ///< channelLabel(), e.g. "position"
  Storage storage = Storage::kSparseFloat;
  uint32_t components = 3;
  uint64_t entries = 0;        ///< stored entries (the vertex count for dense storage)
  uint64_t payload_bytes = 0;  ///< size of the channel's payload section
  /// Index / value split of the payload: known for plain files (4 bytes per sparse index),
  /// unknown (std::nullopt) for packed files, whose codec does not expose it.
  std::optional<uint64_t> index_bytes;
  std::optional<uint64_t> value_bytes;
  uint64_t dense_float_bytes = 0;   ///< vertex_count * components * 4
  uint64_t sparse_float_bytes = 0;  ///< (4 + 4 * components) * baseline entries
  uint64_t sparse_entries = 0;      ///< the baseline entries behind sparse_float_bytes
  uint32_t section = 0;             ///< index of the payload section
};

/// Sizes of one target.
struct TargetSize {
  std::string name;
  uint32_t base = 0;
  uint64_t payload_bytes = 0;       ///< sum over its channels
  uint64_t dense_float_bytes = 0;
  uint64_t sparse_float_bytes = 0;
  std::vector<ChannelSize> channels;
};

/// Where every byte of a file goes. The parts add up exactly:
/// file_size == header_table_bytes + base_section_bytes + targets_section_bytes +
///              payload_bytes + other_section_bytes + padding_bytes.
struct SizeReport {
  uint64_t file_size = 0;
  bool packed = false;
  uint64_t header_table_bytes = 0;     ///< fixed header + section table
  uint64_t base_section_bytes = 0;     ///< the 'BASE' section
  uint64_t targets_section_bytes = 0;  ///< the 'TGTS' section
  uint64_t payload_bytes = 0;          ///< every channel payload ('CHAN') section
  uint64_t other_section_bytes = 0;    ///< ancillary sections no channel uses
  uint64_t padding_bytes = 0;          ///< alignment gaps between the table and the sections
  std::vector<LayoutSection> sections;
  /// What each section is: "base", "targets", "payload" or "other" (same order as `sections`).
  std::vector<std::string> section_roles;
  uint64_t dense_float_bytes = 0;      ///< dense float32 baseline of every channel of every target
  uint64_t sparse_float_bytes = 0;     ///< sparse float32 baseline (see SizeOptions)
  bool sparse_from_reference = false;  ///< the sparse baseline counts the reference's entries
  std::vector<TargetSize> targets;     ///< in file order
};

/// Options of measureSizes.
struct SizeOptions {
  /// When set, the sparse float32 baseline counts this set's entries (matched by target name
  /// and channel; channels it lacks count the file's entries) instead of the file's own.
  /// Dense channels count their non-zero entries.
  const TargetSet* reference = nullptr;
};

/// Accounts for every byte of a file: `set` and `layout` must come from the same successful
/// read. Fails with kInvalidInput when the layout does not fit the set (wrong number of targets
/// or channels, a section index out of range, overlapping sections or sizes that do not add up).
Result<SizeReport> measureSizes(const TargetSet& set, const FileLayout& layout,
                                const SizeOptions& options = {});

/// Measured reconstruction error of one channel of one target against the reference.
struct ChannelError {
  std::string label;
  Semantic semantic = Semantic::kPosition;
  uint32_t set = 0;
  std::string name;
  bool in_file = true;        ///< false: only the reference has this channel (file delta = 0)
  bool in_reference = true;   ///< false: only the file has it (reference delta = 0)
  /// Euclidean error |file delta - reference delta| over every vertex of the base (the union of
  /// both index sets; a vertex neither stores counts as 0 error).
  double max_error = 0;
  double rms_error = 0;
  double mean_error = 0;
  uint32_t worst_vertex = 0;  ///< first vertex reaching max_error (0 when max_error is 0)
  std::optional<double> recorded_bound;  ///< the file channel's error_bound (none if !in_file)
  bool bound_exceeded = false;           ///< max_error > recorded_bound: a morphpack bug
  /// Normal channels with a base mesh only: angle (degrees) between the blended-and-renormalized
  /// normals normalize(n + file delta) and normalize(n + reference delta) at weight 1. A
  /// degenerate (zero-length) blended normal on one side only counts as 180 degrees.
  std::optional<double> max_angle;
  std::optional<double> mean_angle;
  uint32_t worst_angle_vertex = 0;
};

/// Errors of one target.
struct TargetError {
  std::string name;
  uint32_t base = 0;             ///< base index in the file
  uint32_t reference_base = 0;   ///< matching base index in the reference
  double base_diagonal = 0;      ///< bounding-box diagonal of the base (model units)
  std::vector<ChannelError> channels;  ///< file channel order, then reference-only channels
};

/// Error of one channel identity of one blend sample on one base.
struct BlendBaseError {
  uint32_t base = 0;
  double max_error = 0;
  uint32_t worst_vertex = 0;
  std::optional<double> bound;  ///< sum_i |w_i| * bound_i over the base's weighted targets
  double weight_sum = 0;        ///< sum_i |w_i| over the base's targets carrying the channel
  double base_diagonal = 0;
};

/// Error of one channel identity in one blend sample.
struct BlendChannelError {
  std::string label;
  double max_error = 0;  ///< largest |sum_i w_i (file_i - reference_i)| over all vertices
  uint32_t worst_base = 0;
  uint32_t worst_vertex = 0;
  /// Worst-case bound sum_i |w_i| * bound_i (largest over the bases); none when some weighted
  /// target lacks a recorded bound for this channel.
  std::optional<double> bound;
  bool bound_exceeded = false;  ///< on some base, measured > that base's bound
  double weight_sum = 0;        ///< sum_i |w_i| over the targets carrying the channel (largest
                                ///< over the bases)
  std::vector<BlendBaseError> bases;  ///< per base that carries the channel, base order
};

/// One sampled weight vector and its errors.
struct BlendSample {
  std::string name;                  ///< "all" or "random N" (N from 1)
  std::vector<uint32_t> targets;     ///< indices into the file's targets, increasing
  std::vector<double> weights;       ///< same length as `targets`, in [0, 1]
  std::vector<BlendChannelError> channels;  ///< in order of first appearance in the file
};

/// Options of measureErrors.
struct ErrorOptions {
  /// Base mesh for normal angle errors (must match one of the file's bases; its normal
  /// attribute is used). nullptr: no angle errors.
  const Mesh* base_mesh = nullptr;
  uint32_t samples = 16;  ///< random sparse blend samples (0..1000000), besides "all at 1"
  uint64_t seed = 1;      ///< seed of the splitmix64 generator that draws the samples
  bool blends = true;     ///< measure blend samples at all
};

/// The measured errors of a file against a reference.
struct ErrorReport {
  std::vector<TargetError> targets;          ///< file order
  std::vector<std::string> reference_only;   ///< reference targets the file does not have
  bool angles_measured = false;              ///< a base mesh with normals matched a base
  std::string angles_note;                   ///< why angles were not measured, when they were not
  std::vector<BlendSample> blends;           ///< "all", then the random samples
};

/// Measures `file` against `reference` (normally the float output of morph-diff over the same
/// bases). Every file base must have a reference base with the same geometry (vertex count and
/// hashes), otherwise kInvalidInput naming the base; every file target must exist in the
/// reference on the matching base, otherwise kInvalidInput naming it. kUsage when options are
/// out of range; kInvalidInput when the base mesh matches no base or its normals are malformed.
Result<ErrorReport> measureErrors(const TargetSet& file, const TargetSet& reference,
                                  const ErrorOptions& options = {});

/// What the gates of morph-stats check. Unset options check nothing.
struct GateOptions {
  /// Position channels: largest allowed error (model units, or a fraction of the base diagonal
  /// with `relative`). Checked against measured errors when an ErrorReport is given, against
  /// the recorded error bounds otherwise. Blend samples must stay within `max_error` times the
  /// sum of their weights (the error the per-target limit allows at those weights).
  std::optional<double> max_error;
  bool relative = false;
  /// Position channels of blend samples: an absolute limit instead of max_error * weight sum.
  std::optional<double> blend_max_error;
  /// Normal channels: largest allowed angle error (degrees). A normal channel whose angles
  /// were not measured (no normals in the base mesh) fails this check.
  std::optional<double> max_angle;
  /// Fail when a measured error exceeds the bound recorded in the file.
  bool check_bounds = false;
};

/// One failed check, e.g. "target 'jawOpen' position max error 0.00123 exceeds 0.001".
struct GateFailure {
  std::string message;
};

/// Runs the gates: `errors` may be nullptr (then the recorded bounds of `file` are checked).
/// Returns every failure in file order (targets, then blend samples); empty when all pass.
std::vector<GateFailure> checkGates(const TargetSet& file, const ErrorReport* errors,
                                    const GateOptions& options);

/// The length |d| of target `target`'s position delta at every vertex of its base (0 where
/// nothing is stored, all 0 without a position channel); what morph-stats --heatmap colours as
/// the delta magnitude. `target` must be a valid index into file.targets.
std::vector<double> positionDeltaLengths(const TargetSet& file, uint32_t target);

/// The Euclidean position error |file delta - reference delta| of target `target` at every
/// vertex of its base, against the reference target measureErrors pairs it with (same name,
/// base of the same geometry); a side without a position channel counts as 0. What
/// morph-stats --heatmap colours as the error; its maximum is that channel's max_error.
/// kInvalidInput (as measureErrors) when no reference base or target matches.
Result<std::vector<double>> positionErrors(const TargetSet& file, uint32_t target,
                                           const TargetSet& reference);

/// File name stems for `names` (e.g. target names), one each, safe on every file system and
/// distinct even where case is ignored: characters other than ASCII letters, digits, '-' and
/// '_' become '_' (so no '/', '\\', '.' or ".."), runs of '_' are kept, at most 64
/// characters; an empty result becomes "target". A stem seen before (ignoring case) gets "-2",
/// "-3", ... appended. Deterministic: depends only on the names and their order.
std::vector<std::string> uniqueFileStems(const std::vector<std::string>& names);

/// The random blend samples measureErrors draws: `samples` weight vectors over `target_count`
/// targets, each with min(target_count, 3 + r % 6) distinct targets and weights uniform in
/// [0, 1], from splitmix64 seeded with `seed`. Exposed for tests.
std::vector<BlendSample> drawBlendSamples(uint32_t target_count, uint32_t samples, uint64_t seed);

}  // namespace morphpack
