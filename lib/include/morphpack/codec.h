// morphpack: the packed (entropy-coded) channel encoding used by packed target files.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "morphpack/prediction_graph.h"
#include "morphpack/progress.h"
#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {

/// A read-only byte range.
struct ByteSpan {
  const uint8_t* data = nullptr;
  size_t size = 0;
};

/// A packed payload never decodes to more than this many values (entries * components) per
/// payload byte; the encoder pads short payloads so that readers can bound allocations by the
/// file size before decoding. See docs/format.md.
constexpr size_t kMaxValuesPerPackedByte = 64;

/// The encoder sets the parity bit (format 4.0, docs/format-packed.md) on a sparse-quantized
/// channel of 2 or more components with at least this many entries whose every entry has all
/// its components of one parity (entries may differ from each other); never below it, so that
/// data that is not on such a lattice does not switch by accident.
constexpr size_t kParityMinEntries = 16;

/// The payload rules of a packed file's major version (docs/format-packed.md, "Payload layout").
enum class PackedVersion : uint8_t {
  k1 = 1,  ///< format 1.x: predictors 0..3
  k2 = 2,  ///< format 2.0: predictors 0..7 (4..7 read the base's prediction graph)
  k4 = 4,  ///< format 4.0: as 2.0, plus the parity bit
  k6 = 6,  ///< format 6.0: as 4.0, plus the graph-context bit
  k7 = 7,  ///< format 7.0: as 6.0, plus the shared-table bit (tables from the file's TABS section)
  k8 = 8,  ///< format 8.0: as 7.0, plus predictor 8 (two references)
  k9 = 9,  ///< format 9.0: as 8.0, plus the plain-coding bit (no rANS stream, no tables)
  k10 = 10,  ///< format 10.0: as 9.0, entropy-coded payloads in the compact framing
  k11 = 11,  ///< format 11.0: as 10.0, plain payloads in the short form
};

/// True when `payload` (one of encodePackedChannels' payloads) has the parity bit set: it can
/// be stored only in a format 4.0 file.
bool payloadUsesParity(const std::vector<uint8_t>& payload);
/// True when `payload` has the graph-context bit set: it can be stored only in a format 6.0 file.
bool payloadUsesGraphContexts(const std::vector<uint8_t>& payload);
/// True when `payload` uses predictor 8 (two references): it can be stored only in a format 8.0 file.
bool payloadUsesTwoReferences(const std::vector<uint8_t>& payload);
/// True when `payload` has the shared-table bit set: it can be stored only in a format 7.0 file,
/// with the TABS section its encoder gave.
bool payloadUsesSharedTables(const std::vector<uint8_t>& payload);

/// True when `payload` has the plain-coding bit set (no tables, no rANS stream): it can be
/// stored only in a format 9.0 file.
bool payloadUsesPlainCoding(const std::vector<uint8_t>& payload);
/// The plain payload of channel `c` of a base of `vertex_count` vertices (format 9.0's mode bit 7,
/// docs/format-packed.md "Format 9.0: plain payloads"): predictor 0 or 1, whichever takes fewer
/// bits, every gap and residual an Elias gamma code in the raw bit stream; for a channel without
/// entries the mode byte alone (predictor 0). Writers store it in place of the entropy-coded
/// payload where it is smaller. `short_form`: format 11.0's short plain payload instead
/// (docs/format-packed.md "Format 11.0: short plain payloads": the mode byte holds the first
/// bits of the raw stream, and a mask leaves the components that are zero in every entry
/// uncoded where that is shorter); it is never longer than the 9.0 form.
std::vector<uint8_t> encodePlainPayload(const Channel& c, uint32_t vertex_count, bool short_form = false);
/// Format 11.0: rewrites every plain payload of `payloads` (one per channel of `set`, in target
/// then channel order) in the short form. Returns how many of them got shorter; the file is
/// 11.0 (with its entropy-coded payloads in 10.0's compact framing) only if that is not 0.
size_t shortenPlainPayloads(const TargetSet& set, std::vector<std::vector<uint8_t>>& payloads);
/// Format 9.0: replaces each payload of `payloads` (one per channel of `set`, in target then
/// channel order) that neither takes shared tables nor is plain already by the channel's plain
/// payload where that is smaller, as writers do. `smallest`, when given (one per channel), is
/// lowered to the plain payload's size where that is smaller. Returns how many payloads are
/// plain.
size_t usePlainPayloadsWhereSmaller(const TargetSet& set, std::vector<std::vector<uint8_t>>& payloads,
                                    std::vector<uint64_t>* smallest = nullptr);
/// The writer's choice for a packed file without prediction graphs (format 9.0): true when the
/// channels with shared tables (`shared`, with a TABS body of `tables_bytes`) make a smaller
/// file than the channels with their own tables (`own`), both after
/// usePlainPayloadsWhereSmaller; every payload and the TABS body count 8-byte aligned, TABS
/// with its section table entry.
bool sharedTablesPayWithoutGraph(const std::vector<std::vector<uint8_t>>& own,
                                 const std::vector<std::vector<uint8_t>>& shared, size_t tables_bytes);

/// Encodes the deltas of every channel of `set`, in target order then channel order, into one
/// payload per channel. Channels may be predicted from channels that come before them. A
/// payload that couples the parity of its components (kParityMinEntries; payloadUsesParity)
/// must be stored in a format 4.0 file.
/// `set` must be valid (validateTargetSet). Returns one byte vector per channel.
/// `threads`: channels encoded at once (0 = one per hardware thread, at most 1024); the bytes
/// are the same for any count.
Result<std::vector<std::vector<uint8_t>>> encodePackedChannels(const TargetSet& set, unsigned threads = 1);
/// The same with prediction graphs (packed encoding of format 2.0): `graphs[b]`, when given and
/// not null, is the graph of base b (its vertex count; validatePredictionGraph must pass), and
/// lets that base's sparse-quantized channels use the graph predictors 4..7
/// (docs/format-packed.md). The payloads must then be stored in a 2.0 file (4.0 when one uses
/// the parity bit) with those graphs.
/// `bytes_without_graph`, when not null, receives per channel the payload's size when it uses
/// no graph predictor, else an estimate (exact token costs, +3 header bytes) of the cheapest
/// payload without one among those tried (with a graph the encoder tries fewer references, so
/// the 1.0 encoder may do better).
/// `graph_contexts`: payloads with a graph predictor take their gap and value contexts from the
/// graph neighbours (format 6.0's mode bit 5, payloadUsesGraphContexts); the payloads must then
/// be stored in a format 6.0 file when one uses them. False: the payloads of formats 2.0 to 5.0.
/// `shared_tables`, when not null: after every channel is encoded, the encoder chooses table
/// sets for the whole file and lets the payloads that gain by them take their tables from a
/// set (format 7.0's mode bit 6, payloadUsesSharedTables); `*shared_tables` receives the body
/// of the TABS section, or nothing when no payload uses a set (the payloads are then those
/// without it, byte for byte). Null: the payloads of formats 1.0 to 6.0.
/// `two_references`: channels with a graph may also predict from two earlier channels
/// (predictor 8, payloadUsesTwoReferences; the payloads must then be stored in a format 8.0
/// file), where the payloads that use it are smaller by at least 1/64 of all the payloads (and
/// shared tables) without it. False: the payloads of formats 1.0 to 7.0.
/// `unshared`, when not null, receives the payloads as the same call with `shared_tables` null
/// gives them, byte for byte, when `two_references` is false (the channels before sharing; with
/// predictor 8 the encoder may take it back after sharing, so they can differ then). A writer
/// that compares the file with shared tables against the one without needs one encoding.
/// `progress`, when set, is told each channel encoded (step "encoding").
Result<std::vector<std::vector<uint8_t>>> encodePackedChannels(const TargetSet& set, unsigned threads,
                                                               const std::vector<const PredictionGraph*>& graphs,
                                                               std::vector<uint64_t>* bytes_without_graph = nullptr,
                                                               bool graph_contexts = false,
                                                               std::vector<uint8_t>* shared_tables = nullptr,
                                                               bool two_references = false,
                                                               std::vector<std::vector<uint8_t>>* unshared = nullptr,
                                                               const Progress& progress = {});

/// For tests of the decoders: the payload of channel `channel` (file order) of `set` under
/// the given predictor (0..7), whatever the encoder would choose: `ref_distance` for the
/// predictors that carry one, `scale` (C numbers, 1/4096, |scale| <= 65536) for those with
/// scales; the parity bit as the encoder's rule sets it. `graphs` and `graph_contexts` (graph
/// predictors only) as for encodePackedChannels.
/// kUsage when the predictor does not fit the channel (storage, reference, graph).
Result<std::vector<uint8_t>> encodePackedChannelWith(const TargetSet& set,
                                                     const std::vector<const PredictionGraph*>& graphs,
                                                     size_t channel, uint32_t predictor, uint32_t ref_distance,
                                                     const int32_t* scale, bool graph_contexts = false);

/// The packed payloads of a target set, encoded before the set is written (WriteOptions::encoded).
struct EncodedChannels {
  std::vector<std::vector<uint8_t>> payloads;  ///< one per channel, in target then channel order
  std::vector<uint64_t> bytes_without_graph;   ///< per channel, as encodePackedChannels gives it
  std::vector<uint8_t> shared_tables;          ///< format 7.0: the TABS section body (empty: none)
  /// True when the encoder shared tables among channels without any prediction graph
  /// (PackedChannelEncoder with shared tables and no graph): the file without graphs of format
  /// 9.0, which the writer compares with the one whose channels keep their own tables.
  bool tables_without_graph = false;
  /// With tables_without_graph and shared_tables not empty: the payloads before sharing (each
  /// channel with its own tables), so that the writer need not encode them again. Empty
  /// otherwise.
  std::vector<std::vector<uint8_t>> unshared;
};

/// encodePackedChannels one target at a time, so that a tool can encode each target's channels
/// as soon as the target is known, while later targets are still being read: after targets
/// 0..n-1 of a set, finish() gives exactly the payloads and bytes_without_graph that
/// encodePackedChannels(set, threads, graphs, &bytes) gives for those n targets (a channel only
/// reads the channels before it), for any thread count.
class PackedChannelEncoder {
 public:
  /// `bases`: the set's bases. `graphs`: as for encodePackedChannels (graphs[b] for base b;
  /// null or missing: none; none at all for format 1.0 payloads); they must outlive the
  /// encoder, and are checked as encodePackedChannels checks them (the first add() fails).
  /// `threads` (0 = one per hardware thread, at most 1024): 1 encodes each target in add(), on
  /// the calling thread; more leaves the channels to encodeWaiting() on the caller's threads
  /// and to finish(), which encodes those still waiting on that many threads.
  /// `graph_contexts` as for encodePackedChannels. `shared_tables`: finish() chooses the file's
  /// table sets as encodePackedChannels does with its `shared_tables` (EncodedChannels::shared_tables).
  /// `two_references` as for encodePackedChannels.
  PackedChannelEncoder(std::vector<BaseFingerprint> bases, std::vector<const PredictionGraph*> graphs,
                       unsigned threads, bool graph_contexts = false, bool shared_tables = false,
                       bool two_references = false);
  ~PackedChannelEncoder();
  PackedChannelEncoder(const PackedChannelEncoder&) = delete;
  PackedChannelEncoder& operator=(const PackedChannelEncoder&) = delete;

  /// Adds the next target of the set (targets in file order). The target is checked as
  /// validateTargetSet checks it; it must stay at its address, unchanged, until finish()
  /// returns (as must the targets added before it).
  Status add(const Target& target);
  /// Encodes one channel added and not yet taken, on the calling thread; false when there is
  /// none. Any number of threads may call it at once, and while add() is called: a tool lends
  /// its own threads (morph-build's readers, between targets), so no more threads run than it has.
  bool encodeWaiting();
  /// How many targets were added.
  size_t targetCount() const;
  /// Encodes the channels still waiting and gives every payload, in order. Call once, last,
  /// when no thread is in encodeWaiting() any more.
  Result<EncodedChannels> finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// Format 10.0 (docs/format-packed.md, "Format 10.0: compact framing"): rewrites every
/// entropy-coded payload of `payloads` (format 9.0 payloads, one per channel of `set` in target
/// then channel order, as the encoder or usePlainPayloadsWhereSmaller left them) in the compact
/// framing: the same predictor, tokens and tables, without raw_size, with rANS states that start
/// from 0, and, where every context of a payload with the shared-table bit takes a table of
/// `shared_tables` (the TABS body; empty: none) or codes nothing but zeros, one flag for all
/// of them. Frequency tables are written in the compact coding of format 10.0, and
/// `shared_tables` is rewritten as 10.0's TABS body. Plain payloads stay as they are. `graphs`
/// as for encodePackedChannels. The payloads must then be stored in a format 10.0 file with
/// that TABS body. Returns how many payloads were rewritten.
Result<size_t> compactPayloads(const TargetSet& set, const std::vector<const PredictionGraph*>& graphs,
                               std::vector<uint8_t>& shared_tables, std::vector<std::vector<uint8_t>>& payloads,
                               unsigned threads = 1);

/// Encodes a prediction graph as the graph record of the GRPH section (docs/format-packed.md,
/// "Prediction graph"); padded so that vertex_count + neighbours <= 16 * size. `graph` must be valid.
/// `mirror_only`: the record of a derived graph (format 5.0, after its kind byte): the mirror
/// symbols alone, padded so that vertex_count <= 16 * size.
std::vector<uint8_t> encodePredictionGraph(const PredictionGraph& graph, bool mirror_only = false);
/// The graphs of `graphs` without their mirror maps, for packing a file without them: `plain`
/// receives copies with no vertex mirrored and `without` points at them (null where `graphs`
/// is). Returns the bytes the mirror maps take (the derived records, encodePredictionGraph(g,
/// true), of the graphs with a mirrored vertex). The writer packs without them as well, and
/// keeps the smaller file, where mirrorMapsWorthTrying; the rate choice of quantizeDeltas
/// counts its candidates the same way.
uint64_t withoutMirrorMaps(const std::vector<const PredictionGraph*>& graphs, std::vector<PredictionGraph>& plain,
                           std::vector<const PredictionGraph*>& without);
/// True where mirror maps of `mirror_bytes` take more than 1/32 of a packing of `bytes`.
inline bool mirrorMapsWorthTrying(uint64_t mirror_bytes, uint64_t bytes) { return mirror_bytes * 32 > bytes; }
/// Decodes a graph record of a base of `vertex_count` vertices; kInvalidInput when malformed.
/// `mirror_only`: a derived graph's record; the result has the mirror map and no neighbours.
Result<PredictionGraph> decodePredictionGraph(ByteSpan record, uint32_t vertex_count, bool mirror_only = false);

/// Decodes packed payloads into `set`, whose channel descriptors (semantic, storage, components,
/// step, error bound) and base fingerprints are already filled and whose channels have
/// `indices`/`values`/`quantized` empty. `entry_counts` gives each channel's stored entry
/// count, in the same order as `payloads`. Fails with kInvalidInput on any inconsistency.
Status decodePackedChannels(TargetSet& set, const std::vector<ByteSpan>& payloads,
                            const std::vector<uint32_t>& entry_counts);
/// The same for a file of payload rules `version` (PackedVersion::k2 and later: predictors 4..7
/// allowed; k4 and later: also the parity bit; k6 and k7: also the graph-context bit; k7: also
/// the shared-table bit) whose base b has the prediction graph `graphs[b]` (null or missing:
/// none). `shared_tables`: a format 7.0 file's TABS section body (kInvalidInput when malformed).
Status decodePackedChannels(TargetSet& set, const std::vector<ByteSpan>& payloads,
                            const std::vector<uint32_t>& entry_counts,
                            const std::vector<const PredictionGraph*>& graphs, PackedVersion version,
                            ByteSpan shared_tables = {});

}  // namespace morphpack
