// The native target file: header, section table, BASE, TGTS and CHAN sections.
// docs/format.md is the normative description; keep the two in step.
#include "morphpack/formats/target_file.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "morphpack/block_codec.h"
#include "morphpack/codec.h"
#include "morphpack/prediction_graph.h"
#include "morphpack/runtime.h"

namespace morphpack {

namespace {

constexpr char kMagic[4] = {'M', 'R', 'P', 'H'};
constexpr size_t kHeaderSize = 32;
constexpr size_t kSectionEntrySize = 24;
constexpr uint32_t kMaxSections = 1u << 24;

uint32_t fourcc(const char* s) {
  return uint32_t(uint8_t(s[0])) | uint32_t(uint8_t(s[1])) << 8 | uint32_t(uint8_t(s[2])) << 16 |
         uint32_t(uint8_t(s[3])) << 24;
}
std::string fourccString(uint32_t v) {
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) {
    char c = static_cast<char>((v >> (8 * i)) & 0xff);
    s[i] = (c >= 0x20 && c < 0x7f) ? c : '?';
  }
  return s;
}

const uint32_t kBase = fourcc("BASE");
const uint32_t kTgts = fourcc("TGTS");
const uint32_t kChan = fourcc("CHAN");
const uint32_t kGrph = fourcc("GRPH");
const uint32_t kTabs = fourcc("TABS");
constexpr uint16_t kVersion2Major = 2;
constexpr uint16_t kVersion4Major = kFormatVersion4Major;
constexpr uint16_t kVersion5Major = rt::kFormatMajor5;
constexpr uint16_t kVersion6Major = rt::kFormatMajor6;
constexpr uint16_t kVersion7Major = rt::kFormatMajor7;
constexpr uint16_t kVersion8Major = rt::kFormatMajor8;
constexpr uint16_t kVersion9Major = rt::kFormatMajor9;
constexpr uint16_t kVersion10Major = rt::kFormatMajor10;
constexpr uint16_t kVersion11Major = rt::kFormatMajor11;

// ---- little-endian writer ----
struct Writer {
  std::vector<uint8_t> b;
  void u8(uint8_t v) { b.push_back(v); }
  void u16(uint16_t v) { u8(uint8_t(v)); u8(uint8_t(v >> 8)); }
  void u32(uint32_t v) { for (int i = 0; i < 4; ++i) u8(uint8_t(v >> (8 * i))); }
  void u64(uint64_t v) { for (int i = 0; i < 8; ++i) u8(uint8_t(v >> (8 * i))); }
  void f32(float f) { uint32_t v; std::memcpy(&v, &f, 4); u32(v); }
  void f64(double f) { uint64_t v; std::memcpy(&v, &f, 8); u64(v); }
  void str(const std::string& s) { u32(uint32_t(s.size())); b.insert(b.end(), s.begin(), s.end()); }
};

// ---- bounds-checked little-endian reader ----
struct Reader {
  const uint8_t* p;
  size_t n;
  size_t pos = 0;
  bool failed = false;
  Reader(const uint8_t* data, size_t size) : p(data), n(size) {}
  bool need(size_t k) {
    if (failed || n - pos < k) { failed = true; return false; }
    return true;
  }
  uint8_t u8() { if (!need(1)) return 0; return p[pos++]; }
  uint16_t u16() { if (!need(2)) return 0; uint16_t v = uint16_t(p[pos] | p[pos + 1] << 8); pos += 2; return v; }
  uint32_t u32() {
    if (!need(4)) return 0;
    uint32_t v = uint32_t(p[pos]) | uint32_t(p[pos + 1]) << 8 | uint32_t(p[pos + 2]) << 16 |
                 uint32_t(p[pos + 3]) << 24;
    pos += 4;
    return v;
  }
  uint64_t u64() { uint64_t lo = u32(); uint64_t hi = u32(); return lo | hi << 32; }
  float f32() { uint32_t v = u32(); float f; std::memcpy(&f, &v, 4); return f; }
  double f64() { uint64_t v = u64(); double f; std::memcpy(&f, &v, 8); return f; }
  bool str(std::string& s) {
    uint32_t len = u32();
    if (len > rt::kMaxStringBytes || !need(len)) { failed = true; return false; }
    s.assign(reinterpret_cast<const char*>(p + pos), len);
    pos += len;
    return true;
  }
  size_t remaining() const { return n - pos; }
};

/// Tables for CRC-32 eight bytes at a time ("slicing by 8"): t[0] is the bytewise table,
/// t[k][i] the CRC of byte i followed by k zero bytes.
const std::array<std::array<uint32_t, 256>, 8>& crcTables() {
  static const std::array<std::array<uint32_t, 256>, 8> tables = [] {
    std::array<std::array<uint32_t, 256>, 8> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[0][i] = c;
    }
    for (int k = 1; k < 8; ++k)
      for (uint32_t i = 0; i < 256; ++i) t[k][i] = (t[k - 1][i] >> 8) ^ t[0][t[k - 1][i] & 0xff];
    return t;
  }();
  return tables;
}

constexpr bool kLittleEndianHost =
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    true;
#else
    false;
#endif

/// Appends n 32-bit words (uint32, int32 or float bits) little-endian: one copy on a
/// little-endian host.
template <typename T>
void putWords(Writer& w, const std::vector<T>& v) {
  static_assert(sizeof(T) == 4, "32-bit words only");
  if (kLittleEndianHost) {
    size_t at = w.b.size();
    w.b.resize(at + 4 * v.size());
    if (!v.empty()) std::memcpy(w.b.data() + at, v.data(), 4 * v.size());
  } else {
    for (const T& x : v) {
      uint32_t u;
      std::memcpy(&u, &x, 4);
      w.u32(u);
    }
  }
}

/// Reads v.size() 32-bit little-endian words into v (the caller checked that they are there).
template <typename T>
void getWords(Reader& r, std::vector<T>& v) {
  static_assert(sizeof(T) == 4, "32-bit words only");
  if (kLittleEndianHost && r.remaining() >= 4 * v.size()) {
    if (!v.empty()) std::memcpy(v.data(), r.p + r.pos, 4 * v.size());
    r.pos += 4 * v.size();
  } else {
    for (T& x : v) {
      uint32_t u = r.u32();
      std::memcpy(&x, &u, 4);
    }
  }
}

void putRawChannel(Writer& w, const Channel& c) {
  w.b.reserve(w.b.size() + 4 * (c.indices.size() + c.quantized.size() + c.values.size()));
  putWords(w, c.indices);
  if (c.storage == Storage::kSparseQuantized)
    putWords(w, c.quantized);
  else
    putWords(w, c.values);
}

Status readRawChannel(const ByteSpan& s, Channel& c, size_t entries, uint32_t vertex_count) {
  bool dense = c.storage == Storage::kDenseFloat;
  if (dense && entries != vertex_count)
    return invalidInput("dense channel has " + std::to_string(entries) +
                        " entries but the base has " + std::to_string(vertex_count) + " vertices");
  uint64_t want = (dense ? 0 : uint64_t(entries) * 4) + uint64_t(entries) * c.components * 4;
  if (s.size != want)
    return invalidInput("payload has " + std::to_string(s.size) + " bytes, its entry count needs " +
                        std::to_string(want));
  Reader r(s.data, s.size);
  if (!dense) {
    c.indices.resize(entries);
    getWords(r, c.indices);
  }
  if (c.storage == Storage::kSparseQuantized) {
    c.quantized.resize(entries * c.components);
    getWords(r, c.quantized);
  } else {
    c.values.resize(entries * c.components);
    getWords(r, c.values);
  }
  return Status::ok();
}

}  // namespace

uint32_t crc32(const void* data, size_t size, uint32_t crc) {
  const auto& t = crcTables();
  const auto* p = static_cast<const uint8_t*>(data);
  crc = ~crc;
  for (; size >= 8; size -= 8, p += 8) {
    uint32_t lo = crc ^ (uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 |
                         uint32_t(p[3]) << 24);
    uint32_t hi = uint32_t(p[4]) | uint32_t(p[5]) << 8 | uint32_t(p[6]) << 16 | uint32_t(p[7]) << 24;
    crc = t[7][lo & 0xff] ^ t[6][(lo >> 8) & 0xff] ^ t[5][(lo >> 16) & 0xff] ^ t[4][lo >> 24] ^
          t[3][hi & 0xff] ^ t[2][(hi >> 8) & 0xff] ^ t[1][(hi >> 16) & 0xff] ^ t[0][hi >> 24];
  }
  for (; size > 0; --size, ++p) crc = t[0][(crc ^ *p) & 0xff] ^ (crc >> 8);
  return ~crc;
}

namespace {
/// The caller's payloads (WriteOptions::encoded), one per channel of `set`.
Status copyEncoded(const TargetSet& set, const EncodedChannels& encoded, std::vector<std::vector<uint8_t>>& payloads,
                   std::vector<uint64_t>* without_graph) {
  size_t channels = 0;
  for (const Target& t : set.targets) channels += t.channels.size();
  if (encoded.payloads.size() != channels || (without_graph && encoded.bytes_without_graph.size() != channels))
    return internalError("pack: " + std::to_string(encoded.payloads.size()) + " payloads encoded for " +
                         std::to_string(channels) + " channels");
  payloads = encoded.payloads;
  if (without_graph) *without_graph = encoded.bytes_without_graph;
  return Status::ok();
}

/// The name of the file with prediction graphs that the writer reports, by what it uses.
std::string versionWithGraph(bool two, bool shared, bool contexts, bool derive, bool parity) {
  const std::string derived = derive ? ", derived prediction graph)" : ")";
  if (two)
    return std::string("format 8.0 (two-reference predictor") + (shared ? ", shared tables" : "") +
           (contexts ? ", graph contexts" : "") + derived;
  if (shared) return std::string("format 7.0 (shared tables") + (contexts ? ", graph contexts" : "") + derived;
  if (contexts) return "format 6.0 (graph contexts" + derived;
  if (derive) return "format 5.0 (derived prediction graph)";
  return parity ? "format 4.0 with the prediction graph" : "format 2.0";
}

/// writeTargetFile; with `consume` (== &set), each channel's arrays are released once
/// serialized, so the set and the file's bytes are never both held whole.
Result<std::vector<uint8_t>> writeTargetFileImpl(const TargetSet& set, const WriteOptions& options,
                                                 TargetSet* consume) {
  MORPHPACK_RETURN_IF_ERROR(validateTargetSet(set));
  for (const BaseFingerprint& b : set.bases)
    if (b.vertex_count > kMaxVertexCount)
      return unsupported("base has " + std::to_string(b.vertex_count) +
                         " vertices, more than the format's limit of " +
                         std::to_string(kMaxVertexCount));
  // Prediction bases: one graph per base of the set that some mesh matches.
  std::vector<PredictionGraph> graphs;
  std::vector<uint32_t> graph_bases;
  const bool version3 = options.layout == PackedLayout::kBlock;
  if (version3 && !options.packed) return usageError("the block layout needs the packed layout");
  if (version3 && !options.prediction_bases.empty())
    return usageError("the block layout stores no prediction graph (prediction bases given)");
  if (!options.prediction_bases.empty()) {
    if (!options.packed) return usageError("prediction bases need the packed layout");
    std::vector<int64_t> mesh_of(set.bases.size(), -1);
    for (size_t m = 0; m < options.prediction_bases.size(); ++m) {
      const Mesh* mesh = options.prediction_bases[m];
      if (!mesh) return usageError("prediction base " + std::to_string(m) + " is null");
      const BaseFingerprint fp = fingerprintMesh(*mesh);
      bool found = false;
      for (size_t b = 0; b < set.bases.size(); ++b)
        if (set.bases[b].sameGeometry(fp)) {
          found = true;
          if (mesh_of[b] < 0) mesh_of[b] = int64_t(m);
        }
      if (!found)
        return invalidInput("prediction base " + std::to_string(m) + " (" + std::to_string(fp.vertex_count) +
                            " vertices) matches no base of the targets (vertex count, position and topology hash)");
    }
    for (size_t b = 0; b < set.bases.size(); ++b) {
      if (mesh_of[b] < 0) continue;
      const size_t m = size_t(mesh_of[b]);
      if (m < options.prediction_graphs.size() && options.prediction_graphs[m]) {  // built by the caller
        const PredictionGraph& g = *options.prediction_graphs[m];
        if (g.vertex_count != set.bases[b].vertex_count)
          return usageError("prediction graph " + std::to_string(m) + " is not the graph of its base");
        MORPHPACK_RETURN_IF_ERROR(validatePredictionGraph(g));
        graphs.push_back(g);
        graph_bases.push_back(uint32_t(b));
        continue;
      }
      MORPHPACK_ASSIGN_OR_RETURN(PredictionGraph g, buildPredictionGraph(*options.prediction_bases[m]));
      graphs.push_back(std::move(g));
      graph_bases.push_back(uint32_t(b));
    }
  }
  // A GRPH section: format 2.0, or 4.0 with graphs when a payload uses the parity bit.
  const bool with_graph = !graph_bases.empty();
  // Format 5.0: every graph record is a kind byte and, for derived graphs, the mirror map only.
  const bool derive = with_graph && options.derive_graphs;
  std::vector<std::pair<uint32_t, std::vector<uint8_t>>> sections;

  Writer base;
  base.u32(uint32_t(set.bases.size()));
  for (const BaseFingerprint& b : set.bases) {
    base.str(b.name);
    base.u32(b.mesh_index);
    base.u32(b.primitive_index);
    base.u32(b.vertex_count);
    base.u64(b.position_hash);
    base.u64(b.topology_hash);
    for (float f : b.bbox_min) base.f32(f);
    for (float f : b.bbox_max) base.f32(f);
  }
  sections.emplace_back(kBase, std::move(base.b));

  // TGTS; each channel's payload section is patched in once the first one is known (format
  // 7.0 puts TABS before the payloads).
  Writer tg;
  std::vector<size_t> section_fields;
  tg.u32(uint32_t(set.targets.size()));
  for (const Target& t : set.targets) {
    tg.str(t.name);
    tg.u32(t.base);
    tg.u32(uint32_t(t.channels.size()));
    for (const Channel& c : t.channels) {
      tg.u8(uint8_t(c.semantic));
      tg.u8(uint8_t(c.storage));
      tg.u8(uint8_t(c.components));
      tg.u8(0);
      tg.u32(c.set);
      tg.str(c.name);
      tg.u32(uint32_t(c.entryCount(set.bases[t.base].vertex_count)));
      tg.f32(c.storage == Storage::kSparseQuantized ? c.step : 0.0f);
      tg.f64(c.error_bound);
      section_fields.push_back(tg.b.size());
      tg.u32(0);
    }
  }
  auto targetsSection = [&](uint32_t section) {
    for (size_t at : section_fields) {
      for (int b = 0; b < 4; ++b) tg.b[at + size_t(b)] = uint8_t(section >> (8 * b));
      ++section;
    }
    return std::move(tg.b);
  };
  std::vector<std::vector<uint8_t>> payloads;
  std::vector<uint8_t> tabs;  // format 7.0: the TABS section body
  Writer grph;
  std::vector<uint8_t> v1_file;  // the file without graphs, when the estimate leaves the choice in doubt
  bool parity = false;           // a payload uses the parity bit: format 4.0
  auto anyParity = [&] {
    return std::any_of(payloads.begin(), payloads.end(), [](const std::vector<uint8_t>& p) { return payloadUsesParity(p); });
  };
  bool contexts = false;  // a payload uses the graph-context bit: format 6.0
  bool shared = false;    // a payload uses the shared-table bit: format 7.0
  bool two = false;       // a payload uses predictor 8: format 8.0
  size_t plain = 0;       // payloads with the plain-coding bit: format 9.0 when not 0
  bool compact = false;   // the entropy-coded payloads in the compact framing: format 10.0
  bool short_plain = false;  // and the plain payloads in the short form: format 11.0
  std::vector<const PredictionGraph*> by_base(set.bases.size(), nullptr);
  // Format 10.0: the entropy-coded payloads (and TABS) in the compact framing, where that makes
  // them smaller (it almost always does; a float channel's tables of many symbols can take a
  // few bits more). `v9_bytes` receives the payloads' and TABS's bytes before, and
  // `v9_payload_bytes` the payloads', which the writer's other choices go by, as in 9.0.
  uint64_t v9_bytes = 0, v9_payload_bytes = 0;
  auto compactWhereSmaller = [&]() -> Status {
    v9_payload_bytes = 0;
    for (const std::vector<uint8_t>& p : payloads) v9_payload_bytes += p.size();
    v9_bytes = v9_payload_bytes + tabs.size();
    compact = short_plain = false;
    if (!options.compact_framing) return Status::ok();
    const bool entropy_coded = !std::all_of(payloads.begin(), payloads.end(),
                                            [](const std::vector<uint8_t>& p) { return payloadUsesPlainCoding(p); });
    const bool shorten = options.short_plain && plain > 0;
    if (!entropy_coded && !shorten) return Status::ok();
    std::vector<std::vector<uint8_t>> framed = payloads;
    std::vector<uint8_t> framed_tabs = tabs;
    if (entropy_coded) {
      MORPHPACK_ASSIGN_OR_RETURN(size_t rewritten, compactPayloads(set, by_base, framed_tabs, framed, options.threads));
      (void)rewritten;
    }
    auto bytesOf = [&] {
      uint64_t n = framed_tabs.size();
      for (const std::vector<uint8_t>& p : framed) n += p.size();
      return n;
    };
    const uint64_t bytes10 = bytesOf();
    // Format 11.0: the plain payloads in the short form as well, where one gets shorter (none
    // gets longer). The entropy-coded ones are then in the compact framing, smaller or not.
    if (shorten && shortenPlainPayloads(set, framed) > 0 && bytesOf() < v9_bytes) {
      payloads = std::move(framed);
      tabs = std::move(framed_tabs);
      compact = short_plain = true;
      return Status::ok();
    }
    if (!entropy_coded || bytes10 >= v9_bytes) return Status::ok();
    for (size_t k = 0; k < framed.size(); ++k)  // plain payloads back in the 9.0 form
      if (payloadUsesPlainCoding(framed[k])) framed[k] = payloads[k];
    payloads = std::move(framed);
    tabs = std::move(framed_tabs);
    compact = true;
    return Status::ok();
  };
  // Format 9.0: a channel whose plain payload is smaller than its entropy-coded one (tiny
  // channels: no tables, no rANS states) takes the plain payload. It reads no other channel,
  // and the channels that read it see the same integers.
  auto plainWhereSmaller = [&](std::vector<uint64_t>* without_graph) {
    if (options.plain_payloads) plain = usePlainPayloadsWhereSmaller(set, payloads, without_graph);
  };
  auto plainName = [&](const std::string& name) {
    const std::string n = plain ? "format 9.0 (" + std::to_string(plain) + " plain payload" + (plain == 1 ? "" : "s") +
                                      "; otherwise " + name + ")"
                                : name;
    return short_plain ? "format 11.0 (" + n + " in the compact framing, plain payloads short)"
           : compact   ? "format 10.0 (" + n + " in the compact framing)"
                       : n;
  };
  if (with_graph) {
    for (size_t g = 0; g < graphs.size(); ++g) by_base[graph_bases[g]] = &graphs[g];
    std::vector<uint64_t> without_graph;
    if (options.encoded) {
      MORPHPACK_RETURN_IF_ERROR(copyEncoded(set, *options.encoded, payloads, &without_graph));
      tabs = options.encoded->shared_tables;
    } else {
      MORPHPACK_ASSIGN_OR_RETURN(payloads, encodePackedChannels(set, options.threads, by_base, &without_graph,
                                                                options.graph_contexts,
                                                                options.shared_tables ? &tabs : nullptr,
                                                                options.two_references, nullptr, options.progress));
    }
    contexts = std::any_of(payloads.begin(), payloads.end(),
                           [](const std::vector<uint8_t>& p) { return payloadUsesGraphContexts(p); });
    if (contexts && !options.graph_contexts)
      return usageError("pack: the encoded payloads use graph contexts, the write options do not allow them");
    if (std::any_of(payloads.begin(), payloads.end(),
                    [](const std::vector<uint8_t>& p) { return payloadUsesTwoReferences(p); }) &&
        !options.two_references)
      return usageError("pack: the encoded payloads use two references, the write options do not allow them");
    shared = !tabs.empty();
    if (shared && !options.shared_tables)
      return usageError("pack: the encoded payloads use shared tables, the write options do not allow them");
    if (std::any_of(payloads.begin(), payloads.end(),
                    [](const std::vector<uint8_t>& p) { return payloadUsesSharedTables(p); }) != shared)
      return internalError("pack: the payloads and the shared tables disagree");
    two = std::any_of(payloads.begin(), payloads.end(),
                      [](const std::vector<uint8_t>& p) { return payloadUsesTwoReferences(p); });
    plainWhereSmaller(&without_graph);
    MORPHPACK_RETURN_IF_ERROR(compactWhereSmaller());
    // Formats 5.0 to 10.0: every graph record starts with its kind byte.
    const bool kinds = derive || contexts || shared || two || plain || compact;
    grph.u32(uint32_t(graphs.size()));
    for (size_t g = 0; g < graphs.size(); ++g) {
      std::vector<uint8_t> record = encodePredictionGraph(graphs[g], derive);
      grph.u32(graph_bases[g]);
      grph.u32(uint32_t(record.size() + (kinds ? 1 : 0)));
      if (kinds) grph.u8(derive ? rt::kGraphDerived : rt::kGraphStored);
      grph.b.insert(grph.b.end(), record.begin(), record.end());
    }
    // The parity rule reads the channel's integers alone: the file without graphs uses the
    // parity bit exactly when this one does, so the choice is 4.0 with or without graphs then.
    parity = anyParity();
    const std::string with_name = plainName(versionWithGraph(two, shared, contexts, derive, parity));
    const uint16_t with_major = short_plain ? kVersion11Major : compact ? kVersion10Major : plain ? kVersion9Major : two ? kVersion8Major : shared ? kVersion7Major : contexts ? kVersion6Major : derive ? kVersion5Major : parity ? kVersion4Major : kVersion2Major;
    // The 2.0 file costs the graph (section, table entry, alignment) and saves on the channels
    // that use a graph predictor, against the encoder's estimate of their best without one.
    // (By the payloads' and TABS's bytes in 9.0's framing: the estimates are of that.)
    uint64_t estimate = 0;
    for (size_t k = 0; k < payloads.size(); ++k) estimate += without_graph[k];
    const uint64_t v2_payloads = v9_payload_bytes;
    const uint64_t v2_cost = v9_bytes + grph.b.size() + kSectionEntrySize + 8 +
                             (shared ? kSectionEntrySize + 8 : 0);
    if (options.force_version2) {
      if (options.report) {
        options.report->version_major = with_major;
        options.report->reason = with_name + ": forced (--force-v2)";
      }
    } else if (v2_cost + estimate / 16 >= estimate) {
      WriteOptions v1_options = options;
      v1_options.prediction_bases.clear();
      v1_options.prediction_graphs.clear();
      v1_options.encoded = nullptr;
      v1_options.report = nullptr;
      if (options.progress)
        v1_options.progress = [&options](const char*, size_t done, size_t total) {
          options.progress("encoding (without the graph)", done, total);
        };
      MORPHPACK_ASSIGN_OR_RETURN(v1_file, writeTargetFileImpl(set, v1_options, nullptr));
    } else if (options.report) {
      options.report->version_major = with_major;
      options.report->reason = with_name + ": the prediction graph (" + std::to_string(grph.b.size()) +
                               " bytes) saves an estimated " + std::to_string(estimate - v2_payloads) +
                               " bytes on the channels, more than 1/16 of the estimated " +
                               (parity ? "payloads without it" : "1.0 payloads") + " (" +
                               std::to_string(estimate) + " bytes)";
    }
  } else if (version3) {
    // Format 3.0: quantized channels in the block layout, float channels plain.
    for (const Target& t : set.targets)
      for (const Channel& c : t.channels) {
        if (c.storage == Storage::kSparseQuantized) {
          MORPHPACK_ASSIGN_OR_RETURN(std::vector<uint8_t> p, encodeBlockChannel(c));
          payloads.push_back(std::move(p));
        } else {
          Writer w;
          putRawChannel(w, c);
          payloads.push_back(std::move(w.b));
        }
      }
  } else if (options.packed) {
    // Format 9.0 (GRPH optional): the file without graphs may share tables too. The writer
    // encodes the channels with shared tables as well (`with`, and the TABS body `t`; one
    // encoding gives both, unless the channels come encoded), gives them plain payloads where
    // smaller as well, and keeps the result with its TABS section where the whole is smaller.
    const bool try_tabs = options.shared_tables && options.plain_payloads;
    std::vector<std::vector<uint8_t>> with;
    std::vector<uint8_t> t;
    if (options.encoded) {
      const EncodedChannels& e = *options.encoded;
      MORPHPACK_RETURN_IF_ERROR(copyEncoded(set, e, payloads, nullptr));
      if (!e.shared_tables.empty()) {
        if (!e.tables_without_graph || e.unshared.size() != payloads.size())
          return internalError("pack: the encoded payloads share tables, but not as a file without graphs");
        if (!try_tabs)
          return usageError("pack: the encoded payloads share tables without a graph, the write options do not "
                            "allow them");
        with = std::move(payloads);
        payloads = e.unshared;
        t = e.shared_tables;
      } else if (try_tabs && !e.tables_without_graph) {
        MORPHPACK_ASSIGN_OR_RETURN(with, encodePackedChannels(set, options.threads, {}, nullptr, false, &t, false,
                                                              nullptr, options.progress));
      }
    } else if (try_tabs) {
      MORPHPACK_ASSIGN_OR_RETURN(with, encodePackedChannels(set, options.threads, {}, nullptr, false, &t, false,
                                                            &payloads, options.progress));
    } else {
      MORPHPACK_ASSIGN_OR_RETURN(payloads, encodePackedChannels(set, options.threads, {}, nullptr, false, nullptr,
                                                                false, nullptr, options.progress));
    }
    plainWhereSmaller(nullptr);
    if (!t.empty()) {
      const size_t plain_own = plain;
      payloads.swap(with);
      plainWhereSmaller(nullptr);
      if (sharedTablesPayWithoutGraph(with, payloads, t.size())) {
        tabs = std::move(t);
        shared = true;
      } else {
        payloads.swap(with);
        plain = plain_own;
      }
    }
    parity = anyParity();
    MORPHPACK_RETURN_IF_ERROR(compactWhereSmaller());
  } else {
    for (size_t ti = 0; ti < set.targets.size(); ++ti)
      for (size_t ci = 0; ci < set.targets[ti].channels.size(); ++ci) {
        Writer w;
        putRawChannel(w, set.targets[ti].channels[ci]);
        payloads.push_back(std::move(w.b));
        if (consume) {  // serialized: its arrays are no longer needed (peak memory)
          Channel& c = consume->targets[ti].channels[ci];
          std::vector<uint32_t>().swap(c.indices);
          std::vector<float>().swap(c.values);
          std::vector<int32_t>().swap(c.quantized);
        }
      }
  }

  const size_t shared_payloads = size_t(std::count_if(
      payloads.begin(), payloads.end(), [](const std::vector<uint8_t>& p) { return payloadUsesSharedTables(p); }));
  sections.emplace_back(kTgts, targetsSection((with_graph ? 3 : 2) + (shared ? 1 : 0)));
  if (with_graph) sections.emplace_back(kGrph, std::move(grph.b));
  if (shared) sections.emplace_back(kTabs, std::move(tabs));
  const size_t payloads_written = payloads.size();
  for (auto& p : payloads) sections.emplace_back(kChan, std::move(p));

  // Lay out: header, table, then payloads at 8-byte aligned offsets with zero padding.
  size_t table_end = kHeaderSize + kSectionEntrySize * sections.size();
  std::vector<uint64_t> offsets;
  uint64_t off = (table_end + 7) & ~uint64_t(7);
  for (auto& s : sections) {
    offsets.push_back(off);
    off = (off + s.second.size() + 7) & ~uint64_t(7);
  }
  uint64_t file_size = sections.empty() ? table_end : offsets.back() + sections.back().second.size();

  Writer out;
  out.b.reserve(file_size);
  out.b.insert(out.b.end(), kMagic, kMagic + 4);
  const bool tabs_without_graph = shared && !with_graph;  // only 9.0 has TABS without GRPH
  const uint16_t major = version3 ? kFormatVersion3Major
                         : short_plain ? kVersion11Major
                         : compact ? kVersion10Major
                         : plain || tabs_without_graph ? kVersion9Major
                         : two      ? kVersion8Major
                         : shared   ? kVersion7Major
                         : contexts ? kVersion6Major
                         : derive  ? kVersion5Major
                         : parity  ? kVersion4Major
                         : with_graph ? kVersion2Major
                                      : kFormatVersionMajor;
  out.u16(major);
  out.u16(major == kFormatVersionMajor ? kFormatVersionMinor : 0);
  out.u32(options.packed ? kFlagPacked : 0);
  out.u32(uint32_t(sections.size()));
  out.u64(file_size);
  out.u32(0);  // table crc, patched below
  out.u32(0);  // reserved
  for (size_t i = 0; i < sections.size(); ++i) {
    out.u32(sections[i].first);
    out.u32(crc32(sections[i].second.data(), sections[i].second.size()));
    out.u64(offsets[i]);
    out.u64(sections[i].second.size());
  }
  for (size_t i = 0; i < sections.size(); ++i) {
    out.b.resize(offsets[i], 0);
    out.b.insert(out.b.end(), sections[i].second.begin(), sections[i].second.end());
    std::vector<uint8_t>().swap(sections[i].second);  // copied: release it (peak memory)
  }
  uint32_t tcrc = crc32(out.b.data(), 24);
  tcrc = crc32(out.b.data() + kHeaderSize, kSectionEntrySize * sections.size(), tcrc);
  for (int i = 0; i < 4; ++i) out.b[24 + i] = uint8_t(tcrc >> (8 * i));
  if (!v1_file.empty()) {  // in doubt: the smaller file, the one without graphs on a tie
    const bool keep2 = out.b.size() < v1_file.size();
    if (options.report) {
      // The file without graphs chose its own version (4.0 with the parity bit, 9.0 with plain payloads).
      const uint16_t v1_major = uint16_t(v1_file[4] | v1_file[5] << 8);
      options.report->version_major = !keep2 ? v1_major : major;
      const std::string v1_name = v1_major == kVersion11Major  ? "format 11.0 without a prediction graph"
                                  : v1_major == kVersion10Major ? "format 10.0 without a prediction graph"
                                  : v1_major == kVersion9Major ? "format 9.0 without a prediction graph"
                                  : v1_major == kVersion4Major ? "format 4.0 without a prediction graph"
                                                               : "format 1.0";
      if (contexts || shared || two || plain || compact)
        options.report->reason = (keep2 ? plainName(versionWithGraph(two, shared, contexts, derive, parity)) : v1_name) +
                                 ": the file with the " + (derive ? "derived " : "") + "graph (" + std::to_string(out.b.size()) + " bytes, graph included) is " +
                                 (keep2 ? "smaller than" : "not smaller than") + " the file without (" +
                                 std::to_string(v1_file.size()) + " bytes)";
      else if (derive)
        options.report->reason = std::string(keep2 ? "format 5.0 (derived prediction graph)" : v1_name) +
                                 ": the file with the derived graph (" + std::to_string(out.b.size()) + " bytes, mirror map included) is " +
                                 (keep2 ? "smaller than" : "not smaller than") + " the file without (" +
                                 std::to_string(v1_file.size()) + " bytes)";
      else if (parity)
        options.report->reason = std::string(keep2 ? "format 4.0 with the prediction graph" : v1_name) +
                                 ": the file with the graph (" + std::to_string(out.b.size()) + " bytes, graph included) is " +
                                 (keep2 ? "smaller than" : "not smaller than") + " the file without (" +
                                 std::to_string(v1_file.size()) + " bytes)";
      else
        options.report->reason = std::string(keep2 ? "format 2.0" : v1_name) + ": the 2.0 file (" +
                                 std::to_string(out.b.size()) + " bytes, prediction graph included) is " +
                                 (keep2 ? "smaller than" : "not smaller than") + " the 1.0 file (" +
                                 std::to_string(v1_file.size()) + " bytes)";
    }
    if (!keep2) return v1_file;
  }
  if (options.report && options.report->version_major == 0) {
    options.report->version_major = major;
    if ((plain || tabs_without_graph || compact) && options.report->reason.empty()) {
      std::string what;
      if (plain)
        what = std::to_string(plain) + " channel" + (plain == 1 ? "" : "s") +
               " smaller as plain payloads (no tables, no entropy-coded stream)";
      if (tabs_without_graph)
        what += (plain ? "; " : "") + std::to_string(shared_payloads) + " channel" +
                (shared_payloads == 1 ? "" : "s") + " taking shared tables without a prediction graph";
      if (compact && (!short_plain || plain < payloads_written))
        what += std::string(plain || tabs_without_graph ? "; " : "") + "the entropy-coded channels in the compact framing";
      if (short_plain) what += std::string(what.empty() ? "" : "; ") + "the plain payloads in the short form";
      options.report->reason = std::string(short_plain ? "format 11.0: " : compact ? "format 10.0: " : "format 9.0: ") + what;
    }
  }
  return std::move(out.b);
}
}  // namespace

namespace {
// With prediction bases: the file as asked and, where the mirror maps take a noticeable share
// of it (their records more than 1/32 of the file), the same without mirror maps (the
// neighbour predictors still apply; those of the mirror and the twin do not): the smaller, the
// first on a tie. Each base's graph is built once for both.
Result<std::vector<uint8_t>> writeChoosingMirrors(const TargetSet& set, const WriteOptions& options) {
  const size_t n = options.prediction_bases.size();
  if (n == 0 || !options.packed || options.force_version2 || options.layout == PackedLayout::kBlock)
    return writeTargetFileImpl(set, options, nullptr);
  std::vector<PredictionGraph> built(n);
  std::vector<const PredictionGraph*> with(n, nullptr);
  for (size_t m = 0; m < n; ++m) {
    if (m < options.prediction_graphs.size() && options.prediction_graphs[m]) {
      with[m] = options.prediction_graphs[m];
    } else if (options.prediction_bases[m]) {
      MORPHPACK_ASSIGN_OR_RETURN(built[m], buildPredictionGraph(*options.prediction_bases[m]));
      with[m] = &built[m];
    }
  }
  WriteOptions a = options;
  a.prediction_graphs = with;
  MORPHPACK_ASSIGN_OR_RETURN(std::vector<uint8_t> file_a, writeTargetFileImpl(set, a, nullptr));
  std::vector<PredictionGraph> plain;
  std::vector<const PredictionGraph*> without;
  if (!mirrorMapsWorthTrying(withoutMirrorMaps(with, plain, without), file_a.size())) return file_a;
  WriteOptions b = options;
  b.prediction_graphs = without;
  b.encoded = nullptr;
  WriteReport report_b;
  b.report = options.report ? &report_b : nullptr;
  if (options.progress)  // "encoding" and "encoding (without the graph)" of this second file
    b.progress = [&options](const char* what, size_t done, size_t total) {
      const std::string step = std::string(what) + " (graph without its mirror map)";
      options.progress(std::strcmp(what, "encoding") == 0 ? step.c_str() : what, done, total);
    };
  MORPHPACK_ASSIGN_OR_RETURN(std::vector<uint8_t> file_b, writeTargetFileImpl(set, b, nullptr));
  if (file_b.size() >= file_a.size()) return file_a;
  if (options.report) {
    *options.report = report_b;
    options.report->reason += "; without the mirror map (" + std::to_string(file_a.size()) + " bytes with it)";
  }
  return file_b;
}
}  // namespace

Result<std::vector<uint8_t>> writeTargetFile(const TargetSet& set, const WriteOptions& options) {
  return writeChoosingMirrors(set, options);
}

Result<std::vector<uint8_t>> writeTargetFile(TargetSet&& set, const WriteOptions& options) {
  if (options.packed) return writeChoosingMirrors(set, options);
  return writeTargetFileImpl(set, options, &set);
}

Result<TargetSet> readTargetFile(const uint8_t* data, size_t size, TargetFileInfo* info_out) {
  return readTargetFile(data, size, info_out, ReadOptions{});
}

Result<TargetSet> readTargetFile(const uint8_t* data, size_t size, TargetFileInfo* info_out, const ReadOptions& read_options) {
  if (size < kHeaderSize) {
    if (size >= 4 && std::memcmp(data, kMagic, 4) != 0) return invalidInput("not a morphpack target file (bad magic)");
    return invalidInput("truncated: " + std::to_string(size) + " bytes is shorter than the header");
  }
  if (std::memcmp(data, kMagic, 4) != 0) return invalidInput("not a morphpack target file (bad magic)");
  Reader h(data, size);
  h.pos = 4;
  TargetFileInfo info;
  info.version_major = h.u16();
  info.version_minor = h.u16();
  info.flags = h.u32();
  uint32_t section_count = h.u32();
  uint64_t file_size = h.u64();
  uint32_t table_crc = h.u32();
  uint32_t reserved = h.u32();
  if (info.version_major != kFormatVersionMajor && info.version_major != kVersion2Major &&
      info.version_major != kFormatVersion3Major && info.version_major != kVersion4Major &&
      info.version_major != kVersion5Major && info.version_major != kVersion6Major &&
      info.version_major != kVersion7Major && info.version_major != kVersion8Major &&
      info.version_major != kVersion9Major && info.version_major != kVersion10Major &&
      info.version_major != kVersion11Major)
    return unsupported("format version " + std::to_string(info.version_major) + "." +
                       std::to_string(info.version_minor) + " is not supported (this reader reads " +
                       std::to_string(kFormatVersionMajor) + ".x, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0 and 11.0 files)");
  const bool version11 = info.version_major == kVersion11Major;  // 10.0 with short plain payloads
  const bool version10 = info.version_major == kVersion10Major || version11;  // 9.0 in the compact framing
  const bool version9 = info.version_major == kVersion9Major || version10;  // 8.0 with GRPH optional and plain payloads
  const bool version8 = info.version_major == kVersion8Major || version9;  // 7.0 with TABS optional and predictor 8
  const bool version7 = info.version_major == kVersion7Major || version8;  // 6.0 with the TABS section and the shared-table bit
  const bool version6 = info.version_major == kVersion6Major || version7;  // 5.0 with the graph-context bit
  const bool version5 = info.version_major == kVersion5Major || version6;  // 4.0's payloads, GRPH with kind bytes
  const bool version2 = info.version_major == kVersion2Major || (version5 && !version9);  // GRPH required
  const bool version3 = info.version_major == kFormatVersion3Major;
  const bool version4 = info.version_major == kVersion4Major || version5;
  if (file_size != size)
    return invalidInput(file_size > size ? "truncated: header says " + std::to_string(file_size) +
                                               " bytes, file has " + std::to_string(size)
                                         : "header says " + std::to_string(file_size) +
                                               " bytes, file has " + std::to_string(size) +
                                               " (trailing data)");
  if (reserved != 0) return invalidInput("reserved header field is not zero");
  if (section_count > kMaxSections || uint64_t(section_count) * kSectionEntrySize > size - kHeaderSize)
    return invalidInput("section table of " + std::to_string(section_count) +
                        " entries does not fit in the file");
  uint32_t crc = crc32(data, 24);
  crc = crc32(data + kHeaderSize, kSectionEntrySize * size_t(section_count), crc);
  if (crc != table_crc) return invalidInput("header checksum mismatch");
  // After the checksum, so that a corrupted flag reads as corruption, not as a newer feature.
  if ((info.flags & ~kFlagPacked) != 0)
    return unsupported("unknown header flags 0x" + [&] {
      char b[16];
      std::snprintf(b, sizeof b, "%x", info.flags & ~kFlagPacked);
      return std::string(b);
    }());
  info.file_size = size;

  std::vector<ByteSpan> spans(section_count);
  std::vector<uint32_t> types(section_count);
  uint64_t prev_end = kHeaderSize + kSectionEntrySize * uint64_t(section_count);
  for (uint32_t i = 0; i < section_count; ++i) {
    types[i] = h.u32();
    uint32_t scrc = h.u32();
    uint64_t off = h.u64();
    uint64_t len = h.u64();
    std::string name = fourccString(types[i]);
    if (off < prev_end || off > size || len > size - off || (off & 7) != 0)
      return invalidInput("section " + std::to_string(i) + " ('" + name +
                          "') lies outside the file or overlaps another");
    // The padding before a section is covered by no checksum: it must be zero.
    for (uint64_t k = prev_end; k < off; ++k)
      if (data[k] != 0)
        return invalidInput("padding before section " + std::to_string(i) + " ('" + name + "') is not zero");
    prev_end = off + len;
    if (crc32(data + off, len) != scrc)
      return invalidInput("checksum mismatch in section " + std::to_string(i) + " ('" + name + "')");
    spans[i] = {data + off, size_t(len)};
    info.sections.push_back({name, off, len});
  }
  // Nor is anything after the last section.
  for (uint64_t k = prev_end; k < size; ++k)
    if (data[k] != 0) return invalidInput("bytes after the last section are not zero");
  if (section_count < 2 || types[0] != kBase || types[1] != kTgts)
    return invalidInput("the first two sections must be 'BASE' and 'TGTS'");
  // GRPH: section 2 of every 2.0 file, and of the 4.0 files that have prediction graphs.
  const bool with_graph = version2 || (version4 && section_count >= 3 && types[2] == kGrph);
  // TABS: section 3 of every 7.0 file, and of the 8.0 files that have shared tables.
  // 9.0: GRPH optional, and TABS after it (or after TGTS) when the file has shared tables.
  const uint32_t tabs_at = with_graph ? 3 : 2;
  const bool tabs = version7 && (!version8 || (section_count > tabs_at && types[tabs_at] == kTabs));
  const uint32_t first_chan = tabs_at + (tabs ? 1 : 0);
  const std::string vname = version11 ? "11.0" : version10 ? "10.0" : version9 ? "9.0" : version8 ? "8.0" : version7 ? "7.0" : version6 ? "6.0" : version5 ? "5.0" : "2.0";
  if (version2 && (section_count < 3 || types[2] != kGrph))
    return invalidInput("a format " + vname + " file must have section 2 'GRPH'");
  if (tabs && (section_count <= tabs_at || types[tabs_at] != kTabs))
    return invalidInput("a format 7.0 file must have section 3 'TABS'");
  if (version2 && !info.packed()) return invalidInput("a format " + vname + " file must be packed");
  if (version3 && !info.packed()) return invalidInput("a format 3.0 file must be packed");
  if (version4 && !info.packed())
    return invalidInput(std::string("a format ") + (version11 ? "11.0" : version10 ? "10.0" : version9 ? "9.0" : "4.0") + " file must be packed");
  for (uint32_t i = first_chan; i < section_count; ++i) {
    bool ancillary = (types[i] & 0xff) >= 'a' && (types[i] & 0xff) <= 'z';
    if (types[i] != kChan && !ancillary)
      return unsupported("unknown required section '" + fourccString(types[i]) + "'");
  }

  TargetSet set;
  {
    Reader r(spans[0].data, spans[0].size);
    uint32_t n = r.u32();
    // Each base needs at least 4+8+8+12+24 = 56 bytes.
    if (r.failed || uint64_t(n) * 56 > r.remaining()) return invalidInput("'BASE' section: base count " + std::to_string(n) + " does not fit");
    set.bases.resize(n);
    for (BaseFingerprint& b : set.bases) {
      r.str(b.name);
      if (!rt::detail::validUtf8(b.name)) return invalidInput("'BASE' section: a base name is not UTF-8");
      b.mesh_index = r.u32();
      b.primitive_index = r.u32();
      b.vertex_count = r.u32();
      b.position_hash = r.u64();
      b.topology_hash = r.u64();
      for (float& f : b.bbox_min) f = r.f32();
      for (float& f : b.bbox_max) f = r.f32();
      if (r.failed) return invalidInput("'BASE' section is truncated");
      if (b.vertex_count > kMaxVertexCount)
        return unsupported("base declares " + std::to_string(b.vertex_count) +
                           " vertices, more than the format's limit of " + std::to_string(kMaxVertexCount));
      for (int c = 0; c < 3; ++c)
        if ((!std::isfinite(b.bbox_min[c]) || !std::isfinite(b.bbox_max[c])) && b.vertex_count > 0)
          return invalidInput("'BASE' section: bounding box is not finite");
    }
    if (r.remaining() != 0) return invalidInput("'BASE' section has trailing bytes");
  }

  // GRPH (2.0, 4.0): u32 count, then per graph u32 base (increasing), u32 size and the record.
  std::vector<PredictionGraph> graphs;
  std::vector<const PredictionGraph*> graph_of(set.bases.size(), nullptr);
  if (with_graph) {
    Reader r(spans[2].data, spans[2].size);
    uint32_t n = r.u32();
    if (r.failed || n > set.bases.size() || uint64_t(n) * 8 > r.remaining())
      return invalidInput("'GRPH' section: graph count " + std::to_string(n) + " does not fit");
    graphs.reserve(n);
    std::vector<uint32_t> graph_base;
    int64_t prev = -1;
    for (uint32_t g = 0; g < n; ++g) {
      uint32_t b = r.u32();
      uint32_t len = r.u32();
      if (r.failed || !r.need(len)) return invalidInput("'GRPH' section is truncated");
      if (int64_t(b) <= prev || b >= set.bases.size())
        return invalidInput("'GRPH' section: base " + std::to_string(b) + " is out of order or range");
      prev = b;
      ByteSpan record{r.p + r.pos, len};
      bool derived = false;
      if (version5) {  // a kind byte first
        if (len == 0) return invalidInput("'GRPH' section: base " + std::to_string(b) + ": graph record has no kind byte");
        if (record.data[0] > rt::kGraphDerived)
          return invalidInput("'GRPH' section: base " + std::to_string(b) + ": unknown graph record kind " + std::to_string(record.data[0]));
        derived = record.data[0] == rt::kGraphDerived;
        record = {record.data + 1, record.size - 1};
      }
      Result<PredictionGraph> gr = decodePredictionGraph(record, set.bases[b].vertex_count, derived);
      if (!gr) return invalidInput("'GRPH' section: base " + std::to_string(b) + ": " + gr.status().message());
      if (derived) {  // the neighbours come from the base mesh the caller gives
        const Mesh* mesh = nullptr;
        for (const Mesh* m : read_options.base_meshes)
          if (m && set.bases[b].sameGeometry(fingerprintMesh(*m))) { mesh = m; break; }
        if (!mesh)
          return usageError("base " + std::to_string(b) + " (" + quotedName(set.bases[b].name) + ", " +
                            std::to_string(set.bases[b].vertex_count) +
                            " vertices) has a prediction graph derived from its mesh's faces (format 5.0 and later): "
                            "give that mesh (--base-mesh FILE)");
        MORPHPACK_RETURN_IF_ERROR(buildGraphNeighbours(*mesh, gr.value()));
      }
      r.pos += len;
      graphs.push_back(std::move(gr).value());
      graph_base.push_back(b);
    }
    if (r.remaining() != 0) return invalidInput("'GRPH' section has trailing bytes");
    for (size_t g = 0; g < graphs.size(); ++g) graph_of[graph_base[g]] = &graphs[g];
  }

  std::vector<uint32_t> entry_counts;
  std::vector<ByteSpan> payloads;
  std::vector<bool> used(section_count, false);
  {
    Reader r(spans[1].data, spans[1].size);
    uint32_t n = r.u32();
    // Each target needs at least 12 bytes.
    if (r.failed || uint64_t(n) * 12 > r.remaining()) return invalidInput("'TGTS' section: target count " + std::to_string(n) + " does not fit");
    set.targets.resize(n);
    info.channel_sections.resize(n);
    for (uint32_t ti = 0; ti < n; ++ti) {
      Target& t = set.targets[ti];
      r.str(t.name);
      if (!rt::detail::validUtf8(t.name)) return invalidInput("'TGTS' section: a target name is not UTF-8");
      t.base = r.u32();
      uint32_t cn = r.u32();
      // Each channel needs at least 32 bytes.
      if (r.failed || uint64_t(cn) * 32 > r.remaining()) return invalidInput("'TGTS' section is truncated");
      if (t.base >= set.bases.size())
        return invalidInput("target " + quotedName(t.name) + " refers to base " + std::to_string(t.base) + " of " + std::to_string(set.bases.size()));
      uint32_t vc = set.bases[t.base].vertex_count;
      t.channels.resize(cn);
      for (Channel& c : t.channels) {
        c.semantic = static_cast<Semantic>(r.u8());
        c.storage = static_cast<Storage>(r.u8());
        c.components = r.u8();
        uint8_t pad = r.u8();
        c.set = r.u32();
        r.str(c.name);
        if (!rt::detail::validUtf8(c.name)) return invalidInput("'TGTS' section: a channel name is not UTF-8");
        uint32_t entries = r.u32();
        c.step = r.f32();
        c.error_bound = r.f64();
        uint32_t sec = r.u32();
        if (r.failed) return invalidInput("'TGTS' section is truncated");
        std::string where = "target " + quotedName(t.name) + " channel " + printableText(c.label());
        if (pad != 0) return invalidInput(where + ": reserved byte is not zero");
        if (uint8_t(c.semantic) > uint8_t(Semantic::kCustom)) return unsupported(where + ": unknown semantic " + std::to_string(int(c.semantic)));
        if (uint8_t(c.storage) > uint8_t(Storage::kSparseQuantized)) return unsupported(where + ": unknown storage " + std::to_string(int(c.storage)));
        if (c.components < 1 || c.components > 4) return invalidInput(where + ": component count " + std::to_string(c.components) + " not in 1..4");
        if (entries > vc) return invalidInput(where + ": " + std::to_string(entries) + " entries for a base of " + std::to_string(vc) + " vertices");
        if (c.storage != Storage::kSparseQuantized && (c.step != 0.0f || std::signbit(c.step)))
          return invalidInput(where + ": float storage with a step other than +0");
        if (sec < first_chan || sec >= section_count || types[sec] != kChan || used[sec])
          return invalidInput(where + ": payload section " + std::to_string(sec) + " is missing or shared");
        used[sec] = true;
        info.channel_sections[ti].push_back(sec);
        const ByteSpan& s = spans[sec];
        if (version3 && c.storage == Storage::kSparseQuantized) {
          Status st = decodeBlockChannel(s, entries, vc, c);
          if (!st) return Status(st.code(), where + ": " + st.message());
        } else if (info.packed() && !version3) {
          if (uint64_t(entries) * c.components > uint64_t(s.size) * kMaxValuesPerPackedByte)
            return invalidInput(where + ": " + std::to_string(entries) + " entries cannot fit in a packed payload of " + std::to_string(s.size) + " bytes");
          entry_counts.push_back(entries);
          payloads.push_back(s);
        } else {
          Status st = readRawChannel(s, c, entries, vc);
          if (!st) return Status(st.code(), where + ": " + st.message());
        }
      }
    }
    if (r.remaining() != 0) return invalidInput("'TGTS' section has trailing bytes");
  }
  for (uint32_t i = first_chan; i < section_count; ++i)
    if (types[i] == kChan && !used[i])
      return invalidInput("section " + std::to_string(i) + " ('CHAN') belongs to no channel");
  if (info.packed() && !version3)
    MORPHPACK_RETURN_IF_ERROR(decodePackedChannels(
        set, payloads, entry_counts, graph_of,
        version11   ? PackedVersion::k11
        : version10 ? PackedVersion::k10
        : version9 ? PackedVersion::k9
        : version8 ? PackedVersion::k8
        : version7 ? PackedVersion::k7
        : version6 ? PackedVersion::k6
        : version4 ? PackedVersion::k4
        : version2 ? PackedVersion::k2
                   : PackedVersion::k1,
        tabs ? spans[tabs_at] : ByteSpan{}));
  MORPHPACK_RETURN_IF_ERROR(validateTargetSet(set));
  if (info_out) *info_out = std::move(info);
  return set;
}

}  // namespace morphpack
