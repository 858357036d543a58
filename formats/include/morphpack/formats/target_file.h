// morphpack: reader and writer of the native target file (docs/format.md).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "morphpack/mesh.h"
#include "morphpack/progress.h"
#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {

struct EncodedChannels;
struct PredictionGraph;

constexpr uint16_t kFormatVersionMajor = 1;
constexpr uint16_t kFormatVersionMinor = 0;
constexpr uint32_t kFlagPacked = 1u;
/// Largest vertex count a target file may declare for one base.
constexpr uint32_t kMaxVertexCount = 1u << 26;

/// Format 3.0: the block layout (docs/format-block.md).
constexpr uint16_t kFormatVersion3Major = 3;
/// Format 4.0: the packed payloads of 2.0 plus the parity bit (docs/format-packed.md); written
/// exactly when a payload uses it, with a GRPH section only when there are prediction graphs.
constexpr uint16_t kFormatVersion4Major = 4;

/// How a packed file stores its channels (WriteOptions::layout).
enum class PackedLayout : uint8_t {
  kEntropy,  ///< entropy-coded payloads (format 1.0, or 2.0 with prediction bases): the smallest
  kBlock,    ///< format 3.0: quantized channels as bit-packed blocks (fast decoding and blending
             ///< straight from the packed bytes), float channels plain
};

/// What the writer decided (WriteOptions::report).
struct WriteReport {
  uint16_t version_major = 0;  ///< the format written: 1, 2, 3 or 4
  std::string reason;          ///< with prediction bases: why that format, in one sentence
};

/// How to write a target file.
struct WriteOptions {
  bool packed = false;  ///< entropy-code every channel (morph-pack); plain layout otherwise
  unsigned threads = 1; ///< packed: channels encoded at once (0 = one per hardware thread);
                        ///< the bytes are the same for any count
  /// packed: base meshes to predict from (format 2.0, docs/format.md "GRPH"). Each must match
  /// a base of the set by fingerprint (vertex count, position and topology hash; otherwise
  /// kInvalidInput naming its position in this list); the writer builds each one's prediction
  /// graph (buildPredictionGraph) and stores it in the file, so decoding needs nothing else.
  /// Empty (the default): a version 1.0 file, byte for byte what it was before.
  /// The writer writes 2.0 only when the file is smaller than the 1.0 file of the same targets
  /// (graph included); otherwise it writes that 1.0 file (docs/format.md "Versioning"); when a
  /// payload uses the parity bit, the same rule chooses between 4.0 with and without graphs. It
  /// decides from the encoder's estimate of each channel without the graph predictors when the
  /// 2.0 file is smaller by more than 1/16 of it, and else encodes the 1.0 file and compares
  /// the exact sizes (a tie writes 1.0).
  std::vector<const Mesh*> prediction_bases = {};
  /// With prediction bases: store only each graph's mirror map and let decoders derive the
  /// neighbours from the base mesh's faces (format 5.0, docs/format.md "GRPH"): smaller files,
  /// but reading them needs the base meshes (ReadOptions::base_meshes, rt::TargetFile::
  /// setBaseMesh). The choice between the file with graphs and the 1.0/4.0 file without is made
  /// as for stored graphs.
  bool derive_graphs = false;
  /// With prediction bases: let the payloads that use a graph predictor take their contexts
  /// from the graph neighbours too (format 6.0, docs/format-packed.md "Format 6.0: graph
  /// contexts"); the file is 6.0 when one does. False: the files of formats 2.0 to 5.0, byte for
  /// byte as before. WriteOptions::encoded must have been encoded with the same setting.
  bool graph_contexts = true;
  /// With prediction bases: after encoding every channel, choose frequency-table sets for the
  /// whole file and let the payloads that gain by them take their tables from a set (format
  /// 7.0, docs/format-packed.md "Format 7.0: shared tables"); the file is 7.0 when one does.
  /// False: the files of formats 2.0 to 6.0, byte for byte as before. WriteOptions::encoded
  /// must have been encoded with the same setting. With plain_payloads as well, the file
  /// without prediction graphs may share tables too (format 9.0, TABS without GRPH): the
  /// writer keeps that file where it is smaller than the one whose channels keep their own
  /// tables (one encoding gives both).
  bool shared_tables = true;
  /// With prediction bases: let channels predict from two earlier channels as well (predictor
  /// 8, format 8.0, docs/format-packed.md "Format 8.0: two references"), where that makes the
  /// payloads smaller by at least 1/64; the file is 8.0 when one does. False: the files of
  /// formats 2.0 to 7.0, byte for byte as before. WriteOptions::encoded must have been encoded
  /// with the same setting.
  bool two_references = true;
  /// packed (entropy layout): store a channel as a plain payload (format 9.0's plain-coding bit,
  /// docs/format-packed.md "Format 9.0: plain payloads": no tables, no entropy-coded stream)
  /// where that is smaller, as it is for channels of a few entries; the file is 9.0 when one
  /// is. False: the files of formats 1.0 to 8.0, byte for byte as before (readers of those
  /// formats cannot read 9.0). The block layout ignores it.
  bool plain_payloads = true;
  /// packed (entropy layout): write the entropy-coded payloads and TABS in the compact framing
  /// of format 10.0 (docs/format-packed.md "Format 10.0: compact framing": no raw stream size,
  /// one rANS state from 0 in a small payload, one flag where a payload takes every table from
  /// TABS, shorter tables, coarser scales where they pay), which saves 10 to 20 bytes a small
  /// payload; the file is 10.0 when a payload is entropy-coded and the payloads and TABS so
  /// framed are smaller (else the file is what false gives). False:
  /// the files of formats 1.0 to 9.0, byte for byte as before (readers of those formats cannot
  /// read 10.0). The block layout ignores it.
  bool compact_framing = true;
  /// packed (entropy layout), with compact_framing: write the plain payloads in the short form
  /// of format 11.0 (docs/format-packed.md "Format 11.0: short plain payloads": the mode byte
  /// holds the first bits of the raw stream, and the components that are zero in every entry
  /// can go uncoded), which saves a byte in most plain payloads; the file is 11.0 when one gets
  /// shorter and the payloads and TABS are then smaller than in 9.0's framing (its entropy-coded
  /// payloads are those of 10.0). False: the files of formats 1.0 to 10.0, byte for byte as
  /// before. The block layout ignores it.
  bool short_plain = true;
  /// With prediction bases: write 2.0 even when it is not smaller (test vectors of the format).
  bool force_version2 = false;
  /// packed: the payload layout. kBlock writes a format 3.0 file (no prediction graph: with
  /// prediction bases it is a usage error); the default writes what it always did.
  PackedLayout layout = PackedLayout::kEntropy;
  /// With prediction bases: their graphs, already built by the caller (graphs[m], when given
  /// and not null, is buildPredictionGraph(*prediction_bases[m])), so the writer does not
  /// build them again. Empty: the writer builds them.
  std::vector<const PredictionGraph*> prediction_graphs = {};
  /// packed: the channel payloads already encoded by the caller (PackedChannelEncoder) for
  /// exactly this set, with the graphs of the prediction bases (none without prediction bases:
  /// 1.0 payloads), so the writer does not encode them again; when it falls back to the 1.0
  /// file it encodes that one itself. Without prediction bases, payloads encoded with shared
  /// tables (EncodedChannels::tables_without_graph) give the 9.0 file with TABS and the one
  /// without from that one encoding; otherwise the writer encodes them with shared tables
  /// itself (shared_tables and plain_payloads). Null: the writer encodes them.
  const EncodedChannels* encoded = nullptr;
  /// When not null, receives the format written and why.
  WriteReport* report = nullptr;
  /// packed, entropy layout: when set, told each channel the writer encodes (step "encoding";
  /// "encoding (without the graph)" for the file without graphs it encodes to compare).
  Progress progress = {};
};

/// One section as found in a file.
struct SectionInfo {
  std::string type;   ///< four ASCII characters, e.g. "BASE"
  uint64_t offset = 0;
  uint64_t size = 0;
};

/// Layout facts about a file that was read (for morph-dump and morph-stats).
struct TargetFileInfo {
  uint16_t version_major = 0;
  uint16_t version_minor = 0;
  uint32_t flags = 0;
  uint64_t file_size = 0;
  std::vector<SectionInfo> sections;
  /// For each target, for each channel: the index into `sections` of its payload.
  std::vector<std::vector<uint32_t>> channel_sections;
  bool packed() const { return (flags & kFlagPacked) != 0; }
};

/// Serializes `set` (which must pass validateTargetSet) to the bytes of a target file.
/// Deterministic: the same set and options give the same bytes.
Result<std::vector<uint8_t>> writeTargetFile(const TargetSet& set, const WriteOptions& options);
/// The same bytes, from a set the caller gives up: in the plain layout each channel's arrays
/// are released as soon as they are serialized, so the deltas and the file are not both held
/// whole (tools writing large sets use this). On return `set` holds the same targets and
/// channels with empty arrays.
Result<std::vector<uint8_t>> writeTargetFile(TargetSet&& set, const WriteOptions& options);

/// How to read a target file.
struct ReadOptions {
  /// Base meshes for the prediction graphs that a 5.0 file derives from its bases' faces
  /// (WriteOptions::derive_graphs). Each is matched to the file's bases by fingerprint (vertex
  /// count, position and topology hash); meshes that match no base are ignored. A file with a
  /// derived graph whose base none of them matches fails with kUsage, naming the base.
  std::vector<const Mesh*> base_meshes = {};
};

/// Parses and fully validates a target file held in memory. Every count is checked against the
/// sizes before anything is allocated; every section checksum is verified. On success the set
/// passes validateTargetSet. `info`, when given, receives the layout.
Result<TargetSet> readTargetFile(const uint8_t* data, size_t size, TargetFileInfo* info = nullptr);
/// The same with base meshes for derived prediction graphs.
Result<TargetSet> readTargetFile(const uint8_t* data, size_t size, TargetFileInfo* info, const ReadOptions& options);

/// CRC-32 (IEEE 802.3, reflected, init and xorout 0xFFFFFFFF) of `size` bytes.
uint32_t crc32(const void* data, size_t size, uint32_t crc = 0);

}  // namespace morphpack
