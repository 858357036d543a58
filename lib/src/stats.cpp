// Size accounting and error measurement of target files (morph-stats).
#include "morphpack/stats.h"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <tuple>

namespace morphpack {

namespace {

std::string text(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

std::string hex64(uint64_t v) {
  char b[32];
  std::snprintf(b, sizeof b, "0x%016" PRIx64, v);
  return b;
}

using ChannelKey = std::tuple<int, uint32_t, std::string>;
ChannelKey keyOf(const Channel& c) { return ChannelKey(int(c.semantic), c.set, c.name); }

const Channel* findChannel(const Target& t, const ChannelKey& k) {
  return t.findChannel(static_cast<Semantic>(std::get<0>(k)), std::get<1>(k), std::get<2>(k));
}

// Entries a sparse float32 copy of `c` would store: the sparse entries, or the non-zero
// entries of a dense channel.
uint64_t sparseEntries(const Channel& c, uint32_t vertex_count) {
  if (c.storage != Storage::kDenseFloat) return c.indices.size();
  uint64_t n = 0;
  for (uint32_t v = 0; v < vertex_count; ++v) {
    bool zero = true;
    for (uint32_t k = 0; k < c.components; ++k) zero = zero && c.values[size_t(v) * c.components + k] == 0.0f;
    if (!zero) ++n;
  }
  return n;
}

// Index of the reference base with the same geometry as `b` (the same name preferred), or -1.
int matchBase(const BaseFingerprint& b, const TargetSet& reference) {
  int any = -1;
  for (size_t j = 0; j < reference.bases.size(); ++j) {
    if (!reference.bases[j].sameGeometry(b)) continue;
    if (reference.bases[j].name == b.name) return int(j);
    if (any < 0) any = int(j);
  }
  return any;
}

const Target* findTarget(const TargetSet& set, const std::string& name, uint32_t base) {
  for (const Target& t : set.targets)
    if (t.name == name && t.base == base) return &t;
  return nullptr;
}

// Angle in degrees between a and b, robust near 0 (atan2 of |a x b| and a . b).
double angleDegrees(const double a[3], const double b[3]) {
  double la = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  double lb = std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
  if (la == 0 && lb == 0) return 0;
  if (la == 0 || lb == 0) return 180;
  double cx = a[1] * b[2] - a[2] * b[1];
  double cy = a[2] * b[0] - a[0] * b[2];
  double cz = a[0] * b[1] - a[1] * b[0];
  double cross = std::sqrt(cx * cx + cy * cy + cz * cz);
  double dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  return std::atan2(cross, dot) * (180.0 / 3.14159265358979323846);
}

uint64_t splitmix64(uint64_t& state) {
  uint64_t z = (state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// Per target and channel identity: file delta minus reference delta for every vertex, as
// double, plus the recorded bound of the file channel (none when the file lacks the channel).
struct DiffField {
  ChannelKey key;
  uint32_t components = 3;
  std::vector<double> diff;  // vertex_count * components
  std::optional<double> bound;
};

// Measures one channel. `fc` or `rc` may be null (missing = 0 everywhere).
Result<DiffField> diffChannel(const Target& t, const Channel* fc, const Channel* rc,
                              uint32_t vertex_count, ChannelError& out) {
  const Channel& any = fc ? *fc : *rc;
  if (fc && rc && fc->components != rc->components)
    return invalidInput("target " + quotedName(t.name) + " channel " + fc->label() + " has " +
                        std::to_string(fc->components) + " components, the reference's has " +
                        std::to_string(rc->components));
  DiffField f;
  f.key = keyOf(any);
  f.components = any.components;
  f.diff.assign(size_t(vertex_count) * any.components, 0.0);
  if (fc) {
    size_t n = fc->entryCount(vertex_count);
    for (size_t e = 0; e < n; ++e)
      for (uint32_t k = 0; k < fc->components; ++k)
        f.diff[size_t(fc->vertexOf(e)) * f.components + k] += static_cast<double>(fc->delta(e, k));
    f.bound = fc->error_bound;
  }
  if (rc) {
    size_t n = rc->entryCount(vertex_count);
    for (size_t e = 0; e < n; ++e)
      for (uint32_t k = 0; k < rc->components; ++k)
        f.diff[size_t(rc->vertexOf(e)) * f.components + k] -= static_cast<double>(rc->delta(e, k));
  }
  out.label = any.label();
  out.semantic = any.semantic;
  out.set = any.set;
  out.name = any.name;
  out.in_file = fc != nullptr;
  out.in_reference = rc != nullptr;
  out.recorded_bound = f.bound;
  double sum = 0, sum2 = 0, worst = 0;
  uint32_t worst_v = 0;
  for (uint32_t v = 0; v < vertex_count; ++v) {
    double e2 = 0;
    for (uint32_t k = 0; k < f.components; ++k) {
      double d = f.diff[size_t(v) * f.components + k];
      e2 += d * d;
    }
    double e = std::sqrt(e2);
    sum += e;
    sum2 += e2;
    if (e > worst) {
      worst = e;
      worst_v = v;
    }
  }
  out.max_error = worst;
  out.worst_vertex = worst_v;
  out.mean_error = vertex_count ? sum / vertex_count : 0;
  out.rms_error = vertex_count ? std::sqrt(sum2 / vertex_count) : 0;
  out.bound_exceeded = f.bound.has_value() && worst > *f.bound;
  return f;
}

void measureAngles(const Channel* fc, const Channel* rc, const std::vector<float>& normals,
                   uint32_t vertex_count, ChannelError& out) {
  std::vector<float> fd = fc ? denseDeltas(*fc, vertex_count) : std::vector<float>(size_t(vertex_count) * 3, 0.0f);
  std::vector<float> rd = rc ? denseDeltas(*rc, vertex_count) : std::vector<float>(size_t(vertex_count) * 3, 0.0f);
  double worst = 0, sum = 0;
  uint32_t worst_v = 0;
  for (uint32_t v = 0; v < vertex_count; ++v) {
    double a[3], b[3];
    for (int k = 0; k < 3; ++k) {
      size_t i = size_t(v) * 3 + k;
      a[k] = static_cast<double>(normals[i]) + fd[i];
      b[k] = static_cast<double>(normals[i]) + rd[i];
    }
    double ang = angleDegrees(a, b);
    sum += ang;
    if (ang > worst) {
      worst = ang;
      worst_v = v;
    }
  }
  out.max_angle = worst;
  out.mean_angle = vertex_count ? sum / vertex_count : 0;
  out.worst_angle_vertex = worst_v;
}

}  // namespace

Result<SizeReport> measureSizes(const TargetSet& set, const FileLayout& layout,
                                const SizeOptions& options) {
  SizeReport r;
  r.file_size = layout.file_size;
  r.packed = layout.packed;
  r.sections = layout.sections;
  r.header_table_bytes = kTargetFileHeaderBytes + kTargetFileSectionEntryBytes * layout.sections.size();
  if (layout.channel_sections.size() != set.targets.size())
    return invalidInput("stats: layout lists " + std::to_string(layout.channel_sections.size()) +
                        " targets, the set has " + std::to_string(set.targets.size()));
  r.section_roles.assign(layout.sections.size(), "other");
  if (layout.sections.size() >= 1 && layout.sections[0].type == "BASE") r.section_roles[0] = "base";
  if (layout.sections.size() >= 2 && layout.sections[1].type == "TGTS") r.section_roles[1] = "targets";

  // Padding: every gap between the end of the table and the end of the file.
  uint64_t prev = r.header_table_bytes;
  for (size_t i = 0; i < layout.sections.size(); ++i) {
    const LayoutSection& s = layout.sections[i];
    if (s.offset < prev || s.size > layout.file_size || s.offset > layout.file_size - s.size)
      return invalidInput("stats: section " + std::to_string(i) + " ('" + s.type +
                          "') overlaps the table or another section, or lies outside the file");
    r.padding_bytes += s.offset - prev;
    prev = s.offset + s.size;
  }
  if (prev > layout.file_size) return invalidInput("stats: the section table does not fit the file");
  r.padding_bytes += layout.file_size - prev;

  for (size_t ti = 0; ti < set.targets.size(); ++ti) {
    const Target& t = set.targets[ti];
    if (t.base >= set.bases.size()) return invalidInput("stats: target " + quotedName(t.name) + " has no base");
    const uint32_t vc = set.bases[t.base].vertex_count;
    if (layout.channel_sections[ti].size() != t.channels.size())
      return invalidInput("stats: layout of target " + quotedName(t.name) + " lists " +
                          std::to_string(layout.channel_sections[ti].size()) + " channels, the set has " +
                          std::to_string(t.channels.size()));
    const Target* ref_target = nullptr;
    if (options.reference) {
      int rb = matchBase(set.bases[t.base], *options.reference);
      if (rb >= 0) ref_target = findTarget(*options.reference, t.name, uint32_t(rb));
    }
    TargetSize ts;
    ts.name = t.name;
    ts.base = t.base;
    for (size_t ci = 0; ci < t.channels.size(); ++ci) {
      const Channel& c = t.channels[ci];
      uint32_t sec = layout.channel_sections[ti][ci];
      if (sec >= layout.sections.size())
        return invalidInput("stats: target " + quotedName(t.name) + " channel " + printableText(c.label()) +
                            " names section " + std::to_string(sec) + " of " +
                            std::to_string(layout.sections.size()));
      if (r.section_roles[sec] == "payload" || sec < 2)
        return invalidInput("stats: section " + std::to_string(sec) + " is not one channel's payload");
      r.section_roles[sec] = "payload";
      ChannelSize cs;
      cs.label = c.label();
      cs.storage = c.storage;
      cs.components = c.components;
      cs.entries = c.entryCount(vc);
      cs.section = sec;
      cs.payload_bytes = layout.sections[sec].size;
      if (!layout.packed) {
        uint64_t idx = c.storage == Storage::kDenseFloat ? 0 : 4 * cs.entries;
        if (idx > cs.payload_bytes)
          return invalidInput("stats: target " + quotedName(t.name) + " channel " + printableText(c.label()) +
                              ": payload is smaller than its indices");
        cs.index_bytes = idx;
        cs.value_bytes = cs.payload_bytes - idx;
      }
      cs.dense_float_bytes = uint64_t(vc) * c.components * 4;
      const Channel* rc = ref_target ? ref_target->findChannel(c.semantic, c.set, c.name) : nullptr;
      cs.sparse_entries = rc ? sparseEntries(*rc, vc) : sparseEntries(c, vc);
      cs.sparse_float_bytes = (4 + 4 * uint64_t(c.components)) * cs.sparse_entries;
      ts.payload_bytes += cs.payload_bytes;
      ts.dense_float_bytes += cs.dense_float_bytes;
      ts.sparse_float_bytes += cs.sparse_float_bytes;
      ts.channels.push_back(std::move(cs));
    }
    r.payload_bytes += ts.payload_bytes;
    r.dense_float_bytes += ts.dense_float_bytes;
    r.sparse_float_bytes += ts.sparse_float_bytes;
    r.targets.push_back(std::move(ts));
  }
  r.sparse_from_reference = options.reference != nullptr;
  for (size_t i = 0; i < layout.sections.size(); ++i) {
    const std::string& role = r.section_roles[i];
    if (role == "base") r.base_section_bytes += layout.sections[i].size;
    else if (role == "targets") r.targets_section_bytes += layout.sections[i].size;
    else if (role == "other") r.other_section_bytes += layout.sections[i].size;
  }
  uint64_t sum = r.header_table_bytes + r.base_section_bytes + r.targets_section_bytes +
                 r.payload_bytes + r.other_section_bytes + r.padding_bytes;
  if (sum != r.file_size)
    return internalError("stats: the parts add up to " + std::to_string(sum) + " bytes, the file has " +
                         std::to_string(r.file_size));
  return r;
}

std::vector<BlendSample> drawBlendSamples(uint32_t target_count, uint32_t samples, uint64_t seed) {
  std::vector<BlendSample> out;
  if (target_count == 0) return out;
  uint64_t state = seed;
  std::vector<uint32_t> pool(target_count);
  for (uint32_t s = 0; s < samples; ++s) {
    std::iota(pool.begin(), pool.end(), 0u);
    uint32_t k = std::min<uint32_t>(target_count, 3 + uint32_t(splitmix64(state) % 6));
    for (uint32_t i = 0; i < k; ++i) {
      uint32_t j = i + uint32_t(splitmix64(state) % (target_count - i));
      std::swap(pool[i], pool[j]);
    }
    BlendSample b;
    b.name = "random " + std::to_string(s + 1);
    b.targets.assign(pool.begin(), pool.begin() + k);
    std::sort(b.targets.begin(), b.targets.end());
    for (uint32_t i = 0; i < k; ++i)
      b.weights.push_back(double(splitmix64(state) >> 11) * (1.0 / 9007199254740992.0));
    out.push_back(std::move(b));
  }
  return out;
}

Result<ErrorReport> measureErrors(const TargetSet& file, const TargetSet& reference,
                                  const ErrorOptions& options) {
  if (options.samples > 1000000)
    return usageError("stats: --samples must be in 0..1000000, got " + std::to_string(options.samples));
  std::vector<uint32_t> base_map(file.bases.size());
  for (size_t i = 0; i < file.bases.size(); ++i) {
    int j = matchBase(file.bases[i], reference);
    if (j < 0) {
      const BaseFingerprint& b = file.bases[i];
      return invalidInput("base " + std::to_string(i) + (b.name.empty() ? "" : " " + quotedName(b.name)) +
                          " (" + std::to_string(b.vertex_count) + " vertices, position hash " +
                          hex64(b.position_hash) + ") matches no base of the reference");
    }
    base_map[i] = uint32_t(j);
  }

  ErrorReport report;
  // Base normals for angle errors.
  int angle_base = -1;
  const VertexAttribute* normals = nullptr;
  if (!options.base_mesh) {
    report.angles_note = "no base mesh given";
  } else {
    BaseFingerprint fp = fingerprintMesh(*options.base_mesh);
    for (size_t i = 0; i < file.bases.size() && angle_base < 0; ++i)
      if (file.bases[i].sameGeometry(fp)) angle_base = int(i);
    if (angle_base < 0)
      return invalidInput("the base mesh (" + std::to_string(fp.vertex_count) +
                          " vertices) matches no base of the file");
    normals = options.base_mesh->findAttribute(Semantic::kNormal);
    if (!normals) {
      report.angles_note = "the base mesh has no normals";
      angle_base = -1;
    } else if (normals->components != 3 ||
               normals->values.size() != size_t(fp.vertex_count) * 3) {
      return invalidInput("the base mesh's normals do not have 3 components per vertex");
    } else {
      report.angles_measured = true;
    }
  }

  std::vector<std::vector<DiffField>> fields(file.targets.size());
  std::vector<bool> ref_used(reference.targets.size(), false);
  for (size_t ti = 0; ti < file.targets.size(); ++ti) {
    const Target& t = file.targets[ti];
    const uint32_t rb = base_map[t.base];
    const Target* rt = findTarget(reference, t.name, rb);
    if (!rt) return invalidInput("target " + quotedName(t.name) + " is not in the reference");
    ref_used[size_t(rt - reference.targets.data())] = true;
    const uint32_t vc = file.bases[t.base].vertex_count;
    TargetError te;
    te.name = t.name;
    te.base = t.base;
    te.reference_base = rb;
    te.base_diagonal = file.bases[t.base].diagonal();
    std::vector<std::pair<const Channel*, const Channel*>> pairs;
    for (const Channel& c : t.channels) pairs.push_back({&c, findChannel(*rt, keyOf(c))});
    for (const Channel& c : rt->channels)
      if (!findChannel(t, keyOf(c))) pairs.push_back({nullptr, &c});
    for (auto [fc, rc] : pairs) {
      ChannelError ce;
      MORPHPACK_ASSIGN_OR_RETURN(DiffField f, diffChannel(t, fc, rc, vc, ce));
      if (ce.semantic == Semantic::kNormal && int(t.base) == angle_base)
        measureAngles(fc, rc, normals->values, vc, ce);
      te.channels.push_back(std::move(ce));
      fields[ti].push_back(std::move(f));
    }
    report.targets.push_back(std::move(te));
  }
  for (size_t i = 0; i < reference.targets.size(); ++i)
    if (!ref_used[i]) report.reference_only.push_back(reference.targets[i].name);

  if (!options.blends || file.targets.empty()) return report;

  // Channel identities in order of first appearance.
  std::vector<std::pair<ChannelKey, std::string>> keys;
  for (size_t ti = 0; ti < fields.size(); ++ti)
    for (size_t ci = 0; ci < fields[ti].size(); ++ci) {
      const ChannelKey& k = fields[ti][ci].key;
      if (std::none_of(keys.begin(), keys.end(), [&](const auto& p) { return p.first == k; }))
        keys.push_back({k, report.targets[ti].channels[ci].label});
    }

  std::vector<BlendSample> samples;
  BlendSample all;
  all.name = "all";
  for (uint32_t i = 0; i < file.targets.size(); ++i) {
    all.targets.push_back(i);
    all.weights.push_back(1.0);
  }
  samples.push_back(std::move(all));
  for (BlendSample& s : drawBlendSamples(uint32_t(file.targets.size()), options.samples, options.seed))
    samples.push_back(std::move(s));

  for (BlendSample& s : samples) {
    for (const auto& [key, label] : keys) {
      BlendChannelError bc;
      bc.label = label;
      for (uint32_t b = 0; b < file.bases.size(); ++b) {
        const uint32_t vc = file.bases[b].vertex_count;
        BlendBaseError be;
        be.base = b;
        be.base_diagonal = file.bases[b].diagonal();
        be.bound = 0.0;
        std::vector<double> acc;
        uint32_t comps = 0;
        for (size_t i = 0; i < s.targets.size(); ++i) {
          uint32_t ti = s.targets[i];
          if (file.targets[ti].base != b) continue;
          for (const DiffField& f : fields[ti]) {
            if (f.key != key) continue;
            double w = s.weights[i];
            if (acc.empty()) {
              comps = f.components;
              acc.assign(size_t(vc) * comps, 0.0);
            }
            if (f.components != comps) continue;  // inconsistent channel shapes: not blendable
            for (size_t j = 0; j < acc.size(); ++j) acc[j] += w * f.diff[j];
            be.weight_sum += std::fabs(w);
            if (be.bound && f.bound) *be.bound += std::fabs(w) * *f.bound;
            else be.bound.reset();
          }
        }
        if (acc.empty()) continue;
        for (uint32_t v = 0; v < vc; ++v) {
          double e2 = 0;
          for (uint32_t k = 0; k < comps; ++k) e2 += acc[size_t(v) * comps + k] * acc[size_t(v) * comps + k];
          double e = std::sqrt(e2);
          if (e > be.max_error) {
            be.max_error = e;
            be.worst_vertex = v;
          }
        }
        bool exceeded = be.bound && be.max_error > *be.bound * (1 + 1e-9);
        if (bc.bases.empty() || be.max_error > bc.max_error) {
          bc.max_error = be.max_error;
          bc.worst_base = b;
          bc.worst_vertex = be.worst_vertex;
        }
        bc.bound_exceeded = bc.bound_exceeded || exceeded;
        bc.weight_sum = std::max(bc.weight_sum, be.weight_sum);
        bc.bases.push_back(be);
      }
      if (bc.bases.empty()) continue;
      bc.bound = 0.0;
      for (const BlendBaseError& be : bc.bases) {
        if (!be.bound) {
          bc.bound.reset();
          break;
        }
        bc.bound = std::max(*bc.bound, *be.bound);
      }
      s.channels.push_back(std::move(bc));
    }
  }
  report.blends = std::move(samples);
  return report;
}

std::vector<GateFailure> checkGates(const TargetSet& file, const ErrorReport* errors,
                                    const GateOptions& o) {
  std::vector<GateFailure> out;
  auto limitFor = [&](double diagonal) { return o.relative ? *o.max_error * diagonal : *o.max_error; };
  auto limitText = [&](double limit, double diagonal) {
    std::string s = text(limit);
    if (o.relative) s += " (" + text(*o.max_error) + " x base diagonal " + text(diagonal) + ")";
    return s;
  };
  if (!errors) {
    if (!o.max_error) return out;
    for (const Target& t : file.targets) {
      double diag = file.bases[t.base].diagonal();
      double limit = limitFor(diag);
      for (const Channel& c : t.channels)
        if (c.semantic == Semantic::kPosition && c.error_bound > limit)
          out.push_back({"target " + quotedName(t.name) + " " + c.label() + " recorded error bound " +
                         text(c.error_bound) + " exceeds " + limitText(limit, diag)});
    }
    return out;
  }
  for (const TargetError& t : errors->targets) {
    for (const ChannelError& c : t.channels) {
      std::string what = "target " + quotedName(t.name) + " " + c.label;
      if (o.max_error && c.semantic == Semantic::kPosition) {
        double limit = limitFor(t.base_diagonal);
        if (c.max_error > limit)
          out.push_back({what + " max error " + text(c.max_error) + " exceeds " +
                         limitText(limit, t.base_diagonal)});
      }
      if (o.max_angle && c.semantic == Semantic::kNormal && c.in_file && !c.max_angle)
        out.push_back({what + " angle error not measured (" +
                       (errors->angles_note.empty() ? std::string("no base normals") : errors->angles_note) +
                       "), --max-angle cannot pass"});
      if (o.max_angle && c.max_angle && *c.max_angle > *o.max_angle)
        out.push_back({what + " max angle error " + text(*c.max_angle) + " degrees exceeds " +
                       text(*o.max_angle)});
      if (o.check_bounds && c.bound_exceeded)
        out.push_back({what + " max error " + text(c.max_error) + " exceeds its recorded bound " +
                       text(*c.recorded_bound)});
    }
  }
  for (const BlendSample& s : errors->blends) {
    for (const BlendChannelError& c : s.channels) {
      std::string what = "blend " + quotedName(s.name) + " " + printableText(c.label);
      bool position = c.label == channelLabel(Semantic::kPosition, 0, "");
      if (position && (o.blend_max_error || o.max_error)) {
        for (const BlendBaseError& b : c.bases) {
          std::string limit_text;
          double limit;
          if (o.blend_max_error) {
            limit = *o.blend_max_error;
            limit_text = text(limit);
          } else {
            double per = limitFor(b.base_diagonal);
            limit = per * b.weight_sum;
            limit_text = text(limit) + " (" + text(per) + " x weight sum " + text(b.weight_sum) + ")";
          }
          if (b.max_error > limit) {
            out.push_back({what + " max error " + text(b.max_error) + " exceeds " + limit_text});
            break;
          }
        }
      }
      if (o.check_bounds && c.bound_exceeded)
        out.push_back({what + " max error " + text(c.max_error) + " exceeds its worst-case bound " +
                       (c.bound ? text(*c.bound) : std::string("?"))});
    }
  }
  return out;
}

std::vector<double> positionDeltaLengths(const TargetSet& file, uint32_t target) {
  const Target& t = file.targets[target];
  const uint32_t vc = file.bases[t.base].vertex_count;
  std::vector<double> out(vc, 0.0);
  const Channel* c = t.findChannel(Semantic::kPosition);
  if (!c) return out;
  const size_t n = c->entryCount(vc);
  for (size_t e = 0; e < n; ++e) {
    double l2 = 0;
    for (uint32_t k = 0; k < c->components; ++k) {
      const double d = c->delta(e, k);
      l2 += d * d;
    }
    out[c->vertexOf(e)] = std::sqrt(l2);
  }
  return out;
}

Result<std::vector<double>> positionErrors(const TargetSet& file, uint32_t target, const TargetSet& reference) {
  const Target& t = file.targets[target];
  const int rb = matchBase(file.bases[t.base], reference);
  if (rb < 0) return invalidInput("base " + std::to_string(t.base) + " matches no base of the reference");
  const Target* rt = findTarget(reference, t.name, uint32_t(rb));
  if (!rt) return invalidInput("target " + quotedName(t.name) + " is not in the reference");
  const uint32_t vc = file.bases[t.base].vertex_count;
  const Channel* fc = t.findChannel(Semantic::kPosition);
  const Channel* rc = rt->findChannel(Semantic::kPosition);
  std::vector<double> out(vc, 0.0);
  if (!fc && !rc) return out;
  ChannelError unused;
  MORPHPACK_ASSIGN_OR_RETURN(DiffField f, diffChannel(t, fc, rc, vc, unused));
  for (uint32_t v = 0; v < vc; ++v) {
    double e2 = 0;
    for (uint32_t k = 0; k < f.components; ++k) {
      const double d = f.diff[size_t(v) * f.components + k];
      e2 += d * d;
    }
    out[v] = std::sqrt(e2);
  }
  return out;
}

std::vector<std::string> uniqueFileStems(const std::vector<std::string>& names) {
  std::vector<std::string> out;
  std::vector<std::string> seen;  // lower-cased stems handed out so far
  auto lower = [](std::string s) {
    for (char& c : s)
      if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
    return s;
  };
  for (const std::string& name : names) {
    std::string stem;
    for (char c : name) {
      const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_';
      stem += ok ? c : '_';
      if (stem.size() == 64) break;
    }
    if (stem.empty()) stem = "target";
    std::string candidate = stem;
    for (uint32_t i = 2; std::find(seen.begin(), seen.end(), lower(candidate)) != seen.end(); ++i)
      candidate = stem + "-" + std::to_string(i);
    seen.push_back(lower(candidate));
    out.push_back(candidate);
  }
  return out;
}

}  // namespace morphpack
