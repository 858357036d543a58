#include "morphpack/diff.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace morphpack {

namespace {

std::string theBase(const DiffOptions& o) {
  return o.base_name.empty() ? "the base" : "the base " + quotedName(o.base_name);
}

std::string article(const std::string& word) {
  return (!word.empty() && std::string("aeiou").find(word[0]) != std::string::npos) ? "an " : "a ";
}

/// "(1 2 3)", cut after 8 indices.
std::string faceText(const uint32_t* idx, uint32_t n) {
  std::string s = "(";
  for (uint32_t i = 0; i < n && i < 8; ++i) s += (i ? " " : "") + std::to_string(idx[i]);
  if (n > 8) s += " ...";
  return s + ")";
}

bool wanted(const VertexAttribute& a, const DiffOptions& o) {
  if (!o.attributes) return false;
  if (o.attribute_labels.empty()) return true;
  std::string label = channelLabel(a.semantic, a.set, a.name);
  return std::find(o.attribute_labels.begin(), o.attribute_labels.end(), label) !=
         o.attribute_labels.end();
}

Status checkTopology(const Mesh& base, const Mesh& target, const DiffOptions& o) {
  if (target.vertexCount() != base.vertexCount())
    return invalidInput("has " + std::to_string(target.vertexCount()) + " vertices, " + theBase(o) +
                        " has " + std::to_string(base.vertexCount()));
  if (target.faceCount() != base.faceCount())
    return invalidInput("has " + std::to_string(target.faceCount()) + " faces, " + theBase(o) +
                        " has " + std::to_string(base.faceCount()));
  size_t k = 0;
  for (uint32_t f = 0; f < base.faceCount(); ++f) {
    uint32_t nb = base.face_sizes[f];
    uint32_t nt = target.face_sizes[f];
    const uint32_t* ib = base.face_indices.data() + k;
    const uint32_t* it = target.face_indices.data() + k;
    if (nb != nt || !std::equal(ib, ib + nb, it)) {
      std::string t = nb != nt ? std::to_string(nt) + " vertices " + faceText(it, nt) : faceText(it, nt);
      return invalidInput("face " + std::to_string(f) + " differs: " + theBase(o) + " has " +
                          std::to_string(nb) + " vertices " + faceText(ib, nb) +
                          ", the target has " + t);
    }
    k += nb;
  }
  return Status::ok();
}

/// Diffs `components`-wide per-vertex values into a sparse-float channel.
Status diffValues(const float* b, const float* t, uint32_t vertex_count, uint32_t components,
                  const std::string& what, const DiffOptions& o, Channel& out) {
  out.storage = Storage::kSparseFloat;
  out.components = components;
  out.error_bound = 0.0;
  float d[4];
  for (uint32_t v = 0; v < vertex_count; ++v) {
    const float* bv = b + static_cast<size_t>(v) * components;
    const float* tv = t + static_cast<size_t>(v) * components;
    bool nonzero = false;
    for (uint32_t c = 0; c < components; ++c) {
      if (!std::isfinite(tv[c]))
        return invalidInput("vertex " + std::to_string(v) + " has a non-finite " + what);
      if (!std::isfinite(bv[c]))
        return invalidInput("vertex " + std::to_string(v) + " of " + theBase(o) +
                            " has a non-finite " + what);
      d[c] = tv[c] - bv[c];
      if (!std::isfinite(d[c]))
        return invalidInput("vertex " + std::to_string(v) + " " + what +
                            " delta overflows float32");
      if (d[c] != 0.0f) nonzero = true;
    }
    if (!nonzero) continue;
    out.indices.push_back(v);
    out.values.insert(out.values.end(), d, d + components);
  }
  // Drop the growth slack (up to half of the capacity): a tool keeps every target's channels
  // until it writes them, so the slack would be most of its peak memory.
  out.indices.shrink_to_fit();
  out.values.shrink_to_fit();
  return Status::ok();
}

bool isDigits(const std::string& s, size_t from) {
  if (from >= s.size() || s.size() - from > 6) return false;
  for (size_t i = from; i < s.size(); ++i)
    if (s[i] < '0' || s[i] > '9') return false;
  return true;
}

bool validLabel(const std::string& s) {
  if (s == "normal" || s == "tangent") return true;
  if (s.rfind("texcoord", 0) == 0) return isDigits(s, 8);
  if (s.rfind("color", 0) == 0) return isDigits(s, 5);
  if (s.rfind("custom:", 0) == 0) return s.size() > 7;
  return false;
}

}  // namespace

Status parseDiffChannels(const std::string& list, DiffOptions& options) {
  std::vector<std::string> items;
  size_t start = 0;
  for (;;) {
    size_t comma = list.find(',', start);
    std::string item = list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    while (!item.empty() && item.front() == ' ') item.erase(item.begin());
    while (!item.empty() && item.back() == ' ') item.pop_back();
    if (item.empty()) return usageError("empty item in channel list " + quotedName(list));
    if (std::find(items.begin(), items.end(), item) != items.end())
      return usageError("channel " + quotedName(item) + " is listed twice");
    items.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (std::find(items.begin(), items.end(), "all") != items.end()) {
    if (items.size() != 1) return usageError("'all' cannot be combined with other channels");
    options.positions = true;
    options.attributes = true;
    options.attribute_labels.clear();
    return Status::ok();
  }
  options.positions = false;
  options.attribute_labels.clear();
  for (const std::string& item : items) {
    if (item == "position") {
      options.positions = true;
    } else if (validLabel(item)) {
      options.attribute_labels.push_back(item);
    } else {
      return usageError("unknown channel " + quotedName(item) +
                        " (expected all, position, normal, tangent, texcoordN, colorN or "
                        "custom:NAME)");
    }
  }
  options.attributes = !options.attribute_labels.empty();
  return Status::ok();
}

Status checkDiffChannels(const Mesh& base, const DiffOptions& options) {
  if (!options.attributes) return Status::ok();
  for (const std::string& label : options.attribute_labels) {
    bool found = false;
    for (const VertexAttribute& a : base.attributes)
      if (channelLabel(a.semantic, a.set, a.name) == label) found = true;
    if (!found)
      return invalidInput("has no " + label + " attribute (asked for by the channel list)");
  }
  return Status::ok();
}

Result<Target> diffMeshes(const Mesh& base, const Mesh& target, const std::string& name,
                          const DiffOptions& options) {
  if (name.empty()) return invalidInput("diff: the target name is empty");
  if (base.positions.size() % 3 != 0 || target.positions.size() % 3 != 0)
    return internalError("diff: position arrays are not a multiple of 3 floats");
  MORPHPACK_RETURN_IF_ERROR(checkTopology(base, target, options));
  {
    Status s = checkDiffChannels(base, options);
    if (!s) return invalidInput(theBase(options) + " " + s.message());
  }

  uint32_t vc = base.vertexCount();
  Target out;
  out.name = name;
  if (options.positions) {
    Channel c;
    c.semantic = Semantic::kPosition;
    MORPHPACK_RETURN_IF_ERROR(
        diffValues(base.positions.data(), target.positions.data(), vc, 3, "position", options, c));
    out.channels.push_back(std::move(c));
  }

  for (const VertexAttribute& a : target.attributes) {
    if (!wanted(a, options)) continue;
    if (!base.findAttribute(a.semantic, a.set, a.name)) {
      std::string label = channelLabel(a.semantic, a.set, a.name);
      return invalidInput("has " + article(label) + label + " attribute, " + theBase(options) +
                          " has none");
    }
  }
  for (const VertexAttribute& a : base.attributes) {
    if (!wanted(a, options)) continue;
    std::string label = channelLabel(a.semantic, a.set, a.name);
    const VertexAttribute* t = target.findAttribute(a.semantic, a.set, a.name);
    if (!t) return invalidInput("has no " + label + " attribute, " + theBase(options) + " has one");
    if (t->components != a.components)
      return invalidInput("its " + label + " attribute has " + std::to_string(t->components) +
                          " components, " + theBase(options) + "'s has " +
                          std::to_string(a.components));
    if (a.components < 1 || a.components > 4 ||
        a.values.size() != static_cast<size_t>(vc) * a.components ||
        t->values.size() != a.values.size())
      return internalError("diff: the " + label + " attribute has the wrong number of values");
    Channel c;
    c.semantic = a.semantic;
    c.set = a.set;
    c.name = a.name;
    MORPHPACK_RETURN_IF_ERROR(
        diffValues(a.values.data(), t->values.data(), vc, a.components, label, options, c));
    out.channels.push_back(std::move(c));
  }
  return out;
}

}  // namespace morphpack
