// morphpack runtime: a self-contained, header-only reader of morphpack target files (plain and
// packed) for game and engine runtimes. C++17, standard library only, every function inline:
// copy this one file into a project and include it. docs/runtime.md shows how to use it;
// docs/format.md (container), docs/format-packed.md (packed payloads) and docs/format-block.md
// (format 3.0's block layout) are the normative specs.
//
// Everything that reads the file is bounds-checked and validated: corrupted or truncated input
// makes a function return false with a message, never read out of bounds or loop forever.
// Decoding and accumulating take caller-provided scratch memory and do not allocate (decodeTargets
// fills a caller-owned SparseTargets, growing its vectors only when the data grows).

#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

namespace morphpack {
namespace rt {

// ---------------------------------------------------------------------------------------------
// Packed payload constants (docs/format-packed.md).

constexpr uint32_t kProbBits = 10;                  ///< largest table precision (bits)
constexpr uint32_t kRansLow = 1u << 23;             ///< rANS state lower bound
constexpr uint32_t kTokenCount = 72;                ///< token alphabet size
constexpr uint32_t kDirectTokens = 16;              ///< tokens 0..15 are the value itself
constexpr uint32_t kGapContexts = 3;                ///< contexts of the index-gap tokens
constexpr uint32_t kValueClasses = 12;              ///< contexts per component of value tokens
constexpr uint32_t kGraphGapContexts = 4;           ///< gap contexts with graph contexts (format 6.0)
constexpr uint32_t kGraphValueClasses = 18;         ///< value classes per component with graph contexts
constexpr uint32_t kMaxContexts = kGraphGapContexts + 4 * kGraphValueClasses;
constexpr uint32_t kMaxStringBytes = 4096;          ///< a string's length limit (format.md, Conventions)
constexpr uint32_t kScaleBits = 12;                 ///< reference scale: fixed point, 1/4096
constexpr int32_t kMaxScale = 1 << 16;              ///< |reference scale| <= 16.0
constexpr size_t kTableScratchWords = size_t(kMaxContexts) << kProbBits;
constexpr size_t kMaxValuesPerPackedByte = 64;      ///< entries * components <= 64 * bytes
constexpr size_t kGraphScratchWordsPerVertex = 13;  ///< decodePayload's dense_scratch: 3 x 4 words + 4 bytes
constexpr size_t kScratchAlignment = 8;             ///< TargetFile's scratch: the alignment its pointer needs
/// TargetFile::open refuses a file whose scratchBytes() would exceed kTableScratchWords * 4 +
/// kMaxScratchBytesPerFileByte * (file size): the scratch is the tables, the reference slots and
/// one channel's buffers (each at most 2 x 64 words per payload byte) and the graph arrays (52
/// bytes per vertex, at most 16 vertices per graph record byte), so no valid file comes near it.
constexpr size_t kMaxScratchBytesPerFileByte = 1024;

/// Storage codes of the container (same numbers as morphpack::Storage).
enum StorageCode : uint8_t { kDenseFloat = 0, kSparseFloat = 1, kSparseQuantized = 2 };
/// Semantic codes of the container (same numbers as morphpack::Semantic).
enum SemanticCode : uint8_t {
  kPosition = 0, kNormal = 1, kTangent = 2, kColor = 3, kTexCoord = 4, kCustom = 5
};
/// Payload predictors (a packed payload's first byte: bits 0-1 in version 1, 0-3 in 2.0 and 4.0).
enum Predictor : uint8_t {
  kPredictZero = 0,               ///< residual = value
  kPredictPrevious = 1,           ///< residual = value - previous entry's value
  kPredictReference = 2,          ///< residual = value - scale * reference value (same vertex)
  kPredictReferenceGradient = 3,  ///< value - (previous + scale * (ref(vertex) - ref(previous vertex)))
  // Format 2.0 only, sparse-quantized channels of a base with a prediction graph:
  kPredictNeighbours = 4,         ///< value - mean of the decoded lower-index neighbours
  kPredictMirrorResidual = 5,     ///< value - (mean + scale * (R(m) - mean of R at m)), R = reference or self
  kPredictMirror = 6,             ///< value - scale * own value at m (where m < vertex), else as 4
  kPredictNeighbourResidual = 7,  ///< value - (mean + scale * (R(vertex) - mean of R at vertex)), R = reference
  // Format 8.0 only:
  kPredictTwoResiduals = 8,       ///< as 7, plus scale2 * (Q(vertex) - mean of Q at vertex), Q = second reference
};
constexpr uint32_t kMaxPredictor = kPredictNeighbourResidual;  ///< the largest predictor before format 8.0
constexpr uint32_t kMaxPredictor8 = kPredictTwoResiduals;      ///< the largest predictor of format 8.0
constexpr uint32_t kMaxGraphNeighbours = 16;        ///< lower-index neighbours per vertex
constexpr uint32_t kNoMirror = 0xffffffffu;         ///< mirror entry of a vertex without mirror
constexpr uint32_t kGraphContexts = 11;             ///< contexts of a graph record
constexpr uint32_t kFormatMajor2 = 2;               ///< container version using GRPH
constexpr uint32_t kFormatMajor4 = 4;               ///< container version with the parity bit (GRPH optional)
constexpr uint8_t kParityBit = 0x10;                ///< format 4.0 mode bit 4: parity-coupled components
constexpr uint8_t kGraphContextBit = 0x20;          ///< format 6.0 mode bit 5: contexts from the graph neighbours
constexpr uint8_t kSharedTableBit = 0x40;           ///< format 7.0 mode bit 6: tables from the file's TABS section
constexpr uint8_t kPlainBit = 0x80;                 ///< format 9.0 mode bit 7: values in Elias gamma codes, no rANS

/// Which payload rules apply: those of the file's major version (docs/format-packed.md,
/// "Payload layout"). Not a bool, so that no caller passes a stale `version2` flag.
enum PayloadVersion : uint8_t {
  kPayloadV1 = 1,  ///< format 1.x: predictors 0..3
  kPayloadV2 = 2,  ///< format 2.0: predictors 0..7
  kPayloadV4 = 4,  ///< format 4.0: predictors 0..7 and the parity bit
  kPayloadV6 = 6,  ///< format 6.0: as 4.0, plus the graph-context bit
  kPayloadV7 = 7,  ///< format 7.0: as 6.0, plus the shared-table bit
  kPayloadV8 = 8,  ///< format 8.0: as 7.0, plus predictor 8
  kPayloadV9 = 9,  ///< format 9.0: as 8.0, plus the plain-coding bit
  kPayloadV10 = 10,  ///< format 10.0: as 9.0 in the compact framing (no raw_size, states from 0, one shared-table flag)
  kPayloadV11 = 11,  ///< format 11.0: as 10.0 with short plain payloads (stream bits in the mode byte, zero components)
};
/// Format 11.0, a plain payload's mode byte: bit 1 the zero-component bit (the raw stream starts
/// with a mask of the components that code no value), bits 2-6 the first raw stream bits.
constexpr uint8_t kPlainZeroBit = 0x02;
constexpr uint32_t kPlainModeBits = 5;  ///< format 11.0: raw stream bits a plain payload's mode byte holds
constexpr size_t kMaxGraphItemsPerByte = 16;         ///< graph record: vertices + neighbours <= 16 * bytes
/// Format 10.0: a payload of fewer symbols (entries * (components + 1), without the 1 for dense
/// channels) codes them with one rANS state instead of two.
constexpr uint64_t kOneStateSymbols = 4096;

/// True for predictors that read another channel (ref_distance >= 1 in the header).
inline bool usesReferenceChannel(uint32_t predictor, uint32_t ref_distance) {
  return predictor == kPredictReference || predictor == kPredictReferenceGradient ||
         predictor == kPredictNeighbourResidual || predictor == kPredictTwoResiduals ||
         (predictor == kPredictMirrorResidual && ref_distance != 0);
}
/// True for predictors whose header carries ref_distance.
inline bool hasRefDistance(uint32_t predictor) {
  return predictor == kPredictReference || predictor == kPredictReferenceGradient ||
         predictor == kPredictMirrorResidual || predictor == kPredictNeighbourResidual ||
         predictor == kPredictTwoResiduals;
}
/// True for the predictor whose header carries a second reference and scales (format 8.0).
inline bool hasSecondReference(uint32_t predictor) { return predictor == kPredictTwoResiduals; }
/// True for predictors that need the base's prediction graph.
inline bool usesGraph(uint32_t predictor) { return predictor >= kPredictNeighbours; }
/// True for predictors whose header carries per-component scales.
inline bool hasScales(uint32_t predictor) {
  return predictor == kPredictReference || predictor == kPredictReferenceGradient ||
         predictor == kPredictMirrorResidual || predictor == kPredictMirror ||
         predictor == kPredictNeighbourResidual || predictor == kPredictTwoResiduals;
}

/// Maps a value (< 2^32) to its token; `nextra` receives the count of raw extra bits and
/// `extra` their value. Tokens 0..15 are the value; token 16 + 2(n-4) + m covers values
/// with highest set bit n (4..31) and next bit m, followed by n-1 raw bits.
inline uint32_t tokenOf(uint32_t v, uint32_t* nextra, uint32_t* extra) {
  if (v < kDirectTokens) { *nextra = 0; *extra = 0; return v; }
  uint32_t n = 31;
  while (!(v >> n)) --n;
  *nextra = n - 1;
  *extra = v & ((1u << (n - 1)) - 1);
  return kDirectTokens + 2 * (n - 4) + ((v >> (n - 1)) & 1);
}
/// Context of an index-gap token from the previous gap token (0 before the first entry).
inline uint32_t gapContext(uint32_t prev_token) { return prev_token == 0 ? 0 : prev_token < 4 ? 1 : 2; }
/// Class of a value token: from the tokens of the same component of the previous entry
/// (`prev`), of the previous component of this entry (`left`, 0 for component 0) and this
/// entry's gap token (`gap`, 0 for dense channels).
inline uint32_t valueClass(uint32_t prev, uint32_t left, uint32_t gap) {
  uint32_t m = prev > left ? prev : left;
  uint32_t a = m == 0 ? 0 : m <= 2 ? 1 : m <= 8 ? 2 : m <= 18 ? 3 : m <= 24 ? 4 : 5;
  return a * 2 + (gap != 0);
}
/// The level (0..5) of a value token, the measure of valueClass: 0 for token 0, then up to 2,
/// 8, 18, 24 and above.
inline uint32_t tokenLevel(uint32_t t) { return t == 0 ? 0 : t <= 2 ? 1 : t <= 8 ? 2 : t <= 18 ? 3 : t <= 24 ? 4 : 5; }
/// Graph contexts (format 6.0, mode bit 5): the context of an index gap from the vertex u after
/// the previous entry's (vertex 0 before the first entry): `n` lower-index neighbours of u, `s`
/// of them stored in the channel; 0 when u >= V (n = 0).
inline uint32_t graphGapContext(uint32_t n, uint32_t s) { return n == 0 ? 0 : s == 0 ? 1 : s < n ? 2 : 3; }
/// Graph contexts: how many of a vertex's `n` lower-index neighbours are stored (`s`): none,
/// fewer than half, at least half.
inline uint32_t graphStoredState(uint32_t n, uint32_t s) { return s == 0 ? 0 : 2 * s < n ? 1 : 2; }
/// Graph contexts: the class (0..17) of a value token of component k: the level of the largest
/// of the previous entry's token of k (`prev`), the rounded mean of the stored neighbours'
/// tokens of k (`mean`) and this entry's token of component k-1 (`left`, 0 for k = 0), times
/// 3, plus the stored state.
inline uint32_t graphValueClass(uint32_t prev, uint32_t mean, uint32_t left, uint32_t state) {
  uint32_t m = prev > left ? prev : left;
  m = m > mean ? m : mean;
  return tokenLevel(m) * 3 + state;
}
inline uint32_t zigzag(uint32_t v) { return (v << 1) ^ (0u - (v >> 31)); }
inline uint32_t unzigzag(uint32_t z) { return (z >> 1) ^ (0u - (z & 1)); }
/// Parity-coupled components (format 4.0, mode bit 4), component k >= 1 of an entry whose
/// component 0 decoded to `w0`: the word pred + 2 * unzigzag(z) + ((w0 - pred) and 1), which has
/// the parity of w0 (all mod 2^32).
inline uint32_t parityWord(uint32_t pred, uint32_t z, uint32_t w0) {
  return pred + (unzigzag(z) << 1) + ((w0 - pred) & 1u);
}
/// The encoder's side of parityWord: floor(r / 2) of the residual r = w - pred as an int32 (an
/// arithmetic shift), as a word; zigzag of it is the coded z.
inline uint32_t halfResidual(uint32_t r) { return (r >> 1) | (r & 0x80000000u); }
/// Order-preserving map of float32 bit patterns to unsigned integers, and its inverse.
inline uint32_t floatOrder(uint32_t b) { return (b & 0x80000000u) ? ~b : (b | 0x80000000u); }
inline uint32_t floatUnorder(uint32_t o) { return (o & 0x80000000u) ? (o & 0x7fffffffu) : ~o; }
/// round(scale * v / 4096) as the format defines it: floor((scale * v + 2048) / 4096).
inline int64_t scaleValue(int64_t scale, int64_t v) {
  int64_t p = scale * v + (int64_t(1) << (kScaleBits - 1));
  return p >= 0 ? (p >> kScaleBits) : -((-p + ((int64_t(1) << kScaleBits) - 1)) >> kScaleBits);
}

/// The prediction graph of one base (docs/format-packed.md, "Prediction graph"): the lower-index
/// neighbours of vertex i are neighbours[first[i] .. first[i+1]), mirror[i] is its mirror vertex
/// or kNoMirror.
struct GraphView {
  uint32_t vertex_count = 0;
  const uint32_t* first = nullptr;
  const uint32_t* neighbours = nullptr;
  const uint32_t* mirror = nullptr;
};

/// floor(v / 2^16) for |v| < 2^52, exactly (no reliance on signed shifts).
inline int64_t floorShift16(int64_t v) {
  return int64_t((uint64_t(v) + (uint64_t(1) << 52)) >> 16) - (int64_t(1) << 36);
}
/// The neighbour-mean weight of a vertex with n lower-index neighbours (1..16):
/// floor((2^16 + floor(n / 2)) / n).
inline int64_t neighbourWeight(uint32_t n) { return (int64_t(65536) + n / 2) / n; }
/// Graph contexts (format 6.0): the rounded mean of `s` stored neighbours' tokens summing to
/// `sum`, floor((sum * weight(s) + 2^15) / 2^16); 0 when s = 0.
inline uint32_t neighbourTokenMean(uint32_t sum, uint32_t s) {
  return s ? uint32_t((uint64_t(sum) * uint64_t(neighbourWeight(s)) + 32768) >> 16) : 0;
}
/// NM_k(i) for k < nc: floor((sum_j dense[j * nc + k] * weight(n) + 2^15) / 2^16) over the n
/// lower-index neighbours j of i; 0 when n = 0. Exact integers.
/// kC: the component count when known at compile time (0: `components`).
template <uint32_t kC = 0>
inline void neighbourMean(const GraphView& g, const int32_t* dense, uint32_t components, uint32_t i, int64_t* out) {
  const uint32_t nc = kC ? kC : components;
  const uint32_t b = g.first[i], e = g.first[i + 1];
  int64_t sum[4] = {0, 0, 0, 0};
  if (kC == 3) {
    int64_t s0 = 0, s1 = 0, s2 = 0;
    for (uint32_t q = b; q < e; ++q) {
      const int32_t* d = dense + size_t(g.neighbours[q]) * 3;
      s0 += d[0];
      s1 += d[1];
      s2 += d[2];
    }
    sum[0] = s0;
    sum[1] = s1;
    sum[2] = s2;
  } else {
    for (uint32_t q = b; q < e; ++q) {
      const int32_t* d = dense + size_t(g.neighbours[q]) * nc;
      for (uint32_t k = 0; k < nc; ++k) sum[k] += d[k];
    }
  }
  if (e == b) {
    for (uint32_t k = 0; k < nc; ++k) out[k] = 0;
    return;
  }
  const int64_t w = neighbourWeight(e - b);
  for (uint32_t k = 0; k < nc; ++k) out[k] = floorShift16(sum[k] * w + 32768);
}
/// The prediction (mod 2^32) of every component of vertex `i` under graph predictor kP (4..8).
/// `dense` holds the channel's decoded integers (vertex-major, nc a vertex; vertices below i
/// final, the others not read), `ref_dense` those of the reference channel of predictors 5
/// (null for self), 7 and 8, `ref2_dense` those of predictor 8's second reference. `scale`,
/// `scale2`: the header's scales.
template <uint32_t kP, uint32_t kC = 0>
inline void predictFromGraph(const GraphView& g, const int32_t* dense, const int32_t* ref_dense,
                             uint32_t components, uint32_t i, const int64_t* scale, uint32_t* pred,
                             const int32_t* ref2_dense = nullptr, const int64_t* scale2 = nullptr) {
  const uint32_t nc = kC ? kC : components;
  int64_t nm[4];
  neighbourMean<kC>(g, dense, nc, i, nm);
  const uint32_t m = g.mirror[i];
  if (kP == kPredictMirrorResidual && m != kNoMirror && (ref_dense || m < i)) {
    const int32_t* r = ref_dense ? ref_dense : dense;
    int64_t rm[4];
    neighbourMean<kC>(g, r, nc, m, rm);
    // Only the low 32 bits of scaleValue are needed: bits 12..43 of scale * x + 2048.
    for (uint32_t k = 0; k < nc; ++k)
      pred[k] = uint32_t(nm[k]) + uint32_t((uint64_t(scale[k] * (int64_t(r[size_t(m) * nc + k]) - rm[k])) + 2048) >> 12);
  } else if (kP == kPredictNeighbourResidual) {
    int64_t rm[4];
    neighbourMean<kC>(g, ref_dense, nc, i, rm);
    for (uint32_t k = 0; k < nc; ++k)
      pred[k] = uint32_t(nm[k]) + uint32_t((uint64_t(scale[k] * (int64_t(ref_dense[size_t(i) * nc + k]) - rm[k])) + 2048) >> 12);
  } else if (kP == kPredictTwoResiduals) {
    int64_t rm[4], qm[4];
    neighbourMean<kC>(g, ref_dense, nc, i, rm);
    neighbourMean<kC>(g, ref2_dense, nc, i, qm);
    for (uint32_t k = 0; k < nc; ++k)
      pred[k] = uint32_t(nm[k]) +
                uint32_t((uint64_t(scale[k] * (int64_t(ref_dense[size_t(i) * nc + k]) - rm[k])) + 2048) >> 12) +
                uint32_t((uint64_t(scale2[k] * (int64_t(ref2_dense[size_t(i) * nc + k]) - qm[k])) + 2048) >> 12);
  } else if (kP == kPredictMirror && m != kNoMirror && m < i) {
    for (uint32_t k = 0; k < nc; ++k)
      pred[k] = uint32_t((uint64_t(scale[k] * int64_t(dense[size_t(m) * nc + k])) + 2048) >> 12);
  } else {
    for (uint32_t k = 0; k < nc; ++k) pred[k] = uint32_t(nm[k]);
  }
}


// ---------------------------------------------------------------------------------------------
// Low-level readers.

/// Little-endian LEB128 (7 bits a byte) of at most 5 bytes holding a uint32.
inline bool readVarint(const uint8_t*& p, const uint8_t* end, uint32_t* out) {
  uint64_t v = 0;
  for (int i = 0; i < 5; ++i) {
    if (p >= end) return false;
    uint8_t b = *p++;
    v |= uint64_t(b & 0x7f) << (7 * i);
    if (!(b & 0x80)) {
      if (v > 0xffffffffu) return false;
      *out = uint32_t(v);
      return true;
    }
  }
  return false;
}

/// Reads bits least significant first. Reading past the end yields zero bits and is detected
/// afterwards by `bitsRead()`.
struct BitReader {
  const uint8_t* p = nullptr;
  const uint8_t* end = nullptr;
  uint64_t buf = 0;
  uint32_t count = 0;
  uint64_t total = 0;  // bits handed out
  void init(const uint8_t* data, size_t size) { p = data; end = data + size; buf = 0; count = 0; total = 0; }
  void refill() {
    while (count <= 56) {
      uint64_t b = p < end ? *p++ : 0;
      buf |= b << count;
      count += 8;
    }
  }
  /// n <= 32
  uint32_t read(uint32_t n) {
    if (n == 0) return 0;
    if (count < n) refill();
    uint32_t v = uint32_t(buf & ((uint64_t(1) << n) - 1));
    buf >>= n;
    count -= n;
    total += n;
    return v;
  }
  uint64_t bitsRead() const { return total; }
};

/// An Elias gamma code of at most `max_zeros` leading zeros (value >= 1); false when it has more.
inline bool readGamma(BitReader& br, uint32_t max_zeros, uint32_t* v) {
  uint32_t z = 0;
  while (br.read(1) == 0)
    if (++z > max_zeros) return false;
  *v = (1u << z) | br.read(z);
  return true;
}

/// Reads one frequency table (docs/format-packed.md, "Frequency tables"): `freq` receives the
/// frequencies of symbols 0..*nsym-1, which sum to 2^*pb. `compact`: format 10.0's coding of the
/// symbol count and the implied symbol ("Format 10.0: compact framing"). Returns nullptr or an
/// error message.
inline const char* readFrequencies(BitReader& br, uint16_t* freq, uint32_t* nsym_out, uint32_t* pb_out,
                                   bool compact = false) {
  uint32_t nsym = 0;
  if (br.read(1)) {
    if (!compact) {
      nsym = br.read(7);
    } else if (!readGamma(br, 6, &nsym) || ++nsym > kTokenCount) {
      return "frequency table symbol count is not in 2..72";
    }
  }
  uint32_t pb = 0;
  if (nsym == 0) {
    freq[0] = 1;
    nsym = 1;
  } else {
    if (nsym < 2 || nsym > kTokenCount) return "frequency table symbol count is not in 2..72";
    pb = br.read(4);
    if (pb > kProbBits) return "frequency table precision is above 10 bits";
    uint32_t imax = 0;
    if (!compact) {
      imax = br.read(7);
    } else if (br.read(1) && !readGamma(br, 6, &imax)) {
      return "frequency table names a symbol outside its range";
    }
    if (imax >= nsym) return "frequency table names a symbol outside its range";
    uint32_t total = 1u << pb, sum = 0;
    for (uint32_t s = 0; s < nsym; ++s) {
      if (s == imax) continue;
      uint32_t z = 0;
      while (z <= kProbBits + 1 && br.read(1) == 0) ++z;
      if (z > kProbBits + 1) return "frequency table has a malformed frequency code";
      uint32_t v = ((1u << z) | br.read(z)) - 1;
      if (v > total - sum) return "frequency table frequencies exceed the table total";
      freq[s] = uint16_t(v);
      sum += v;
    }
    if (sum >= total) return "frequency table leaves no room for its largest symbol";
    freq[imax] = uint16_t(total - sum);
  }
  *nsym_out = nsym;
  *pb_out = pb;
  return nullptr;
}

constexpr uint32_t kMaxSharedTables = 8;  ///< tables a context of a TABS group, at most
constexpr uint32_t kMaxTableGroups = 8;   ///< groups of a TABS section: one per payload layout

/// Bits of the index of one of `n` shared tables: 0 for one table, else ceil(log2 n).
inline uint32_t tableIndexBits(uint32_t n) {
  uint32_t b = 0;
  while ((1u << b) < n) ++b;
  return b;
}

/// Format 7.0: one group of the TABS section (docs/format-packed.md, "Format 7.0: shared
/// tables"): for every context of one payload layout, the frequency tables that payloads of
/// that layout with the shared-table bit may take instead of their own.
struct TableGroup {
  struct Frequencies {
    uint32_t nsym = 0, pb = 0;
    uint16_t freq[kTokenCount] = {};
  };
  bool graph_contexts = false;  ///< the layout of format 6.0's graph contexts (else version 1's)
  uint32_t components = 0;      ///< 1..4
  uint32_t count = 0;           ///< contexts: 3 + 12C, or 4 + 18C with graph contexts
  uint8_t tables[kMaxContexts] = {};  ///< tables of each context (0..kMaxSharedTables)
  uint32_t first[kMaxContexts] = {};  ///< index in `freqs` of each context's first table
  std::vector<Frequencies> freqs;
};

/// Parses the body of a TABS section into `groups`. `compact`: the section of a format 10.0 file
/// (docs/format.md). Returns nullptr or an error message.
inline const char* readTableGroups(const uint8_t* data, size_t size, std::vector<TableGroup>& groups,
                                   bool compact = false) {
  const uint8_t* p = data;
  const uint8_t* end = data + size;
  auto u32 = [&p]() { uint32_t v = uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24; p += 4; return v; };
  if (end - p < (compact ? 1 : 4)) return "'TABS' section is truncated";
  const uint32_t n = compact ? *p++ : u32();
  if (n == 0 || n > kMaxTableGroups) return "'TABS' section: group count is not in 1..8";
  groups.assign(n, TableGroup());
  for (uint32_t i = 0; i < n; ++i) {
    TableGroup& g = groups[i];
    uint32_t flags, comps, len;
    if (compact) {  // u8: bit 0 graph contexts, bits 1-2 components - 1; then varint size
      if (end - p < 1) return "'TABS' section is truncated";
      const uint8_t layout = *p++;
      if (layout > 7) return "'TABS' section: a group has unknown flags";
      flags = layout & 1u;
      comps = (layout >> 1) + 1;
      if (!readVarint(p, end, &len)) return "'TABS' section is truncated";
    } else {
      if (end - p < 8) return "'TABS' section is truncated";
      flags = p[0];
      comps = p[1];
      if (flags > 1) return "'TABS' section: a group has unknown flags";
      if (comps < 1 || comps > 4) return "'TABS' section: a group's component count is not in 1..4";
      if (p[2] || p[3]) return "'TABS' section: a group's reserved bytes are not zero";
      p += 4;
      len = u32();
    }
    if (len > uint64_t(end - p)) return "'TABS' section is truncated";
    g.graph_contexts = flags == 1;
    g.components = comps;
    for (uint32_t j = 0; j < i; ++j)
      if (groups[j].graph_contexts == g.graph_contexts && groups[j].components == g.components)
        return "'TABS' section: two groups of one layout";
    g.count = g.graph_contexts ? kGraphGapContexts + comps * kGraphValueClasses : kGapContexts + comps * kValueClasses;
    BitReader br;
    br.init(p, len);
    for (uint32_t c = 0; c < g.count; ++c) {
      uint32_t t = 0;
      if (!compact) {
        t = br.read(4);
      } else if (!readGamma(br, 3, &t) || --t > kMaxSharedTables) {  // format 10.0: gamma of t + 1
        return "'TABS' section: a context has more than 8 tables";
      }
      if (t > kMaxSharedTables) return "'TABS' section: a context has more than 8 tables";
      if (uint64_t(br.bitsRead()) > uint64_t(len) * 8) return "'TABS' section: a group's bit stream is truncated";
      g.tables[c] = uint8_t(t);
      g.first[c] = uint32_t(g.freqs.size());
      for (uint32_t k = 0; k < t; ++k) {
        TableGroup::Frequencies f;
        if (const char* err = readFrequencies(br, f.freq, &f.nsym, &f.pb, compact)) return err;
        if (uint64_t(br.bitsRead()) > uint64_t(len) * 8) return "'TABS' section: a group's bit stream is truncated";
        g.freqs.push_back(f);
      }
    }
    const uint64_t bits = br.bitsRead();
    if ((bits + 7) / 8 != len || (bits & 7 && p[len - 1] >> (bits & 7)))
      return "'TABS' section: a group's bit stream does not end with its last table";
    p += len;
  }
  if (p != end) return "'TABS' section has trailing bytes";
  return nullptr;
}

// Decoding tables. Each context has a table of 2^pb slots, one word a slot: the symbol (bits
// 0-6), j = slot - c[symbol] (7-16), its frequency (17-27) and `aux` (28-31), what the next
// context depends on. A context is one word too: the offset of its table in the scratch (bits
// 0-15), 2^pb - 1 (16-25) and pb (26-29), so that finding a slot is one load.

/// aux of a value token: twice its class level (valueClass(t, 0, 0)); the level of
/// max(prev, left) is the larger of the two levels, so class = max of the auxes + gap bit.
inline uint32_t valueAux(uint32_t t) { return valueClass(t, 0, 0); }
/// aux of a gap token: its gap context (bits 0-1) and whether it is not zero (bit 2).
inline uint32_t gapAux(uint32_t t) { return gapContext(t) | uint32_t(t != 0) << 2; }

/// Fills the 2^pb slots of one context from its frequencies.
inline void buildTable(const uint16_t* freq, uint32_t nsym, bool gap, uint32_t* slots) {
  uint32_t cum = 0;
  for (uint32_t s = 0; s < nsym; ++s) {
    const uint32_t f = freq[s];
    const uint32_t head = s | f << 17 | (gap ? gapAux(s) : valueAux(s)) << 28;
    for (uint32_t j = 0; j < f; ++j) slots[cum + j] = head | j << 7;
    cum += f;
  }
}
inline uint32_t slotAux(uint32_t e) { return e >> 28; }

/// The value of a token without its extra bits, and its count of extra bits.
struct TokenTable {
  uint32_t base[kTokenCount];
  uint8_t extra[kTokenCount];
};
constexpr TokenTable makeTokenTable() {
  TokenTable t{};
  for (uint32_t s = 0; s < kTokenCount; ++s) {
    uint32_t n = s < kDirectTokens ? 0 : (s - kDirectTokens) / 2 + 4;
    t.base[s] = s < kDirectTokens ? s : (1u << n) | ((s & 1) << (n - 1));
    t.extra[s] = uint8_t(s < kDirectTokens ? 0 : n - 1);
  }
  return t;
}
inline constexpr TokenTable kTokens = makeTokenTable();

/// Little-endian load of 8 bytes.
inline uint64_t load64(const uint8_t* p) {
  uint64_t w;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  std::memcpy(&w, p, 8);
#else
  w = 0;
  for (int i = 0; i < 8; ++i) w |= uint64_t(p[i]) << (8 * i);
#endif
  return w;
}

// The per-symbol steps are inlined whatever the compiler's unit-growth limits (with the entry
// loops of every predictor, storage and parity in one unit, GCC 12 stopped inlining one call of
// decode() and 1.0 files decoded 10% slower); the rare loops, out of line.
#if defined(__GNUC__)
#define MORPHPACK_RT_HOT inline __attribute__((always_inline))
#define MORPHPACK_RT_NOINLINE __attribute__((noinline))
#elif defined(_MSC_VER)
#define MORPHPACK_RT_HOT __forceinline
#define MORPHPACK_RT_NOINLINE __declspec(noinline)
#else
#define MORPHPACK_RT_HOT inline
#define MORPHPACK_RT_NOINLINE
#endif

/// Two interleaved rANS states over the entropy-coded stream, and the raw bit stream of the
/// extra bits (read past its end as zero bits, which the final checks detect).
struct SymbolReader {
  const uint8_t* p = nullptr;
  const uint8_t* end = nullptr;
  uint32_t x0 = 0, x1 = 0;
  bool overrun = false;
  uint32_t end_state = kRansLow;  ///< x0 once every symbol is decoded (0 with one state, format 10.0)
  const uint8_t* raw = nullptr;
  size_t raw_size = 0;
  size_t raw_pos = 0;  ///< bytes of the raw stream moved into `buf` (may pass raw_size)
  uint64_t buf = 0;    ///< the next `count` bits of the raw stream, first bit lowest
  uint32_t count = 0;
  bool bad = false;    ///< plainValue read a malformed code

  /// Format 10.0's compact framing, a payload of fewer than kOneStateSymbols symbols: one state
  /// (4 bytes, below 2^31) that every symbol uses, and that ends at 0 (its encoder starts there,
  /// so once the stream is read it is not renormalized); x1 stays at 2^23.
  bool initOne(const uint8_t* data, size_t size) {
    if (size < 4) return false;
    x0 = uint32_t(data[0]) | uint32_t(data[1]) << 8 | uint32_t(data[2]) << 16 | uint32_t(data[3]) << 24;
    x1 = kRansLow;
    end_state = 0;
    p = data + 4;
    end = data + size;
    return x0 < (kRansLow << 8);
  }
  bool init(const uint8_t* data, size_t size) {
    if (size < 8) return false;
    x0 = uint32_t(data[0]) | uint32_t(data[1]) << 8 | uint32_t(data[2]) << 16 | uint32_t(data[3]) << 24;
    x1 = uint32_t(data[4]) | uint32_t(data[5]) << 8 | uint32_t(data[6]) << 16 | uint32_t(data[7]) << 24;
    p = data + 8;
    end = data + size;
    return x0 >= kRansLow && x0 < (kRansLow << 8) && x1 >= kRansLow && x1 < (kRansLow << 8);
  }
  /// Starts the raw stream at bit `bit`.
  void initBits(const uint8_t* data, size_t size, uint64_t bit) {
    raw = data;
    raw_size = size;
    raw_pos = size_t(bit >> 3);
    buf = 0;
    count = 0;
    refill();
    buf >>= bit & 7;
    count -= uint32_t(bit & 7);
  }
  /// Format 11.0's short plain payload: the raw stream is the `n` (< 8) bits of `prefix`, then
  /// the bytes of `data`. bitsRead() then counts n bits fewer than the stream's.
  void initPrefixed(uint32_t prefix, uint32_t n, const uint8_t* data, size_t size) {
    raw = data;
    raw_size = size;
    raw_pos = 0;
    buf = prefix & ((1u << n) - 1);
    count = n;
    refill();
  }
  /// The next n (<= 32) bits of the raw stream, first bit lowest.
  uint32_t bits(uint32_t n) {
    if (count < n) refill();
    const uint32_t v = uint32_t(buf & ((uint64_t(1) << n) - 1));
    buf >>= n;
    count -= n;
    return v;
  }
  /// Tops `buf` up to at least 56 bits.
  void refill() {
    if (raw_pos + 8 <= raw_size) {
      buf |= load64(raw + raw_pos) << count;
      raw_pos += (63 - count) >> 3;
      count |= 56;
    } else {
      for (; count <= 56; count += 8, ++raw_pos) buf |= uint64_t(raw_pos < raw_size ? raw[raw_pos] : 0) << count;
    }
  }
  /// Bits of the raw stream consumed.
  uint64_t bitsRead() const { return uint64_t(raw_pos) * 8 - count; }
  /// Decodes a symbol with state 0 in `context` (a context word, its table in `tables`), swaps
  /// the states (symbols alternate between them; kOne: not, one state takes every symbol) and
  /// returns the symbol's slot. `safe`: the stream may end within the next two bytes.
  template <bool kOne = false>
  MORPHPACK_RT_HOT uint32_t decode(bool safe, const uint32_t* tables, uint32_t context) {
    uint32_t x = x0;
    const uint32_t e = tables[(context & 0xffff) + (x & ((context >> 16) & 0x3ff))];
    x = (e >> 17 & 0x7ff) * (x >> (context >> 26)) + ((e >> 7) & 0x3ff);
    // x >= 2^23 before the step, so x >= 2^13 after it: at most two bytes renormalize it. (A
    // single state started from 0 is below 2^23 only once at most one byte is left: safe.)
    if (!safe) {
      const uint32_t n = uint32_t(x < kRansLow) + uint32_t(x < (kRansLow >> 8));
      const uint64_t b = uint64_t(x) << 16 | uint32_t(p[0]) << 8 | p[1];
      x = uint32_t(b >> (16 - 8 * n));
      p += n;
    } else {
      while (x < kRansLow) {
        uint32_t b = 0;
        if (p < end) {
          b = *p++;
        } else {
          // One state (format 10.0) started from 0: below 2^23 once its bytes are all read.
          if (kOne) break;
          overrun = true;
        }
        x = (x << 8) | b;
      }
    }
    if (kOne) {
      x0 = x;
    } else {
      x0 = x1;
      x1 = x;
    }
    return e;
  }
  /// The value of the token in slot `e`, with its extra bits.
  MORPHPACK_RT_HOT uint32_t value(uint32_t e) {
    const uint32_t s = e & 0x7f;
    const uint32_t n = kTokens.extra[s];
    if (count < n) refill();
    const uint32_t v = kTokens.base[s] + uint32_t(buf & ((uint64_t(1) << n) - 1));
    buf >>= n;
    count -= n;
    return v;
  }
  /// Format 9.0's plain coding: the next value of the raw stream, the Elias gamma code of the
  /// value + 1 (at most 32 leading zeros, value < 2^32); sets `bad` on a malformed code.
  uint32_t plainValue() {
    if (count < 33) refill();
    if ((buf & ((uint64_t(1) << 33) - 1)) == 0) {
      bad = true;
      return 0;
    }
    uint32_t n = 0;
    while (!((buf >> n) & 1)) ++n;
    buf >>= n + 1;
    count -= n + 1;
    if (count < n) refill();
    const uint64_t x = (uint64_t(1) << n) | (buf & ((uint64_t(1) << n) - 1));
    buf >>= n;
    count -= n;
    if (x - 1 > 0xffffffffu) {
      bad = true;
      return 0;
    }
    return uint32_t(x - 1);
  }
  /// True when the stream was consumed exactly and both states are back at their start (2^23;
  /// 0 for the one state of a small format 10.0 payload).
  bool finished() const { return !overrun && p == end && x0 == end_state && x1 == kRansLow; }
};

/// The fixed part of a packed payload (docs/format-packed.md, "Payload header").
struct PayloadHeader {
  uint32_t predictor = 0;     ///< mode bits 0-3
  uint32_t ref_distance = 0;  ///< predictors 2 and 3: the reference is this many channels back
  int32_t scale[4] = {0, 0, 0, 0};
  uint32_t ref_distance2 = 0;  ///< predictor 8 (format 8.0): the second reference, this many channels back
  int32_t scale2[4] = {0, 0, 0, 0};  ///< predictor 8: the second reference's scales
  const uint8_t* rans = nullptr;
  size_t rans_size = 0;
  const uint8_t* raw = nullptr;
  size_t raw_size = 0;
  bool parity = false;        ///< format 4.0 mode bit 4: components 1..C-1 coupled to the parity of 0
  bool graph_contexts = false;  ///< format 6.0 mode bit 5: gap and value contexts from the graph
  bool shared_tables = false;   ///< format 7.0 mode bit 6: contexts may take the file's tables
  bool plain = false;           ///< format 9.0 mode bit 7: no sizes, tables or rANS stream; gamma codes
  /// Format 11.0's short plain payload: the mode byte holds the zero-component bit and the
  /// first kPlainModeBits bits of the raw stream (`plain_prefix`), which goes on at `raw`.
  bool plain_short = false;
  bool plain_zero = false;        ///< format 11.0 mode bit 1: the stream starts with the zero-component mask
  uint32_t plain_prefix = 0;      ///< format 11.0: mode bits 2-6
  uint32_t plain_zero_mask = 0;   ///< components whose every residual is 0 and not coded (decodePayload sets it)
  /// Format 10.0's compact framing (entropy-coded payloads): no raw_size (the raw stream runs
  /// to the end of the payload, zero bytes after its last bit), rANS states that start from 0,
  /// and with the shared-table bit a first raw bit that lets every context take a shared table.
  bool compact = false;
  /// The compact framing with fewer than kOneStateSymbols symbols (decodePayload sets it): one
  /// rANS state of 4 bytes instead of two.
  bool one_state = false;
};

/// Parses a payload's header and stream layout. Returns nullptr or an error message.
/// `version`: the rules of the file's major version (2.0: predictors 4..7 allowed; 4.0: also
/// the parity bit, on sparse-quantized channels of 2 or more components only).
inline const char* readPayloadHeader(const uint8_t* data, size_t size, uint32_t storage,
                                     uint32_t components, PayloadHeader* h, PayloadVersion version = kPayloadV1) {
  const uint8_t* p = data;
  const uint8_t* end = data + size;
  if (p >= end) return "packed payload is empty";
  uint8_t mode = *p++;
  const uint8_t reserved = version >= kPayloadV9   ? 0x00
                           : version >= kPayloadV7 ? 0x80
                           : version == kPayloadV6 ? 0xc0
                           : version == kPayloadV4 ? 0xe0
                           : version == kPayloadV2 ? 0xf0
                                                   : 0xfc;
  if (mode & reserved) return "packed payload header has reserved bits set";
  if (version >= kPayloadV11 && (mode & kPlainBit)) {
    // Format 11.0's short plain payload: bit 0 the predictor (0 or 1), bit 1 the zero-component
    // bit, bits 2-6 the first bits of the raw stream, which goes on from the next byte.
    h->parity = h->graph_contexts = h->shared_tables = false;
    h->plain = h->plain_short = true;
    h->predictor = mode & 1u;
    h->plain_zero = (mode & kPlainZeroBit) != 0;
    h->plain_prefix = (mode >> 2) & 0x1fu;
    h->ref_distance = h->ref_distance2 = 0;
    h->rans = h->raw = p;
    h->rans_size = 0;
    h->raw_size = size_t(end - p);
    return nullptr;
  }
  h->parity = (mode & kParityBit) != 0;
  h->graph_contexts = (mode & kGraphContextBit) != 0;
  h->shared_tables = (mode & kSharedTableBit) != 0;
  h->plain = (mode & kPlainBit) != 0;
  mode &= uint8_t(~(kParityBit | kGraphContextBit | kSharedTableBit | kPlainBit));
  if (mode > (version >= kPayloadV8 ? kMaxPredictor8 : kMaxPredictor)) return "packed payload has an unknown predictor";
  if (h->graph_contexts && !usesGraph(mode)) return "graph-context bit on a payload without a graph predictor";
  if (h->parity && storage != kSparseQuantized) return "parity bit on a float channel";
  if (h->parity && components < 2) return "parity bit on a channel of one component";
  if (h->plain && mode > kPredictPrevious) return "plain-coding bit on a payload with a predictor other than 0 or 1";
  if (h->plain && (h->parity || h->graph_contexts || h->shared_tables))
    return "plain-coding bit with the parity, graph-context or shared-table bit";
  h->predictor = mode;
  h->ref_distance = 0;
  h->ref_distance2 = 0;
  if (h->predictor >= kPredictReference) {
    if (storage != kSparseQuantized) return "reference predictor on a float channel";
    // Format 10.0: the field is ref_distance * 8 + the scale shift, and each scale is coded
    // divided by 2^shift.
    uint32_t shift = 0;
    if (hasRefDistance(h->predictor)) {
      if (!readVarint(p, end, &h->ref_distance)) return "packed payload has a malformed reference distance";
      if (version >= kPayloadV10) {
        shift = h->ref_distance & 7u;
        h->ref_distance >>= 3;
      }
      if (h->ref_distance == 0 && h->predictor != kPredictMirrorResidual)
        return "packed payload has a malformed reference distance";
    }
    auto readScales = [&](int32_t* scale) -> const char* {
      for (uint32_t k = 0; k < components; ++k) {
        uint32_t z;
        if (!readVarint(p, end, &z)) return "packed payload has a malformed reference scale";
        const int64_t s = int64_t(int32_t(unzigzag(z))) * (int64_t(1) << shift);
        if (s > kMaxScale || s < -kMaxScale) return "packed payload reference scale is out of range";
        scale[k] = int32_t(s);
      }
      return nullptr;
    };
    if (hasScales(h->predictor))
      if (const char* err = readScales(h->scale)) return err;
    if (hasSecondReference(h->predictor)) {
      if (!readVarint(p, end, &h->ref_distance2) || h->ref_distance2 == 0 || h->ref_distance2 == h->ref_distance)
        return "packed payload has a malformed second reference distance";
      if (const char* err = readScales(h->scale2)) return err;
    }
  }
  if (h->plain) {  // format 9.0: the raw bit stream is the rest of the payload
    h->rans = p;
    h->rans_size = 0;
    h->raw = p;
    h->raw_size = size_t(end - p);
    return nullptr;
  }
  if (version >= kPayloadV10) {  // format 10.0: rans_size, the rANS stream, the raw stream to the end
    uint32_t rs;
    if (!readVarint(p, end, &rs)) return "packed payload has malformed stream sizes";
    if (rs > uint64_t(end - p)) return "packed payload streams run past its end";
    h->compact = true;
    h->rans = p;
    h->rans_size = rs;
    h->raw = p + rs;
    h->raw_size = size_t(end - p - rs);
    return nullptr;
  }
  uint32_t rs, ws;
  if (!readVarint(p, end, &rs) || !readVarint(p, end, &ws))
    return "packed payload has malformed stream sizes";
  if (uint64_t(rs) + ws > uint64_t(end - p)) return "packed payload streams run past its end";
  h->rans = p;
  h->rans_size = rs;
  h->raw = p + rs;
  h->raw_size = ws;
  for (const uint8_t* q = p + rs + ws; q < end; ++q)
    if (*q) return "packed payload padding is not zero";
  return nullptr;
}

namespace detail {
/// The decoding tables of one payload.
struct PayloadTables {
  const uint32_t* slots = nullptr;
  uint32_t context[kMaxContexts];  ///< context words (gap contexts first)
};

/// Low 32 bits of scaleValue(scale, v) (an arithmetic shift is a floor division, and the bits
/// that the shift fills in lie above bit 31).
inline uint32_t scaleValueLow(int64_t scale, int64_t v) {
  return uint32_t((uint64_t(scale * v) + (uint64_t(1) << (kScaleBits - 1))) >> kScaleBits);
}

/// The entry loop of decodePayload for predictor kP, `kC` components (0: `components`),
/// sparse or dense storage, with or without parity-coupled components (kParity: format 4.0's
/// mode bit 4, a template parameter so that payloads without it decode by the same loop as
/// before). Returns nullptr or an error message.
/// Graph contexts: how many of vertex v's lower-index neighbours are stored (`*stored`, from
/// `tokens`, each vertex's tokens + 1 or 0) and the sums of their tokens per component (`sum`);
/// returns the neighbour count.
inline uint32_t neighbourTokens(const GraphView& g, const uint8_t* tokens, uint32_t nc, uint32_t v,
                                uint32_t* stored, uint32_t* sum) {
  const uint32_t b = g.first[v], q1 = g.first[v + 1];
  uint32_t st = 0;
  sum[0] = sum[1] = sum[2] = sum[3] = 0;
  for (uint32_t q = b; q < q1; ++q) {
    const uint8_t* tk = tokens + size_t(g.neighbours[q]) * nc;
    if (!tk[0]) continue;
    ++st;
    for (uint32_t k = 0; k < nc; ++k) sum[k] += tk[k] - 1u;
  }
  *stored = st;
  return q1 - b;
}

/// kGraphCtx (format 6.0's mode bit 5, graph predictors only): the gap and value contexts come
/// from the graph neighbours; `tokens` (vertex_count * components bytes, zero) receives each
/// decoded entry's value tokens + 1 at its vertex.
template <uint32_t kP, uint32_t kC, bool kSparse, bool kParity = false, bool kGraphCtx = false, bool kPlain = false,
          bool kOne = false>
inline const char* decodeEntries(SymbolReader& reader, const PayloadTables& tables, const PayloadHeader& h,
                                 uint32_t components, bool quantized, uint32_t entries,
                                 uint32_t vertex_count, const uint32_t* ref_indices,
                                 const int32_t* ref_values, uint32_t ref_entries,
                                 uint32_t* indices, uint32_t* values, const GraphView* graph,
                                 int32_t* dense, const int32_t* ref_dense, uint8_t* tokens = nullptr) {
  // Local copies: the output stores could otherwise alias the decoder state.
  SymbolReader sr = reader;
  const PayloadTables t = tables;
  const int64_t scale[4] = {h.scale[0], h.scale[1], h.scale[2], h.scale[3]};
  const int64_t scale2[4] = {h.scale2[0], h.scale2[1], h.scale2[2], h.scale2[3]};
  const uint32_t nc = kC ? kC : components;
  // Predictor 8: the second reference follows the first in the scratch.
  const int32_t* ref2_dense = kP == kPredictTwoResiduals ? ref_dense + size_t(vertex_count) * nc : nullptr;
  const uint32_t base_pred = quantized ? 0u : 0x80000000u;  // 0 or the order of +0.0f
  uint32_t prev[4] = {base_pred, base_pred, base_pred, base_pred};
  uint32_t aux_prev[4] = {0, 0, 0, 0};  // value aux of each component's previous token
  int64_t ref_prev[4] = {0, 0, 0, 0};
  uint32_t gap_aux = 0;  // aux of the previous gap token
  uint32_t rp = 0;
  uint64_t index = 0;
  // kGraphCtx: the stored lower neighbours of vertex nb_vertex, and their token sums.
  uint32_t nb_vertex = 0xffffffffu, nb_stored = 0, nb_sum[4] = {0, 0, 0, 0};
  // Entries whose symbols surely have their renormalization bytes in the stream (two a symbol)
  // skip the end-of-stream checks.
  const size_t safe_bytes = 2 * size_t(nc + 1);
  for (uint32_t e = 0; e < entries; ++e) {
    const bool safe = size_t(sr.end - sr.p) < safe_bytes;
    sr.refill();
    uint32_t gap_bit = 0;
    if (kSparse) {
      uint32_t gctx = gap_aux & 3;
      if (kGraphCtx) {
        // The vertex after the previous entry's: how many of its lower neighbours are stored
        // (and their token sums, which the values reuse when the gap is 0, the common case).
        const uint64_t u = e == 0 ? 0 : index + 1;
        uint32_t n = 0;
        if (u < vertex_count) {
          n = neighbourTokens(*graph, tokens, nc, uint32_t(u), &nb_stored, nb_sum);
          nb_vertex = uint32_t(u);
        } else {
          nb_stored = 0;
          nb_vertex = 0xffffffffu;
        }
        gctx = graphGapContext(n, nb_stored);
      }
      uint32_t gv;
      if constexpr (kPlain) {
        (void)gctx;
        gv = sr.plainValue();
      } else {
        const uint32_t g = sr.template decode<kOne>(safe, t.slots, t.context[gctx]);
        gap_aux = slotAux(g);
        gap_bit = gap_aux >> 2;
        gv = sr.value(g);
      }
      index = (e == 0 ? 0 : index + 1) + gv;
      if (index >= vertex_count) return "index gap runs past the vertex count";
      indices[e] = uint32_t(index);
    } else {
      index = e;
      if (indices) indices[e] = e;
    }
    const int32_t* rv = nullptr;
    uint32_t gp[4];
    if (kP >= kPredictNeighbours) {
      predictFromGraph<kP, kC>(*graph, dense, ref_dense, nc, uint32_t(index), scale, gp, ref2_dense, scale2);
    } else if (kP >= kPredictReference) {
      while (rp < ref_entries && ref_indices[rp] < index) ++rp;
      if (rp < ref_entries && ref_indices[rp] == index) rv = ref_values + size_t(rp) * nc;
    }
    uint32_t* out = values + size_t(e) * nc;
    uint32_t left = 0;
    uint32_t w0 = 0;  // kParity: the entry's component 0
    // kGraphCtx: the stored state of the entry's lower neighbours and their token means.
    uint32_t nstate = 0, tmean[4] = {0, 0, 0, 0};
    if (kGraphCtx) {
      uint32_t n = graph->first[index + 1] - graph->first[index];
      if (index != nb_vertex) n = neighbourTokens(*graph, tokens, nc, uint32_t(index), &nb_stored, nb_sum);
      nstate = graphStoredState(n, nb_stored);
      for (uint32_t k = 0; k < nc; ++k) tmean[k] = valueAux(neighbourTokenMean(nb_sum[k], nb_stored));
    }
    for (uint32_t k = 0; k < nc; ++k) {
      uint32_t ctx;
      if (kGraphCtx) {
        // An aux is twice a token's level: the class is 3 * (the largest level) + state.
        uint32_t m2 = aux_prev[k] > left ? aux_prev[k] : left;
        m2 = m2 > tmean[k] ? m2 : tmean[k];
        ctx = kGraphGapContexts + k * kGraphValueClasses + m2 / 2 * 3 + nstate;
      } else {
        ctx = kGapContexts + k * kValueClasses + (aux_prev[k] > left ? aux_prev[k] : left) + gap_bit;
      }
      uint32_t z;
      if constexpr (kPlain) {
        (void)ctx;
        z = (h.plain_zero_mask >> k) & 1u ? 0u : sr.plainValue();
      } else {
        const uint32_t s = sr.template decode<kOne>(safe, t.slots, t.context[ctx]);
        if (kGraphCtx) tokens[size_t(index) * nc + k] = uint8_t((s & 0x7f) + 1);
        left = aux_prev[k] = slotAux(s);
        z = sr.value(s);
      }
      uint32_t pred;
      if (kP == kPredictZero) {
        pred = base_pred;
      } else if (kP == kPredictPrevious) {
        pred = prev[k];
      } else if (kP == kPredictReference) {
        pred = scaleValueLow(scale[k], rv ? rv[k] : 0);
      } else if (kP == kPredictReferenceGradient) {
        const int64_t r = rv ? rv[k] : 0;
        pred = prev[k] + scaleValueLow(scale[k], r - ref_prev[k]);
        ref_prev[k] = r;
      } else {
        pred = gp[k];
      }
      const uint32_t v = kParity && k != 0 ? parityWord(pred, z, w0) : pred + unzigzag(z);
      if (kParity && k == 0) w0 = v;
      prev[k] = v;
      if (kP >= kPredictNeighbours) dense[size_t(index) * nc + k] = int32_t(v);
      out[k] = quantized ? v : floatUnorder(v);
    }
  }
  reader = sr;
  return nullptr;
}

/// decodeEntries with the parity bit (sparse-quantized channels of 2..4 components only,
/// readPayloadHeader), out of line: decodePayload inlines the loops of payloads without it
/// as it did before the bit existed.
template <uint32_t kP>
MORPHPACK_RT_NOINLINE inline const char* decodeParityEntries(
    SymbolReader& sr, const PayloadTables& t, const PayloadHeader& h, uint32_t components, uint32_t entries,
    uint32_t vertex_count, const uint32_t* ref_indices, const int32_t* ref_values, uint32_t ref_entries,
    uint32_t* indices, uint32_t* values, const GraphView* graph, int32_t* dense_values, const int32_t* ref_dense) {
  if (components == 3)
    return decodeEntries<kP, 3, true, true>(sr, t, h, 3, true, entries, vertex_count, ref_indices, ref_values, ref_entries, indices, values, graph, dense_values, ref_dense);
  return decodeEntries<kP, 0, true, true>(sr, t, h, components, true, entries, vertex_count, ref_indices, ref_values, ref_entries, indices, values, graph, dense_values, ref_dense);
}

/// decodeEntries with graph contexts (format 6.0's mode bit 5; graph predictors, sparse-quantized
/// channels), with or without the parity bit.
template <uint32_t kP>
MORPHPACK_RT_NOINLINE inline const char* decodeGraphContextEntries(
    SymbolReader& sr, const PayloadTables& t, const PayloadHeader& h, uint32_t components, uint32_t entries,
    uint32_t vertex_count, uint32_t* indices, uint32_t* values, const GraphView* graph, int32_t* dense_values,
    const int32_t* ref_dense, uint8_t* tokens, bool parity) {
  if (components == 3 && parity)
    return decodeEntries<kP, 3, true, true, true>(sr, t, h, 3, true, entries, vertex_count, nullptr, nullptr, 0, indices, values, graph, dense_values, ref_dense, tokens);
  if (components == 3)
    return decodeEntries<kP, 3, true, false, true>(sr, t, h, 3, true, entries, vertex_count, nullptr, nullptr, 0, indices, values, graph, dense_values, ref_dense, tokens);
  if (parity)
    return decodeEntries<kP, 0, true, true, true>(sr, t, h, components, true, entries, vertex_count, nullptr, nullptr, 0, indices, values, graph, dense_values, ref_dense, tokens);
  return decodeEntries<kP, 0, true, false, true>(sr, t, h, components, true, entries, vertex_count, nullptr, nullptr, 0, indices, values, graph, dense_values, ref_dense, tokens);
}

/// decodeEntries of a plain payload (format 9.0's mode bit 7; predictors 0 and 1 only), out of line.
template <uint32_t kP>
MORPHPACK_RT_NOINLINE inline const char* decodePlainEntries(SymbolReader& sr, const PayloadHeader& h,
                                                            uint32_t components, bool quantized, uint32_t entries,
                                                            uint32_t vertex_count, uint32_t* indices,
                                                            uint32_t* values, bool dense) {
  const PayloadTables t{};
  if (dense)
    return decodeEntries<kP, 0, false, false, false, true>(sr, t, h, components, quantized, entries, vertex_count,
                                                           nullptr, nullptr, 0, indices, values, nullptr, nullptr, nullptr);
  return decodeEntries<kP, 0, true, false, false, true>(sr, t, h, components, quantized, entries, vertex_count,
                                                        nullptr, nullptr, 0, indices, values, nullptr, nullptr, nullptr);
}

/// decodeEntries of a payload with one rANS state (format 10.0, fewer than kOneStateSymbols
/// symbols), out of line and without the loops for three components: small payloads.
template <uint32_t kP>
MORPHPACK_RT_NOINLINE inline const char* decodeOneStateEntries(
    SymbolReader& sr, const PayloadTables& t, const PayloadHeader& h, uint32_t components, bool quantized,
    uint32_t entries, uint32_t vertex_count, const uint32_t* ref_indices, const int32_t* ref_values,
    uint32_t ref_entries, uint32_t* indices, uint32_t* values, bool dense, bool parity, const GraphView* graph,
    int32_t* dense_values, const int32_t* ref_dense, uint8_t* tokens) {
  if (dense)
    return decodeEntries<kP, 0, false, false, false, false, true>(sr, t, h, components, quantized, entries, vertex_count, ref_indices, ref_values, ref_entries, indices, values, graph, dense_values, ref_dense);
  if constexpr (kP >= kPredictNeighbours) {
    if (h.graph_contexts && parity)
      return decodeEntries<kP, 0, true, true, true, false, true>(sr, t, h, components, true, entries, vertex_count, nullptr, nullptr, 0, indices, values, graph, dense_values, ref_dense, tokens);
    if (h.graph_contexts)
      return decodeEntries<kP, 0, true, false, true, false, true>(sr, t, h, components, true, entries, vertex_count, nullptr, nullptr, 0, indices, values, graph, dense_values, ref_dense, tokens);
  }
  if (parity)
    return decodeEntries<kP, 0, true, true, false, false, true>(sr, t, h, components, true, entries, vertex_count, ref_indices, ref_values, ref_entries, indices, values, graph, dense_values, ref_dense);
  return decodeEntries<kP, 0, true, false, false, false, true>(sr, t, h, components, quantized, entries, vertex_count, ref_indices, ref_values, ref_entries, indices, values, graph, dense_values, ref_dense);
}

template <uint32_t kP>
inline const char* decodeEntriesFor(SymbolReader& sr, const PayloadTables& t, const PayloadHeader& h,
                                    uint32_t components, bool quantized, uint32_t entries,
                                    uint32_t vertex_count, const uint32_t* ref_indices,
                                    const int32_t* ref_values, uint32_t ref_entries,
                                    uint32_t* indices, uint32_t* values, bool dense, bool parity,
                                    const GraphView* graph = nullptr, int32_t* dense_values = nullptr,
                                    const int32_t* ref_dense = nullptr, uint8_t* tokens = nullptr) {
  if (h.one_state)
    return decodeOneStateEntries<kP>(sr, t, h, components, quantized, entries, vertex_count, ref_indices, ref_values,
                                     ref_entries, indices, values, dense, parity, graph, dense_values, ref_dense, tokens);
  if (kP >= kPredictNeighbours && h.graph_contexts)
    return decodeGraphContextEntries<kP>(sr, t, h, components, entries, vertex_count, indices, values, graph,
                                         dense_values, ref_dense, tokens, parity);
  if (parity)
    return decodeParityEntries<kP>(sr, t, h, components, entries, vertex_count, ref_indices, ref_values, ref_entries,
                                   indices, values, graph, dense_values, ref_dense);
  if (components == 3 && !dense)
    return decodeEntries<kP, 3, true>(sr, t, h, 3, quantized, entries, vertex_count, ref_indices, ref_values, ref_entries, indices, values, graph, dense_values, ref_dense);
  if (dense)
    return decodeEntries<kP, 0, false>(sr, t, h, components, quantized, entries, vertex_count, ref_indices, ref_values, ref_entries, indices, values, graph, dense_values, ref_dense);
  return decodeEntries<kP, 0, true>(sr, t, h, components, quantized, entries, vertex_count, ref_indices, ref_values, ref_entries, indices, values, graph, dense_values, ref_dense);
}
}  // namespace detail

/// Decodes one packed payload. `storage`/`components`/`entries`/`vertex_count` come from the
/// channel descriptor. For predictors 2 and 3, `ref_indices`/`ref_values` hold the reference
/// channel's decoded indices and quantized values (`ref_entries` entries, same components).
/// Writes `entries` indices (sparse storages only; may be null for dense) and
/// entries * components value words (int32 for quantized, float32 bit patterns otherwise).
/// `tables` must hold kTableScratchWords words. `version`: the payload rules of the file's
/// major version (readPayloadHeader). Formats 2.0 and later: predictors 4..8 need
/// `graph`, the prediction graph of the channel's base (vertex_count vertices), and `dense_scratch`,
/// 3 * vertex_count * components int32 words followed by vertex_count * components bytes
/// (graph contexts, format 6.0), all zero, and zero again on return (kGraphScratchWordsPerVertex
/// words a vertex cover any component count). Predictor 8 (format 8.0) also needs the second
/// reference's indices and values (`ref2_indices`, `ref2_values`, `ref2_entries` entries).
/// Returns nullptr or an error message.
inline const char* decodePayload(const uint8_t* data, size_t size, uint32_t storage,
                                 uint32_t components, uint32_t entries, uint32_t vertex_count,
                                 const uint32_t* ref_indices, const int32_t* ref_values,
                                 uint32_t ref_entries, uint32_t* indices, uint32_t* values,
                                 uint32_t* tables, const GraphView* graph = nullptr,
                                 int32_t* dense_scratch = nullptr, PayloadVersion version = kPayloadV1,
                                 const TableGroup* table_groups = nullptr, size_t table_group_count = 0,
                                 const uint32_t* ref2_indices = nullptr, const int32_t* ref2_values = nullptr,
                                 uint32_t ref2_entries = 0) {
  if (storage > kSparseQuantized) return "unknown storage";
  if (components < 1 || components > 4) return "component count not in 1..4";
  if (entries > vertex_count) return "more entries than vertices";
  const bool dense = storage == kDenseFloat;
  if (dense && entries != vertex_count) return "dense channel entry count is not the vertex count";
  PayloadHeader h;
  if (const char* err = readPayloadHeader(data, size, storage, components, &h, version)) return err;
  const bool quantized = storage == kSparseQuantized;
  if (usesReferenceChannel(h.predictor, h.ref_distance) && (!ref_indices || !ref_values))
    return "reference channel is missing";
  if (hasSecondReference(h.predictor) && (!ref2_indices || !ref2_values)) return "second reference channel is missing";
  if (usesGraph(h.predictor) && (!graph || graph->vertex_count != vertex_count || !dense_scratch))
    return "graph predictor on a base without a prediction graph";
  if (entries == 0) {
    if (h.rans_size || (h.raw_size && !h.compact) || h.plain_prefix || h.plain_zero)
      return "packed payload of an empty channel has streams";
    for (size_t i = 0; i < h.raw_size; ++i)  // format 10.0: the rest is padding
      if (h.raw[i]) return "packed payload padding is not zero";
    return nullptr;
  }
  if (h.plain) {  // format 9.0: the raw stream holds every value's gamma code, in symbol order
    SymbolReader sr;
    if (h.plain_short) {  // format 11.0: the stream starts in the mode byte, maybe with the mask
      sr.initPrefixed(h.plain_prefix, kPlainModeBits, h.raw, h.raw_size);
      if (h.plain_zero) {
        h.plain_zero_mask = sr.bits(components);
        if (h.plain_zero_mask == 0) return "plain payload has an empty zero-component mask";
      }
    } else {
      sr.initBits(h.raw, h.raw_size, 0);
    }
    const char* err = h.predictor == kPredictZero
                          ? detail::decodePlainEntries<kPredictZero>(sr, h, components, quantized, entries,
                                                                     vertex_count, indices, values, dense)
                          : detail::decodePlainEntries<kPredictPrevious>(sr, h, components, quantized, entries,
                                                                         vertex_count, indices, values, dense);
    if (err) return err;
    if (sr.bad) return "plain payload has a malformed value code";
    if (h.plain_short) {  // format 11.0: the stream's first bits are in the mode byte
      const uint64_t read = sr.bitsRead() + kPlainModeBits;
      if (read < kPlainModeBits) {  // within the mode byte: its unused bits are zero
        if (h.raw_size != 0) return "raw bit stream length does not match its contents";
        if (h.plain_prefix >> read) return "raw bit stream padding is not zero";
        return nullptr;
      }
      const uint64_t bits = read - kPlainModeBits;
      if ((bits + 7) / 8 != h.raw_size) return "raw bit stream length does not match its contents";
      if (bits % 8 && (h.raw[h.raw_size - 1] >> (bits % 8)) != 0) return "raw bit stream padding is not zero";
      return nullptr;
    }
    const uint64_t bits = sr.bitsRead();
    if ((bits + 7) / 8 != h.raw_size) return "raw bit stream length does not match its contents";
    if (bits % 8 && (h.raw[h.raw_size - 1] >> (bits % 8)) != 0) return "raw bit stream padding is not zero";
    return nullptr;
  }
  // The frequencies of every context, then their tables, one after the other in `tables`.
  BitReader br;
  br.init(h.raw, h.raw_size);
  uint16_t freq[kMaxContexts][kTokenCount];
  uint32_t nsym[kMaxContexts], pb[kMaxContexts];
  // Contexts 0..2 are the gap contexts (0..3 with graph contexts), the value contexts follow.
  const uint32_t gaps = h.graph_contexts ? kGraphGapContexts : kGapContexts;
  const uint32_t first = dense ? gaps : 0;
  const uint32_t count = gaps + components * (h.graph_contexts ? kGraphValueClasses : kValueClasses);
  const TableGroup* shared = nullptr;
  if (h.shared_tables) {
    for (size_t g = 0; g < table_group_count && !shared; ++g)
      if (table_groups[g].graph_contexts == h.graph_contexts && table_groups[g].components == components)
        shared = &table_groups[g];
    if (!shared) return "shared-table bit on a payload whose layout has no tables in the file";
  }
  // Format 10.0: one bit set says every context takes a shared table (its index alone), or the
  // unused table where the group has none.
  const bool all_shared = shared && h.compact && br.read(1);
  for (uint32_t c = first; c < count; ++c) {
    const uint32_t n = shared ? shared->tables[c] : 0;
    if (all_shared && n == 0) {
      nsym[c] = 1;
      pb[c] = 0;
      freq[c][0] = 1;
      continue;
    }
    if (n && (all_shared || br.read(1))) {  // format 7.0: this context takes one of the file's tables
      const uint32_t j = br.read(tableIndexBits(n));
      if (j >= n) return "packed payload names a shared table the file does not have";
      const TableGroup::Frequencies& f = shared->freqs[shared->first[c] + j];
      nsym[c] = f.nsym;
      pb[c] = f.pb;
      std::memcpy(freq[c], f.freq, sizeof(uint16_t) * f.nsym);
      continue;
    }
    if (const char* err = readFrequencies(br, freq[c], &nsym[c], &pb[c], h.compact)) return err;
  }
  detail::PayloadTables t;
  t.slots = tables;
  uint32_t offset = 0;
  for (uint32_t c = first; c < count; ++c) {
    buildTable(freq[c], nsym[c], c < gaps, tables + offset);
    t.context[c] = offset | ((1u << pb[c]) - 1) << 16 | pb[c] << 26;
    offset += 1u << pb[c];
  }
  SymbolReader sr;
  h.one_state = h.compact && uint64_t(entries) * (components + (dense ? 0 : 1)) < kOneStateSymbols;
  if (!(h.one_state ? sr.initOne(h.rans, h.rans_size) : sr.init(h.rans, h.rans_size)))
    return "packed payload has a malformed entropy-coded stream";
  sr.initBits(h.raw, h.raw_size, br.bitsRead());
  const char* err;
  switch (h.predictor) {
    case kPredictZero: err = detail::decodeEntriesFor<kPredictZero>(sr, t, h, components, quantized, entries, vertex_count, ref_indices, ref_values, ref_entries, indices, values, dense, h.parity); break;
    case kPredictPrevious: err = detail::decodeEntriesFor<kPredictPrevious>(sr, t, h, components, quantized, entries, vertex_count, ref_indices, ref_values, ref_entries, indices, values, dense, h.parity); break;
    case kPredictReference: err = detail::decodeEntriesFor<kPredictReference>(sr, t, h, components, quantized, entries, vertex_count, ref_indices, ref_values, ref_entries, indices, values, dense, h.parity); break;
    case kPredictReferenceGradient: err = detail::decodeEntriesFor<kPredictReferenceGradient>(sr, t, h, components, quantized, entries, vertex_count, ref_indices, ref_values, ref_entries, indices, values, dense, h.parity); break;
    default: {
      // Graph predictors: the channel's decoded integers and the reference's, vertex-major.
      const size_t words = size_t(vertex_count) * components;
      int32_t* ref_dense = nullptr;
      // Graph contexts: the tokens + 1 of each decoded vertex, after the two dense arrays.
      uint8_t* tokens = h.graph_contexts ? reinterpret_cast<uint8_t*>(dense_scratch + 3 * words) : nullptr;
      if (h.ref_distance != 0) {
        ref_dense = dense_scratch + words;
        for (uint32_t r = 0; r < ref_entries; ++r)
          for (uint32_t k = 0; k < components; ++k)
            ref_dense[size_t(ref_indices[r]) * components + k] = ref_values[size_t(r) * components + k];
      }
      // Predictor 8: the second reference right after the first (decodeEntries finds it there).
      int32_t* ref2_dense = hasSecondReference(h.predictor) ? dense_scratch + 2 * words : nullptr;
      if (ref2_dense)
        for (uint32_t r = 0; r < ref2_entries; ++r)
          for (uint32_t k = 0; k < components; ++k)
            ref2_dense[size_t(ref2_indices[r]) * components + k] = ref2_values[size_t(r) * components + k];
      if (h.predictor == kPredictNeighbours)
        err = detail::decodeEntriesFor<kPredictNeighbours>(sr, t, h, components, true, entries, vertex_count, nullptr, nullptr, 0, indices, values, false, h.parity, graph, dense_scratch, ref_dense, tokens);
      else if (h.predictor == kPredictMirrorResidual)
        err = detail::decodeEntriesFor<kPredictMirrorResidual>(sr, t, h, components, true, entries, vertex_count, nullptr, nullptr, 0, indices, values, false, h.parity, graph, dense_scratch, ref_dense, tokens);
      else if (h.predictor == kPredictNeighbourResidual)
        err = detail::decodeEntriesFor<kPredictNeighbourResidual>(sr, t, h, components, true, entries, vertex_count, nullptr, nullptr, 0, indices, values, false, h.parity, graph, dense_scratch, ref_dense, tokens);
      else if (h.predictor == kPredictTwoResiduals)
        err = detail::decodeEntriesFor<kPredictTwoResiduals>(sr, t, h, components, true, entries, vertex_count, nullptr, nullptr, 0, indices, values, false, h.parity, graph, dense_scratch, ref_dense, tokens);
      else
        err = detail::decodeEntriesFor<kPredictMirror>(sr, t, h, components, true, entries, vertex_count, nullptr, nullptr, 0, indices, values, false, h.parity, graph, dense_scratch, ref_dense, tokens);
      // Leave the scratch zero.
      if (err) {
        std::memset(dense_scratch, 0, words * 4);
        if (tokens) std::memset(tokens, 0, words);
      } else {
        for (uint32_t e = 0; e < entries; ++e)
          for (uint32_t k = 0; k < components; ++k) dense_scratch[size_t(indices[e]) * components + k] = 0;
        if (tokens)
          for (uint32_t e = 0; e < entries; ++e)
            for (uint32_t k = 0; k < components; ++k) tokens[size_t(indices[e]) * components + k] = 0;
      }
      if (ref_dense)
        for (uint32_t r = 0; r < ref_entries; ++r)
          for (uint32_t k = 0; k < components; ++k) ref_dense[size_t(ref_indices[r]) * components + k] = 0;
      if (ref2_dense)
        for (uint32_t r = 0; r < ref2_entries; ++r)
          for (uint32_t k = 0; k < components; ++k) ref2_dense[size_t(ref2_indices[r]) * components + k] = 0;
      break;
    }
  }
  if (err) return err;
  if (!sr.finished()) return "entropy-coded stream does not end where it should (corrupted)";
  const uint64_t bits = sr.bitsRead();
  if (h.compact) {  // format 10.0: the raw stream, then zero bits and bytes to the end
    const size_t used = size_t((bits + 7) / 8);
    if (bits > uint64_t(h.raw_size) * 8) return "raw bit stream length does not match its contents";
    if (bits % 8 && (h.raw[used - 1] >> (bits % 8)) != 0) return "raw bit stream padding is not zero";
    for (size_t i = used; i < h.raw_size; ++i)
      if (h.raw[i]) return "packed payload padding is not zero";
    return nullptr;
  }
  if ((bits + 7) / 8 != h.raw_size) return "raw bit stream length does not match its contents";
  if (bits % 8 && (h.raw[h.raw_size - 1] >> (bits % 8)) != 0) return "raw bit stream padding is not zero";
  return nullptr;
}

/// Graph record contexts (docs/format-packed.md, "Prediction graph").
inline uint32_t graphCountContext(uint32_t prev_count) { return prev_count == 0 ? 0 : prev_count <= 2 ? 1 : 2; }
inline uint32_t graphGapContext(uint32_t rank) { return 3 + (rank < 2 ? rank : 2); }
inline uint32_t graphMirrorContext(uint32_t prev_symbol) { return 6 + (prev_symbol == 1 ? 0 : prev_symbol == 0 ? 1 : 2); }
inline uint32_t graphFlagContext(uint32_t prev_flag) { return 9 + (prev_flag != 0); }
constexpr uint32_t kMaxMirrorCandidates = 2 * kMaxGraphNeighbours;

/// The graph so far while a graph record is read or written: the lower-index neighbours of the
/// vertices before the current one (CSR) and, for each vertex, the later vertices that have it
/// as a neighbour (linked lists), so that a vertex's known adjacency can be listed.
struct GraphState {
  std::vector<uint32_t> first, neighbours, mirror;
  std::vector<uint32_t> upper_head, upper_next, upper_vertex;  // kNoMirror ends a list
  void reset(uint32_t vertex_count) {
    first.assign(size_t(vertex_count) + 1, 0);
    mirror.assign(vertex_count, kNoMirror);
    upper_head.assign(vertex_count, kNoMirror);
    neighbours.clear();
    upper_next.clear();
    upper_vertex.clear();
  }
  /// Records j (< i) as a lower-index neighbour of i.
  void add(uint32_t i, uint32_t j) {
    neighbours.push_back(j);
    upper_vertex.push_back(i);
    upper_next.push_back(upper_head[j]);
    upper_head[j] = uint32_t(upper_vertex.size() - 1);
  }
  /// The mirror candidates of vertex i (whose mirror m = mirror[i] is < i): the mirrors x < i
  /// of every known neighbour y of m (y in m's lower-index neighbours, and the 16 largest of
  /// the vertices below i that have m as a neighbour), distinct, descending, at most
  /// kMaxMirrorCandidates (the largest). Returns their count.
  uint32_t candidates(uint32_t i, uint32_t* out) const {
    const uint32_t m = mirror[i];
    uint32_t n = 0;
    auto consider = [&](uint32_t y) {
      const uint32_t x = mirror[y];
      if (x == kNoMirror || x >= i) return;
      // Insert into the descending list, dropping duplicates and what falls off the end.
      uint32_t at = 0;
      while (at < n && out[at] > x) ++at;
      if (at < n && out[at] == x) return;
      if (at == kMaxMirrorCandidates) return;
      if (n < kMaxMirrorCandidates) ++n;
      for (uint32_t k = n - 1; k > at; --k) out[k] = out[k - 1];
      out[at] = x;
    };
    for (uint32_t q = first[m]; q < first[m + 1]; ++q) consider(neighbours[q]);
    // The latest kMaxGraphNeighbours of those that list m (bounds the work per vertex).
    uint32_t walked = 0;
    for (uint32_t e = upper_head[m]; e != kNoMirror && walked < kMaxGraphNeighbours; e = upper_next[e], ++walked)
      consider(upper_vertex[e]);
    return n;
  }
};

/// Decodes one graph record of a base of `vertex_count` vertices into `g` (first: vertex_count
/// + 1 offsets into neighbours; mirror). `tables` must hold kTableScratchWords words. Returns
/// nullptr or an error message. Checks vertex_count + neighbours <= 16 * size (before it
/// allocates for the vertices, and as the neighbours come), so it allocates at most 3 words
/// per vertex and per neighbour: 192 bytes per record byte.
/// `mirror_only` (the record of a derived graph, format 5.0): the record holds the mirror symbols
/// alone; `g` receives the mirror map and no neighbours (buildNeighbours gives them).
inline const char* decodeGraph(const uint8_t* data, size_t size, uint32_t vertex_count, GraphState* g,
                               uint32_t* tables, bool mirror_only = false) {
  if (uint64_t(vertex_count) > uint64_t(size) * kMaxGraphItemsPerByte)
    return "prediction graph record is too short for its vertex count";
  const uint8_t* p = data;
  const uint8_t* end = data + size;
  uint32_t rs, ws;
  if (!readVarint(p, end, &rs) || !readVarint(p, end, &ws)) return "prediction graph has malformed stream sizes";
  if (uint64_t(rs) + ws > uint64_t(end - p)) return "prediction graph streams run past its end";
  for (const uint8_t* q = p + rs + ws; q < end; ++q)
    if (*q) return "prediction graph padding is not zero";
  g->reset(vertex_count);
  if (vertex_count == 0) return rs || ws ? "prediction graph of an empty base has streams" : nullptr;
  BitReader br;
  br.init(p + rs, ws);
  uint16_t freq[kGraphContexts][kTokenCount];
  uint32_t nsym[kGraphContexts], pb[kGraphContexts], context[kGraphContexts];
  for (uint32_t c = 0; c < kGraphContexts; ++c)
    if (const char* err = readFrequencies(br, freq[c], &nsym[c], &pb[c])) return err;
  uint32_t offset = 0;
  for (uint32_t c = 0; c < kGraphContexts; ++c) {
    buildTable(freq[c], nsym[c], false, tables + offset);
    context[c] = offset | ((1u << pb[c]) - 1) << 16 | pb[c] << 26;
    offset += 1u << pb[c];
  }
  SymbolReader sr;
  if (!sr.init(p, rs)) return "prediction graph has a malformed entropy-coded stream";
  sr.initBits(p + rs, ws, br.bitsRead());
  uint32_t prev_count = 0, prev_symbol = 1, prev_flag = 1;
  int64_t prev_mirror = -1;
  uint32_t cand[kMaxMirrorCandidates];
  uint32_t list[kMaxGraphNeighbours + kMaxMirrorCandidates];
  for (uint32_t i = 0; i < vertex_count; ++i) {
    g->first[i] = uint32_t(g->neighbours.size());
    const uint32_t s = sr.value(sr.decode(true, tables, context[graphMirrorContext(prev_symbol)]));
    prev_symbol = s;
    if (s != 0) {
      const int64_t m = prev_mirror + 1 + int64_t(int32_t(unzigzag(s - 1)));
      if (m < 0 || m >= int64_t(vertex_count)) return "prediction graph mirror vertex is out of range";
      g->mirror[i] = uint32_t(m);
      prev_mirror = m;
    }
    if (mirror_only) continue;
    uint32_t n = 0;
    if (g->mirror[i] < i) {
      const uint32_t nc = g->candidates(i, cand);
      for (uint32_t c = 0; c < nc; ++c) {
        prev_flag = sr.value(sr.decode(true, tables, context[graphFlagContext(prev_flag)]));
        if (prev_flag > 1) return "prediction graph candidate flag is not 0 or 1";
        if (prev_flag) list[n++] = cand[c];
      }
    }
    const uint32_t rest = sr.value(sr.decode(true, tables, context[graphCountContext(prev_count)]));
    prev_count = rest;
    if (uint64_t(rest) + n > kMaxGraphNeighbours || uint64_t(rest) + n > i)
      return "prediction graph gives a vertex too many lower-index neighbours";
    if (uint64_t(vertex_count) + g->neighbours.size() + rest + n > uint64_t(size) * kMaxGraphItemsPerByte)
      return "prediction graph record is too short for its neighbours";
    int64_t j = i;
    for (uint32_t t = 0; t < rest; ++t) {
      j = j - 1 - int64_t(sr.value(sr.decode(true, tables, context[graphGapContext(t)])));
      if (j < 0) return "prediction graph neighbour index is below 0";
      list[n++] = uint32_t(j);
    }
    // Merge into descending order; neighbours must be distinct.
    for (uint32_t a = 1; a < n; ++a)
      for (uint32_t b2 = a; b2 > 0 && list[b2 - 1] < list[b2]; --b2) std::swap(list[b2 - 1], list[b2]);
    for (uint32_t a = 0; a < n; ++a) {
      if (a > 0 && list[a] == list[a - 1]) return "prediction graph lists a neighbour twice";
      g->add(i, list[a]);
    }
  }
  if (mirror_only) std::fill(g->first.begin(), g->first.end(), 0u);
  g->first[vertex_count] = uint32_t(g->neighbours.size());
  if (!sr.finished()) return "prediction graph entropy-coded stream does not end where it should (corrupted)";
  const uint64_t bits = sr.bitsRead();
  if ((bits + 7) / 8 != ws) return "prediction graph raw bit stream length does not match its contents";
  if (bits % 8 && (p[rs + ws - 1] >> (bits % 8)) != 0) return "prediction graph raw bit stream padding is not zero";
  return nullptr;
}

/// The first byte of a graph record in a format 5.0 file: the 2.0 record follows, or only its
/// mirror symbols (the neighbours are derived from the base's faces: buildNeighbours).
constexpr uint8_t kGraphStored = 0;
constexpr uint8_t kGraphDerived = 1;
constexpr uint32_t kFormatMajor5 = 5;               ///< container version with derived graphs
constexpr uint32_t kFormatMajor6 = 6;               ///< container version with graph contexts (5.0 + mode bit 5)
constexpr uint32_t kFormatMajor7 = 7;               ///< container version with shared tables (6.0 + TABS + mode bit 6)
constexpr uint32_t kFormatMajor8 = 8;               ///< container version with predictor 8 (7.0, TABS optional)
constexpr uint32_t kFormatMajor9 = 9;               ///< container version with plain payloads (8.0, GRPH optional)
constexpr uint32_t kFormatMajor10 = 10;             ///< container version of 9.0 with the compact payload framing
constexpr uint32_t kFormatMajor11 = 11;             ///< container version of 10.0 with short plain payloads

/// FNV-1a 64 of the u32 `v` as 4 little-endian bytes, continuing `h`.
inline uint64_t fnvU32(uint64_t h, uint32_t v) {
  for (int b = 0; b < 4; ++b) h = (h ^ ((v >> (8 * b)) & 0xffu)) * 0x100000001b3ull;
  return h;
}
constexpr uint64_t kFnvBasis = 0xcbf29ce484222325ull;
/// position_hash of a base (docs/format.md, BASE): over the f32 bit patterns, vertex-major.
inline uint64_t positionHash(const float* positions, uint32_t vertex_count) {
  uint64_t h = kFnvBasis;
  for (size_t i = 0; i < size_t(vertex_count) * 3; ++i) {
    uint32_t b;
    std::memcpy(&b, &positions[i], 4);
    h = fnvU32(h, b);
  }
  return h;
}
/// topology_hash of a base: the face count, then each face's size and vertex indices.
/// `face_sizes` null: `face_count` triangles.
inline uint64_t topologyHash(const uint32_t* face_sizes, size_t face_count, const uint32_t* indices) {
  uint64_t h = fnvU32(kFnvBasis, uint32_t(face_count));
  size_t k = 0;
  for (size_t f = 0; f < face_count; ++f) {
    const uint32_t n = face_sizes ? face_sizes[f] : 3;
    h = fnvU32(h, n);
    for (uint32_t t = 0; t < n; ++t) h = fnvU32(h, indices[k++]);
  }
  return h;
}

/// The lower-index neighbours of every vertex of a base (docs/format-packed.md, "Derived
/// graphs"): along the polygon edges of its faces, except where vertices share the very same
/// position (the same three f32 bit patterns, -0 equal to +0), where a vertex with coincident
/// lower-index vertices takes those (nearest first) and the first vertex of each position takes
/// the first vertices of the positions its corners share an edge with; each list descending,
/// distinct, the 16 largest. `face_sizes` null: `face_count` triangles. `first` receives
/// vertex_count + 1 offsets into `neighbours`. Returns nullptr or an error message.
inline const char* buildNeighbours(const float* positions, uint32_t vertex_count, const uint32_t* face_sizes,
                                   size_t face_count, const uint32_t* indices, size_t index_count,
                                   std::vector<uint32_t>* first, std::vector<uint32_t>* neighbours) {
  const uint32_t vc = vertex_count;
  std::vector<std::vector<uint32_t>> low(vc);
  size_t at = 0;
  for (size_t f = 0; f < face_count; ++f) {
    const uint32_t n = face_sizes ? face_sizes[f] : 3;
    if (n > index_count - at) return "prediction graph: face list is truncated";
    for (uint32_t t = 0; t < n; ++t) {
      uint32_t a = indices[at + t], b = indices[at + (t + 1) % n];
      if (a >= vc || b >= vc) return "prediction graph: face index out of range";
      if (a == b) continue;
      if (a < b) std::swap(a, b);
      low[a].push_back(b);
    }
    at += n;
  }
  // Coincident vertices.
  auto bitsOf = [&](uint32_t i, int a) {
    float f = positions[3 * size_t(i) + a];
    if (f == 0) f = 0;  // -0 and +0 coincide
    uint32_t b;
    std::memcpy(&b, &f, 4);
    return b;
  };
  std::vector<uint32_t> order(vc);
  for (uint32_t i = 0; i < vc; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) {
    for (int a = 0; a < 3; ++a)
      if (bitsOf(x, a) != bitsOf(y, a)) return bitsOf(x, a) < bitsOf(y, a);
    return x < y;
  });
  std::vector<uint32_t> rep(vc);
  bool any = false;
  for (uint32_t k = 0; k < vc; ++k) {
    const uint32_t i = order[k];
    const bool same = k > 0 && bitsOf(order[k - 1], 0) == bitsOf(i, 0) && bitsOf(order[k - 1], 1) == bitsOf(i, 1) &&
                      bitsOf(order[k - 1], 2) == bitsOf(i, 2);
    rep[i] = same ? rep[order[k - 1]] : i;
    any = any || same;
  }
  if (any) {
    // Edges between positions, by their first vertices.
    std::vector<std::vector<uint32_t>> welded(vc);
    for (uint32_t a = 0; a < vc; ++a)
      for (uint32_t b : low[a]) {
        const uint32_t ra = rep[a], rb = rep[b];
        if (ra == rb) continue;
        if (ra > rb) welded[ra].push_back(rb);
        else welded[rb].push_back(ra);
      }
    for (uint32_t k = 0; k < vc; ++k) {
      const uint32_t i = order[k];
      std::vector<uint32_t>& l = low[i];
      l.clear();
      if (rep[i] == i) {
        l = std::move(welded[i]);
      } else {  // the coincident vertices below it, nearest first
        for (uint32_t q = k; q-- > 0 && rep[order[q]] == rep[i] && l.size() < kMaxGraphNeighbours;) l.push_back(order[q]);
      }
    }
  }
  first->assign(size_t(vc) + 1, 0);
  neighbours->clear();
  for (uint32_t i = 0; i < vc; ++i) {
    std::vector<uint32_t>& l = low[i];
    std::sort(l.begin(), l.end(), [](uint32_t x, uint32_t y) { return x > y; });
    l.erase(std::unique(l.begin(), l.end()), l.end());
    if (l.size() > kMaxGraphNeighbours) l.resize(kMaxGraphNeighbours);
    (*first)[i] = uint32_t(neighbours->size());
    neighbours->insert(neighbours->end(), l.begin(), l.end());
    std::vector<uint32_t>().swap(l);
  }
  (*first)[vc] = uint32_t(neighbours->size());
  return nullptr;
}

// ---------------------------------------------------------------------------------------------
// Block layout (format 3.0; docs/format-block.md): the payload of a sparse-quantized channel is
// a sequence of blocks of 128 entries (the last may hold fewer), each a small header of bit
// widths followed by bit-packed fields, no entropy coding. A field packs entry e into lane
// e % 4 (four interleaved streams of 32-bit words), so that unpacking shifts four entries at
// once by the same amount: the loops, specialized per width, vectorize.

constexpr uint32_t kFormatMajor3 = 3;               ///< container version of the block layout
constexpr uint32_t kBlockEntries = 128;             ///< entries per block (the last may have fewer)
constexpr uint32_t kBlockLanes = 4;                 ///< a field is 4 interleaved lanes of 32-bit words
constexpr uint32_t kBlockMaxIndexBits = 26;         ///< index offsets are < 2^26 (kMaxVertexCount)
constexpr uint32_t kBlockMaxValueBits = 32;
constexpr uint8_t kBlockDeltaFlag = 0x80;           ///< value width byte: residuals from the previous entry
constexpr uint8_t kBlockWidthMask = 0x3f;

namespace detail {
inline uint32_t load32(const uint8_t* p) {
  uint32_t w;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  std::memcpy(&w, p, 4);
#else
  w = uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
#endif
  return w;
}
/// Bytes of a field of width w for a block of m entries: 4 lanes of the words that hold their
/// first ceil(m / 4) numbers (w words each for a full block).
inline size_t fieldBytes(uint32_t m, uint32_t w) {
  return size_t(16) * ((size_t(m + kBlockLanes - 1) / kBlockLanes * w + 31) / 32);
}
/// Largest block: header (4 + 1 + 4 bytes) and full fields.
constexpr size_t kBlockMaxBytes = 9 + 16 * (kBlockMaxIndexBits + 4 * kBlockMaxValueBits);
#if defined(__GNUC__)
/// Four lanes at once (GCC/Clang vector extension: SSE2 / NEON).
typedef uint32_t Lanes __attribute__((vector_size(16)));
#else
struct Lanes {  // portable fallback with the same operations
  uint32_t v[4];
  Lanes operator>>(uint32_t s) const { return {{v[0] >> s, v[1] >> s, v[2] >> s, v[3] >> s}}; }
  Lanes operator<<(uint32_t s) const { return {{v[0] << s, v[1] << s, v[2] << s, v[3] << s}}; }
  Lanes operator|(const Lanes& o) const { return {{v[0] | o.v[0], v[1] | o.v[1], v[2] | o.v[2], v[3] | o.v[3]}}; }
  Lanes operator-(const Lanes& o) const { return {{v[0] - o.v[0], v[1] - o.v[1], v[2] - o.v[2], v[3] - o.v[3]}}; }
  Lanes operator&(uint32_t m) const { return {{v[0] & m, v[1] & m, v[2] & m, v[3] & m}}; }
};
#endif
inline Lanes loadLanes(const uint8_t* p) {
  Lanes v;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  std::memcpy(&v, p, 16);
#else
  uint32_t w[4];
  for (int l = 0; l < 4; ++l) w[l] = load32(p + 4 * l);
  std::memcpy(&v, w, 16);
#endif
  return v;
}
/// out[e] for the 128 entries of a field of width W at p: entry e = 4i + l is bits
/// [i * W, i * W + W) of lane l, whose word j is at p + 16j + 4l. Reads the 16 * W bytes of
/// a full field.
template <uint32_t W>
inline void unpackField(const uint8_t* p, uint32_t* out) {
  if (W == 0) {
    std::memset(out, 0, kBlockEntries * 4);
    return;
  }
  const uint32_t mask = W == 32 ? 0xffffffffu : (1u << W) - 1;
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC unroll 32
#elif defined(__clang__)
#pragma unroll
#endif
  for (uint32_t i = 0; i < kBlockEntries / kBlockLanes; ++i) {
    const uint32_t bit = i * W, j = bit >> 5, sh = bit & 31;
    Lanes v = loadLanes(p + 16 * j) >> sh;
    if (sh + W > 32) v = v | (loadLanes(p + 16 * (j + 1)) << ((32 - sh) & 31));  // sh > 0 here
    v = v & mask;
    std::memcpy(out + i * kBlockLanes, &v, 16);
  }
}
using UnpackFn = void (*)(const uint8_t*, uint32_t*);
template <size_t... W>
constexpr std::array<UnpackFn, sizeof...(W)> makeUnpackers(std::index_sequence<W...>) {
  return {{&unpackField<uint32_t(W)>...}};
}
inline constexpr std::array<UnpackFn, kBlockMaxValueBits + 1> kUnpackers =
    makeUnpackers(std::make_index_sequence<kBlockMaxValueBits + 1>());

/// One decoded block: m entries, their vertex indices and the integers of each component
/// (entries m..127 hold unspecified values).
struct Block {
  uint32_t m = 0;
  uint32_t index[kBlockEntries];
  int32_t value[4][kBlockEntries];
};

/// Walks the blocks of a block-layout payload of `n` entries of `nc` components (kC: nc when
/// known at compile time, else 0) for a base of `vertex_count` vertices, validating each, and
/// calls sink(const Block&) for each. Returns nullptr or an error message; never reads outside
/// the payload.
template <uint32_t kC, class Sink>
inline const char* forEachBlock(const uint8_t* payload, size_t size, uint32_t components, uint32_t n,
                                uint32_t vertex_count, Sink&& sink) {
  const uint32_t nc = kC ? kC : components;
  Block b;
  uint32_t z[kBlockEntries];
  int32_t prev[4] = {0, 0, 0, 0};
  uint8_t tail[kBlockMaxBytes];
  size_t pos = 0;
  int64_t last = -1;
  for (uint32_t done = 0; done < n; done += b.m) {
    const uint32_t m = n - done < kBlockEntries ? n - done : kBlockEntries;
    b.m = m;
    const size_t header = 5 + nc;
    if (size - pos < header) return "block payload is truncated (block header)";
    const uint8_t* p = payload + pos;
    const uint32_t first = load32(p);
    const uint32_t wi = p[4];
    if (wi > kBlockMaxIndexBits) return "block index width is above 26 bits";
    size_t bytes = header + fieldBytes(m, wi);
    uint8_t wv[4];
    for (uint32_t k = 0; k < nc; ++k) {
      wv[k] = p[5 + k];
      if ((wv[k] & ~(kBlockDeltaFlag | kBlockWidthMask)) || (wv[k] & kBlockWidthMask) > kBlockMaxValueBits)
        return "block value width byte is not a width of 0..32 bits with the delta flag";
      bytes += fieldBytes(m, wv[k] & kBlockWidthMask);
    }
    if (size - pos < bytes) return "block payload is truncated (block fields)";
    if (m < kBlockEntries) {
      // A partial block's fields are shorter than the 128 entries unpacked: unpack from a
      // zero-padded copy so that no read leaves the payload.
      std::memset(tail, 0, sizeof tail);
      std::memcpy(tail, p, bytes);
      p = tail;
    }
    if (int64_t(first) <= last || first >= vertex_count) return "block first index is not above the previous block's last and below the vertex count";
    const uint8_t* f = p + header;
    kUnpackers[wi](f, z);
    f += fieldBytes(m, wi);
    // Fixed trip counts (entries past m are computed and ignored) so that the loops vectorize.
    for (uint32_t e = m; e < kBlockEntries; ++e) z[e] = z[m - 1];
    // Offsets are < 2^26: z[e] < z[e - 1] exactly when z[e] - z[e - 1] has bit 31 set. Four
    // differences at a time, then the last three.
    Lanes acc;
    std::memset(&acc, 0, sizeof acc);
    for (uint32_t e = 0; e + 4 < kBlockEntries; e += 4) {
      Lanes lo, hi;
      std::memcpy(&lo, z + e, 16);
      std::memcpy(&hi, z + e + 1, 16);
      acc = acc | (hi - lo);
    }
    uint32_t lanes[4];
    std::memcpy(lanes, &acc, 16);
    uint32_t bad = lanes[0] | lanes[1] | lanes[2] | lanes[3];
    for (uint32_t e = kBlockEntries - 3; e < kBlockEntries; ++e) bad |= z[e] - z[e - 1];
    if (bad >> 31) return "block index offsets decrease";
    for (uint32_t e = 0; e < kBlockEntries; ++e) b.index[e] = first + e + z[e];
    last = int64_t(b.index[m - 1]);
    if (last >= int64_t(vertex_count)) return "block index is not below the vertex count";
    for (uint32_t k = 0; k < nc; ++k) {
      const uint32_t w = wv[k] & kBlockWidthMask;
      kUnpackers[w](f, z);
      f += fieldBytes(m, w);
      int32_t* v = b.value[k];
      for (uint32_t e = 0; e < kBlockEntries; ++e) v[e] = int32_t(unzigzag(z[e]));
      if (wv[k] & kBlockDeltaFlag) {
        uint32_t s = uint32_t(prev[k]);
        for (uint32_t e = 0; e < m; ++e) v[e] = int32_t(s += uint32_t(v[e]));
      }
      prev[k] = v[m - 1];
    }
    sink(static_cast<const Block&>(b));
    pos += bytes;
  }
  if (pos != size) return "block payload has bytes after its last block";
  return nullptr;
}
}  // namespace detail

/// Decodes a block-layout payload (format 3.0, sparse-quantized channel of `n` entries of
/// `components` components, base of `vertex_count` vertices) into `indices` (n) and `values`
/// (n * components int32 words, vertex-major). Returns nullptr or an error message.
inline const char* decodeBlockPayload(const uint8_t* payload, size_t size, uint32_t components, uint32_t n,
                                      uint32_t vertex_count, uint32_t* indices, uint32_t* values) {
  if (components < 1 || components > 4) return "component count is not in 1..4";
  size_t at = 0;
  if (components == 3)
    return detail::forEachBlock<3>(payload, size, 3, n, vertex_count, [&](const detail::Block& b) {
      uint32_t* o = values + at * 3;
      for (uint32_t e = 0; e < b.m; ++e) {
        indices[at + e] = b.index[e];
        o[e * 3] = uint32_t(b.value[0][e]);
        o[e * 3 + 1] = uint32_t(b.value[1][e]);
        o[e * 3 + 2] = uint32_t(b.value[2][e]);
      }
      at += b.m;
    });
  return detail::forEachBlock<0>(payload, size, components, n, vertex_count, [&](const detail::Block& b) {
    for (uint32_t e = 0; e < b.m; ++e) {
      indices[at + e] = b.index[e];
      for (uint32_t k = 0; k < components; ++k) values[(at + e) * components + k] = uint32_t(b.value[k][e]);
    }
    at += b.m;
  });
}

/// out[index * components + k] += float(q) * weighted_step for every entry of a block-layout
/// payload, straight from its bytes (the same floats as accumulating the decoded channel).
inline const char* accumulateBlockPayload(const uint8_t* payload, size_t size, uint32_t components, uint32_t n,
                                          uint32_t vertex_count, float weighted_step, float* out) {
  if (components < 1 || components > 4) return "component count is not in 1..4";
  const float ws = weighted_step;
  if (components == 3)
    return detail::forEachBlock<3>(payload, size, 3, n, vertex_count, [out, ws](const detail::Block& b) {
      // The products first (vectorized, the same floats), then the scatter-add.
      float d[3][kBlockEntries];
      for (uint32_t k = 0; k < 3; ++k)
        for (uint32_t e = 0; e < kBlockEntries; ++e) d[k][e] = float(b.value[k][e]) * ws;
      for (uint32_t e = 0; e < b.m; ++e) {
        float* o = out + size_t(b.index[e]) * 3;
        o[0] += d[0][e];
        o[1] += d[1][e];
        o[2] += d[2][e];
      }
    });
  return detail::forEachBlock<0>(payload, size, components, n, vertex_count, [&](const detail::Block& b) {
    for (uint32_t e = 0; e < b.m; ++e)
      for (uint32_t k = 0; k < components; ++k) out[size_t(b.index[e]) * components + k] += float(b.value[k][e]) * ws;
  });
}

// ---------------------------------------------------------------------------------------------
// The container (docs/format.md).

inline uint32_t crc32(const uint8_t* data, size_t size, uint32_t crc = 0) {
  static const struct Table {
    uint32_t t[256];
    Table() {
      for (uint32_t i = 0; i < 256; ++i) {
        uint32_t c = i;
        for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        t[i] = c;
      }
    }
  } table;
  crc = ~crc;
  for (size_t i = 0; i < size; ++i) crc = table.t[(crc ^ data[i]) & 0xff] ^ (crc >> 8);
  return ~crc;
}

/// One base mesh of a file.
struct BaseInfo {
  std::string name;
  uint32_t vertex_count = 0;
  uint32_t mesh_index = 0;      ///< source mesh and primitive (glTF), else 0
  uint32_t primitive_index = 0;
  uint64_t position_hash = 0;  ///< the fingerprint of docs/format.md, BASE
  uint64_t topology_hash = 0;
};

/// One channel of a target.
struct ChannelInfo {
  uint8_t semantic = 0;
  uint8_t storage = 0;
  uint8_t components = 0;
  uint32_t set = 0;
  std::string name;
  uint32_t entries = 0;
  float step = 0;
  double error_bound = 0;
  uint32_t target = 0;
  const uint8_t* payload = nullptr;
  size_t payload_size = 0;
  int32_t ref = -1;       ///< packed: ordinal of the reference channel, or -1
  int32_t ref2 = -1;      ///< packed, predictor 8: ordinal of the second reference channel, or -1
  int32_t slot = -1;      ///< packed: scratch slot holding this channel while others need it
  bool uses_graph = false; ///< packed: its predictor reads its base's prediction graph
};

/// One target.
struct TargetInfo {
  std::string name;
  uint32_t base = 0;
  uint32_t first_channel = 0;  ///< ordinal of its first channel
  uint32_t channel_count = 0;
};

namespace detail {
/// out[idx[e] * nc + k] += w * delta(e, k) for one decoded channel (`val`: int32 words of a
/// quantized channel, accumulated as float(q) * (w * step), or float32 bit patterns).
inline void accumulateChannel(uint8_t storage, uint32_t nc, uint32_t n, const uint32_t* idx,
                              const uint32_t* val, float w, float step, float* out) {
  if (storage == kSparseQuantized) {
    const float ws = w * step;
    const int32_t* q = reinterpret_cast<const int32_t*>(val);
    if (nc == 3) {
      for (uint32_t e = 0; e < n; ++e) {
        float* o = out + size_t(idx[e]) * 3;
        o[0] += float(q[e * 3]) * ws;
        o[1] += float(q[e * 3 + 1]) * ws;
        o[2] += float(q[e * 3 + 2]) * ws;
      }
    } else {
      for (uint32_t e = 0; e < n; ++e)
        for (uint32_t k = 0; k < nc; ++k) out[size_t(idx[e]) * nc + k] += float(q[e * nc + k]) * ws;
    }
  } else {
    for (uint32_t e = 0; e < n; ++e)
      for (uint32_t k = 0; k < nc; ++k) {
        float f;
        std::memcpy(&f, &val[e * nc + k], 4);
        out[size_t(idx[e]) * nc + k] += w * f;
      }
  }
}
}  // namespace detail

/// The channels of one semantic of the targets of one base, decoded once (by
/// TargetFile::decodeTargets) into a compact sparse form, to blend them every frame without
/// entropy decoding: for each channel its vertex indices and its stored words (quantized
/// integers, or float32 bit patterns for float channels) with its step. Takes 4 bytes per
/// index plus 4 per component of each stored entry.
struct SparseTargets {
  struct Channel {
    uint32_t target = 0;   ///< the target (the index of its weight)
    uint8_t storage = 0;   ///< StorageCode
    uint32_t first = 0;    ///< its first entry in `indices` (its values start at first * components)
    uint32_t entries = 0;
    float step = 0;        ///< quantized channels: delta = float(int32(word)) * step
  };
  uint32_t components = 0;
  uint32_t vertex_count = 0;
  std::vector<Channel> channels;  ///< in file order
  std::vector<uint32_t> indices;
  std::vector<uint32_t> values;

  /// out[v * components + k] += sum over channels of weights[target] * delta(v, k); channels
  /// whose weight is 0 are skipped. The same floats, bit for bit, as TargetFile::accumulate.
  void accumulate(const float* weights, float* out) const {
    for (const Channel& c : channels)
      if (weights[c.target] != 0.0f)
        detail::accumulateChannel(c.storage, components, c.entries, indices.data() + c.first,
                                  values.data() + size_t(c.first) * components, weights[c.target],
                                  c.step, out);
  }
  /// Bytes held by the decoded data.
  size_t bytes() const {
    return channels.size() * sizeof(Channel) + (indices.size() + values.size()) * 4;
  }
};

/// A validated view of a target file held in memory (which must outlive it).
class TargetFile {
 public:
  /// Validates header, section table, checksums, BASE and TGTS (and the reference structure of
  /// packed payloads); reads format 1.x, 2.0, 3.0 (block layout), 4.0 (parity-coupled
  /// payloads), 5.0 (derived prediction graphs), 6.0 (graph contexts), 7.0 (shared tables), 8.0
  /// (two references), 9.0 (plain payloads) and 10.0 (the compact payload framing) and decodes the prediction graphs (GRPH; derived
  /// graphs wait for setBaseMesh) into memory it owns. Payload contents are validated when they
  /// are decoded. Whatever the object held before is dropped; when open fails the object is
  /// empty (no base, target or channel), as a new one is. A copy of an open TargetFile is
  /// independent of it (its graphs are its own); both read the same `data`.
  bool open(const uint8_t* data, size_t size, std::string* error);

  bool packed() const { return packed_; }
  /// 1, 2 (format 2.0 holds prediction graphs), 3 (format 3.0: the block layout), 4 (format
  /// 4.0: payloads may couple the parity of their components; prediction graphs optional), 5
  /// (derived prediction graphs), 6 (payloads may take their contexts from the graph), 7
  /// (shared tables), 8 (two references), 9 (plain payloads), 10 (the compact payload framing)
  /// or 11 (short plain payloads).
  uint32_t versionMajor() const { return version11_ ? 11 : version10_ ? 10 : version9_ ? 9 : version8_ ? 8 : version7_ ? 7 : version6_ ? 6 : version5_ ? 5 : version4_ ? 4 : version3_ ? 3 : version2_ ? 2 : 1; }
  size_t baseCount() const { return bases_.size(); }
  const BaseInfo& base(size_t i) const { return bases_[i]; }
  size_t targetCount() const { return targets_.size(); }
  const TargetInfo& target(size_t i) const { return targets_[i]; }
  size_t channelCount() const { return channels_.size(); }
  /// Channels are numbered in file order (target order, then channel order).
  const ChannelInfo& channel(size_t ordinal) const { return channels_[ordinal]; }
  /// Ordinal of the channel (semantic, set) of `target`, or -1.
  int32_t findChannel(size_t target, uint8_t semantic, uint32_t set = 0) const {
    const TargetInfo& t = targets_[target];
    for (uint32_t c = t.first_channel; c < t.first_channel + t.channel_count; ++c)
      if (channels_[c].semantic == semantic && channels_[c].set == set && semantic != kCustom)
        return int32_t(c);
    return -1;
  }
  /// True when base `base` has a prediction graph derived from its mesh's faces (format 5.0 and later)
  /// that setBaseMesh has not given yet: its channels that predict from the graph fail to decode.
  bool needsBaseMesh(uint32_t base) const {
    if (base >= base_graph_.size() || base_graph_[base] < 0) return false;
    return graphs_[size_t(base_graph_[base])].view.first == nullptr;
  }
  /// Gives the mesh of base `base` for its derived prediction graph: `vertex_count` positions (3
  /// floats each) and `face_count` faces of `face_sizes[f]` vertices each (null: triangles)
  /// whose vertex indices are `indices` (`index_count` of them) — exactly the base the file was
  /// packed from (checked against its position and topology hashes; a glTF primitive's triangle
  /// list, an OBJ's polygons). Derives the neighbours (buildNeighbours) once; a base without a
  /// derived graph needs nothing (true). Fails on another mesh.
  bool setBaseMesh(uint32_t base, const float* positions, uint32_t vertex_count, const uint32_t* face_sizes,
                   size_t face_count, const uint32_t* indices, size_t index_count, std::string* error);

  /// Bytes of scratch memory that decodeChannel, accumulate and decodeTargets need, at a pointer
  /// aligned to kScratchAlignment (8) bytes; at most kTableScratchWords * 4 +
  /// kMaxScratchBytesPerFileByte * (file size) (open refuses a file that would need more).
  size_t scratchBytes() const { return scratch_words_ * 4; }

  /// Decodes one channel: `indices` receives entries vertex indices (may be null for dense
  /// channels), `deltas` entries * components floats (quantized: float(q) * step). On failure
  /// both hold unspecified values.
  bool decodeChannel(size_t ordinal, uint32_t* indices, float* deltas, void* scratch,
                     size_t scratch_size, std::string* error) const;

  /// out[v * components + k] += sum over targets t of base `base` of weights[t] * delta_t(v, k)
  /// for the channel (semantic, set 0) of each target; targets with weight 0 are skipped
  /// (except as references). `weights` holds one weight per target of the file (targetCount(),
  /// indexed by target, whatever its base); `out` holds base(base).vertex_count * components
  /// floats, where components is that of the first such channel (all must agree). kCustom
  /// channels and sets other than 0 are never blended. Fails before it writes to `out` when an
  /// argument is wrong (base, scratch, disagreeing components, a base mesh that setBaseMesh has
  /// not given yet); a payload found corrupt while decoding fails after the channels before it
  /// were added: `out` then holds a partial sum and must be discarded.
  bool accumulate(uint32_t base, uint8_t semantic, const float* weights, float* out,
                  void* scratch, size_t scratch_size, std::string* error) const;

  /// Decodes the channel (semantic, set 0) of every target of base `base` into `out`, each once
  /// and in file order, to blend them with SparseTargets::accumulate. Reuses the memory of
  /// `out`: it allocates only when the data grows (4 * (1 + components) bytes per entry of all
  /// those channels together; more than 2^32 - 1 entries together fail). Fails as `accumulate`
  /// does; a failure leaves `out` empty (no channel, components and vertex_count 0; its memory
  /// kept), so that a later out->accumulate adds nothing.
  bool decodeTargets(uint32_t base, uint8_t semantic, SparseTargets* out, void* scratch,
                     size_t scratch_size, std::string* error) const;

 private:
  bool fail(std::string* error, const std::string& m) const { if (error) *error = m; return false; }
  /// Why `scratch` cannot be used (too small, null or misaligned), or nullptr.
  const char* scratchProblem(const void* scratch, size_t scratch_size) const {
    if (scratch_size < scratchBytes() || !scratch) return "scratch is too small";
    if (reinterpret_cast<uintptr_t>(scratch) % kScratchAlignment != 0) return "scratch is not 8-byte aligned";
    return nullptr;
  }
  /// Why the channels flagged (bit 0 or 1) in `needed` cannot be decoded before any is (a graph
  /// that waits for setBaseMesh), or nullptr.
  const char* decodeProblem(const uint8_t* needed) const {
    for (size_t c = 0; c < channels_.size(); ++c)
      if (needed[c] && channels_[c].uses_graph && needsBaseMesh(targets_[channels_[c].target].base))
        return kNeedsBaseMeshMessage;
    return nullptr;
  }
  static constexpr const char* kNeedsBaseMeshMessage =
      "its base's prediction graph is derived from the base mesh's faces (format 5.0 and later): give the mesh first (setBaseMesh)";
  bool decodeTargetsInto(uint32_t base, uint8_t semantic, SparseTargets* out, uint32_t* scratch,
                         std::string* error) const;
  // Decodes channel `c` into indices + values words. Its reference comes from `ref_indices` /
  // `ref_values` when given, else from its slot, which must be ready; so does predictor 8's
  // second reference (`ref2_indices` / `ref2_values`).
  const char* decodeRaw(uint32_t c, uint32_t* indices, uint32_t* values, uint32_t* tables,
                        uint32_t* slots, const uint32_t* ref_indices = nullptr,
                        const int32_t* ref_values = nullptr, const uint32_t* ref2_indices = nullptr,
                        const int32_t* ref2_values = nullptr) const;
  // The scratch after the tables: the slots (slot s at slot_offset_[s] words, a channel's values
  // right after its indices), one channel's indices (max_entries_ words) and values
  // (max_values_), the channel flags (a byte per channel), then the dense arrays.
  uint32_t* slotIndices(uint32_t* slots, int32_t s) const { return slots + slot_offset_[size_t(s)]; }
  uint32_t* tmpIndices(uint32_t* slots) const { return slots + slots_words_; }
  uint32_t* tmpValues(uint32_t* slots) const { return slots + slots_words_ + max_entries_; }
  uint8_t* channelFlags(uint32_t* slots) const {
    return reinterpret_cast<uint8_t*>(slots + slots_words_ + max_entries_ + max_values_);
  }
  /// Zeroes the dense arrays of the graph predictors (decodePayload keeps them zero after).
  void clearDense(uint32_t* scratch) const {
    if (scratch_words_ > dense_offset_) std::memset(scratch + dense_offset_, 0, (scratch_words_ - dense_offset_) * 4);
  }
  const char* decodeChain(uint32_t c, uint32_t* tables, uint32_t* slots) const;

  /// A prediction graph and the view of it that decoding reads. The view points into `state`
  /// (null where the graph waits for setBaseMesh), so a copy points into its own state.
  struct Graph {
    GraphState state;
    GraphView view;
    Graph() = default;
    Graph(const Graph& o) : state(o.state), view(o.view) { rebind(o.view); }
    Graph(Graph&&) noexcept = default;  // moved vectors keep their arrays: the view stays valid
    Graph& operator=(const Graph& o) {
      if (this != &o) {
        state = o.state;
        view = o.view;
        rebind(o.view);
      }
      return *this;
    }
    Graph& operator=(Graph&&) noexcept = default;
    void rebind(const GraphView& from) {
      view.first = from.first ? state.first.data() : nullptr;
      view.neighbours = from.neighbours ? state.neighbours.data() : nullptr;
      view.mirror = from.mirror ? state.mirror.data() : nullptr;
    }
  };
  bool openFile(const uint8_t* data, size_t size, std::string* error);
  bool packed_ = false;
  bool version2_ = false;
  bool version3_ = false;  ///< block layout: quantized payloads are blocks, float ones plain
  bool version4_ = false;  ///< 2.0's payloads and the parity bit; GRPH optional
  bool version5_ = false;  ///< 4.0's payloads; GRPH required, records with a kind byte (derived graphs)
  bool version6_ = false;  ///< as 5.0, payloads may have the graph-context bit
  bool version7_ = false;  ///< as 6.0, plus section 3 'TABS' and the shared-table bit
  bool version8_ = false;  ///< as 7.0 with 'TABS' optional, plus predictor 8
  bool version9_ = false;  ///< as 8.0 with 'GRPH' optional, plus the plain-coding bit
  bool version10_ = false;  ///< as 9.0, entropy-coded payloads in the compact framing
  bool version11_ = false;  ///< as 10.0, plain payloads in the short form
  bool tabs_ = false;      ///< section 3 is 'TABS' (7.0, and 8.0 with shared tables)
  std::vector<TableGroup> table_groups_;  ///< format 7.0: the groups of TABS
  PayloadVersion payload_version_ = kPayloadV1;
  std::vector<Graph> graphs_;
  std::vector<int32_t> base_graph_;  ///< per base: index into graphs_, or -1
  size_t dense_offset_ = 0;          ///< words from the start of the scratch to the dense arrays
  size_t table_words_ = 0;           ///< the rANS table area at the start of the scratch (none when unused)
  std::vector<BaseInfo> bases_;
  std::vector<TargetInfo> targets_;
  std::vector<ChannelInfo> channels_;
  size_t max_entries_ = 0;           ///< the most entries of a channel
  size_t max_values_ = 0;            ///< the most entries * components of a channel
  std::vector<size_t> slot_offset_;  ///< per slot: words from the first slot
  size_t slots_words_ = 0;           ///< words of all the slots
  size_t slot_count_ = 0;
  size_t scratch_words_ = 0;
};

namespace detail {
/// True when s[0..n) is well-formed UTF-8 (RFC 3629: no overlong forms, no surrogates, nothing
/// above U+10FFFF), as the format's strings must be.
inline bool validUtf8(const char* s, size_t n) {
  const unsigned char* p = reinterpret_cast<const unsigned char*>(s);
  size_t i = 0;
  while (i < n) {
    const unsigned c = p[i];
    if (c < 0x80) { ++i; continue; }
    size_t len;
    unsigned lo = 0x80, hi = 0xbf;  // the range of the second byte
    if (c >= 0xc2 && c <= 0xdf) len = 2;
    else if (c >= 0xe0 && c <= 0xef) { len = 3; if (c == 0xe0) lo = 0xa0; if (c == 0xed) hi = 0x9f; }
    else if (c >= 0xf0 && c <= 0xf4) { len = 4; if (c == 0xf0) lo = 0x90; if (c == 0xf4) hi = 0x8f; }
    else return false;
    if (n - i < len || p[i + 1] < lo || p[i + 1] > hi) return false;
    for (size_t k = 2; k < len; ++k)
      if ((p[i + k] & 0xc0) != 0x80) return false;
    i += len;
  }
  return true;
}
inline bool validUtf8(const std::string& s) { return validUtf8(s.data(), s.size()); }
/// The length (2 to 4) of the well-formed multi-byte UTF-8 sequence that starts s[i], or 0 (an
/// ASCII byte, or a byte no well-formed sequence starts with there).
inline size_t utf8SequenceAt(const std::string& s, size_t i) {
  const unsigned c = static_cast<unsigned char>(s[i]);
  if (c < 0x80) return 0;
  const size_t len = c >= 0xf0 ? 4 : c >= 0xe0 ? 3 : 2;
  return s.size() - i >= len && validUtf8(s.data() + i, len) ? len : 0;
}

struct Cursor {
  const uint8_t* p;
  size_t n;
  size_t pos = 0;
  bool bad = false;
  bool need(size_t k) { if (bad || n - pos < k) { bad = true; return false; } return true; }
  uint8_t u8() { return need(1) ? p[pos++] : 0; }
  uint16_t u16() { if (!need(2)) return 0; uint16_t v = uint16_t(p[pos] | p[pos + 1] << 8); pos += 2; return v; }
  uint32_t u32() {
    if (!need(4)) return 0;
    uint32_t v = uint32_t(p[pos]) | uint32_t(p[pos + 1]) << 8 | uint32_t(p[pos + 2]) << 16 | uint32_t(p[pos + 3]) << 24;
    pos += 4;
    return v;
  }
  uint64_t u64() { uint64_t lo = u32(); return lo | uint64_t(u32()) << 32; }
  float f32() { uint32_t v = u32(); float f; std::memcpy(&f, &v, 4); return f; }
  double f64() { uint64_t v = u64(); double f; std::memcpy(&f, &v, 8); return f; }
  bool str(std::string& s) {
    uint32_t len = u32();
    if (len > kMaxStringBytes || !need(len)) { bad = true; return false; }
    s.assign(reinterpret_cast<const char*>(p + pos), len);
    pos += len;
    return true;
  }
};
inline uint32_t fourcc(const char* s) {
  return uint32_t(uint8_t(s[0])) | uint32_t(uint8_t(s[1])) << 8 | uint32_t(uint8_t(s[2])) << 16 | uint32_t(uint8_t(s[3])) << 24;
}
}  // namespace detail

inline bool TargetFile::open(const uint8_t* data, size_t size, std::string* error) {
  *this = TargetFile();  // nothing of an earlier file stays
  if (openFile(data, size, error)) return true;
  *this = TargetFile();  // a failed open leaves no target and no channel half read
  return false;
}

inline bool TargetFile::openFile(const uint8_t* data, size_t size, std::string* error) {
  using detail::Cursor;
  if (size < 32 || std::memcmp(data, "MRPH", 4) != 0) return fail(error, "not a morphpack target file");
  Cursor h{data, size};
  h.pos = 4;
  uint16_t major = h.u16();
  h.u16();
  uint32_t flags = h.u32();
  uint32_t section_count = h.u32();
  uint64_t file_size = h.u64();
  uint32_t table_crc = h.u32();
  uint32_t reserved = h.u32();
  if (major != 1 && major != kFormatMajor2 && major != kFormatMajor3 && major != kFormatMajor4 &&
      major != kFormatMajor5 && major != kFormatMajor6 && major != kFormatMajor7 && major != kFormatMajor8 && major != kFormatMajor9 &&
      major != kFormatMajor10 && major != kFormatMajor11)
    return fail(error, "unsupported format version");
  // Format 5.0 reads as 2.0 (GRPH required) with 4.0's payloads, plus the graph kind bytes;
  // 6.0 as 5.0 with the graph-context bit in its payloads; 7.0 as 6.0 with section 3 'TABS'
  // and the shared-table bit; 8.0 as 7.0 with 'TABS' optional and predictor 8; 9.0 as 8.0 with
  // 'GRPH' optional as well and the plain-coding bit; 10.0 as 9.0 with its entropy-coded payloads
  // in the compact framing; 11.0 as 10.0 with its plain payloads in the short form.
  version11_ = major == kFormatMajor11;
  version10_ = major == kFormatMajor10 || version11_;
  version9_ = major == kFormatMajor9 || version10_;
  version8_ = major == kFormatMajor8 || version9_;
  version7_ = major == kFormatMajor7 || version8_;
  version6_ = major == kFormatMajor6 || version7_;
  version5_ = major == kFormatMajor5 || version6_;
  version2_ = major == kFormatMajor2 || (version5_ && !version9_);
  version3_ = major == kFormatMajor3;
  version4_ = major == kFormatMajor4 || version5_;
  payload_version_ = version11_ ? kPayloadV11 : version10_ ? kPayloadV10 : version9_ ? kPayloadV9 : version8_ ? kPayloadV8 : version7_ ? kPayloadV7 : version6_ ? kPayloadV6 : version4_ ? kPayloadV4 : version2_ ? kPayloadV2 : kPayloadV1;
  if (file_size != size) return fail(error, "file size does not match the header");
  if (flags & ~1u) return fail(error, "unknown header flags");
  if (reserved) return fail(error, "reserved header field is not zero");
  packed_ = flags & 1u;
  if (section_count > (1u << 24) || uint64_t(section_count) * 24 > size - 32)
    return fail(error, "section table does not fit in the file");
  if (crc32(data + 32, size_t(section_count) * 24, crc32(data, 24)) != table_crc)
    return fail(error, "header checksum mismatch");
  struct Span { const uint8_t* p; size_t n; uint32_t type; };
  std::vector<Span> sec(section_count);
  uint64_t prev_end = 32 + 24 * uint64_t(section_count);
  for (uint32_t i = 0; i < section_count; ++i) {
    uint32_t type = h.u32();
    uint32_t crc = h.u32();
    uint64_t off = h.u64();
    uint64_t len = h.u64();
    if (off < prev_end || off > size || len > size - off || (off & 7))
      return fail(error, "section " + std::to_string(i) + " lies outside the file or overlaps another");
    // The padding before a section is covered by no checksum: it must be zero.
    for (uint64_t k = prev_end; k < off; ++k)
      if (data[k] != 0) return fail(error, "padding before section " + std::to_string(i) + " is not zero");
    prev_end = off + len;
    if (crc32(data + off, size_t(len)) != crc)
      return fail(error, "checksum mismatch in section " + std::to_string(i));
    sec[i] = {data + off, size_t(len), type};
  }
  for (uint64_t k = prev_end; k < size; ++k)
    if (data[k] != 0) return fail(error, "bytes after the last section are not zero");
  const uint32_t kChan = detail::fourcc("CHAN");
  if (section_count < 2 || sec[0].type != detail::fourcc("BASE") || sec[1].type != detail::fourcc("TGTS"))
    return fail(error, "the first two sections must be 'BASE' and 'TGTS'");
  // Format 2.0: section 2 is 'GRPH' and the file is packed. Format 4.0: packed, and section 2
  // is 'GRPH' when the file has prediction graphs.
  const bool graph_section = version2_ || (version4_ && section_count >= 3 && sec[2].type == detail::fourcc("GRPH"));
  // Format 7.0: section 3 is 'TABS'; 8.0: when the file has shared tables.
  // 9.0: 'GRPH' optional, then 'TABS' when the file has shared tables.
  const uint32_t tabs_at = graph_section ? 3 : 2;
  tabs_ = version7_ && (!version8_ || (section_count > tabs_at && sec[tabs_at].type == detail::fourcc("TABS")));
  const uint32_t first_chan = tabs_at + (tabs_ ? 1 : 0);
  if (version2_ && (section_count < 3 || sec[2].type != detail::fourcc("GRPH") || !packed_))
    return fail(error, "a format 2.0 file must be packed and have section 2 'GRPH'");
  if (tabs_) {
    if (section_count <= tabs_at || sec[tabs_at].type != detail::fourcc("TABS"))
      return fail(error, "a format 7.0 file must have section 3 'TABS'");
    if (const char* err = readTableGroups(sec[tabs_at].p, sec[tabs_at].n, table_groups_, version10_))
      return fail(error, err);
  }
  if (version3_ && !packed_) return fail(error, "a format 3.0 file must be packed");
  if (version4_ && !packed_) return fail(error, version11_ ? "a format 11.0 file must be packed" : version10_ ? "a format 10.0 file must be packed" : version9_ ? "a format 9.0 file must be packed" : "a format 4.0 file must be packed");
  for (uint32_t i = first_chan; i < section_count; ++i) {
    bool ancillary = (sec[i].type & 0xff) >= 'a' && (sec[i].type & 0xff) <= 'z';
    if (sec[i].type != kChan && !ancillary) return fail(error, "unknown required section");
  }
  {
    Cursor r{sec[0].p, sec[0].n};
    uint32_t n = r.u32();
    if (r.bad || uint64_t(n) * 56 > r.n - r.pos) return fail(error, "'BASE' section: base count does not fit");
    bases_.resize(n);
    for (BaseInfo& b : bases_) {
      r.str(b.name);
      if (!detail::validUtf8(b.name)) return fail(error, "'BASE' section: a base name is not UTF-8");
      b.mesh_index = r.u32();
      b.primitive_index = r.u32();
      b.vertex_count = r.u32();
      b.position_hash = r.u64();
      b.topology_hash = r.u64();
      for (int k = 0; k < 6; ++k) r.f32();
      if (r.bad) return fail(error, "'BASE' section is truncated");
      if (b.vertex_count > (1u << 26)) return fail(error, "base has too many vertices");
    }
    if (r.pos != r.n) return fail(error, "'BASE' section has trailing bytes");
  }
  base_graph_.assign(bases_.size(), -1);
  size_t max_graph_vertices = 0;
  if (graph_section) {
    Cursor r{sec[2].p, sec[2].n};
    uint32_t n = r.u32();
    if (r.bad || n > bases_.size() || uint64_t(n) * 8 > r.n - r.pos) return fail(error, "'GRPH' section: graph count does not fit");
    std::vector<uint32_t> tables(kTableScratchWords);
    int64_t prev_base = -1;
    graphs_.resize(n);
    for (uint32_t g = 0; g < n; ++g) {
      uint32_t b = r.u32();
      uint32_t len = r.u32();
      if (r.bad || !r.need(len)) return fail(error, "'GRPH' section is truncated");
      if (int64_t(b) <= prev_base || b >= bases_.size()) return fail(error, "'GRPH' section: base indices are not increasing and in range");
      prev_base = b;
      Graph& gr = graphs_[g];
      const uint8_t* record = r.p + r.pos;
      size_t record_size = len;
      bool derived = false;
      if (version5_) {  // a kind byte first
        if (len == 0) return fail(error, "'GRPH' section: graph record has no kind byte");
        if (record[0] > kGraphDerived) return fail(error, "'GRPH' section: unknown graph record kind");
        derived = record[0] == kGraphDerived;
        ++record;
        --record_size;
      }
      if (const char* err = decodeGraph(record, record_size, bases_[b].vertex_count, &gr.state, tables.data(), derived))
        return fail(error, std::string("'GRPH' section: ") + err);
      r.pos += len;
      // Only the CSR arrays and the mirror map are needed from here on.
      std::vector<uint32_t>().swap(gr.state.upper_head);
      std::vector<uint32_t>().swap(gr.state.upper_next);
      std::vector<uint32_t>().swap(gr.state.upper_vertex);
      gr.view.vertex_count = bases_[b].vertex_count;
      gr.view.first = derived ? nullptr : gr.state.first.data();  // derived: setBaseMesh gives them
      gr.view.neighbours = gr.state.neighbours.data();
      gr.view.mirror = gr.state.mirror.data();
      base_graph_[b] = int32_t(g);
      if (bases_[b].vertex_count > max_graph_vertices) max_graph_vertices = bases_[b].vertex_count;
    }
    if (r.pos != r.n) return fail(error, "'GRPH' section has trailing bytes");
  }
  std::vector<bool> used(section_count, false);
  {
    Cursor r{sec[1].p, sec[1].n};
    uint32_t n = r.u32();
    if (r.bad || uint64_t(n) * 12 > r.n - r.pos) return fail(error, "'TGTS' section: target count does not fit");
    targets_.resize(n);
    for (uint32_t ti = 0; ti < n; ++ti) {
      TargetInfo& t = targets_[ti];
      r.str(t.name);
      if (!detail::validUtf8(t.name)) return fail(error, "'TGTS' section: a target name is not UTF-8");
      t.base = r.u32();
      uint32_t cn = r.u32();
      if (r.bad || uint64_t(cn) * 32 > r.n - r.pos) return fail(error, "'TGTS' section is truncated");
      if (t.base >= bases_.size()) return fail(error, "target '" + t.name + "' refers to a missing base");
      // Ordinals are 32-bit (first_channel) and references and slots 31-bit.
      if (uint64_t(channels_.size()) + cn > uint64_t(INT32_MAX)) return fail(error, "'TGTS' section has more than 2^31 - 1 channels");
      t.first_channel = uint32_t(channels_.size());
      t.channel_count = cn;
      uint32_t vc = bases_[t.base].vertex_count;
      for (uint32_t ci = 0; ci < cn; ++ci) {
        ChannelInfo c;
        c.target = ti;
        c.semantic = r.u8();
        c.storage = r.u8();
        c.components = r.u8();
        uint8_t pad = r.u8();
        c.set = r.u32();
        r.str(c.name);
        if (!detail::validUtf8(c.name)) return fail(error, "'TGTS' section: a channel name is not UTF-8");
        c.entries = r.u32();
        c.step = r.f32();
        c.error_bound = r.f64();
        uint32_t s = r.u32();
        std::string where = "target '" + t.name + "' channel " + std::to_string(ci);
        if (r.bad) return fail(error, "'TGTS' section is truncated");
        if (pad || c.semantic > kCustom || c.storage > kSparseQuantized || c.components < 1 ||
            c.components > 4 || c.entries > vc || (c.storage == kDenseFloat && c.entries != vc))
          return fail(error, where + ": invalid descriptor");
        if (c.storage == kSparseQuantized && !(c.step > 0 && c.step <= 3.4e38f))
          return fail(error, where + ": step is not positive and finite");
        if (s < first_chan || s >= section_count || sec[s].type != kChan || used[s])
          return fail(error, where + ": payload section is missing or shared");
        used[s] = true;
        c.payload = sec[s].p;
        c.payload_size = sec[s].n;
        uint64_t words = uint64_t(c.entries) * c.components;
        const bool block = version3_ && c.storage == kSparseQuantized;
        if (block) {
          // Block layout: validated block by block when decoded.
          if (words > uint64_t(c.payload_size) * kMaxValuesPerPackedByte)
            return fail(error, where + ": entry count cannot fit in its packed payload");
        } else if (packed_ && !version3_) {
          if (words > uint64_t(c.payload_size) * kMaxValuesPerPackedByte)
            return fail(error, where + ": entry count cannot fit in its packed payload");
          PayloadHeader ph;
          if (const char* err = readPayloadHeader(c.payload, c.payload_size, c.storage, c.components, &ph, payload_version_))
            return fail(error, where + ": " + err);
          if (usesGraph(ph.predictor) && base_graph_[t.base] < 0)
            return fail(error, where + ": graph predictor on a base without a prediction graph");
          c.uses_graph = usesGraph(ph.predictor);
          // A reference (`what`: "reference" or "second reference") `distance` channels back.
          auto reference = [&](uint32_t distance, const char* what, int32_t* ref) {
            if (distance > channels_.size()) return fail(error, where + ": " + what + " channel is missing");
            *ref = int32_t(channels_.size() - distance);
            const ChannelInfo& rc = channels_[size_t(*ref)];
            if (rc.storage != kSparseQuantized || rc.components != c.components || targets_[rc.target].base != t.base)
              return fail(error, where + ": " + what + " channel is not a quantized channel of the same shape and base");
            return true;
          };
          if (usesReferenceChannel(ph.predictor, ph.ref_distance) && !reference(ph.ref_distance, "reference", &c.ref))
            return false;
          if (hasSecondReference(ph.predictor) && !reference(ph.ref_distance2, "second reference", &c.ref2))
            return false;
        } else {
          uint64_t want = (c.storage == kDenseFloat ? 0 : uint64_t(c.entries) * 4) + words * 4;
          if (c.payload_size != want) return fail(error, where + ": payload size does not match its entry count");
        }
        if (c.entries > max_entries_) max_entries_ = c.entries;
        if (words > max_values_) max_values_ = size_t(words);
        channels_.push_back(std::move(c));
      }
    }
    if (r.pos != r.n) return fail(error, "'TGTS' section has trailing bytes");
  }
  for (uint32_t i = first_chan; i < section_count; ++i)
    if (sec[i].type == kChan && !used[i]) return fail(error, "a 'CHAN' section belongs to no channel");
  // Scratch slots: a channel that later channels reference stays decoded in a slot from its own
  // decoding to its last use; slots are assigned greedily in file order.
  std::vector<uint32_t> last_use(channels_.size(), 0);
  for (uint32_t c = 0; c < channels_.size(); ++c)
    for (int32_t r : {channels_[c].ref, channels_[c].ref2})
      if (r >= 0) last_use[size_t(r)] = c;
  // Each slot is as large as the largest channel it holds (its indices, then its values), so
  // the slots together take at most the words of the channels held in them.
  std::vector<int64_t> slot_owner;  // ordinal occupying each slot
  std::vector<uint64_t> slot_size;  // words of each slot
  for (uint32_t c = 0; c < channels_.size(); ++c) {
    if (last_use[c] <= c) continue;
    int32_t s = -1;
    for (size_t k = 0; k < slot_owner.size() && s < 0; ++k)
      if (last_use[size_t(slot_owner[k])] < c) s = int32_t(k);
    if (s < 0) {
      s = int32_t(slot_owner.size());
      slot_owner.push_back(c);
      slot_size.push_back(0);
    }
    slot_owner[size_t(s)] = c;
    slot_size[size_t(s)] = std::max(slot_size[size_t(s)], uint64_t(channels_[c].entries) * (1 + channels_[c].components));
    channels_[c].slot = s;
  }
  slot_count_ = slot_owner.size();
  uint64_t slots_words = 0;
  slot_offset_.resize(slot_count_);
  for (size_t k = 0; k < slot_count_; ++k) {
    slot_offset_[k] = size_t(slots_words);  // checked below, with the total
    slots_words += slot_size[k];
  }
  // tables | slots | indices (max entries) | values (max entries * components) | channel flags
  // | dense arrays. Only the rANS payloads take tables: a plain file and a 3.0 file have no
  // table area. Graph predictors: three dense vertex_count x 4 arrays (the channel's, its
  // references') and the graph contexts' tokens, kept zero between decodes.
  table_words_ = packed_ && !version3_ ? kTableScratchWords : 0;
  const uint64_t dense_offset = uint64_t(table_words_) + slots_words + max_entries_ + max_values_ +
                                (channels_.size() + 3) / 4 + 2;
  const uint64_t words = dense_offset + uint64_t(max_graph_vertices) * kGraphScratchWordsPerVertex;
  // Every count above is checked against the bytes that hold it, so that a file can make a
  // reader allocate only a fixed multiple of its size (docs/format.md); check the total too,
  // in 64 bits, against that multiple and what a size_t holds.
  const uint64_t limit = uint64_t(kTableScratchWords) * 4 + uint64_t(kMaxScratchBytesPerFileByte) * size;
  if (words * 4 > limit || words * 4 > uint64_t(SIZE_MAX))
    return fail(error, "the file would need " + std::to_string(words * 4) +
                           " bytes of scratch, more than the runtime allows for its size (311296 + 1024 per byte)");
  slots_words_ = size_t(slots_words);
  dense_offset_ = size_t(dense_offset);
  scratch_words_ = size_t(words);
  return true;
}

inline bool TargetFile::setBaseMesh(uint32_t base, const float* positions, uint32_t vertex_count,
                                    const uint32_t* face_sizes, size_t face_count, const uint32_t* indices,
                                    size_t index_count, std::string* error) {
  if (base >= bases_.size()) return fail(error, "base " + std::to_string(base) + " is not in the file");
  if (!needsBaseMesh(base)) return true;
  const BaseInfo& b = bases_[base];
  uint64_t expected = 0;  // 64 bits: a 32-bit size_t could wrap round to index_count
  for (size_t f = 0; f < face_count; ++f) expected += face_sizes ? face_sizes[f] : 3;
  if (vertex_count != b.vertex_count || expected != index_count ||
      positionHash(positions, vertex_count) != b.position_hash ||
      topologyHash(face_sizes, face_count, indices) != b.topology_hash)
    return fail(error, "the mesh given for base " + std::to_string(base) +
                           " is not the base the file was packed from (vertex count, position or topology hash differ)");
  Graph& gr = graphs_[size_t(base_graph_[base])];
  std::vector<uint32_t> first;
  if (const char* err = buildNeighbours(positions, vertex_count, face_sizes, face_count, indices, index_count,
                                        &first, &gr.state.neighbours))
    return fail(error, err);
  gr.state.first = std::move(first);
  gr.view.first = gr.state.first.data();
  gr.view.neighbours = gr.state.neighbours.data();
  return true;
}

inline const char* TargetFile::decodeRaw(uint32_t c, uint32_t* indices, uint32_t* values,
                                         uint32_t* tables, uint32_t* slots,
                                         const uint32_t* ref_indices, const int32_t* ref_values,
                                         const uint32_t* ref2_indices, const int32_t* ref2_values) const {
  const ChannelInfo& ch = channels_[c];
  uint32_t vc = bases_[targets_[ch.target].base].vertex_count;
  if (ch.uses_graph && needsBaseMesh(targets_[ch.target].base)) return kNeedsBaseMeshMessage;
  if (version3_ && ch.storage == kSparseQuantized)
    return decodeBlockPayload(ch.payload, ch.payload_size, ch.components, ch.entries, vc, indices, values);
  if (!packed_ || version3_) {  // plain payloads (format 3.0 stores float channels plain)
    const uint8_t* p = ch.payload;
    auto get = [&p]() { uint32_t v = uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24; p += 4; return v; };
    for (uint32_t e = 0; e < ch.entries; ++e) {
      uint32_t i = ch.storage == kDenseFloat ? e : get();
      if (i >= vc || (e > 0 && ch.storage != kDenseFloat && i <= indices[e - 1])) return "indices are not increasing and in range";
      indices[e] = i;
    }
    for (size_t k = 0; k < size_t(ch.entries) * ch.components; ++k) values[k] = get();
    return nullptr;
  }
  // A reference's indices, values and entry count: as given, else from its slot.
  auto reference = [&](int32_t r, const uint32_t* given_indices, const int32_t* given_values, const uint32_t** ri,
                       const int32_t** rv, uint32_t* rn) {
    if (r < 0) return;
    const ChannelInfo& rc = channels_[size_t(r)];
    *ri = given_indices ? given_indices : slotIndices(slots, rc.slot);
    *rv = given_values ? given_values : reinterpret_cast<const int32_t*>(*ri + rc.entries);
    *rn = rc.entries;
  };
  const uint32_t *ri = nullptr, *qi = nullptr;
  const int32_t *rv = nullptr, *qv = nullptr;
  uint32_t rn = 0, qn = 0;
  reference(ch.ref, ref_indices, ref_values, &ri, &rv, &rn);
  reference(ch.ref2, ref2_indices, ref2_values, &qi, &qv, &qn);
  const int32_t g = base_graph_[targets_[ch.target].base];
  return decodePayload(ch.payload, ch.payload_size, ch.storage, ch.components, ch.entries, vc, ri,
                       rv, rn, indices, values, tables, g >= 0 ? &graphs_[size_t(g)].view : nullptr,
                       g >= 0 ? reinterpret_cast<int32_t*>(tables) + dense_offset_ : nullptr, payload_version_,
                       table_groups_.data(), table_groups_.size(), qi, qv, qn);
}

inline const char* TargetFile::decodeChain(uint32_t c, uint32_t* tables, uint32_t* slots) const {
  // Decode the channels that `c` reads, directly or through others (its references, theirs, ...),
  // oldest first into their slots. Every such channel has a slot (a later channel reads it), and
  // in file order none of them is overwritten before its last reader among them is decoded.
  uint8_t* needed = channelFlags(slots);
  std::memset(needed, 0, size_t(c) + 1);
  needed[c] = 1;
  for (size_t o = size_t(c) + 1; o-- > 0;) {
    if (!needed[o]) continue;
    for (int32_t r : {channels_[o].ref, channels_[o].ref2})
      if (r >= 0) needed[size_t(r)] = 1;
  }
  for (uint32_t o = 0; o < c; ++o) {
    if (!needed[o]) continue;
    uint32_t* si = slotIndices(slots, channels_[o].slot);
    if (const char* err = decodeRaw(o, si, si + channels_[o].entries, tables, slots)) return err;
  }
  return nullptr;
}

inline bool TargetFile::decodeChannel(size_t ordinal, uint32_t* indices, float* deltas,
                                      void* scratch, size_t scratch_size, std::string* error) const {
  if (ordinal >= channels_.size()) return fail(error, "no such channel");
  if (const char* err = scratchProblem(scratch, scratch_size)) return fail(error, err);
  uint32_t* tables = static_cast<uint32_t*>(scratch);
  uint32_t* slots = tables + table_words_;
  uint32_t* tmp = tmpIndices(slots);
  clearDense(tables);
  const ChannelInfo& ch = channels_[ordinal];
  if (const char* err = decodeChain(uint32_t(ordinal), tables, slots)) return fail(error, err);
  uint32_t* vals = reinterpret_cast<uint32_t*>(deltas);
  if (const char* err = decodeRaw(uint32_t(ordinal), indices ? indices : tmp, vals, tables, slots))
    return fail(error, err);
  size_t n = size_t(ch.entries) * ch.components;
  if (ch.storage == kSparseQuantized) {
    for (size_t k = 0; k < n; ++k) deltas[k] = float(int32_t(vals[k])) * ch.step;
  }  // float storages: the words already are the float bit patterns
  return true;
}

inline bool TargetFile::accumulate(uint32_t base, uint8_t semantic, const float* weights, float* out,
                                   void* scratch, size_t scratch_size, std::string* error) const {
  if (base >= bases_.size()) return fail(error, "no such base");
  if (const char* err = scratchProblem(scratch, scratch_size)) return fail(error, err);
  uint32_t* tables = static_cast<uint32_t*>(scratch);
  uint32_t* slots = tables + table_words_;
  uint32_t* tmp_idx = tmpIndices(slots);
  uint32_t* tmp_val = tmpValues(slots);
  uint8_t* needed = channelFlags(slots);
  std::memset(needed, 0, channels_.size());
  clearDense(tables);
  int components = -1;
  for (size_t t = 0; t < targets_.size(); ++t) {
    if (targets_[t].base != base) continue;
    int32_t c = findChannel(t, semantic);
    if (c < 0) continue;
    if (components < 0) components = channels_[size_t(c)].components;
    if (channels_[size_t(c)].components != components) return fail(error, "channels disagree on components");
    if (weights[t] != 0.0f) needed[c] = 1;
  }
  for (size_t c = channels_.size(); c-- > 0;)
    if (needed[c])
      for (int32_t r : {channels_[c].ref, channels_[c].ref2})
        if (r >= 0) needed[size_t(r)] |= 2;
  // Whatever can be found wrong without decoding fails before `out` changes.
  if (const char* err = decodeProblem(needed)) return fail(error, err);
  for (uint32_t c = 0; c < channels_.size(); ++c) {
    if (!needed[c]) continue;
    const ChannelInfo& ch = channels_[c];
    if (version3_ && ch.storage == kSparseQuantized && (needed[c] & 1)) {  // straight from the packed bytes
      if (const char* err = accumulateBlockPayload(ch.payload, ch.payload_size, ch.components, ch.entries,
                                                   bases_[base].vertex_count, weights[ch.target] * ch.step, out))
        return fail(error, err);
      continue;
    }
    uint32_t* idx = tmp_idx;
    uint32_t* val = tmp_val;
    if (ch.slot >= 0) { idx = slotIndices(slots, ch.slot); val = idx + ch.entries; }
    if (const char* err = decodeRaw(c, idx, val, tables, slots)) return fail(error, err);
    if (needed[c] & 1)
      detail::accumulateChannel(ch.storage, ch.components, ch.entries, idx, val, weights[ch.target],
                                ch.step, out);
  }
  return true;
}

inline bool TargetFile::decodeTargets(uint32_t base, uint8_t semantic, SparseTargets* out,
                                      void* scratch, size_t scratch_size, std::string* error) const {
  if (!out) return fail(error, "no SparseTargets to decode into");
  bool ok = false;
  if (base >= bases_.size()) ok = fail(error, "no such base");
  else if (const char* err = scratchProblem(scratch, scratch_size)) ok = fail(error, err);
  else ok = decodeTargetsInto(base, semantic, out, static_cast<uint32_t*>(scratch), error);
  if (!ok) {  // nothing half decoded stays: an empty SparseTargets accumulates nothing
    out->components = 0;
    out->vertex_count = 0;
    out->channels.clear();
    out->indices.clear();
    out->values.clear();
  }
  return ok;
}

inline bool TargetFile::decodeTargetsInto(uint32_t base, uint8_t semantic, SparseTargets* out,
                                          uint32_t* scratch, std::string* error) const {
  uint32_t* tables = scratch;
  uint32_t* slots = tables + table_words_;
  uint8_t* needed = channelFlags(slots);
  std::memset(needed, 0, channels_.size());
  clearDense(tables);
  out->channels.clear();
  out->vertex_count = bases_[base].vertex_count;
  int components = -1;
  uint64_t total = 0;  // 64 bits: 65 channels of 2^26 entries pass 2^32
  for (size_t t = 0; t < targets_.size(); ++t) {
    if (targets_[t].base != base) continue;
    int32_t c = findChannel(t, semantic);
    if (c < 0) continue;
    const ChannelInfo& ch = channels_[size_t(c)];
    if (components < 0) components = ch.components;
    if (ch.components != components) return fail(error, "channels disagree on components");
    needed[c] = 1;
    SparseTargets::Channel sc;
    sc.target = uint32_t(t);
    sc.storage = ch.storage;
    sc.first = uint32_t(total);  // checked below
    sc.entries = ch.entries;
    sc.step = ch.step;
    out->channels.push_back(sc);
    total += ch.entries;
  }
  out->components = components < 0 ? 0 : uint32_t(components);
  // Channel::first is 32 bits, and both arrays must fit in memory a size_t can count.
  if (total > 0xffffffffu || total * out->components > out->values.max_size() || total > out->indices.max_size())
    return fail(error, "the channels hold " + std::to_string(total) +
                           " entries together, more than a SparseTargets can hold (2^32 - 1)");
  for (size_t c = channels_.size(); c-- > 0;)
    if (needed[c])
      for (int32_t r : {channels_[c].ref, channels_[c].ref2})
        if (r >= 0) needed[size_t(r)] |= 2;
  if (const char* err = decodeProblem(needed)) return fail(error, err);
  out->indices.resize(size_t(total));
  out->values.resize(size_t(total) * out->components);
  // Channels of `out` decode into it (and are read there as references); the others, needed
  // only as references, into their slots.
  auto place = [&](uint32_t c, uint32_t** idx, uint32_t** val) {
    const SparseTargets::Channel* sc = out->channels.data();
    size_t lo = 0, hi = out->channels.size();
    while (hi - lo > 1) {
      size_t mid = (lo + hi) / 2;
      (sc[mid].target <= channels_[c].target ? lo : hi) = mid;
    }
    *idx = out->indices.data() + sc[lo].first;
    *val = out->values.data() + size_t(sc[lo].first) * out->components;
  };
  for (uint32_t c = 0; c < channels_.size(); ++c) {
    if (!needed[c]) continue;
    const ChannelInfo& ch = channels_[c];
    uint32_t* idx;
    uint32_t* val;
    if (needed[c] & 1) {
      place(c, &idx, &val);
    } else {
      idx = slotIndices(slots, ch.slot);
      val = idx + ch.entries;
    }
    uint32_t* ri = nullptr;
    uint32_t* rv = nullptr;
    if (ch.ref >= 0 && (needed[size_t(ch.ref)] & 1)) place(uint32_t(ch.ref), &ri, &rv);
    uint32_t* qi = nullptr;
    uint32_t* qv = nullptr;
    if (ch.ref2 >= 0 && (needed[size_t(ch.ref2)] & 1)) place(uint32_t(ch.ref2), &qi, &qv);
    if (const char* err = decodeRaw(c, idx, val, tables, slots, ri, reinterpret_cast<const int32_t*>(rv), qi,
                                    reinterpret_cast<const int32_t*>(qv)))
      return fail(error, err);
  }
  return true;
}

}  // namespace rt
}  // namespace morphpack
