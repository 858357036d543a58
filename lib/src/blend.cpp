#include "morphpack/blend.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace morphpack {

const char* blendModeName(BlendMode mode) {
  switch (mode) {
    case BlendMode::kAdditive: return "additive";
    case BlendMode::kAverage: return "average";
    case BlendMode::kConvex: return "convex";
  }
  return "unknown";
}

namespace {

/// Shortest %g text that reads back as the same float ("0.6", not "0.600000024").
std::string shortFloat(double v) {
  float f = static_cast<float>(v);
  char buf[64];
  for (int precision = 6; precision <= 9; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, static_cast<double>(f));
    if (std::strtof(buf, nullptr) == f) break;
  }
  return buf;
}

char lowerChar(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      size_t up = row[j];
      size_t cost = lowerChar(a[i - 1]) == lowerChar(b[j - 1]) ? 0 : 1;
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + cost});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string listWeights(const std::vector<std::pair<std::string, float>>& weights,
                        bool (*pick)(float)) {
  std::string out;
  for (const auto& [name, w] : weights) {
    if (!pick(w)) continue;
    if (!out.empty()) out += ", ";
    out += quotedName(name) + "=" + shortFloat(w);
  }
  return out;
}

/// Where one channel of a target lands in the output.
struct Destination {
  std::vector<double>* acc = nullptr;
  std::vector<uint8_t>* touched = nullptr;  ///< normals and tangents only
  uint32_t stride = 0;                      ///< components per vertex in `acc`
};

}  // namespace

bool parseWeightValue(const std::string& text, float* weight) {
  char* end = nullptr;
  double d = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0') return false;
  *weight = static_cast<float>(d);
  return true;
}

void setWeight(std::vector<std::pair<std::string, float>>& weights, const std::string& name, float weight) {
  for (auto& [n, v] : weights)
    if (n == name) {
      v = weight;
      return;
    }
  weights.emplace_back(name, weight);
}

Result<std::vector<std::pair<std::string, float>>> parseWeightsText(const std::string& text,
                                                                   std::vector<size_t>* lines) {
  std::vector<std::pair<std::string, float>> out;
  std::vector<size_t> first_line;
  size_t pos = 0;
  for (int line = 1; pos < text.size(); ++line) {
    size_t eol = text.find('\n', pos);
    std::string l = text.substr(pos, eol == std::string::npos ? std::string::npos : eol - pos);
    pos = eol == std::string::npos ? text.size() : eol + 1;
    // Words: runs of bytes up to a space, tab, CR or '#', or a name in double quotes, which may
    // hold any of them (a backslash before a quote or a backslash inside stands for that
    // character). '#' outside quotes starts a comment.
    std::vector<std::string> words;
    for (size_t i = 0; i < l.size();) {
      size_t b = l.find_first_not_of(" \t\r", i);
      if (b == std::string::npos || l[b] == '#') break;
      if (l[b] == '"') {
        std::string word;
        size_t k = b + 1;
        for (; k < l.size() && l[k] != '"'; ++k) {
          if (l[k] == '\\' && k + 1 < l.size() && (l[k + 1] == '"' || l[k + 1] == '\\')) ++k;
          word += l[k];
        }
        if (k >= l.size()) return invalidInput("line " + std::to_string(line) + ": a quoted name has no closing quote");
        words.push_back(std::move(word));
        i = k + 1;
        if (i < l.size() && l.find_first_of(" \t\r#", i) != i)
          return invalidInput("line " + std::to_string(line) + ": expected a space after the quoted name");
        continue;
      }
      size_t e = l.find_first_of(" \t\r#", b);
      words.push_back(l.substr(b, e == std::string::npos ? std::string::npos : e - b));
      i = e == std::string::npos ? l.size() : e;
    }
    if (words.empty()) continue;
    float w = 0;
    if (words.size() != 2 || !parseWeightValue(words[1], &w))
      return invalidInput("line " + std::to_string(line) + ": expected 'name weight'" +
                          (words.size() > 2 ? " (a name that holds spaces or '#' goes in double quotes: \"Key 1\" 0.5)" : ""));
    for (size_t i = 0; i < out.size(); ++i)
      if (out[i].first == words[0])
        return usageError("line " + std::to_string(line) + ": weight of " + quotedName(words[0]) +
                          " given twice (first on line " + std::to_string(first_line[i]) + ")");
    out.emplace_back(words[0], w);
    first_line.push_back(size_t(line));
  }
  if (lines) *lines = std::move(first_line);
  return out;
}

std::vector<std::string> suggestNames(const std::string& name,
                                      const std::vector<std::string>& candidates, size_t limit) {
  std::vector<std::pair<size_t, size_t>> scored;  // (distance, candidate index)
  for (size_t i = 0; i < candidates.size(); ++i) {
    size_t d = editDistance(name, candidates[i]);
    size_t longer = std::max(name.size(), candidates[i].size());
    if (d <= longer / 2) scored.emplace_back(d, i);
  }
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::string> out;
  for (size_t i = 0; i < scored.size() && out.size() < limit; ++i)
    out.push_back(candidates[scored[i].second]);
  return out;
}

namespace {
std::string describeMismatch(const BaseFingerprint& mesh, const BaseFingerprint& base) {
  if (mesh.vertex_count != base.vertex_count)
    return "the mesh has " + std::to_string(mesh.vertex_count) + " vertices, the base has " +
           std::to_string(base.vertex_count);
  if (mesh.position_hash != base.position_hash)
    return "same " + std::to_string(mesh.vertex_count) + " vertices, other positions";
  return "same positions, other faces";
}
}  // namespace

Result<uint32_t> selectBase(const Mesh& mesh, const TargetSet& set, int64_t requested,
                            const std::string& file_label) {
  BaseFingerprint fp = fingerprintMesh(mesh);
  const size_t n = set.bases.size();
  if (requested >= 0) {
    if (static_cast<uint64_t>(requested) >= n)
      return usageError(file_label + " has no base " + std::to_string(requested) + " (it has " +
                        std::to_string(n) + ")");
    const BaseFingerprint& b = set.bases[static_cast<size_t>(requested)];
    if (!fp.sameGeometry(b))
      return invalidInput("not base " + std::to_string(requested) + " of " + file_label + ": " +
                          describeMismatch(fp, b));
    return static_cast<uint32_t>(requested);
  }
  std::vector<uint32_t> matches;
  for (uint32_t b = 0; b < n; ++b)
    if (fp.sameGeometry(set.bases[b])) matches.push_back(b);
  if (matches.size() == 1) return matches[0];
  if (matches.empty()) {
    if (n == 1) return invalidInput("not the base of " + file_label + ": " + describeMismatch(fp, set.bases[0]));
    return invalidInput("not a base of " + file_label + ": the mesh matches none of its " +
                        std::to_string(n) + " bases");
  }
  std::string list;
  for (uint32_t b : matches) list += (list.empty() ? "" : ", ") + std::to_string(b);
  return usageError("the mesh matches more than one base of " + file_label + " (" + list + ")");
}

Status checkTargetName(const TargetSet& set, uint32_t base_index, const std::string& name) {
  std::vector<std::string> names;
  for (const Target& t : set.targets)
    if (t.base == base_index) {
      if (t.name == name) return Status::ok();
      names.push_back(t.name);
    }
  std::string m = "no target " + quotedName(name);
  std::vector<std::string> close = suggestNames(name, names);
  if (!close.empty()) {
    m += " (did you mean ";
    for (size_t i = 0; i < close.size(); ++i) m += (i ? ", '" : "'") + close[i] + "'";
    m += "?)";
  }
  return usageError(m);
}

Result<BlendResult> blendTargets(const Mesh& base, const TargetSet& set, uint32_t base_index,
                                 const std::vector<std::pair<std::string, float>>& weights,
                                 const BlendOptions& options) {
  if (base_index >= set.bases.size())
    return invalidInput("blend: base " + std::to_string(base_index) + " out of range (the file has " +
                        std::to_string(set.bases.size()) + ")");
  const uint32_t vc = set.bases[base_index].vertex_count;
  if (base.vertexCount() != vc)
    return invalidInput("blend: the mesh has " + std::to_string(base.vertexCount()) +
                        " vertices, the base has " + std::to_string(vc));

  // Resolve names to targets of this base.
  std::vector<size_t> candidates;  // indices into set.targets
  std::vector<std::string> names;
  for (size_t t = 0; t < set.targets.size(); ++t)
    if (set.targets[t].base == base_index) {
      candidates.push_back(t);
      names.push_back(set.targets[t].name);
    }
  std::vector<double> target_weight(set.targets.size(), 0.0);
  std::vector<uint8_t> given(set.targets.size(), 0);
  double sum = 0.0;
  for (const auto& [name, w] : weights) {
    auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) return checkTargetName(set, base_index, name);
    size_t t = candidates[static_cast<size_t>(it - names.begin())];
    if (given[t]) return usageError("weight of " + quotedName(name) + " given twice");
    if (!std::isfinite(w))
      return usageError("weight of " + quotedName(name) + " is not finite (weights are float32: at most about 3.4e38)");
    given[t] = 1;
    target_weight[t] = static_cast<double>(w);
    sum += static_cast<double>(w);
  }
  if (options.mode == BlendMode::kConvex) {
    std::string out = listWeights(weights, [](float w) { return w < 0.0f || w > 1.0f; });
    if (!out.empty()) return usageError("convex: every weight must lie in [0, 1]: " + out);
    if (sum > 1.0 + kWeightSumTolerance)
      return usageError("convex: the weights sum to " + shortFloat(sum) + ", more than 1: " +
                        listWeights(weights, [](float w) { return w != 0.0f; }));
  }
  if (options.mode == BlendMode::kAverage && std::fabs(sum - 1.0) > kWeightSumTolerance) {
    std::string out = listWeights(weights, [](float w) { return w != 0.0f; });
    return usageError("average: the weights must sum to 1, they sum to " + shortFloat(sum) +
                      (out.empty() ? std::string() : ": " + out));
  }

  // Accumulators, initialised with the base values.
  std::vector<double> pos(base.positions.begin(), base.positions.end());
  std::vector<std::vector<double>> attr(base.attributes.size());
  std::vector<std::vector<uint8_t>> touched(base.attributes.size());
  for (size_t a = 0; a < base.attributes.size(); ++a)
    attr[a].assign(base.attributes[a].values.begin(), base.attributes[a].values.end());

  BlendResult result;
  for (size_t t : candidates) {
    const double w = target_weight[t];
    if (w == 0.0) continue;
    const Target& target = set.targets[t];
    ++result.blended_targets;
    for (const Channel& ch : target.channels) {
      Destination dst;
      if (ch.semantic == Semantic::kPosition) {
        if (ch.components != 3)
          return invalidInput("target " + quotedName(target.name) + " channel position has " +
                              std::to_string(ch.components) + " components, not 3");
        dst.acc = &pos;
        dst.stride = 3;
      } else {
        const VertexAttribute* a = base.findAttribute(ch.semantic, ch.set, ch.name);
        if (!a)
          return invalidInput("target " + quotedName(target.name) + " has a " + ch.label() +
                              " channel but the base mesh has no " + ch.label() + " attribute");
        size_t ai = static_cast<size_t>(a - base.attributes.data());
        bool tangent_xyz = ch.semantic == Semantic::kTangent && ch.components == 3 &&
                           (a->components == 3 || a->components == 4);
        if (a->components != ch.components && !tangent_xyz)
          return invalidInput("target " + quotedName(target.name) + " channel " + ch.label() + " has " +
                              std::to_string(ch.components) + " components, the mesh's has " +
                              std::to_string(a->components));
        dst.acc = &attr[ai];
        dst.stride = a->components;
        if (ch.semantic == Semantic::kNormal || ch.semantic == Semantic::kTangent) {
          if (touched[ai].empty()) touched[ai].assign(vc, 0);
          dst.touched = &touched[ai];
        }
      }
      size_t n = ch.entryCount(vc);
      for (size_t e = 0; e < n; ++e) {
        uint32_t v = ch.vertexOf(e);
        double* out = dst.acc->data() + static_cast<size_t>(v) * dst.stride;
        for (uint32_t k = 0; k < ch.components; ++k)
          out[k] += w * static_cast<double>(ch.delta(e, k));
        if (dst.touched) (*dst.touched)[v] = 1;
      }
    }
  }

  // Round once to float; renormalize moved normals and tangents.
  Mesh& mesh = result.mesh;
  mesh = base;
  for (size_t i = 0; i < pos.size(); ++i) {
    mesh.positions[i] = static_cast<float>(pos[i]);
    if (!std::isfinite(mesh.positions[i]))
      return invalidInput("blend: the position of vertex " + std::to_string(i / 3) +
                          " is not finite (the weighted deltas exceed float32)");
  }
  for (size_t a = 0; a < base.attributes.size(); ++a) {
    VertexAttribute& out = mesh.attributes[a];
    const uint32_t stride = out.components;
    const bool unit = out.semantic == Semantic::kNormal || out.semantic == Semantic::kTangent;
    for (uint32_t v = 0; v < vc; ++v) {
      const double* in = attr[a].data() + static_cast<size_t>(v) * stride;
      float* o = out.values.data() + static_cast<size_t>(v) * stride;
      if (unit && !touched[a].empty() && touched[a][v]) {
        double len = std::sqrt(in[0] * in[0] + in[1] * in[1] + in[2] * in[2]);
        if (!(len >= kMinBlendedLength) || !std::isfinite(len)) {
          // keep the base value
          if (out.semantic == Semantic::kNormal) ++result.zero_normals;
          else ++result.zero_tangents;
          continue;
        }
        for (int k = 0; k < 3; ++k) o[k] = static_cast<float>(in[k] / len);
        continue;  // tangent w (k = 3) stays the base's
      }
      for (uint32_t k = 0; k < stride; ++k) {
        o[k] = static_cast<float>(in[k]);
        if (!std::isfinite(o[k]))
          return invalidInput("blend: the " + channelLabel(out.semantic, out.set, out.name) +
                              " of vertex " + std::to_string(v) + " is not finite (the weighted deltas exceed float32)");
      }
    }
  }
  return result;
}

}  // namespace morphpack
