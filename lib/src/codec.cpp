// The packed channel encoding (docs/format-packed.md). The decoder is the one of the runtime
// header (morphpack/runtime.h), so there is one implementation of decoding; this file adds the
// encoder: predictor choice, tokenization, frequency tables and the rANS encoder.
#include "morphpack/codec.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <deque>
#include <mutex>
#include <string>
#include <thread>

#include "morphpack/runtime.h"
#include "morphpack/scale_fit.h"
#include "morphpack/stats.h"
#include "morphpack/twin.h"

namespace morphpack {

namespace {

using rt::kDirectTokens;
using rt::kGapContexts;
using rt::kMaxContexts;
using rt::kProbBits;
using rt::kRansLow;
using rt::kTokenCount;
using rt::kValueClasses;

static_assert(rt::kMaxValuesPerPackedByte == kMaxValuesPerPackedByte, "rule shared with the container");
static_assert(uint8_t(PackedVersion::k1) == rt::kPayloadV1 && uint8_t(PackedVersion::k2) == rt::kPayloadV2 &&
                  uint8_t(PackedVersion::k4) == rt::kPayloadV4 && uint8_t(PackedVersion::k6) == rt::kPayloadV6 &&
                  uint8_t(PackedVersion::k7) == rt::kPayloadV7 && uint8_t(PackedVersion::k8) == rt::kPayloadV8 &&
                  uint8_t(PackedVersion::k9) == rt::kPayloadV9 && uint8_t(PackedVersion::k10) == rt::kPayloadV10 &&
                      uint8_t(PackedVersion::k11) == rt::kPayloadV11,
              "the same version numbers");

// Context ids of the encoder: 0..2 gap contexts, 3 + k * 12 + class value contexts; with graph
// contexts (format 6.0) 0..3 and 4 + k * 18 + class.
constexpr uint32_t kValueContextBase = kGapContexts;
using rt::kGraphGapContexts;
using rt::kGraphValueClasses;

struct BitWriter {
  std::vector<uint8_t> bytes;
  uint64_t buf = 0;
  uint32_t count = 0;
  void put(uint32_t v, uint32_t n) {  // n <= 32
    if (n == 0) return;
    buf |= uint64_t(v & (n == 32 ? 0xffffffffu : ((1u << n) - 1))) << count;
    count += n;
    while (count >= 8) {
      bytes.push_back(uint8_t(buf));
      buf >>= 8;
      count -= 8;
    }
  }
  void flush() {
    if (count) bytes.push_back(uint8_t(buf));
    buf = 0;
    count = 0;
  }
};

uint32_t floorLog2(uint32_t v) {
  uint32_t n = 0;
  while (v >>= 1) ++n;
  return n;
}
uint32_t floorLog2Wide(uint64_t v) {
  uint32_t n = 0;
  while (v >>= 1) ++n;
  return n;
}
uint32_t gammaBits(uint32_t v) { return 2 * (31 - uint32_t(__builtin_clz(v))) + 1; }  // v >= 1
void putGamma(BitWriter& w, uint32_t v) {
  uint32_t z = floorLog2(v);
  w.put(0, z);
  w.put(1, 1);
  w.put(v & ((1u << z) - 1), z);
}

// The symbol sequence of one channel under one predictor.
struct Symbols {
  std::vector<uint8_t> ctx;
  std::vector<uint8_t> tok;
  std::vector<uint32_t> extra;     // per symbol (0 bits for direct tokens)
  std::vector<uint8_t> nextra;
  std::vector<uint8_t> entry_tokens;  // costing with graph contexts: each entry's tokens
  uint32_t hist[kMaxContexts][kTokenCount];
  uint64_t extra_bits = 0;
  void clear() {
    ctx.clear();
    tok.clear();
    extra.clear();
    nextra.clear();
    std::memset(hist, 0, sizeof hist);
    extra_bits = 0;
  }
};

struct PredictorChoice {
  uint32_t predictor = rt::kPredictPrevious;
  const Channel* ref = nullptr;
  uint32_t ref_distance = 0;
  int32_t scale[4] = {0, 0, 0, 0};
  // Graph predictors (4..6): the base's graph, the channel's values and the reference's
  // (predictor 5 with ref_distance >= 1), dense and vertex-major.
  const rt::GraphView* graph = nullptr;
  const int32_t* dense = nullptr;
  const int32_t* ref_dense = nullptr;
  // Format 6.0: gap and value contexts from the graph neighbours (graph predictors only).
  bool graph_contexts = false;
  // Format 8.0, predictor 8: the second reference, its distance, scales and dense values.
  const Channel* ref2 = nullptr;
  uint32_t ref_distance2 = 0;
  int32_t scale2[4] = {0, 0, 0, 0};
  const int32_t* ref2_dense = nullptr;
};

// The encoder's rule for the parity bit (format 4.0): a sparse-quantized channel of 2 or more
// components and at least kParityMinEntries entries, every entry's components of one parity.
bool parityCoupled(const Channel& c) {
  const uint32_t nc = c.components;
  if (c.storage != Storage::kSparseQuantized || nc < 2 || c.indices.size() < kParityMinEntries) return false;
  for (size_t e = 0; e < c.indices.size(); ++e) {
    const uint32_t p = uint32_t(c.quantized[e * nc]) & 1u;
    for (uint32_t k = 1; k < nc; ++k)
      if ((uint32_t(c.quantized[e * nc + k]) & 1u) != p) return false;
  }
  return true;
}

// Produces the tokens of `c` under `p` (the chosen predictor; the candidates are costed by
// predictorBits without producing their tokens).
void tokenize(const Channel& c, uint32_t vc, const PredictorChoice& p, Symbols& s) {
  s.clear();
  const bool parity = parityCoupled(c);
  const bool dense = c.storage == Storage::kDenseFloat;
  const bool quantized = c.storage == Storage::kSparseQuantized;
  const uint32_t nc = c.components;
  const size_t n = c.entryCount(vc);
  auto emit = [&](uint32_t ctx, uint32_t v) {
    uint32_t nx, ex;
    uint32_t t = rt::tokenOf(v, &nx, &ex);
    s.hist[ctx][t]++;
    s.extra_bits += nx;
    s.ctx.push_back(uint8_t(ctx));
    s.tok.push_back(uint8_t(t));
    s.extra.push_back(ex);
    s.nextra.push_back(uint8_t(nx));
    return t;
  };
  uint32_t gap_prev = 0;
  uint32_t tok_prev[4] = {0, 0, 0, 0};
  const uint32_t base_pred = quantized ? 0u : 0x80000000u;
  uint32_t prev[4] = {base_pred, base_pred, base_pred, base_pred};
  int64_t ref_prev[4] = {0, 0, 0, 0};
  size_t rp = 0;
  const size_t rn = p.ref ? p.ref->indices.size() : 0;
  // Graph contexts: each stored vertex's tokens + 1, as the decoder keeps them.
  const bool gctx = p.graph_contexts;
  std::vector<uint8_t> tokens;
  if (gctx) tokens.assign(size_t(vc) * nc, 0);
  auto storedNeighbours = [&](uint32_t v, uint32_t* sum) {
    uint32_t st = 0;
    for (uint32_t q = p.graph->first[v]; q < p.graph->first[v + 1]; ++q) {
      const uint8_t* tk = &tokens[size_t(p.graph->neighbours[q]) * nc];
      if (!tk[0]) continue;
      ++st;
      if (sum)
        for (uint32_t k = 0; k < nc; ++k) sum[k] += tk[k] - 1u;
    }
    return st;
  };
  for (size_t e = 0; e < n; ++e) {
    uint32_t index = dense ? uint32_t(e) : c.indices[e];
    if (!dense) {
      uint32_t gap = e == 0 ? index : index - c.indices[e - 1] - 1;
      uint32_t ctx = rt::gapContext(gap_prev);
      if (gctx) {
        const uint32_t u = e == 0 ? 0 : c.indices[e - 1] + 1;  // < vc: entry e exists
        ctx = rt::graphGapContext(p.graph->first[u + 1] - p.graph->first[u], storedNeighbours(u, nullptr));
      }
      gap_prev = emit(ctx, gap);
    }
    uint32_t nstate = 0, tmean[4] = {0, 0, 0, 0};
    if (gctx) {
      uint32_t sum[4] = {0, 0, 0, 0};
      const uint32_t st = storedNeighbours(index, sum);
      nstate = rt::graphStoredState(p.graph->first[index + 1] - p.graph->first[index], st);
      for (uint32_t k = 0; k < nc; ++k) tmean[k] = rt::neighbourTokenMean(sum[k], st);
    }
    const int32_t* rv = nullptr;
    uint32_t gp[4] = {0, 0, 0, 0};
    if (p.predictor >= rt::kPredictNeighbours) {
      const int64_t scale[4] = {p.scale[0], p.scale[1], p.scale[2], p.scale[3]};
      if (p.predictor == rt::kPredictNeighbours)
        rt::predictFromGraph<rt::kPredictNeighbours>(*p.graph, p.dense, p.ref_dense, nc, index, scale, gp);
      else if (p.predictor == rt::kPredictMirrorResidual)
        rt::predictFromGraph<rt::kPredictMirrorResidual>(*p.graph, p.dense, p.ref_dense, nc, index, scale, gp);
      else if (p.predictor == rt::kPredictNeighbourResidual)
        rt::predictFromGraph<rt::kPredictNeighbourResidual>(*p.graph, p.dense, p.ref_dense, nc, index, scale, gp);
      else if (p.predictor == rt::kPredictTwoResiduals) {
        const int64_t scale2[4] = {p.scale2[0], p.scale2[1], p.scale2[2], p.scale2[3]};
        rt::predictFromGraph<rt::kPredictTwoResiduals>(*p.graph, p.dense, p.ref_dense, nc, index, scale, gp,
                                                       p.ref2_dense, scale2);
      }
      else
        rt::predictFromGraph<rt::kPredictMirror>(*p.graph, p.dense, p.ref_dense, nc, index, scale, gp);
    } else if (p.ref) {
      while (rp < rn && p.ref->indices[rp] < index) ++rp;
      if (rp < rn && p.ref->indices[rp] == index) rv = &p.ref->quantized[rp * nc];
    }
    uint32_t left = 0;
    for (uint32_t k = 0; k < nc; ++k) {
      uint32_t v;
      if (quantized) {
        v = static_cast<uint32_t>(c.quantized[e * nc + k]);
      } else {
        uint32_t b;
        std::memcpy(&b, &c.values[e * nc + k], 4);
        v = rt::floatOrder(b);
      }
      uint32_t pred;
      switch (p.predictor) {
        case rt::kPredictZero: pred = base_pred; break;
        case rt::kPredictPrevious: pred = prev[k]; break;
        case rt::kPredictReference: pred = uint32_t(rt::scaleValue(p.scale[k], rv ? rv[k] : 0)); break;
        case rt::kPredictReferenceGradient: {
          int64_t r = rv ? rv[k] : 0;
          pred = prev[k] + uint32_t(rt::scaleValue(p.scale[k], r - ref_prev[k]));
          ref_prev[k] = r;
          break;
        }
        default: pred = gp[k]; break;
      }
      prev[k] = v;
      const uint32_t ctx =
          gctx ? kGraphGapContexts + k * kGraphValueClasses + rt::graphValueClass(tok_prev[k], tmean[k], left, nstate)
               : kValueContextBase + k * kValueClasses + rt::valueClass(tok_prev[k], left, dense ? 0 : gap_prev);
      // Parity: components 1.. code half their residual (the decoder knows the low bit).
      tok_prev[k] = emit(ctx, rt::zigzag(parity && k != 0 ? rt::halfResidual(v - pred) : v - pred));
      if (gctx) tokens[size_t(index) * nc + k] = uint8_t(tok_prev[k] + 1);
      left = tok_prev[k];
    }
  }
}

// A normalized frequency table of one context.
struct Table {
  uint32_t nsym = 0;  // 0: unused or only symbol 0 (written as "no symbols")
  uint32_t pb = 0;
  uint32_t imax = 0;
  uint32_t freq[kTokenCount] = {};
  uint32_t cum[kTokenCount] = {};
  double bits = 0;  // table + data bits
};

// Normalizes `hist` to a total of 2^pb (every used symbol >= 1). False when impossible.
bool normalize(const uint32_t* hist, uint32_t nsym, uint32_t pb, uint32_t* freq) {
  uint64_t total = 0;
  uint32_t used = 0;
  for (uint32_t s = 0; s < nsym; ++s) {
    total += hist[s];
    used += hist[s] > 0;
  }
  const uint32_t target = 1u << pb;
  if (used > target || total == 0) return false;
  int64_t sum = 0;
  for (uint32_t s = 0; s < nsym; ++s) {
    if (!hist[s]) { freq[s] = 0; continue; }
    double f = double(hist[s]) * target / double(total);
    uint32_t q = uint32_t(f + 0.5);
    freq[s] = std::max<uint32_t>(1, q);
    sum += freq[s];
  }
  while (sum != int64_t(target)) {
    if (sum < int64_t(target)) {
      // Give the rest to the most frequent symbol.
      uint32_t best = 0;
      for (uint32_t s = 1; s < nsym; ++s) if (hist[s] > hist[best]) best = s;
      freq[best] += uint32_t(int64_t(target) - sum);
      sum = target;
    } else {
      // Take one from the symbol where it costs least (largest freq / count ratio).
      int32_t best = -1;
      double best_r = -1;
      for (uint32_t s = 0; s < nsym; ++s) {
        if (freq[s] <= 1) continue;
        double r = double(freq[s]) / double(hist[s]);
        if (r > best_r) { best_r = r; best = int32_t(s); }
      }
      if (best < 0) return false;
      freq[best]--;
      sum--;
    }
  }
  return true;
}

// std::log2 of every frequency a table can hold (1 .. 2^kProbBits), computed once: chooseTable
// tries each precision on every context of every candidate predictor.
const double* log2Table() {
  static const std::vector<double> table = [] {
    std::vector<double> t((1u << kProbBits) + 1, 0.0);
    for (uint32_t f = 1; f < t.size(); ++f) t[f] = std::log2(double(f));
    return t;
  }();
  return table.data();
}

// The cheapest precision for `hist` (nsym symbols, `used` of them nonzero) and its table and
// data bits in `bits`; -1 (bits 1e300) when no precision can hold it.
int32_t bestPrecision(const uint32_t* hist, uint32_t nsym, uint32_t used, double* bits_out) {
  static const double* const log2_of = log2Table();
  int32_t best_pb = -1;
  double best_bits = 1e300;
  uint32_t freq[kTokenCount];
  for (uint32_t pb = floorLog2(used) + (used & (used - 1) ? 1 : 0); pb <= kProbBits; ++pb) {
    if (!normalize(hist, nsym, pb, freq)) continue;
    uint32_t imax = 0;
    for (uint32_t s = 1; s < nsym; ++s) if (freq[s] > freq[imax]) imax = s;
    double bits = 1 + 7 + 4 + 7;
    for (uint32_t s = 0; s < nsym; ++s) {
      if (s != imax) bits += gammaBits(freq[s] + 1);
      if (hist[s]) bits += double(hist[s]) * (pb - log2_of[freq[s]]);
    }
    if (bits < best_bits) {
      best_bits = bits;
      best_pb = int32_t(pb);
    }
  }
  *bits_out = best_bits;
  return best_pb;
}

// The symbol count of `hist` (highest used symbol + 1) and how many symbols are used.
uint32_t symbolCount(const uint32_t* hist, uint32_t* used) {
  uint32_t nsym = 0;
  *used = 0;
  for (uint32_t s = 0; s < kTokenCount; ++s)
    if (hist[s]) { nsym = s + 1; ++*used; }
  return nsym;
}

// chooseTable(hist).bits, without building the table.
double tableBits(const uint32_t* hist) {
  uint32_t used;
  const uint32_t nsym = symbolCount(hist, &used);
  if (nsym <= 1) return 1;
  double bits;
  bestPrecision(hist, nsym, used, &bits);
  return bits;
}

Table chooseTable(const uint32_t* hist) {
  Table best;
  uint32_t used;
  const uint32_t nsym = symbolCount(hist, &used);
  if (nsym <= 1) {  // unused, or symbol 0 only: "no symbols", decodes symbol 0 for free
    best.nsym = 0;
    best.freq[0] = 1;
    best.bits = 1;
    return best;
  }
  const int32_t pb = bestPrecision(hist, nsym, used, &best.bits);
  if (pb < 0) return best;
  best.nsym = nsym;
  best.pb = uint32_t(pb);
  normalize(hist, nsym, best.pb, best.freq);
  best.imax = 0;
  for (uint32_t s = 1; s < nsym; ++s) if (best.freq[s] > best.freq[best.imax]) best.imax = s;
  uint32_t c = 0;
  for (uint32_t s = 0; s < best.nsym; ++s) { best.cum[s] = c; c += best.freq[s]; }
  return best;
}

// `compact`: format 10.0's coding (a gamma code of the symbol count less 1, and of the implied
// symbol after a flag that it is not 0).
void writeTable(BitWriter& w, const Table& t, bool compact = false) {
  w.put(t.nsym != 0, 1);
  if (t.nsym == 0) return;
  if (compact) {
    putGamma(w, t.nsym - 1);
  } else {
    w.put(t.nsym, 7);
  }
  w.put(t.pb, 4);
  if (!compact) {
    w.put(t.imax, 7);
  } else {
    w.put(t.imax != 0, 1);
    if (t.imax != 0) putGamma(w, t.imax);
  }
  for (uint32_t s = 0; s < t.nsym; ++s)
    if (s != t.imax) putGamma(w, t.freq[s] + 1);
}

uint32_t contextCount(const Channel& c, bool graph_contexts) {
  return graph_contexts ? kGraphGapContexts + c.components * kGraphValueClasses : kGapContexts + c.components * kValueClasses;
}

void putVarint(std::vector<uint8_t>& out, uint32_t v) {
  while (v >= 0x80) {
    out.push_back(uint8_t(v | 0x80));
    v >>= 7;
  }
  out.push_back(uint8_t(v));
}

// Appends the two zero stream sizes of an empty payload (the one of rans_size when `compact`).
void appendEmptyStreams(std::vector<uint8_t>& out, bool compact = false) {
  putVarint(out, 0);
  if (!compact) putVarint(out, 0);
}

// Appends rans_size, raw_size and the two streams of the symbols in `s`: the raw stream starts
// with `raw` (the tables, already written), then the extra bits of the tokens; the tokens are
// coded with `tables`. `compact`: format 10.0's framing (no raw_size), with `one_state` a single
// rANS state that starts from 0.
void appendCodedStreams(const Symbols& s, const Table* tables, BitWriter& raw, std::vector<uint8_t>& out,
                        bool compact = false, bool one_state = false) {
  const uint8_t* ctx = s.ctx.data();
  const uint8_t* tok = s.tok.data();
  const size_t n = s.tok.size();
  for (size_t i = 0; i < n; ++i) raw.put(s.extra[i], s.nextra[i]);
  raw.flush();
  // rANS, two interleaved states, symbols encoded last to first.
  std::vector<uint8_t> rans;
  const bool one = compact && one_state;
  // One state (format 10.0) starts from 0: its final state carries no 23 bits of nothing.
  uint32_t x[2] = {one ? 0u : kRansLow, kRansLow};
  std::vector<uint8_t> rev;
  for (size_t i = n; i-- > 0;) {
    const Table& t = tables[ctx[i]];
    uint32_t sym = tok[i];
    uint32_t f = t.nsym == 0 ? 1 : t.freq[sym];
    uint32_t cum = t.nsym == 0 ? 0 : t.cum[sym];
    uint32_t pb = t.nsym == 0 ? 0 : t.pb;
    uint32_t& st = x[one ? 0 : i & 1];
    uint32_t x_max = ((kRansLow >> pb) << 8) * f;
    while (st >= x_max) {
      rev.push_back(uint8_t(st));
      st >>= 8;
    }
    st = ((st / f) << pb) + (st % f) + cum;
  }
  for (int k = 0; k < (one ? 1 : 2); ++k)
    for (int b = 0; b < 4; ++b) rans.push_back(uint8_t(x[k] >> (8 * b)));
  rans.insert(rans.end(), rev.rbegin(), rev.rend());
  putVarint(out, uint32_t(rans.size()));
  if (!compact) putVarint(out, uint32_t(raw.bytes.size()));
  out.insert(out.end(), rans.begin(), rans.end());
  out.insert(out.end(), raw.bytes.begin(), raw.bytes.end());
}

// Appends rans_size, raw_size and the two streams of the symbols in `s` (tables of contexts
// first_ctx..ctx_count-1); nothing but the two zero sizes when there are no symbols and `empty`.
// Gives the bits of the tables written. `compact`, `one_state`: as for appendCodedStreams.
uint64_t appendStreams(const Symbols& s, uint32_t first_ctx, uint32_t ctx_count, bool empty, std::vector<uint8_t>& out,
                       bool compact = false, bool one_state = false) {
  if (empty) {
    appendEmptyStreams(out, compact);
    return 0;
  }
  Table tables[kMaxContexts];
  BitWriter raw;
  for (uint32_t x = first_ctx; x < ctx_count; ++x) {
    tables[x] = chooseTable(s.hist[x]);
    writeTable(raw, tables[x]);
  }
  const uint64_t table_bits = uint64_t(raw.bytes.size()) * 8 + raw.count;
  appendCodedStreams(s, tables, raw, out, compact, one_state);
  return table_bits;
}

// Format 7.0: what the table-sharing pass needs of a channel's encoding: its chosen predictor
// (the channel and its reference stay where they are until the pass is done; the dense arrays
// of the graph predictors are scattered again), from which the pass tokenizes the channel once
// more, and the histograms of its symbols. Not the symbols themselves: on large rigs they would
// take 2 bytes each until the end.
struct KeptChoice {
  std::vector<uint8_t> prefix;  // mode byte, reference distance and scales
  PredictorChoice choice;       // dense and ref_dense null
  bool scatter_ref = false;     // the choice reads the reference's dense values
  const Channel* channel = nullptr;
  uint32_t vertex_count = 0;
  std::vector<uint32_t> hist;   // (context << 8 | token, count) pairs of the symbols
  uint32_t first = 0, count = 0, components = 0;
  bool graph_contexts = false;
  bool empty = true;     // no streams
  size_t min_size = 0;   // padding rule
  // graph_contexts: how many more bits the same choice costs with the version 1 contexts
  // (own tables, the encoder's estimate).
  double flat_extra_bits = 0;
  uint64_t table_bits = 0;  // of the payload's own tables
};

// Pads `out` so that entries * components <= 64 * bytes (readers bound allocations by it).
void padPayload(std::vector<uint8_t>& out, size_t min_size) {
  if (out.size() < min_size) out.resize(min_size, 0);
}

std::vector<uint8_t> assemble(const Channel& c, uint32_t vc, const PredictorChoice& p, Symbols& s,
                              KeptChoice* keep = nullptr) {
  tokenize(c, vc, p, s);
  const bool dense = c.storage == Storage::kDenseFloat;
  const size_t n = c.entryCount(vc);
  std::vector<uint8_t> out;
  out.push_back(uint8_t(p.predictor | (parityCoupled(c) ? rt::kParityBit : 0u) |
                        (p.graph_contexts ? rt::kGraphContextBit : 0u)));
  if (rt::hasRefDistance(p.predictor)) putVarint(out, p.ref_distance);
  if (rt::hasScales(p.predictor))
    for (uint32_t k = 0; k < c.components; ++k) putVarint(out, rt::zigzag(uint32_t(p.scale[k])));
  if (rt::hasSecondReference(p.predictor)) {
    putVarint(out, p.ref_distance2);
    for (uint32_t k = 0; k < c.components; ++k) putVarint(out, rt::zigzag(uint32_t(p.scale2[k])));
  }
  const size_t values = n * c.components;
  const size_t min_size = (values + kMaxValuesPerPackedByte - 1) / kMaxValuesPerPackedByte;
  if (keep) {
    keep->prefix = out;
    keep->first = dense ? kGapContexts : 0;
    keep->count = contextCount(c, p.graph_contexts);
    keep->components = c.components;
    keep->graph_contexts = p.graph_contexts;
    keep->empty = n == 0;
    keep->min_size = min_size;
    keep->choice = p;
    keep->choice.dense = nullptr;
    keep->choice.ref_dense = nullptr;
    keep->choice.ref2_dense = nullptr;
    keep->scatter_ref = p.ref_dense != nullptr;
    keep->channel = &c;
    keep->vertex_count = vc;
    keep->hist.clear();
    for (uint32_t x = keep->first; x < keep->count; ++x)
      for (uint32_t t = 0; t < kTokenCount; ++t)
        if (s.hist[x][t]) {
          keep->hist.push_back(x << 8 | t);
          keep->hist.push_back(s.hist[x][t]);
        }
  }
  const uint64_t table_bits = appendStreams(s, dense ? kGapContexts : 0, contextCount(c, p.graph_contexts), n == 0, out);
  if (keep) keep->table_bits = table_bits;
  padPayload(out, min_size);
  return out;
}

// Format 7.0: shared tables (docs/format-packed.md, "Format 7.0: shared tables").

// The encoder's search: up to this many tables a context in a group, and rounds of it
// (assignment of the payloads' contexts to tables, then the tables from the assignment).
constexpr uint32_t kPoolSearchRounds = 8;

// Bits of coding the symbols counted in `h` with `t`; 1e300 when `t` cannot code one of them.
double codedBits(const uint32_t* h, const Table& t) {
  static const double* const log2_of = log2Table();
  if (t.nsym == 0) {
    for (uint32_t s = 1; s < kTokenCount; ++s)
      if (h[s]) return 1e300;
    return 0;
  }
  double bits = 0;
  for (uint32_t s = 0; s < kTokenCount; ++s) {
    if (!h[s]) continue;
    if (s >= t.nsym || t.freq[s] == 0) return 1e300;
    bits += double(h[s]) * (double(t.pb) - log2_of[t.freq[s]]);
  }
  return bits;
}

// The bits writeTable writes for `t`.
uint32_t writtenBits(const Table& t) {
  if (t.nsym == 0) return 1;
  uint32_t bits = 1 + 7 + 4 + 7;
  for (uint32_t s = 0; s < t.nsym; ++s)
    if (s != t.imax) bits += gammaBits(t.freq[s] + 1);
  return bits;
}

// The per-context histograms of a kept channel (contexts 0..count-1).
std::vector<uint32_t> histogramsOf(const KeptChoice& k) {
  std::vector<uint32_t> h(size_t(k.count) * kTokenCount, 0);
  for (size_t i = 0; i + 1 < k.hist.size(); i += 2) h[size_t(k.hist[i] >> 8) * kTokenCount + (k.hist[i] & 0xff)] = k.hist[i + 1];
  return h;
}

void scatter(const Channel& c, uint32_t vc, std::vector<int32_t>& dense);

// One thread's buffers for tokenizing channels again.
struct RetokenScratch {
  Symbols s;
  std::vector<int32_t> dense, ref_dense, ref2_dense;
};

// The tables of one payload layout (graph contexts or not, component count) in TABS: for each
// context, the tables a payload may take instead of its own.
struct TableGroup {
  bool graph = false;
  uint32_t components = 0;
  std::vector<std::vector<Table>> tables;  // per context
};

// The payload of `k` with the shared-table bit: at context x, choice[x] >= 0 takes that table
// of the group's context (`group`), -1 its own table.
std::vector<uint8_t> sharedPayload(const KeptChoice& k, const std::vector<uint32_t>& hist, const TableGroup& group,
                                   const std::vector<int32_t>& choice, RetokenScratch& w) {
  // The channel's symbols once more, as its encoder produced them.
  PredictorChoice p = k.choice;
  if (rt::usesGraph(p.predictor)) {
    scatter(*k.channel, k.vertex_count, w.dense);
    p.dense = w.dense.data();
  }
  if (k.scatter_ref) {
    scatter(*p.ref, k.vertex_count, w.ref_dense);
    p.ref_dense = w.ref_dense.data();
  }
  if (p.ref2) {
    scatter(*p.ref2, k.vertex_count, w.ref2_dense);
    p.ref2_dense = w.ref2_dense.data();
  }
  Symbols& s = w.s;
  tokenize(*k.channel, k.vertex_count, p, s);
  std::vector<uint8_t> out = k.prefix;
  out[0] |= rt::kSharedTableBit;
  Table tables[kMaxContexts];
  BitWriter raw;
  for (uint32_t x = k.first; x < k.count; ++x) {
    const uint32_t n = uint32_t(group.tables[x].size());
    if (n > 0) {
      raw.put(choice[x] >= 0, 1);
      if (choice[x] >= 0) {
        raw.put(uint32_t(choice[x]), rt::tableIndexBits(n));
        tables[x] = group.tables[x][size_t(choice[x])];
        continue;
      }
    }
    tables[x] = chooseTable(&hist[size_t(x) * kTokenCount]);
    writeTable(raw, tables[x]);
  }
  appendCodedStreams(s, tables, raw, out);
  padPayload(out, k.min_size);
  return out;
}

// What the TABS section costs beyond its body: a section table entry and up to 7 bytes of
// alignment.
constexpr int64_t kTabsSectionOverhead = 24 + 8;

// Chooses the shared tables of a file and rewrites the payloads that gain by them; gives the
// body of the TABS section, or nothing (and leaves every payload as it was) when sharing does
// not pay for the section. Deterministic: channels in file order, layouts in a fixed order.
std::vector<uint8_t> shareTables(const std::vector<KeptChoice>& kept, std::vector<std::vector<uint8_t>>& payloads,
                                 unsigned threads) {
  struct Member {
    size_t k;
    uint32_t first;
    std::vector<uint32_t> hist;
    std::vector<double> own;  // own table and data bits per context
    double plain = 0;
  };
  static const double* const log2_of = log2Table();
  std::vector<TableGroup> groups;
  std::vector<int32_t> group_of(kept.size(), -1);
  std::vector<std::vector<int32_t>> choice_of(kept.size());
  std::vector<std::vector<uint32_t>> hist_of(kept.size());
  for (int graph = 0; graph < 2; ++graph)
    for (uint32_t comps = 1; comps <= 4; ++comps) {
      const uint32_t count = graph ? kGraphGapContexts + comps * kGraphValueClasses : kGapContexts + comps * kValueClasses;
      std::vector<Member> m;
      for (size_t k = 0; k < kept.size(); ++k) {
        const KeptChoice& ks = kept[k];
        if (ks.empty || ks.graph_contexts != bool(graph) || ks.components != comps) continue;
        Member mb;
        mb.k = k;
        mb.first = ks.first;
        mb.hist = histogramsOf(ks);
        mb.own.assign(count, 0);
        for (uint32_t x = ks.first; x < count; ++x) {
          mb.own[x] = tableBits(&mb.hist[size_t(x) * kTokenCount]);
          mb.plain += mb.own[x];
        }
        m.push_back(std::move(mb));
      }
      if (m.size() < 2) continue;
      TableGroup group;
      group.graph = graph;
      group.components = comps;
      std::vector<std::vector<int32_t>> choice(m.size(), std::vector<int32_t>(count, -1));
      std::vector<uint8_t> active(m.size(), 1);  // the payloads that set the shared-table bit
      for (uint32_t outer = 0; outer < 3; ++outer) {
        group.tables.assign(count, {});
        for (auto& c : choice) std::fill(c.begin(), c.end(), -1);
        // Each context on its own: the contexts are spread over the threads, the result is the same.
        auto clusterContext = [&](uint32_t x) {
          std::vector<size_t> users;  // active members that code context x
          for (size_t i = 0; i < m.size(); ++i)
            if (active[i] && x >= m[i].first) users.push_back(i);
          if (users.size() < 2) return;
          // The users by the mean of their tokens at x, for the first split into tables.
          std::vector<double> mean(m.size(), 0);
          for (size_t i : users) {
            const uint32_t* h = &m[i].hist[size_t(x) * kTokenCount];
            double n = 0, sum = 0;
            for (uint32_t t = 0; t < kTokenCount; ++t) { n += h[t]; sum += double(h[t]) * t; }
            mean[i] = n > 0 ? sum / n : 0;
          }
          // The symbols each user codes at x.
          std::vector<std::vector<uint8_t>> symbols(m.size());
          for (size_t i : users)
            for (uint32_t t = 0; t < kTokenCount; ++t)
              if (m[i].hist[size_t(x) * kTokenCount + t]) symbols[i].push_back(uint8_t(t));
          std::vector<size_t> order = users;
          std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return mean[a] < mean[b]; });
          double best_saved = 0;
          std::vector<Table> best_tables;
          std::vector<int32_t> best_assign;
          const uint32_t max_tables = uint32_t(std::min<size_t>(rt::kMaxSharedTables, users.size() / 2));
          for (uint32_t n = 1; n <= max_tables; ++n) {
            std::vector<int32_t> assign(m.size(), -1);
            for (size_t r = 0; r < order.size(); ++r) assign[order[r]] = int32_t(r * n / order.size());
            std::vector<Table> tables(n);
            double saved = 0;
            for (uint32_t round = 0; round < kPoolSearchRounds; ++round) {
              for (uint32_t j = 0; j < n; ++j) {
                uint32_t sum[kTokenCount] = {};
                for (size_t i : users)
                  if (assign[i] == int32_t(j))
                    for (uint8_t t : symbols[i]) sum[t] += m[i].hist[size_t(x) * kTokenCount + t];
                tables[j] = chooseTable(sum);
              }
              // -log2 of each table's probabilities (1e300 where a symbol cannot be coded).
              std::vector<double> cost(size_t(n) * kTokenCount);
              for (uint32_t j = 0; j < n; ++j)
                for (uint32_t t = 0; t < kTokenCount; ++t) {
                  const Table& tb = tables[j];
                  cost[size_t(j) * kTokenCount + t] =
                      tb.nsym == 0 ? (t == 0 ? 0.0 : 1e300)
                      : t < tb.nsym && tb.freq[t] ? double(tb.pb) - log2_of[tb.freq[t]] : 1e300;
                }
              const double index_bits = rt::tableIndexBits(n);
              bool changed = false;
              saved = -double(users.size());  // a flag bit each
              std::vector<uint8_t> taken(n, 0);
              for (size_t i : users) {
                const uint32_t* h = &m[i].hist[size_t(x) * kTokenCount];
                const std::vector<uint8_t>& used = symbols[i];
                int32_t best_j = -1;
                double best_bits = m[i].own[x];
                for (uint32_t j = 0; j < n; ++j) {
                  const double* c = &cost[size_t(j) * kTokenCount];
                  double bits = index_bits;
                  for (uint8_t t : used) bits += double(h[t]) * c[t];
                  if (bits < best_bits) { best_bits = bits; best_j = int32_t(j); }
                }
                if (best_j != assign[i]) changed = true;
                assign[i] = best_j;
                saved += m[i].own[x] - best_bits;
                if (best_j >= 0) taken[size_t(best_j)] = 1;
              }
              for (uint32_t j = 0; j < n; ++j)
                if (taken[j]) saved -= writtenBits(tables[j]);
              if (!changed) break;
            }
            if (saved > best_saved) {
              // Drop the tables no user takes (the index costs what the count needs).
              std::vector<int32_t> renumber(n, -1);
              std::vector<Table> kept_tables;
              for (size_t i : users)
                if (assign[i] >= 0 && renumber[size_t(assign[i])] < 0) renumber[size_t(assign[i])] = 0;
              for (uint32_t j = 0; j < n; ++j)
                if (renumber[j] >= 0) {
                  renumber[j] = int32_t(kept_tables.size());
                  kept_tables.push_back(tables[j]);
                }
              for (size_t i : users)
                if (assign[i] >= 0) assign[i] = renumber[size_t(assign[i])];
              best_saved = saved;
              best_tables = std::move(kept_tables);
              best_assign = assign;
            }
          }
          if (best_tables.empty()) return;
          group.tables[x] = std::move(best_tables);
          for (size_t i : users) choice[i][x] = best_assign[i];
        };
        std::atomic<uint32_t> next{0};
        auto work = [&] {
          for (uint32_t x; (x = next.fetch_add(1)) < count;) clusterContext(x);
        };
        std::vector<std::thread> pool;
        for (unsigned t = 1; t < std::min<unsigned>(threads, count); ++t) pool.emplace_back(work);
        work();
        for (std::thread& th : pool) th.join();
        // Each payload sets the bit only where its flags and indices pay.
        bool changed = false;
        for (size_t i = 0; i < m.size(); ++i) {
          double with = 0;
          for (uint32_t x = m[i].first; x < count; ++x) {
            const uint32_t n = uint32_t(group.tables[x].size());
            if (n == 0) { with += m[i].own[x]; continue; }
            with += 1;
            if (choice[i][x] >= 0 && active[i])
              with += codedBits(&m[i].hist[size_t(x) * kTokenCount], group.tables[x][size_t(choice[i][x])]) +
                      rt::tableIndexBits(n);
            else
              with += m[i].own[x];
          }
          const uint8_t a = active[i] && with < m[i].plain;
          if (a != active[i]) changed = true;
          active[i] = a;
        }
        if (!changed) break;
      }
      bool any = false;
      for (size_t i = 0; i < m.size(); ++i) any = any || active[i];
      if (!any) continue;
      for (size_t i = 0; i < m.size(); ++i) {
        if (!active[i]) continue;
        group_of[m[i].k] = int32_t(groups.size());
        choice_of[m[i].k] = std::move(choice[i]);
        hist_of[m[i].k] = std::move(m[i].hist);
      }
      groups.push_back(std::move(group));
    }
  if (groups.empty()) return {};
  // The payloads with the shared tables, where they are smaller.
  std::vector<std::vector<uint8_t>> rewritten(kept.size());
  {
    std::atomic<size_t> next{0};
    auto work = [&] {
      RetokenScratch w;
      for (size_t k; (k = next.fetch_add(1)) < kept.size();) {
        if (group_of[k] < 0) continue;
        std::vector<uint8_t> p = sharedPayload(kept[k], hist_of[k], groups[size_t(group_of[k])], choice_of[k], w);
        if (p.size() < payloads[k].size()) rewritten[k] = std::move(p);
      }
    };
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < std::min<size_t>(threads, kept.size()); ++t) pool.emplace_back(work);
    work();
    for (std::thread& th : pool) th.join();
  }
  int64_t saved = 0;
  for (size_t k = 0; k < kept.size(); ++k)
    if (!rewritten[k].empty()) saved += int64_t(payloads[k].size()) - int64_t(rewritten[k].size());
  // TABS: u32 group count; per group u8 flags (bit 0: graph contexts), u8 components, u16
  // zero, u32 byte count and, per context, 4 bits of table count and those tables.
  std::vector<uint8_t> body;
  auto u32 = [&body](uint32_t v) {
    for (int b = 0; b < 4; ++b) body.push_back(uint8_t(v >> (8 * b)));
  };
  u32(uint32_t(groups.size()));
  for (const TableGroup& g : groups) {
    BitWriter w;
    for (const std::vector<Table>& tables : g.tables) {
      w.put(uint32_t(tables.size()), 4);
      for (const Table& t : tables) writeTable(w, t);
    }
    w.flush();
    body.push_back(g.graph ? 1 : 0);
    body.push_back(uint8_t(g.components));
    body.push_back(0);
    body.push_back(0);
    u32(uint32_t(w.bytes.size()));
    body.insert(body.end(), w.bytes.begin(), w.bytes.end());
  }
  if (saved <= int64_t(body.size()) + kTabsSectionOverhead) return {};
  for (size_t k = 0; k < kept.size(); ++k)
    if (!rewritten[k].empty()) payloads[k] = std::move(rewritten[k]);
  return body;
}

}  // namespace

namespace {

// How many of the nearest earlier channels the encoder tries as references (without and with
// a prediction graph for the channel's base).
constexpr size_t kReferenceWindow = 8;
constexpr size_t kGraphReferenceWindow = 2;
// Predictor 8 (format 8.0) pairs the reference of predictor 7 with each other of this many
// nearest references.
constexpr size_t kTwoReferenceWindow = 3;
// A predictor 8 candidate whose second scales all fit below this (1/16, in 1/4096) is not costed:
// the second reference adds little there (expressions rather than frames of a motion).
constexpr int32_t kMinSecondScale = 256;

}  // namespace

namespace {

// Appends one symbol (value v in context ctx) to `s`.
void emitSymbol(Symbols& s, uint32_t ctx, uint32_t v) {
  uint32_t nx, ex;
  uint32_t t = rt::tokenOf(v, &nx, &ex);
  s.hist[ctx][t]++;
  s.extra_bits += nx;
  s.ctx.push_back(uint8_t(ctx));
  s.tok.push_back(uint8_t(t));
  s.extra.push_back(ex);
  s.nextra.push_back(uint8_t(nx));
}

rt::GraphView viewOf(const PredictionGraph& g) {
  rt::GraphView v;
  v.vertex_count = g.vertex_count;
  v.first = g.first.data();
  v.neighbours = g.neighbours.data();
  v.mirror = g.mirror.data();
  return v;
}

// Scatters a sparse-quantized channel into `dense` (vc x components, zero elsewhere).
void scatter(const Channel& c, uint32_t vc, std::vector<int32_t>& dense) {
  const uint32_t nc = c.components;
  dense.assign(size_t(vc) * nc, 0);
  for (size_t e = 0; e < c.indices.size(); ++e)
    for (uint32_t k = 0; k < nc; ++k) dense[size_t(c.indices[e]) * nc + k] = c.quantized[e * nc + k];
}

// The token of value v (rt::tokenOf) and its count of extra bits, without the extra bits.
inline uint32_t tokenAndExtraBits(uint32_t v, uint32_t* nextra) {
  if (v < kDirectTokens) {
    *nextra = 0;
    return v;
  }
  const uint32_t n = 31u - uint32_t(__builtin_clz(v));
  *nextra = n - 1;
  return kDirectTokens + 2 * (n - 4) + ((v >> (n - 1)) & 1);
}

// What every candidate predictor of one channel shares, computed once per channel: the values
// as the coder sees them, the index gaps (their tokens and table costs are the same under every
// predictor) and, with a graph, the channel's neighbour means and mirror terms.
struct ChannelFacts {
  uint32_t nc = 0;
  size_t n = 0;
  bool dense = false;
  uint32_t base_pred = 0;        // the zero predictor's value (and "previous" before entry 0)
  bool parity = false;           // parityCoupled: components 1.. cost half their residual
  std::vector<uint32_t> value;   // n * nc
  std::vector<uint8_t> gap_set;  // sparse: per entry, whether its gap token is not 0
  uint64_t gap_extra_bits = 0;
  double gap_bits[kGapContexts] = {};  // chooseTable(hist).bits of each gap context
  // With a graph, per entry at vertex i: NM(i) of the channel (n * nc); whether its mirror m
  // is a lower vertex; then dense[m] and dense[m] - NM(m).
  std::vector<int64_t> nm;
  std::vector<uint8_t> mirror_lower;
  std::vector<int64_t> mirror_value, mirror_residual;
  // Graph contexts (format 6.0), which depend on which vertices are stored, not on the
  // predictor: per entry, the stored state of its lower neighbours and the entries they are
  // (stored_first: n + 1 offsets into stored_entry); the gap contexts' table costs.
  std::vector<uint8_t> stored_state;
  std::vector<uint32_t> stored_first, stored_entry;
  std::vector<int32_t> entry_of;  // vc: the entry of each vertex, -1 where none
  double graph_gap_bits[rt::kGraphGapContexts] = {};
  uint64_t graph_gap_extra_bits = 0;
};

void neighbourMeanOf(const rt::GraphView& g, const int32_t* dense, uint32_t nc, uint32_t i, int64_t* out) {
  if (nc == 3) rt::neighbourMean<3>(g, dense, nc, i, out);
  else rt::neighbourMean(g, dense, nc, i, out);
}

// Fills `f` for channel `c` (vc vertices); with a graph `g`, `dense` holds the channel scattered.
void gatherFacts(const Channel& c, uint32_t vc, const rt::GraphView* g, const int32_t* dense, bool graph_contexts,
                 ChannelFacts& f) {
  const bool quantized = c.storage == Storage::kSparseQuantized;
  f.nc = c.components;
  f.n = c.entryCount(vc);
  f.dense = c.storage == Storage::kDenseFloat;
  f.base_pred = quantized ? 0u : 0x80000000u;
  f.parity = parityCoupled(c);
  const size_t nv = f.n * f.nc;
  f.value.resize(nv);
  for (size_t i = 0; i < nv; ++i) {
    if (quantized) {
      f.value[i] = static_cast<uint32_t>(c.quantized[i]);
    } else {
      uint32_t b;
      std::memcpy(&b, &c.values[i], 4);
      f.value[i] = rt::floatOrder(b);
    }
  }
  f.gap_extra_bits = 0;
  f.gap_set.clear();
  if (!f.dense) {
    uint32_t hist[kGapContexts][kTokenCount] = {};
    f.gap_set.resize(f.n);
    uint32_t gap_prev = 0;
    for (size_t e = 0; e < f.n; ++e) {
      const uint32_t gap = e == 0 ? c.indices[e] : c.indices[e] - c.indices[e - 1] - 1;
      uint32_t nx;
      const uint32_t t = tokenAndExtraBits(gap, &nx);
      hist[rt::gapContext(gap_prev)][t]++;
      f.gap_extra_bits += nx;
      gap_prev = t;
      f.gap_set[e] = t != 0;
    }
    for (uint32_t x = 0; x < kGapContexts; ++x) f.gap_bits[x] = tableBits(hist[x]);
  }
  if (!g) return;
  // Graph contexts: stored neighbours, their states, the gap tokens in their contexts.
  if (graph_contexts) {
  f.entry_of.assign(vc, -1);
  for (size_t e = 0; e < f.n; ++e) f.entry_of[c.indices[e]] = int32_t(e);
  f.stored_state.resize(f.n);
  f.stored_first.resize(f.n + 1);
  f.stored_entry.clear();
  {
    uint32_t hist[rt::kGraphGapContexts][kTokenCount] = {};
    f.graph_gap_extra_bits = 0;
    auto storedCount = [&](uint32_t v) {
      uint32_t st = 0;
      for (uint32_t q = g->first[v]; q < g->first[v + 1]; ++q) st += f.entry_of[g->neighbours[q]] >= 0;
      return st;
    };
    for (size_t e = 0; e < f.n; ++e) {
      const uint32_t i = c.indices[e];
      const uint32_t gap = e == 0 ? i : i - c.indices[e - 1] - 1;
      const uint32_t u = e == 0 ? 0 : c.indices[e - 1] + 1;
      uint32_t nx;
      const uint32_t t = tokenAndExtraBits(gap, &nx);
      // Only the entries before e are stored when the decoder reads gap e: neighbours of u are < u <= i.
      hist[rt::graphGapContext(g->first[u + 1] - g->first[u], storedCount(u))][t]++;
      f.graph_gap_extra_bits += nx;
      f.stored_first[e] = uint32_t(f.stored_entry.size());
      for (uint32_t q = g->first[i]; q < g->first[i + 1]; ++q)
        if (f.entry_of[g->neighbours[q]] >= 0) f.stored_entry.push_back(uint32_t(f.entry_of[g->neighbours[q]]));
      f.stored_state[e] = uint8_t(rt::graphStoredState(g->first[i + 1] - g->first[i],
                                                       uint32_t(f.stored_entry.size()) - f.stored_first[e]));
    }
    f.stored_first[f.n] = uint32_t(f.stored_entry.size());
    for (uint32_t x = 0; x < rt::kGraphGapContexts; ++x) f.graph_gap_bits[x] = tableBits(hist[x]);
  }
  }
  f.nm.resize(nv);
  f.mirror_lower.assign(f.n, 0);
  f.mirror_value.assign(nv, 0);
  f.mirror_residual.assign(nv, 0);
  for (size_t e = 0; e < f.n; ++e) {
    const uint32_t i = c.indices[e];
    neighbourMeanOf(*g, dense, f.nc, i, &f.nm[e * f.nc]);
    const uint32_t m = g->mirror[i];
    if (m == rt::kNoMirror || m >= i) continue;
    f.mirror_lower[e] = 1;
    int64_t rm[4];
    neighbourMeanOf(*g, dense, f.nc, m, rm);
    for (uint32_t k = 0; k < f.nc; ++k) {
      f.mirror_value[e * f.nc + k] = dense[size_t(m) * f.nc + k];
      f.mirror_residual[e * f.nc + k] = int64_t(dense[size_t(m) * f.nc + k]) - rm[k];
    }
  }
}

// The terms a candidate reads besides the channel's facts: the reference's values aligned to
// the channel's entries (0 where it has none; predictors 2, 3), or a residual per entry and
// whether it applies (predictors 5 and 7: the mirror's or the reference's neighbour-mean
// residual).
struct CandidateTerms {
  const int32_t* ref_values = nullptr;
  const int64_t* residual = nullptr;
  const uint8_t* residual_on = nullptr;
  const int64_t* residual2 = nullptr;  // predictor 8: the second reference's residual at each entry's vertex
};

// The estimated payload bits of the tokens tokenize(c, vc, p, s) would give: their extra
// bits plus chooseTable(hist).bits of each context in context order (every candidate is costed
// the same way, so the choice is deterministic), from the facts: `predict(e, pred)` gives the
// predictions of entry e. kParity: components 1.. cost their halved residuals (f.parity).
template <bool kParity, bool kGraphCtx, class Predict>
double tokenBits(const ChannelFacts& f, Symbols& s, Predict& predict) {
  std::memset(&s.hist[kValueContextBase][0], 0, sizeof(uint32_t) * kTokenCount * (kMaxContexts - kValueContextBase));
  // rt::valueClass(max(prev, left), 0, 0) of every token, looked up.
  static const std::vector<uint8_t> class_of = [] {
    std::vector<uint8_t> t(kTokenCount);
    for (uint32_t i = 0; i < kTokenCount; ++i) t[i] = uint8_t(rt::valueClass(i, 0, 0));
    return t;
  }();
  uint64_t extra = kGraphCtx ? f.graph_gap_extra_bits : f.gap_extra_bits;
  uint32_t tok_prev[4] = {0, 0, 0, 0};
  const uint32_t nc = f.nc;
  if (kGraphCtx) s.entry_tokens.resize(f.n * nc);
  uint8_t* etok = s.entry_tokens.data();
  for (size_t e = 0; e < f.n; ++e) {
    uint32_t pred[4];
    predict(e, pred);
    const uint32_t gap = f.dense ? 0 : f.gap_set[e];
    uint32_t tmean[4] = {0, 0, 0, 0};
    if (kGraphCtx) {
      uint32_t sum[4] = {0, 0, 0, 0};
      const uint32_t b = f.stored_first[e], q1 = f.stored_first[e + 1];
      for (uint32_t q = b; q < q1; ++q)
        for (uint32_t k = 0; k < nc; ++k) sum[k] += etok[size_t(f.stored_entry[q]) * nc + k];
      for (uint32_t k = 0; k < nc; ++k) tmean[k] = rt::neighbourTokenMean(sum[k], q1 - b);
    }
    uint32_t left = 0;
    for (uint32_t k = 0; k < nc; ++k) {
      uint32_t nx;
      const uint32_t r = f.value[e * nc + k] - pred[k];
      const uint32_t t = tokenAndExtraBits(rt::zigzag(kParity && k != 0 ? rt::halfResidual(r) : r), &nx);
      extra += nx;
      if (kGraphCtx) {
        s.hist[kGraphGapContexts + k * kGraphValueClasses +
               rt::graphValueClass(tok_prev[k], tmean[k], left, f.stored_state[e])][t]++;
        etok[e * nc + k] = uint8_t(t);
      } else {
        s.hist[kValueContextBase + k * kValueClasses + class_of[std::max(tok_prev[k], left)] + gap][t]++;
      }
      tok_prev[k] = t;
      left = t;
    }
  }
  double bits = double(extra);
  if (kGraphCtx) {
    for (uint32_t x = 0; x < kGraphGapContexts; ++x) bits += f.graph_gap_bits[x];
    for (uint32_t x = kGraphGapContexts; x < kGraphGapContexts + nc * kGraphValueClasses; ++x) bits += tableBits(s.hist[x]);
    return bits;
  }
  if (!f.dense)
    for (uint32_t x = 0; x < kGapContexts; ++x) bits += f.gap_bits[x];
  for (uint32_t x = kGapContexts; x < kGapContexts + nc * kValueClasses; ++x) bits += tableBits(s.hist[x]);
  return bits;
}
template <class Predict>
double candidateBits(const ChannelFacts& f, Symbols& s, bool graph_contexts, Predict&& predict) {
  if (graph_contexts) return f.parity ? tokenBits<true, true>(f, s, predict) : tokenBits<false, true>(f, s, predict);
  return f.parity ? tokenBits<true, false>(f, s, predict) : tokenBits<false, false>(f, s, predict);
}

// The low 32 bits of round(scale * x / 4096) as the graph predictors compute them.
inline uint32_t graphTerm(int64_t scale, int64_t x) { return uint32_t((uint64_t(scale * x) + 2048) >> 12); }

// The estimated bits of the tokens of the channel of `f` under `p` (whose reference values or residuals are
// in `terms`), as tokenize would give them.
double predictorBits(const ChannelFacts& f, const PredictorChoice& p, const CandidateTerms& terms, Symbols& s) {
  const uint32_t nc = f.nc;
  const int64_t scale[4] = {p.scale[0], p.scale[1], p.scale[2], p.scale[3]};
  const uint32_t* v = f.value.data();
  switch (p.predictor) {
    case rt::kPredictZero:
      return candidateBits(f, s, p.graph_contexts, [&](size_t, uint32_t* pred) {
        for (uint32_t k = 0; k < nc; ++k) pred[k] = f.base_pred;
      });
    case rt::kPredictPrevious:
      return candidateBits(f, s, p.graph_contexts, [&](size_t e, uint32_t* pred) {
        for (uint32_t k = 0; k < nc; ++k) pred[k] = e ? v[(e - 1) * nc + k] : f.base_pred;
      });
    case rt::kPredictReference:
      return candidateBits(f, s, p.graph_contexts, [&](size_t e, uint32_t* pred) {
        for (uint32_t k = 0; k < nc; ++k) pred[k] = uint32_t(rt::scaleValue(p.scale[k], terms.ref_values[e * nc + k]));
      });
    case rt::kPredictReferenceGradient:
      return candidateBits(f, s, p.graph_contexts, [&](size_t e, uint32_t* pred) {
        for (uint32_t k = 0; k < nc; ++k) {
          const int64_t r = terms.ref_values[e * nc + k], r_prev = e ? terms.ref_values[(e - 1) * nc + k] : 0;
          pred[k] = (e ? v[(e - 1) * nc + k] : f.base_pred) + uint32_t(rt::scaleValue(p.scale[k], r - r_prev));
        }
      });
    case rt::kPredictNeighbours:
      return candidateBits(f, s, p.graph_contexts, [&](size_t e, uint32_t* pred) {
        for (uint32_t k = 0; k < nc; ++k) pred[k] = uint32_t(f.nm[e * nc + k]);
      });
    case rt::kPredictMirror:
      return candidateBits(f, s, p.graph_contexts, [&](size_t e, uint32_t* pred) {
        for (uint32_t k = 0; k < nc; ++k)
          pred[k] = f.mirror_lower[e] ? graphTerm(scale[k], f.mirror_value[e * nc + k]) : uint32_t(f.nm[e * nc + k]);
      });
    case rt::kPredictTwoResiduals: {
      const int64_t scale2[4] = {p.scale2[0], p.scale2[1], p.scale2[2], p.scale2[3]};
      return candidateBits(f, s, p.graph_contexts, [&](size_t e, uint32_t* pred) {
        for (uint32_t k = 0; k < nc; ++k)
          pred[k] = uint32_t(f.nm[e * nc + k]) + graphTerm(scale[k], terms.residual[e * nc + k]) +
                    graphTerm(scale2[k], terms.residual2[e * nc + k]);
      });
    }
    default:  // 5 and 7: the neighbour mean plus a scaled residual where it applies
      return candidateBits(f, s, p.graph_contexts, [&](size_t e, uint32_t* pred) {
        for (uint32_t k = 0; k < nc; ++k)
          pred[k] = uint32_t(f.nm[e * nc + k]) +
                    (terms.residual_on[e] ? graphTerm(scale[k], terms.residual[e * nc + k]) : 0u);
      });
  }
}

// The reference's values at the channel's entries, 0 where it stores none (n * nc).
void alignReference(const Channel& c, const Channel& ref, std::vector<int32_t>& out) {
  const uint32_t nc = c.components;
  out.assign(c.indices.size() * nc, 0);
  size_t rp = 0;
  const size_t rn = ref.indices.size();
  for (size_t e = 0; e < c.indices.size(); ++e) {
    const uint32_t index = c.indices[e];
    while (rp < rn && ref.indices[rp] < index) ++rp;
    if (rp < rn && ref.indices[rp] == index)
      for (uint32_t k = 0; k < nc; ++k) out[e * nc + k] = ref.quantized[rp * nc + k];
  }
}

// The scales of the reference predictors 2 and 3, per component, from the aligned reference
// values (ScaleFit).
void fitScales(const Channel& c, const int32_t* ref_values, uint32_t predictor, int32_t* scale, ScaleFit* fit) {
  const uint32_t nc = c.components;
  for (uint32_t k = 0; k < nc; ++k) fit[k].clear();
  double prev[4] = {0, 0, 0, 0}, rprev[4] = {0, 0, 0, 0};
  for (size_t e = 0; e < c.indices.size(); ++e) {
    for (uint32_t k = 0; k < nc; ++k) {
      double q = c.quantized[e * nc + k];
      double r = ref_values[e * nc + k];
      fit[k].add(predictor == rt::kPredictReference ? r : r - rprev[k],
                 predictor == rt::kPredictReference ? q : q - prev[k]);
      prev[k] = q;
      rprev[k] = r;
    }
  }
  for (uint32_t k = 0; k < nc; ++k) scale[k] = fit[k].fixedScale();
}

// The scales of graph predictor 6 (the mirror's value) or, for 5 and 7, of the residual in
// `terms` against the channel's neighbour-mean residual, per component (ScaleFit: reweighted
// towards the coder's cost; ICT-FaceKit 1e-3, packed alone: -10.4 KB against least squares).
void fitGraphScales(const Channel& c, const ChannelFacts& f, const CandidateTerms& terms, PredictorChoice& p,
                    ScaleFit* fit) {
  const uint32_t nc = c.components;
  const bool mirror = p.predictor == rt::kPredictMirror;
  for (uint32_t k = 0; k < nc; ++k) fit[k].clear();
  for (size_t e = 0; e < c.indices.size(); ++e) {
    if (!(mirror ? f.mirror_lower[e] : terms.residual_on[e])) continue;
    for (uint32_t k = 0; k < nc; ++k) {
      const size_t j = e * nc + k;
      fit[k].add(mirror ? double(f.mirror_value[j]) : double(terms.residual[j]),
                 mirror ? double(c.quantized[j]) : double(c.quantized[j] - f.nm[j]));
    }
  }
  for (uint32_t k = 0; k < nc; ++k) p.scale[k] = fit[k].fixedScale();
}

// The neighbour-mean residual ref[v] - NM_ref(v) of `ref_dense` at each entry's vertex i
// (predictor 7: v = i) or at its mirror m (predictor 5: v = m, where m exists), and where it
// applies.
void residualsOf(const Channel& c, const rt::GraphView& g, const int32_t* ref_dense, bool at_mirror,
                 std::vector<int64_t>& residual, std::vector<uint8_t>& on) {
  const uint32_t nc = c.components;
  residual.assign(c.indices.size() * nc, 0);
  on.assign(c.indices.size(), 0);
  for (size_t e = 0; e < c.indices.size(); ++e) {
    const uint32_t i = c.indices[e];
    const uint32_t v = at_mirror ? g.mirror[i] : i;
    if (v == rt::kNoMirror) continue;
    on[e] = 1;
    int64_t rm[4];
    neighbourMeanOf(g, ref_dense, nc, v, rm);
    for (uint32_t k = 0; k < nc; ++k) residual[e * nc + k] = int64_t(ref_dense[size_t(v) * nc + k]) - rm[k];
  }
}

}  // namespace

uint64_t withoutMirrorMaps(const std::vector<const PredictionGraph*>& graphs, std::vector<PredictionGraph>& plain,
                           std::vector<const PredictionGraph*>& without) {
  uint64_t mirror_bytes = 0;
  plain.assign(graphs.size(), PredictionGraph());
  without.assign(graphs.size(), nullptr);
  for (size_t b = 0; b < graphs.size(); ++b) {
    if (!graphs[b]) continue;
    const PredictionGraph& g = *graphs[b];
    if (std::any_of(g.mirror.begin(), g.mirror.end(), [](uint32_t x) { return x != kNoMirror; }))
      mirror_bytes += encodePredictionGraph(g, true).size();
    plain[b] = g;
    plain[b].mirror.assign(g.vertex_count, kNoMirror);
    without[b] = &plain[b];
  }
  return mirror_bytes;
}

std::vector<uint8_t> encodePredictionGraph(const PredictionGraph& g, bool mirror_only) {
  Symbols s;
  s.clear();
  rt::GraphState state;  // what the decoder knows so far
  state.reset(g.vertex_count);
  uint32_t prev_count = 0, prev_symbol = 1, prev_flag = 1;
  int64_t prev_mirror = -1;
  uint32_t cand[rt::kMaxMirrorCandidates];
  std::vector<uint32_t> rest;
  for (uint32_t i = 0; i < g.vertex_count; ++i) {
    state.first[i] = uint32_t(state.neighbours.size());
    const uint32_t m = g.mirror[i];
    const uint32_t sym = m == kNoMirror ? 0 : rt::zigzag(uint32_t(int64_t(m) - (prev_mirror + 1))) + 1;
    emitSymbol(s, rt::graphMirrorContext(prev_symbol), sym);
    prev_symbol = sym;
    if (m != kNoMirror) prev_mirror = m;
    state.mirror[i] = m;
    if (mirror_only) continue;
    const uint32_t* nb = g.neighbours.data() + g.first[i];
    const uint32_t n = g.first[i + 1] - g.first[i];
    auto listed = [&](uint32_t x) { return std::find(nb, nb + n, x) != nb + n; };
    uint32_t nc = 0;
    if (m < i) {
      nc = state.candidates(i, cand);
      for (uint32_t c = 0; c < nc; ++c) {
        const uint32_t f = listed(cand[c]) ? 1 : 0;
        emitSymbol(s, rt::graphFlagContext(prev_flag), f);
        prev_flag = f;
      }
    }
    rest.clear();
    for (uint32_t t = 0; t < n; ++t)
      if (std::find(cand, cand + nc, nb[t]) == cand + nc) rest.push_back(nb[t]);
    emitSymbol(s, rt::graphCountContext(prev_count), uint32_t(rest.size()));
    prev_count = uint32_t(rest.size());
    uint32_t j = i;
    for (uint32_t t = 0; t < rest.size(); ++t) {
      emitSymbol(s, rt::graphGapContext(t), j - 1 - rest[t]);
      j = rest[t];
    }
    for (uint32_t t = 0; t < n; ++t) state.add(i, nb[t]);
  }
  std::vector<uint8_t> out;
  appendStreams(s, 0, rt::kGraphContexts, g.vertex_count == 0, out);
  // Pad so that vertices + neighbours <= 16 * bytes (readers bound allocations by it).
  const size_t items = size_t(g.vertex_count) + (mirror_only ? 0 : g.neighbours.size());
  const size_t min_size = (items + rt::kMaxGraphItemsPerByte - 1) / rt::kMaxGraphItemsPerByte;
  if (out.size() < min_size) out.resize(min_size, 0);
  return out;
}

Result<PredictionGraph> decodePredictionGraph(ByteSpan record, uint32_t vertex_count, bool mirror_only) {
  rt::GraphState state;
  std::vector<uint32_t> tables(rt::kTableScratchWords);
  if (const char* err = rt::decodeGraph(record.data, record.size, vertex_count, &state, tables.data(), mirror_only))
    return invalidInput(err);
  PredictionGraph g;
  g.vertex_count = vertex_count;
  g.first = std::move(state.first);
  g.neighbours = std::move(state.neighbours);
  g.mirror = std::move(state.mirror);
  return g;
}

Result<std::vector<std::vector<uint8_t>>> encodePackedChannels(const TargetSet& set, unsigned threads) {
  return encodePackedChannels(set, threads, {}, nullptr);
}

namespace {

// One channel of the set in file order, as the encoder of a later channel sees it.
struct EarlierChannel {
  const Channel* channel;
  uint32_t base;
  const std::string* target_name;
};

// One encoding thread's buffers.
struct EncodeScratch {
  Symbols s;
  ChannelFacts facts;
  std::vector<int32_t> dense, ref_dense, ref2_dense, ref_values;
  std::vector<int64_t> residual, residual2;
  std::vector<uint8_t> residual_on;
  ScaleFit fit[4];
  // Predictor 8: the neighbour-mean residuals of its two references, and the fits.
  std::vector<int64_t> near_residual[2];
  TwoScaleFit two_fit[4];
};

// Checks `graphs` against the bases of `set` and gives their views (empty where none).
Status graphViews(const TargetSet& set, const std::vector<const PredictionGraph*>& graphs,
                  std::vector<rt::GraphView>& views) {
  if (graphs.size() > set.bases.size()) return internalError("pack: more prediction graphs than bases");
  views.assign(set.bases.size(), rt::GraphView());
  for (size_t b = 0; b < graphs.size(); ++b) {
    if (!graphs[b]) continue;
    if (graphs[b]->vertex_count != set.bases[b].vertex_count)
      return invalidInput("pack: the prediction graph of base " + std::to_string(b) + " has " +
                          std::to_string(graphs[b]->vertex_count) + " vertices, the base " +
                          std::to_string(set.bases[b].vertex_count));
    MORPHPACK_RETURN_IF_ERROR(validatePredictionGraph(*graphs[b]));
    views[b] = viewOf(*graphs[b]);
  }
  return Status::ok();
}

// Encodes channel k of `earlier` (every channel of the set in file order, or at least those up
// to k), choosing its predictor among those that read channels before it (earlier[0, k)),
// never what was encoded for them: channels encode independently, the same bytes in any order
// and on any thread. `without_graph` receives the payload's size without a graph predictor (or
// the estimate of the best without one).
std::vector<uint8_t> encodeChannel(const std::vector<BaseFingerprint>& bases, const std::vector<rt::GraphView>& views,
                                   const std::vector<EarlierChannel>& earlier, size_t k, EncodeScratch& w,
                                   bool graph_contexts, uint64_t* without_graph, KeptChoice* keep = nullptr,
                                   bool two_references = false) {
  Symbols& s = w.s;
  const Channel& c = *earlier[k].channel;
  const uint32_t base = earlier[k].base;
  const uint32_t vc = bases[base].vertex_count;
  const bool sparse_quantized = c.storage == Storage::kSparseQuantized && !c.indices.empty();
  const bool graph = sparse_quantized && views[base].first;
  if (graph) scatter(c, vc, w.dense);
  // Every candidate's cost is computed from the channel's facts (neighbour means, gap
  // tokens) gathered once here; only the chosen predictor's symbols are produced.
  gatherFacts(c, vc, graph ? &views[base] : nullptr, w.dense.data(), graph_contexts, w.facts);
  const ChannelFacts& f = w.facts;
  PredictorChoice best;
  double best_bits = 1e300, best_plain_bits = 1e300;
  bool contexts = graph_contexts;  // candidates costed with the graph contexts where they apply
  auto consider = [&](const PredictorChoice& candidate, const CandidateTerms& terms) {
    // Format 6.0: graph predictors read their contexts from the graph too.
    PredictorChoice p = candidate;
    p.graph_contexts = contexts && rt::usesGraph(p.predictor);
    double bits = predictorBits(f, p, terms, s) +
                  (p.predictor >= rt::kPredictReference ? 8.0 * (2 + c.components * 2) : 0) +
                  (rt::hasSecondReference(p.predictor) ? 8.0 * (1 + c.components * 2) : 0);
    if (!rt::usesGraph(p.predictor)) best_plain_bits = std::min(best_plain_bits, bits);
    if (bits < best_bits) {
      best_bits = bits;
      best = p;
    }
  };
  // Reference rc scattered into w.ref_dense, and its neighbour-mean residual at each entry's
  // vertex (predictor 7) or mirror (predictor 5 from the twin).
  auto residualTerms = [&](const Channel& rc, bool at_mirror) {
    scatter(rc, vc, w.ref_dense);
    residualsOf(c, views[base], w.ref_dense.data(), at_mirror, w.residual, w.residual_on);
    CandidateTerms terms;
    terms.residual = w.residual.data();
    terms.residual_on = w.residual_on.data();
    return terms;
  };
  auto search = [&]() {
    PredictorChoice p;
    p.predictor = rt::kPredictZero;
    consider(p, {});
    p.predictor = rt::kPredictPrevious;
    consider(p, {});
    if (sparse_quantized) {
      // Reference candidates: the kReferenceWindow nearest eligible earlier channels, plus the
      // left/right twin by name wherever it is. Bounding the candidates keeps packing linear
      // in the number of targets (trying every earlier channel is quadratic).
      std::vector<size_t> candidates;
      const std::string twin = twinTargetName(*earlier[k].target_name);
      for (size_t r = k; r-- > 0;) {
        const Channel& rc = *earlier[r].channel;
        if (earlier[r].base != base || rc.storage != Storage::kSparseQuantized ||
            rc.components != c.components || rc.semantic != c.semantic || rc.set != c.set ||
            rc.name != c.name || rc.indices.empty())
          continue;
        bool near = candidates.size() < kReferenceWindow;
        if (near || (!twin.empty() && *earlier[r].target_name == twin)) candidates.push_back(r);
        else if (twin.empty()) break;
      }
      std::sort(candidates.begin(), candidates.end());
      for (size_t r : candidates) {
        const Channel& rc = *earlier[r].channel;
        // With a prediction graph the farther references stop paying (ICT-FaceKit: the same
        // bytes with 2 as with 8, in 35% less time); the twin stays.
        if (graph && k - r > kGraphReferenceWindow && *earlier[r].target_name != twin) continue;
        alignReference(c, rc, w.ref_values);
        CandidateTerms terms;
        terms.ref_values = w.ref_values.data();
        for (uint32_t pred : {uint32_t(rt::kPredictReference), uint32_t(rt::kPredictReferenceGradient)}) {
          PredictorChoice q;
          q.predictor = pred;
          q.ref = &rc;
          q.ref_distance = uint32_t(k - r);
          fitScales(c, w.ref_values.data(), pred, q.scale, w.fit);
          consider(q, terms);
        }
        if (graph) {
          // Format 2.0: the neighbour mean plus the reference's neighbour-mean residual at
          // the same vertex (frame-to-frame correlated targets: animation rigs).
          const CandidateTerms rterms = residualTerms(rc, false);
          PredictorChoice q;
          q.predictor = rt::kPredictNeighbourResidual;
          q.graph = &views[base];
          q.dense = w.dense.data();
          q.ref = &rc;
          q.ref_dense = w.ref_dense.data();
          q.ref_distance = uint32_t(k - r);
          fitGraphScales(c, f, rterms, q, w.fit);
          consider(q, rterms);
          // The fitted scales shrunk: residuals of two targets correlate less than the fit says
          // (ICT-FaceKit: 0.6 KB).
          const PredictorChoice fitted = q;
          for (int fs : {2048, 3072}) {  // x 0.5, 0.75 (of 4096)
            for (uint32_t kk = 0; kk < c.components; ++kk)
              q.scale[kk] = int32_t((int64_t(fitted.scale[kk]) * fs + 2048) / 4096);
            consider(q, rterms);
          }
          // Predictor 8 below pairs the leading predictor 7 reference with others: keep its
          // residual, which the next reference's overwrites in w.residual.
          if (two_references && best.predictor == rt::kPredictNeighbourResidual && best.ref == &rc)
            w.near_residual[0].assign(w.residual.begin(), w.residual.end());
        }
      }
      // Format 2.0: the mesh-neighbour and mirror predictors.
      if (graph) {
        CandidateTerms self;  // predictor 5 from the channel's own mirror residual
        self.residual = f.mirror_residual.data();
        self.residual_on = f.mirror_lower.data();
        PredictorChoice q;
        q.graph = &views[base];
        q.dense = w.dense.data();
        q.predictor = rt::kPredictNeighbours;
        consider(q, {});
        q.predictor = rt::kPredictMirror;
        fitGraphScales(c, f, {}, q, w.fit);
        consider(q, {});
        q.predictor = rt::kPredictMirrorResidual;
        fitGraphScales(c, f, self, q, w.fit);
        consider(q, self);
        if (!twin.empty()) {
          for (size_t r = k; r-- > 0;) {
            const Channel& rc = *earlier[r].channel;
            if (earlier[r].base != base || *earlier[r].target_name != twin ||
                rc.storage != Storage::kSparseQuantized || rc.components != c.components ||
                rc.semantic != c.semantic || rc.set != c.set || rc.name != c.name)
              continue;
            const CandidateTerms tterms = residualTerms(rc, true);
            q.ref = &rc;
            q.ref_dense = w.ref_dense.data();
            q.ref_distance = uint32_t(k - r);
            fitGraphScales(c, f, tterms, q, w.fit);
            consider(q, tterms);
            break;
          }
        }
      }
      // Format 8.0: the neighbour mean plus the residuals of two references at the same vertex
      // (a periodic motion has x(t) = a x(t-1) + b x(t-2)). Tried only where predictor 7 leads
      // (predictor 8 is predictor 7 with a second term): its reference with each other of the
      // nearest references, costed where the fit gives the second term some weight. ICT-FaceKit
      // (default flags): the same file in 0.42 s against 0.41 s without predictor 8; every pair
      // of the 3 nearest, costed for every channel, took 0.57 s against 0.45 s. Flamingo and Horse:
      // the same bytes either way.
      if (graph && two_references && best.predictor == rt::kPredictNeighbourResidual) {
        const size_t first = k - best.ref_distance;  // its residual is in w.near_residual[0]
        const PredictorChoice leader = best;
        size_t tried = 0;
        for (size_t i = candidates.size(); i-- > 0 && tried + 1 < kTwoReferenceWindow;) {
          const size_t second = candidates[i];
          if (second == first) continue;
          ++tried;
          scatter(*earlier[second].channel, vc, w.ref2_dense);
          residualsOf(c, views[base], w.ref2_dense.data(), false, w.near_residual[1], w.residual_on);
          const uint32_t nc = c.components;
          PredictorChoice q;
          q.predictor = rt::kPredictTwoResiduals;
          q.graph = &views[base];
          q.dense = w.dense.data();
          q.ref = leader.ref;
          q.ref_distance = leader.ref_distance;
          q.ref_dense = w.ref_dense.data();  // both scattered again once chosen
          q.ref2 = earlier[second].channel;
          q.ref_distance2 = uint32_t(k - second);
          q.ref2_dense = w.ref2_dense.data();
          const int64_t* ra = w.near_residual[0].data();
          const int64_t* rb = w.near_residual[1].data();
          for (uint32_t kk = 0; kk < nc; ++kk) w.two_fit[kk].clear();
          for (size_t e = 0; e < c.indices.size(); ++e)
            for (uint32_t kk = 0; kk < nc; ++kk) {
              const size_t j = e * nc + kk;
              w.two_fit[kk].add(double(ra[j]), double(rb[j]), double(c.quantized[j] - f.nm[j]));
            }
          bool second_term = false;
          for (uint32_t kk = 0; kk < nc; ++kk) {
            w.two_fit[kk].fixedScales(&q.scale[kk], &q.scale2[kk]);
            second_term = second_term || std::abs(q.scale2[kk]) >= kMinSecondScale;
          }
          if (!second_term) continue;  // predictor 7 with extra header bytes: not costed
          CandidateTerms terms;
          terms.residual = ra;
          terms.residual_on = w.residual_on.data();
          terms.residual2 = rb;
          consider(q, terms);
        }
      }
    }
  };
  search();
  // Format 6.0: where the graph contexts do not pay for their larger set of tables (small
  // channels), the chosen graph predictor keeps the version 1 contexts; a tie keeps them too.
  double flat_extra_bits = 0;
  if (best.graph_contexts) {
    PredictorChoice alt = best;
    alt.graph_contexts = false;
    CandidateTerms terms;
    if (best.predictor == rt::kPredictMirrorResidual && best.ref_distance == 0) {
      terms.residual = f.mirror_residual.data();
      terms.residual_on = f.mirror_lower.data();
    } else if (best.predictor == rt::kPredictMirrorResidual || best.predictor == rt::kPredictNeighbourResidual) {
      terms = residualTerms(*best.ref, best.predictor == rt::kPredictMirrorResidual);
    } else if (best.predictor == rt::kPredictTwoResiduals) {
      scatter(*best.ref2, vc, w.ref2_dense);
      residualsOf(c, views[base], w.ref2_dense.data(), false, w.residual2, w.residual_on);
      terms = residualTerms(*best.ref, false);
      terms.residual2 = w.residual2.data();
    }
    const double bits = predictorBits(f, alt, terms, s) + 8.0 * (2 + c.components * 2);
    if (bits <= best_bits) {
      best = alt;
      best_bits = bits;
    } else {
      flat_extra_bits = bits - best_bits;
    }
  }
  // Where the graph contexts lost, the choice made with their costs need not be the best
  // without them: the candidates are costed again with the version 1 contexts, and the cheaper
  // choice kept (a tie keeps the second: what --no-graph-contexts writes).
  if (graph_contexts && graph && !best.graph_contexts) {
    const PredictorChoice first = best;
    const double first_bits = best_bits;
    best = PredictorChoice();
    best_bits = 1e300;
    contexts = false;
    search();
    if (first_bits < best_bits) {
      best = first;
      best_bits = first_bits;
    }
  }
  // w.ref_dense holds the last reference tried; give the chosen one back.
  if (best.ref_dense) {
    scatter(*best.ref, vc, w.ref_dense);
    best.ref_dense = w.ref_dense.data();
  }
  if (best.ref2_dense) {
    scatter(*best.ref2, vc, w.ref2_dense);
    best.ref2_dense = w.ref2_dense.data();
  }
  std::vector<uint8_t> payload = assemble(c, vc, best, s, keep);
  if (keep && best.graph_contexts) keep->flat_extra_bits = flat_extra_bits;
  // The payload itself, or the estimate of the best without the graph.
  *without_graph = rt::usesGraph(best.predictor) ? uint64_t(std::ceil(best_plain_bits / 8)) + 3
                                                 : uint64_t(payload.size());
  return payload;
}

}  // namespace

Result<std::vector<uint8_t>> encodePackedChannelWith(const TargetSet& set,
                                                     const std::vector<const PredictionGraph*>& graphs,
                                                     size_t channel, uint32_t predictor, uint32_t ref_distance,
                                                     const int32_t* scale, bool graph_contexts) {
  MORPHPACK_RETURN_IF_ERROR(validateTargetSet(set));
  std::vector<rt::GraphView> views;
  MORPHPACK_RETURN_IF_ERROR(graphViews(set, graphs, views));
  std::vector<EarlierChannel> earlier;
  for (const Target& t : set.targets)
    for (const Channel& c : t.channels) earlier.push_back({&c, t.base, &t.name});
  if (channel >= earlier.size()) return usageError("pack: no channel " + std::to_string(channel));
  const Channel& c = *earlier[channel].channel;
  const uint32_t base = earlier[channel].base;
  const uint32_t vc = set.bases[base].vertex_count;
  if (predictor > rt::kMaxPredictor) return usageError("pack: no predictor " + std::to_string(predictor));
  if (predictor >= rt::kPredictReference && c.storage != Storage::kSparseQuantized)
    return usageError("pack: predictor " + std::to_string(predictor) + " needs a sparse-quantized channel");
  if (rt::usesGraph(predictor) && !views[base].first)
    return usageError("pack: predictor " + std::to_string(predictor) + " needs the base's prediction graph");
  PredictorChoice p;
  p.predictor = predictor;
  if (rt::hasScales(predictor))
    for (uint32_t k = 0; k < c.components; ++k) {
      if (scale[k] > rt::kMaxScale || scale[k] < -rt::kMaxScale)
        return usageError("pack: scale " + std::to_string(scale[k]) + " is out of range");
      p.scale[k] = scale[k];
    }
  EncodeScratch w;
  if (rt::hasRefDistance(predictor)) p.ref_distance = ref_distance;
  if (rt::usesReferenceChannel(predictor, p.ref_distance)) {
    if (ref_distance == 0 || ref_distance > channel) return usageError("pack: no channel at that reference distance");
    const EarlierChannel& r = earlier[channel - ref_distance];
    if (r.base != base || r.channel->storage != Storage::kSparseQuantized || r.channel->components != c.components)
      return usageError("pack: the reference is not a quantized channel of the same shape and base");
    p.ref = r.channel;
    if (rt::usesGraph(predictor)) {
      scatter(*p.ref, vc, w.ref_dense);
      p.ref_dense = w.ref_dense.data();
    }
  }
  if (rt::usesGraph(predictor)) {
    scatter(c, vc, w.dense);
    p.graph = &views[base];
    p.dense = w.dense.data();
    p.graph_contexts = graph_contexts;
  }
  return assemble(c, vc, p, w.s);
}

namespace {

// The payloads' sizes, with the TABS section `tabs` (if any) and its overhead.
int64_t totalBytes(const std::vector<std::vector<uint8_t>>& payloads, const std::vector<uint8_t>& tabs) {
  int64_t n = tabs.empty() ? 0 : int64_t(tabs.size()) + kTabsSectionOverhead;
  for (const std::vector<uint8_t>& x : payloads) n += int64_t(x.size());
  return n;
}

// shareTables, choosing between two context layouts. Each payload chose the graph contexts
// or version 1's for its own tables, but shared tables can reverse that: the version 1
// contexts are fewer and alike across payloads (the quantized face rig of the goldens with
// --graph faces: 1,549 bytes against 1,616). So the channels that took the graph contexts may
// be encoded again as without them, the tables shared a second time, and the smaller result
// kept (a tie keeps the first). That can only win where the second sharing saves more than
// the first plus what the graph contexts save those channels (their own-table estimates), and
// no sharing saves more than the payloads' own tables cost: where that sum reaches the tables'
// bytes it is not tried (ICT-FaceKit: 14.3 KB + 9.5 KB against 19.0 KB of tables).
std::vector<uint8_t> shareTablesChoosingContexts(const std::vector<BaseFingerprint>& bases,
                                                 const std::vector<rt::GraphView>& views,
                                                 const std::vector<EarlierChannel>& earlier,
                                                 const std::vector<KeptChoice>& kept,
                                                 std::vector<std::vector<uint8_t>>& payloads, unsigned threads,
                                                 bool two_references) {
  std::vector<std::vector<uint8_t>> shared = payloads;
  std::vector<uint8_t> tabs = shareTables(kept, shared, threads);
  double graph_saved = 0, table_bytes = 0;
  std::vector<size_t> again;
  for (size_t k = 0; k < kept.size(); ++k) {
    table_bytes += double(kept[k].table_bits) / 8;
    if (!kept[k].empty && kept[k].graph_contexts) {
      again.push_back(k);
      graph_saved += kept[k].flat_extra_bits / 8;
    }
  }
  const int64_t shared_total = totalBytes(shared, tabs);
  if (again.empty() || graph_saved + double(totalBytes(payloads, {}) - shared_total) >= table_bytes) {
    payloads = std::move(shared);
    return tabs;
  }
  std::vector<KeptChoice> flat = kept;
  std::vector<std::vector<uint8_t>> alt = payloads;
  {
    std::atomic<size_t> next{0};
    auto work = [&] {
      EncodeScratch w;
      uint64_t without_graph;  // the first encoding's estimate stands
      for (size_t i; (i = next.fetch_add(1)) < again.size();)
        alt[again[i]] =
            encodeChannel(bases, views, earlier, again[i], w, false, &without_graph, &flat[again[i]], two_references);
    };
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < std::min<size_t>(threads, again.size()); ++t) pool.emplace_back(work);
    work();
    for (std::thread& th : pool) th.join();
  }
  std::vector<uint8_t> alt_tabs = shareTables(flat, alt, threads);
  if (totalBytes(alt, alt_tabs) < shared_total) {
    payloads = std::move(alt);
    return alt_tabs;
  }
  payloads = std::move(shared);
  return tabs;
}

// Format 8.0: the encoder costs predictor 8 with each channel's own tables, and its residuals
// may share tables less well than those of predictor 7 (Flamingo at 1e-2 of the diagonal: 11
// bytes more). So where some channels took it, those channels are encoded again without it (the
// tables shared again when `share`), and the payloads with predictor 8 are kept only where they
// are smaller by at least 1/kTwoReferenceGain of the whole: a new major version, which older
// readers refuse, is not worth a few bytes (ICT-FaceKit, the default file: 19 bytes of 338,210).
// Gives the TABS body of the kept payloads (empty without `share`). `kept` as
// shareTablesChoosingContexts reads it (empty without `share`).
constexpr int64_t kTwoReferenceGain = 64;
std::vector<uint8_t> finishPayloads(const std::vector<BaseFingerprint>& bases, const std::vector<rt::GraphView>& views,
                                    const std::vector<EarlierChannel>& earlier, const std::vector<KeptChoice>& kept,
                                    std::vector<std::vector<uint8_t>>& payloads, unsigned threads, bool graph_contexts,
                                    bool share, bool two_references) {
  // The payloads before sharing: the encoding without predictor 8 starts from them.
  std::vector<std::vector<uint8_t>> alt;
  if (two_references) alt = payloads;
  std::vector<uint8_t> tabs;
  if (share) tabs = shareTablesChoosingContexts(bases, views, earlier, kept, payloads, threads, two_references);
  if (!two_references) return tabs;
  // The channels with predictor 8, before sharing or after it (which may encode some again).
  std::vector<size_t> again;
  for (size_t k = 0; k < payloads.size(); ++k)
    if (payloadUsesTwoReferences(alt[k]) || payloadUsesTwoReferences(payloads[k])) again.push_back(k);
  if (again.empty()) return tabs;
  std::vector<KeptChoice> flat = kept;
  {
    std::atomic<size_t> next{0};
    auto work = [&] {
      EncodeScratch w;
      uint64_t without_graph;  // the first encoding's estimate stands
      for (size_t i; (i = next.fetch_add(1)) < again.size();)
        alt[again[i]] = encodeChannel(bases, views, earlier, again[i], w, graph_contexts, &without_graph,
                                      share ? &flat[again[i]] : nullptr, false);
    };
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < std::min<size_t>(threads, again.size()); ++t) pool.emplace_back(work);
    work();
    for (std::thread& th : pool) th.join();
  }
  std::vector<uint8_t> alt_tabs;
  if (share) alt_tabs = shareTablesChoosingContexts(bases, views, earlier, flat, alt, threads, false);
  const int64_t without = totalBytes(alt, alt_tabs);
  if (totalBytes(payloads, tabs) + without / kTwoReferenceGain > without) {
    payloads = std::move(alt);
    return alt_tabs;
  }
  return tabs;
}

}  // namespace

Result<std::vector<std::vector<uint8_t>>> encodePackedChannels(const TargetSet& set, unsigned threads,
                                                               const std::vector<const PredictionGraph*>& graphs,
                                                               std::vector<uint64_t>* bytes_without_graph,
                                                               bool graph_contexts, std::vector<uint8_t>* shared_tables,
                                                               bool two_references,
                                                               std::vector<std::vector<uint8_t>>* unshared,
                                                               const Progress& progress) {
  if (threads > 1024)
    return usageError("pack: threads must be at most 1024, got " + std::to_string(threads));
  MORPHPACK_RETURN_IF_ERROR(validateTargetSet(set));
  std::vector<rt::GraphView> views;
  MORPHPACK_RETURN_IF_ERROR(graphViews(set, graphs, views));
  std::vector<EarlierChannel> earlier;  // every channel, in file order
  for (const Target& t : set.targets)
    for (const Channel& c : t.channels) earlier.push_back({&c, t.base, &t.name});
  std::vector<uint64_t> without_graph(earlier.size(), 0);
  std::vector<KeptChoice> kept(shared_tables ? earlier.size() : 0);
  ProgressCount count(progress, "encoding", earlier.size());
  auto encodeOne = [&](size_t k, EncodeScratch& w) {
    std::vector<uint8_t> p = encodeChannel(set.bases, views, earlier, k, w, graph_contexts, &without_graph[k],
                                           shared_tables ? &kept[k] : nullptr, two_references);
    count.finish();
    return p;
  };
  std::vector<std::vector<uint8_t>> out(earlier.size());
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  auto share = [&](std::vector<std::vector<uint8_t>>& payloads) {
    if (unshared) *unshared = payloads;  // each channel with its own tables: what sharing starts from
    std::vector<uint8_t> tabs = finishPayloads(set.bases, views, earlier, kept, payloads, threads, graph_contexts,
                                               shared_tables != nullptr, two_references);
    if (shared_tables) *shared_tables = std::move(tabs);
  };
  const size_t workers = std::min<size_t>(threads, earlier.size());
  if (workers <= 1) {
    EncodeScratch w;
    for (size_t k = 0; k < earlier.size(); ++k) out[k] = encodeOne(k, w);
    share(out);
    if (bytes_without_graph) *bytes_without_graph = std::move(without_graph);
    return out;
  }
  std::atomic<size_t> next{0};
  auto work = [&]() {
    EncodeScratch w;
    for (size_t k; (k = next.fetch_add(1)) < earlier.size();) out[k] = encodeOne(k, w);
  };
  std::vector<std::thread> pool;
  for (size_t w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
  share(out);
  if (bytes_without_graph) *bytes_without_graph = std::move(without_graph);
  return out;
}

struct PackedChannelEncoder::State {
  // One encoding thread's buffers and its copy of earlier[0, k] (a prefix of `earlier`; it may
  // hold more than the channel being encoded needs).
  struct Scratch {
    EncodeScratch w;
    std::vector<EarlierChannel> local;
  };
  std::vector<BaseFingerprint> bases;
  std::vector<rt::GraphView> views;
  Status graph_status;
  unsigned threads = 1;
  bool graph_contexts = false;
  bool shared_tables = false;
  bool two_references = false;
  std::deque<KeptChoice> kept;  // shared_tables: per channel (a deque: stable while encoding)
  size_t targets = 0;
  // Every channel added, in file order, and its payload once encoded. Guarded by `mu`; each
  // channel is encoded outside the lock, with a scratch taken from `spare`.
  std::mutex mu;
  std::vector<EarlierChannel> earlier;
  size_t next = 0;  // the next channel to encode
  size_t done = 0;  // channels encoded
  bool finished = false;
  EncodedChannels encoded;
  std::vector<std::unique_ptr<Scratch>> spare;

  // Encodes channel `next` on the calling thread; false when every channel added is taken.
  bool encodeOne() {
    size_t k;
    std::unique_ptr<Scratch> sc;
    {
      std::lock_guard<std::mutex> lock(mu);
      if (next >= earlier.size()) return false;
      k = next++;
      if (!spare.empty()) {
        sc = std::move(spare.back());
        spare.pop_back();
      } else {
        sc = std::make_unique<Scratch>();
      }
      if (sc->local.size() < k + 1)
        sc->local.insert(sc->local.end(), earlier.begin() + ptrdiff_t(sc->local.size()), earlier.begin() + ptrdiff_t(k + 1));
    }
    uint64_t without_graph = 0;
    KeptChoice* keep = nullptr;
    if (shared_tables) {
      std::lock_guard<std::mutex> lock(mu);
      keep = &kept[k];
    }
    std::vector<uint8_t> payload =
        encodeChannel(bases, views, sc->local, k, sc->w, graph_contexts, &without_graph, keep, two_references);
    std::lock_guard<std::mutex> lock(mu);
    encoded.payloads[k] = std::move(payload);
    encoded.bytes_without_graph[k] = without_graph;
    ++done;
    spare.push_back(std::move(sc));
    return true;
  }
};

PackedChannelEncoder::PackedChannelEncoder(std::vector<BaseFingerprint> bases,
                                           std::vector<const PredictionGraph*> graphs, unsigned threads,
                                           bool graph_contexts, bool shared_tables, bool two_references)
    : state_(std::make_unique<State>()) {
  State& st = *state_;
  st.graph_contexts = graph_contexts;
  st.two_references = two_references;
  st.shared_tables = shared_tables;
  st.bases = std::move(bases);
  TargetSet shape;  // the bases alone, to check the graphs against
  shape.bases = st.bases;
  st.graph_status = threads > 1024 ? usageError("pack: threads must be at most 1024, got " + std::to_string(threads))
                                   : graphViews(shape, graphs, st.views);
  st.threads = threads == 0 ? std::max(1u, std::thread::hardware_concurrency()) : threads;
}

PackedChannelEncoder::~PackedChannelEncoder() = default;

Status PackedChannelEncoder::add(const Target& target) {
  State& st = *state_;
  MORPHPACK_RETURN_IF_ERROR(st.graph_status);
  {
    TargetSet one;  // the target alone, checked as validateTargetSet checks a whole set
    one.bases = st.bases;
    one.targets.push_back(target);
    MORPHPACK_RETURN_IF_ERROR(validateTargetSet(one));
  }
  {
    std::lock_guard<std::mutex> lock(st.mu);
    if (st.finished) return internalError("pack: target added to the encoder after finish()");
    for (const Channel& c : target.channels) st.earlier.push_back({&c, target.base, &target.name});
    st.encoded.payloads.resize(st.earlier.size());
    st.encoded.bytes_without_graph.resize(st.earlier.size());
    if (st.shared_tables) st.kept.resize(st.earlier.size());
    ++st.targets;
  }
  if (st.threads == 1)  // one thread: encode right here
    while (st.encodeOne()) {
    }
  return Status::ok();
}

bool PackedChannelEncoder::encodeWaiting() { return state_->encodeOne(); }

size_t PackedChannelEncoder::targetCount() const {
  std::lock_guard<std::mutex> lock(state_->mu);
  return state_->targets;
}

Result<EncodedChannels> PackedChannelEncoder::finish() {
  State& st = *state_;
  MORPHPACK_RETURN_IF_ERROR(st.graph_status);
  {
    std::lock_guard<std::mutex> lock(st.mu);
    if (st.finished) return internalError("pack: finish() called twice");
    st.finished = true;
  }
  // The channels no thread has taken: on `threads` threads, this one included.
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < st.threads; ++t)
    pool.emplace_back([&st] {
      while (st.encodeOne()) {
      }
    });
  while (st.encodeOne()) {
  }
  for (std::thread& t : pool) t.join();
  std::lock_guard<std::mutex> lock(st.mu);
  if (st.done != st.earlier.size()) return internalError("pack: the encoder did not encode every channel");
  std::vector<KeptChoice> kept(std::make_move_iterator(st.kept.begin()), std::make_move_iterator(st.kept.end()));
  st.kept.clear();
  st.encoded.tables_without_graph =
      st.shared_tables && std::all_of(st.views.begin(), st.views.end(), [](const rt::GraphView& v) { return !v.first; });
  if (st.encoded.tables_without_graph) st.encoded.unshared = st.encoded.payloads;
  st.encoded.shared_tables = finishPayloads(st.bases, st.views, st.earlier, kept, st.encoded.payloads, st.threads,
                                            st.graph_contexts, st.shared_tables, st.two_references);
  if (st.encoded.shared_tables.empty()) std::vector<std::vector<uint8_t>>().swap(st.encoded.unshared);
  return std::move(st.encoded);
}

namespace {
/// Bits of the plain code of v: the Elias gamma code of v + 1 (v + 1 <= 2^32).
uint32_t plainBits(uint32_t v) { return 2 * floorLog2Wide(uint64_t(v) + 1) + 1; }
void putPlain(BitWriter& w, uint32_t v) {
  const uint64_t x = uint64_t(v) + 1;
  const uint32_t n = floorLog2Wide(x);
  w.put(0, n);
  w.put(1, 1);
  w.put(uint32_t(x), n);  // the n low bits of x (n <= 32)
}
}  // namespace

std::vector<uint8_t> encodePlainPayload(const Channel& c, uint32_t vertex_count, bool short_form) {
  const size_t n = c.entryCount(vertex_count);
  if (n == 0) return {uint8_t(rt::kPredictZero | rt::kPlainBit)};  // the mode byte alone
  const bool dense = c.storage == Storage::kDenseFloat;
  const uint32_t nc = c.components;
  const uint32_t base = c.storage == Storage::kSparseQuantized ? 0u : 0x80000000u;
  auto word = [&](size_t e, uint32_t k) -> uint32_t {
    if (c.storage == Storage::kSparseQuantized) return uint32_t(c.quantized[e * nc + k]);
    uint32_t b;
    std::memcpy(&b, &c.values[e * nc + k], 4);
    return rt::floatOrder(b);
  };
  // Format 11.0: the components whose every word is the predictors' start (0, or +0.0f), whose
  // residuals are then 0 under either predictor; the mask leaves them uncoded where it saves
  // more bits (a bit per entry each) than it costs (a bit per component).
  uint32_t zero = 0;
  if (short_form) {
    for (uint32_t k = 0; k < nc; ++k) {
      bool all = true;
      for (size_t e = 0; e < n && all; ++e) all = word(e, k) == base;
      if (all) zero |= 1u << k;
    }
    const uint64_t saved = uint64_t(n) * uint32_t(__builtin_popcount(zero));
    // (Every coded value and gap takes a bit: the container's bound on values per payload byte
    // holds unless the mask leaves almost nothing coded, as in a dense channel of zeros.)
    const uint64_t coded = uint64_t(n) * (nc - uint32_t(__builtin_popcount(zero))) + (dense ? 0 : n);
    if (saved <= nc || coded * 8 < uint64_t(n) * nc) zero = 0;
  }
  // The values of predictor p in symbol order, as encodePlainPayload writes them.
  auto forEachValue = [&](uint32_t p, auto&& sink) {
    uint32_t prev[4] = {base, base, base, base};
    for (size_t e = 0; e < n; ++e) {
      if (!dense) sink(e == 0 ? c.indices[0] : c.indices[e] - c.indices[e - 1] - 1);
      for (uint32_t k = 0; k < nc; ++k) {
        const uint32_t w = word(e, k);
        if (!((zero >> k) & 1u)) sink(rt::zigzag(w - (p == rt::kPredictPrevious ? prev[k] : base)));
        prev[k] = w;
      }
    }
  };
  uint64_t bits[2] = {0, 0};
  for (uint32_t p = 0; p < 2; ++p) forEachValue(p, [&](uint32_t v) { bits[p] += plainBits(v); });
  const uint32_t p = bits[1] < bits[0] ? rt::kPredictPrevious : rt::kPredictZero;
  BitWriter raw;
  if (zero) raw.put(zero, nc);
  forEachValue(p, [&](uint32_t v) { putPlain(raw, v); });
  const uint32_t tail = raw.count;  // bits in the last byte (0: whole bytes)
  raw.flush();
  std::vector<uint8_t> out;
  // The mode byte, then the raw bit stream to the end of the payload. Every value takes at
  // least a bit, so the container's bound on values per payload byte (kMaxValuesPerPackedByte)
  // holds without padding (which the reader would take for raw bits).
  if (!short_form) {
    out.push_back(uint8_t(p | rt::kPlainBit));
    out.insert(out.end(), raw.bytes.begin(), raw.bytes.end());
    return out;
  }
  // Format 11.0: the first kPlainModeBits bits of the stream go in mode bits 2-6, the rest
  // follows from the next byte on.
  const std::vector<uint8_t>& b = raw.bytes;
  const uint64_t total = b.empty() ? 0 : uint64_t(b.size() - (tail ? 1 : 0)) * 8 + tail;
  const uint32_t m = rt::kPlainModeBits;
  out.push_back(uint8_t(p | rt::kPlainBit | (zero ? rt::kPlainZeroBit : 0) | ((b.empty() ? 0 : b[0] & 0x1f) << 2)));
  const size_t rest = total > m ? size_t((total - m + 7) / 8) : 0;
  for (size_t j = 0; j < rest; ++j) {
    const uint32_t lo = b[j] >> m;
    const uint32_t hi = j + 1 < b.size() ? uint32_t(b[j + 1]) << (8 - m) : 0;
    out.push_back(uint8_t(lo | hi));
  }
  return out;
}

bool payloadUsesPlainCoding(const std::vector<uint8_t>& payload) {
  return !payload.empty() && (payload[0] & rt::kPlainBit) != 0;
}

size_t usePlainPayloadsWhereSmaller(const TargetSet& set, std::vector<std::vector<uint8_t>>& payloads,
                                    std::vector<uint64_t>* smallest) {
  size_t k = 0;
  for (const Target& t : set.targets)
    for (const Channel& c : t.channels) {
      if (k >= payloads.size()) break;
      std::vector<uint8_t>& p = payloads[k];
      if (!payloadUsesSharedTables(p) && !payloadUsesPlainCoding(p)) {
        std::vector<uint8_t> q = encodePlainPayload(c, set.bases[t.base].vertex_count);
        if (smallest && k < smallest->size() && !q.empty()) (*smallest)[k] = std::min<uint64_t>((*smallest)[k], q.size());
        if (!q.empty() && q.size() < p.size()) p = std::move(q);
      }
      ++k;
    }
  return size_t(std::count_if(payloads.begin(), payloads.end(),
                              [](const std::vector<uint8_t>& p) { return payloadUsesPlainCoding(p); }));
}

size_t shortenPlainPayloads(const TargetSet& set, std::vector<std::vector<uint8_t>>& payloads) {
  size_t k = 0, shorter = 0;
  for (const Target& t : set.targets)
    for (const Channel& c : t.channels) {
      if (k >= payloads.size()) break;
      std::vector<uint8_t>& p = payloads[k++];
      if (!payloadUsesPlainCoding(p)) continue;
      std::vector<uint8_t> q = encodePlainPayload(c, set.bases[t.base].vertex_count, true);
      if (q.size() < p.size()) ++shorter;
      p = std::move(q);
    }
  return shorter;
}

bool sharedTablesPayWithoutGraph(const std::vector<std::vector<uint8_t>>& own,
                                 const std::vector<std::vector<uint8_t>>& shared, size_t tables_bytes) {
  auto aligned = [](uint64_t n) { return (n + 7) & ~uint64_t(7); };
  uint64_t own_bytes = 0, shared_bytes = aligned(tables_bytes) + kTargetFileSectionEntryBytes;
  for (const std::vector<uint8_t>& p : own) own_bytes += aligned(p.size());
  for (const std::vector<uint8_t>& p : shared) shared_bytes += aligned(p.size());
  return tables_bytes > 0 && shared_bytes < own_bytes;
}

bool payloadUsesParity(const std::vector<uint8_t>& payload) {
  return !payload.empty() && (payload[0] & rt::kParityBit) != 0;
}

bool payloadUsesGraphContexts(const std::vector<uint8_t>& payload) {
  return !payload.empty() && (payload[0] & rt::kGraphContextBit) != 0;
}

bool payloadUsesSharedTables(const std::vector<uint8_t>& payload) {
  return !payload.empty() && (payload[0] & rt::kSharedTableBit) != 0;
}

bool payloadUsesTwoReferences(const std::vector<uint8_t>& payload) {
  return !payload.empty() &&
         (payload[0] & ~(rt::kParityBit | rt::kGraphContextBit | rt::kSharedTableBit)) == rt::kPredictTwoResiduals;
}

namespace {

// A codec table from frequencies read by the runtime (an unused table reads as f[0] = 1, pb = 0).
// The implied symbol is the most frequent (the first of them), as chooseTable takes it. An
// unused table is written as unused.
Table tableOf(const uint16_t* freq, uint32_t nsym, uint32_t pb) {
  Table t;
  t.nsym = nsym;
  t.pb = pb;
  uint32_t cum = 0;
  for (uint32_t s = 0; s < nsym; ++s) {
    t.freq[s] = freq[s];
    t.cum[s] = cum;
    cum += freq[s];
    if (freq[s] > t.freq[t.imax]) t.imax = s;
  }
  if (nsym == 1 && pb == 0) t.nsym = 0;
  return t;
}

// One channel of compactPayloads: `payload` (format 9.0, entropy-coded) in the compact framing.
Status compactPayload(const Channel& c, uint32_t vc, const rt::GraphView* view, const std::vector<const Channel*>& flat,
                      size_t k, const std::vector<rt::TableGroup>& groups, RetokenScratch& w,
                      std::vector<uint8_t>& payload) {
  rt::PayloadHeader h;
  if (const char* err = rt::readPayloadHeader(payload.data(), payload.size(), uint8_t(c.storage), c.components, &h,
                                              rt::kPayloadV9))
    return internalError(std::string("compact framing: ") + err);
  const uint32_t predictor = h.predictor;
  const uint32_t nc = c.components;
  // The header in format 10.0: the reference field holds ref_distance * 8 + the scale shift, and
  // the scales (multiples of 2^shift) are coded divided by it.
  auto prefixFor = [&](uint32_t shift, const int32_t* scale, const int32_t* scale2) {
    std::vector<uint8_t> out{payload[0]};
    if (rt::hasRefDistance(predictor)) putVarint(out, h.ref_distance * 8 + shift);
    if (rt::hasScales(predictor))
      for (uint32_t j = 0; j < nc; ++j) putVarint(out, rt::zigzag(uint32_t(scale[j] / (int32_t(1) << shift))));
    if (rt::hasSecondReference(predictor)) {
      putVarint(out, h.ref_distance2);
      for (uint32_t j = 0; j < nc; ++j) putVarint(out, rt::zigzag(uint32_t(scale2[j] / (int32_t(1) << shift))));
    }
    return out;
  };
  const size_t n = c.entryCount(vc);
  if (n == 0) {  // the predictor's fields, then rans_size 0 and nothing else
    std::vector<uint8_t> out = prefixFor(0, h.scale, h.scale2);
    appendEmptyStreams(out, true);
    payload = std::move(out);
    return Status::ok();
  }
  // The channel's symbols once more, under the predictor its payload names.
  PredictorChoice p;
  p.predictor = predictor;
  p.ref_distance = h.ref_distance;
  std::copy(h.scale, h.scale + 4, p.scale);
  p.graph_contexts = h.graph_contexts;
  auto earlier = [&](uint32_t distance) -> const Channel* { return distance <= k ? flat[k - distance] : nullptr; };
  if (rt::usesReferenceChannel(predictor, h.ref_distance) && !(p.ref = earlier(h.ref_distance)))
    return internalError("compact framing: a reference before the first channel");
  if (rt::usesGraph(predictor)) {
    if (!view) return internalError("compact framing: a graph predictor without a graph");
    p.graph = view;
    scatter(c, vc, w.dense);
    p.dense = w.dense.data();
    if (p.ref) {
      scatter(*p.ref, vc, w.ref_dense);
      p.ref_dense = w.ref_dense.data();
    }
  }
  if (rt::hasSecondReference(predictor)) {
    if (!(p.ref2 = earlier(h.ref_distance2))) return internalError("compact framing: a second reference before the first channel");
    p.ref_distance2 = h.ref_distance2;
    std::copy(h.scale2, h.scale2 + 4, p.scale2);
    scatter(*p.ref2, vc, w.ref2_dense);
    p.ref2_dense = w.ref2_dense.data();
  }
  Symbols& s = w.s;
  tokenize(c, vc, p, s);
  // The tables the payload names: its own, or the file's.
  const bool dense = c.storage == Storage::kDenseFloat;
  const uint32_t first = dense ? (h.graph_contexts ? kGraphGapContexts : kGapContexts) : 0;
  const uint32_t count = contextCount(c, h.graph_contexts);
  const rt::TableGroup* group = nullptr;
  if (h.shared_tables)
    for (const rt::TableGroup& g : groups)
      if (g.graph_contexts == h.graph_contexts && g.components == c.components) group = &g;
  if (h.shared_tables && !group) return internalError("compact framing: a shared-table payload without its group");
  auto sharedTable = [&](uint32_t x, uint32_t j) {
    const rt::TableGroup::Frequencies& f = group->freqs[group->first[x] + j];
    return tableOf(f.freq, f.nsym, f.pb);
  };
  Table tables[kMaxContexts];
  int32_t index[kMaxContexts];  // the shared table a context takes, -1 for its own
  rt::BitReader br;
  br.init(h.raw, h.raw_size);
  for (uint32_t x = first; x < count; ++x) {
    const uint32_t nt = group ? group->tables[x] : 0;
    index[x] = -1;
    if (nt && br.read(1)) {
      const uint32_t j = br.read(rt::tableIndexBits(nt));
      if (j >= nt) return internalError("compact framing: a shared table the file does not have");
      tables[x] = sharedTable(x, j);
      index[x] = int32_t(j);
      continue;
    }
    uint16_t freq[kTokenCount];
    uint32_t nsym = 0, pb = 0;
    if (const char* err = rt::readFrequencies(br, freq, &nsym, &pb)) return internalError(std::string("compact framing: ") + err);
    tables[x] = tableOf(freq, nsym, pb);
  }
  const uint64_t table_bits = br.bitsRead();
  if ((table_bits + s.extra_bits + 7) / 8 != h.raw_size)
    return internalError("compact framing: the channel's symbols are not those of its payload");
  for (size_t i = 0; i < s.tok.size(); ++i) {
    const Table& t = tables[s.ctx[i]];
    if (t.nsym == 0 ? s.tok[i] != 0 : s.tok[i] >= t.nsym || t.freq[s.tok[i]] == 0)
      return internalError("compact framing: the channel's symbols are not those of its payload");
  }
  const size_t min_size = (n * nc + kMaxValuesPerPackedByte - 1) / kMaxValuesPerPackedByte;
  const bool one_state = s.tok.size() < rt::kOneStateSymbols;
  auto finish = [&](std::vector<uint8_t> out, const Table* t, BitWriter& raw) {
    appendCodedStreams(s, t, raw, out, true, one_state);
    padPayload(out, min_size);
    return out;
  };
  // The tables as the payload names them: its flags and indices, its own tables in the compact
  // coding.
  BitWriter named_raw;
  if (group) named_raw.put(0, 1);
  for (uint32_t x = first; x < count; ++x) {
    const uint32_t nt = group ? group->tables[x] : 0;
    if (nt) {
      named_raw.put(index[x] >= 0, 1);
      if (index[x] >= 0) {
        named_raw.put(uint32_t(index[x]), rt::tableIndexBits(nt));
        continue;
      }
    }
    writeTable(named_raw, tables[x], true);
  }
  std::vector<uint8_t> best = finish(prefixFor(0, h.scale, h.scale2), tables, named_raw);
  // Then the tokens of `s` chosen afresh: at each context its own table or the group's cheapest
  // (a flag each), and with the shared-table bit also the one flag, where it is possible: the
  // group's cheapest table at every context (any, where the payload codes nothing there), and the
  // unused table where the group has none (possible only where the payload codes nothing but
  // zeros there).
  auto chooseAfresh = [&](const std::vector<uint8_t>& prefix) {
    Table own[kMaxContexts];
    BitWriter raw;
    if (group) raw.put(0, 1);
    Table all[kMaxContexts];
    BitWriter indices;
    indices.put(1, 1);
    bool possible = group != nullptr;
    for (uint32_t x = first; x < count; ++x) {
      const uint32_t nt = group ? group->tables[x] : 0;
      own[x] = chooseTable(s.hist[x]);
      double best_bits = 1e300;
      uint32_t best_j = 0;
      for (uint32_t j = 0; j < nt; ++j) {
        const double bits = codedBits(s.hist[x], sharedTable(x, j));
        if (bits < best_bits) {
          best_bits = bits;
          best_j = j;
        }
      }
      if (nt == 0) {
        for (uint32_t t = 1; t < kTokenCount && possible; ++t)
          if (s.hist[x][t]) possible = false;
      } else {
        if (best_bits >= 1e300) possible = false;
        indices.put(best_j, rt::tableIndexBits(nt));
        all[x] = sharedTable(x, best_j);
        const bool take = best_bits + rt::tableIndexBits(nt) < own[x].bits;
        raw.put(take, 1);
        if (take) {
          raw.put(best_j, rt::tableIndexBits(nt));
          own[x] = all[x];
          continue;
        }
      }
      writeTable(raw, own[x], true);
    }
    std::vector<uint8_t> out = finish(prefix, own, raw);
    if (possible) {
      std::vector<uint8_t> one = finish(prefix, all, indices);
      if (one.size() < out.size()) out = std::move(one);
    }
    return out;
  };
  {
    std::vector<uint8_t> fresh = chooseAfresh(prefixFor(0, h.scale, h.scale2));
    if (fresh.size() < best.size()) best = std::move(fresh);
  }
  // Coarser scales where they shorten the header: for each header size below that of the exact
  // scales, the smallest shift that gives it, the scales rounded to multiples of 2^shift.
  if (rt::hasRefDistance(predictor) && rt::hasScales(predictor)) {
    size_t header = prefixFor(0, h.scale, h.scale2).size();
    for (uint32_t shift = 1; shift <= 7; ++shift) {
      int32_t scale[4] = {0, 0, 0, 0}, scale2[4] = {0, 0, 0, 0};
      auto round = [&](int32_t v) {
        const int64_t r = int64_t(std::llround(double(v) / double(1 << shift))) * (int64_t(1) << shift);
        return int32_t(std::clamp<int64_t>(r, -rt::kMaxScale, rt::kMaxScale));
      };
      for (uint32_t j = 0; j < nc; ++j) {
        scale[j] = round(h.scale[j]);
        scale2[j] = round(h.scale2[j]);
      }
      const std::vector<uint8_t> prefix = prefixFor(shift, scale, scale2);
      if (prefix.size() >= header) continue;
      header = prefix.size();
      std::copy(scale, scale + 4, p.scale);
      std::copy(scale2, scale2 + 4, p.scale2);
      tokenize(c, vc, p, s);
      std::vector<uint8_t> coarse = chooseAfresh(prefix);
      if (coarse.size() < best.size()) best = std::move(coarse);
    }
  }
  payload = std::move(best);
  return Status::ok();
}

}  // namespace

Result<size_t> compactPayloads(const TargetSet& set, const std::vector<const PredictionGraph*>& graphs,
                               std::vector<uint8_t>& shared_tables, std::vector<std::vector<uint8_t>>& payloads,
                               unsigned threads) {
  std::vector<rt::TableGroup> groups;
  if (!shared_tables.empty())
    if (const char* err = rt::readTableGroups(shared_tables.data(), shared_tables.size(), groups))
      return internalError(std::string("compact framing: ") + err);
  if (graphs.size() > set.bases.size()) return internalError("compact framing: more prediction graphs than bases");
  // TABS in format 10.0: a u8 group count; per group a u8 layout (bit 0 graph contexts, bits 1-2
  // components - 1) and a varint size; per context a gamma code of its table count + 1, then
  // its tables in the compact coding.
  if (!shared_tables.empty()) {
    std::vector<uint8_t> body;
    body.push_back(uint8_t(groups.size()));
    for (const rt::TableGroup& g : groups) {
      BitWriter w;
      for (uint32_t x = 0; x < g.count; ++x) {
        putGamma(w, g.tables[x] + 1u);
        for (uint32_t j = 0; j < g.tables[x]; ++j) {
          const rt::TableGroup::Frequencies& f = g.freqs[g.first[x] + j];
          writeTable(w, tableOf(f.freq, f.nsym, f.pb), true);
        }
      }
      w.flush();
      body.push_back(uint8_t((g.graph_contexts ? 1 : 0) | (g.components - 1) << 1));
      putVarint(body, uint32_t(w.bytes.size()));
      body.insert(body.end(), w.bytes.begin(), w.bytes.end());
    }
    shared_tables = std::move(body);
  }
  std::vector<rt::GraphView> views(set.bases.size());
  for (size_t b = 0; b < graphs.size(); ++b)
    if (graphs[b]) views[b] = viewOf(*graphs[b]);
  std::vector<const Channel*> flat;
  std::vector<uint32_t> base_of;
  for (const Target& t : set.targets)
    for (const Channel& c : t.channels) {
      flat.push_back(&c);
      base_of.push_back(t.base);
    }
  if (flat.size() != payloads.size()) return internalError("compact framing: payload and channel counts differ");
  std::vector<Status> status(flat.size(), Status::ok());
  std::atomic<size_t> next{0}, done{0};
  auto work = [&] {
    RetokenScratch w;
    for (size_t k; (k = next.fetch_add(1)) < flat.size();) {
      if (payloadUsesPlainCoding(payloads[k])) continue;
      const uint32_t b = base_of[k];
      status[k] = compactPayload(*flat[k], set.bases[b].vertex_count, views[b].first ? &views[b] : nullptr, flat, k,
                                 groups, w, payloads[k]);
      done.fetch_add(1);
    }
  };
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < std::min<size_t>(threads, flat.size()); ++t) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
  for (const Status& st : status) MORPHPACK_RETURN_IF_ERROR(st);
  return done.load();
}

Status decodePackedChannels(TargetSet& set, const std::vector<ByteSpan>& payloads,
                            const std::vector<uint32_t>& entry_counts) {
  return decodePackedChannels(set, payloads, entry_counts, {}, PackedVersion::k1);
}

Status decodePackedChannels(TargetSet& set, const std::vector<ByteSpan>& payloads,
                            const std::vector<uint32_t>& entry_counts,
                            const std::vector<const PredictionGraph*>& graphs, PackedVersion version,
                            ByteSpan shared_tables) {
  const rt::PayloadVersion rules = rt::PayloadVersion(uint8_t(version));
  // Format 7.0: the table sets of the TABS section (each at least 8 bytes of it).
  std::vector<rt::TableGroup> table_groups;
  if (shared_tables.data)
    if (const char* err = rt::readTableGroups(shared_tables.data, shared_tables.size, table_groups,
                                              version >= PackedVersion::k10))
      return invalidInput(err);
  if (payloads.size() != entry_counts.size()) return internalError("payload and entry counts differ");
  if (graphs.size() > set.bases.size()) return internalError("more prediction graphs than bases");
  std::vector<rt::GraphView> views(set.bases.size());
  size_t dense_words = 0;
  for (size_t b = 0; b < graphs.size(); ++b) {
    if (!graphs[b]) continue;
    if (graphs[b]->vertex_count != set.bases[b].vertex_count)
      return internalError("prediction graph and base disagree on the vertex count");
    views[b] = viewOf(*graphs[b]);
    dense_words = std::max(dense_words, size_t(graphs[b]->vertex_count) * rt::kGraphScratchWordsPerVertex);
  }
  std::vector<int32_t> dense_values(dense_words, 0);  // graph predictors: kept zero by rt::decodePayload
  std::vector<uint32_t> tables(rt::kTableScratchWords);
  std::vector<Channel*> decoded;
  std::vector<uint32_t> decoded_base;
  std::vector<uint32_t> words;
  size_t k = 0;
  for (Target& t : set.targets)
    for (Channel& c : t.channels) {
      std::string where = "target " + quotedName(t.name) + " channel " + printableText(c.label()) + ": ";
      if (k >= payloads.size()) return invalidInput("fewer packed payloads than channels");
      const ByteSpan s = payloads[k];
      const uint32_t n = entry_counts[k++];
      const uint32_t vc = set.bases[t.base].vertex_count;
      const bool dense = c.storage == Storage::kDenseFloat;
      if (uint8_t(c.storage) > uint8_t(Storage::kSparseQuantized)) return unsupported(where + "unknown storage");
      rt::PayloadHeader h;
      if (const char* err = rt::readPayloadHeader(s.data, s.size, uint8_t(c.storage), c.components, &h, rules))
        return invalidInput(where + err);
      // A reference (`what`: "reference" or "second reference") `distance` channels back.
      auto reference = [&](uint32_t distance, const char* what, const Channel** ref) -> Status {
        if (distance > decoded.size()) return invalidInput(where + what + " channel is missing");
        const size_t r = decoded.size() - distance;
        *ref = decoded[r];
        if ((*ref)->storage != Storage::kSparseQuantized || (*ref)->components != c.components ||
            decoded_base[r] != t.base)
          return invalidInput(where + what + " channel is not a quantized channel of the same shape and base");
        return Status::ok();
      };
      const Channel* ref = nullptr;
      const Channel* ref2 = nullptr;
      if (rt::usesReferenceChannel(h.predictor, h.ref_distance))
        MORPHPACK_RETURN_IF_ERROR(reference(h.ref_distance, "reference", &ref));
      if (rt::hasSecondReference(h.predictor))
        MORPHPACK_RETURN_IF_ERROR(reference(h.ref_distance2, "second reference", &ref2));
      if (!dense) c.indices.resize(n);
      words.resize(size_t(n) * c.components);
      const char* err = rt::decodePayload(
          s.data, s.size, uint8_t(c.storage), c.components, n, vc,
          ref ? ref->indices.data() : nullptr, ref ? ref->quantized.data() : nullptr,
          ref ? uint32_t(ref->indices.size()) : 0, dense ? nullptr : c.indices.data(), words.data(),
          tables.data(), views[t.base].first ? &views[t.base] : nullptr,
          views[t.base].first ? dense_values.data() : nullptr, rules, table_groups.data(), table_groups.size(),
          ref2 ? ref2->indices.data() : nullptr, ref2 ? ref2->quantized.data() : nullptr,
          ref2 ? uint32_t(ref2->indices.size()) : 0);
      if (err) return invalidInput(where + err);
      if (c.storage == Storage::kSparseQuantized) {
        c.quantized.resize(words.size());
        for (size_t i = 0; i < words.size(); ++i) c.quantized[i] = static_cast<int32_t>(words[i]);
      } else {
        c.values.resize(words.size());
        if (!words.empty()) std::memcpy(c.values.data(), words.data(), words.size() * 4);
      }
      decoded.push_back(&c);
      decoded_base.push_back(t.base);
    }
  if (k != payloads.size()) return invalidInput("more packed payloads than channels");
  return Status::ok();
}

}  // namespace morphpack
