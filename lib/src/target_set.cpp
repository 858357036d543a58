#include "morphpack/target_set.h"

#include "morphpack/runtime.h"

#include <cmath>
#include <set>
#include <tuple>

namespace morphpack {

const char* storageName(Storage storage) {
  switch (storage) {
    case Storage::kDenseFloat: return "dense-float";
    case Storage::kSparseFloat: return "sparse-float";
    case Storage::kSparseQuantized: return "sparse-quantized";
  }
  return "unknown";
}

const Channel* Target::findChannel(Semantic semantic, uint32_t set,
                                   const std::string& name) const {
  for (const Channel& c : channels)
    if (c.semantic == semantic && c.set == set && c.name == name) return &c;
  return nullptr;
}

Status checkName(const std::string& what, const std::string& s) {
  if (s.size() > rt::kMaxStringBytes)
    return invalidInput(what + " " + quotedName(s.substr(0, 40)) + "... is " + std::to_string(s.size()) +
                        " bytes long; a target file holds names of at most " + std::to_string(rt::kMaxStringBytes));
  if (!rt::detail::validUtf8(s)) return invalidInput(what + " " + quotedName(s) + " is not UTF-8");
  return Status::ok();
}

namespace {

Status channelError(const Target& t, const Channel& c, const std::string& what) {
  return invalidInput("target " + quotedName(t.name) + " channel " + printableText(c.label()) + ": " + what);
}

Status validateChannel(const Target& t, const Channel& c, uint32_t vertex_count) {
  if (static_cast<uint8_t>(c.semantic) > static_cast<uint8_t>(Semantic::kCustom))
    return channelError(t, c, "unknown semantic " + std::to_string(int(c.semantic)));
  if (c.components < 1 || c.components > 4)
    return channelError(t, c, "component count " + std::to_string(c.components) + " not in 1..4");
  if ((c.semantic == Semantic::kPosition || c.semantic == Semantic::kNormal ||
       c.semantic == Semantic::kTangent) && c.components != 3)
    return channelError(t, c, "must have 3 components, has " + std::to_string(c.components));
  if ((c.semantic == Semantic::kCustom) != !c.name.empty())
    return channelError(t, c, "only custom channels carry a name");
  if (!(c.error_bound >= 0) || !std::isfinite(c.error_bound))
    return channelError(t, c, "error bound is negative or not finite");
  size_t n = 0;
  switch (c.storage) {
    case Storage::kDenseFloat:
      if (!c.indices.empty()) return channelError(t, c, "dense storage has indices");
      n = vertex_count;
      break;
    case Storage::kSparseFloat:
    case Storage::kSparseQuantized: {
      n = c.indices.size();
      for (size_t i = 0; i < n; ++i) {
        if (c.indices[i] >= vertex_count)
          return channelError(t, c, "vertex index " + std::to_string(c.indices[i]) +
                                        " out of range (base has " +
                                        std::to_string(vertex_count) + " vertices)");
        if (i > 0 && c.indices[i] <= c.indices[i - 1])
          return channelError(t, c, "vertex indices not strictly increasing at entry " +
                                        std::to_string(i));
      }
      break;
    }
    default:
      return channelError(t, c, "unknown storage " + std::to_string(int(c.storage)));
  }
  if (c.storage == Storage::kSparseQuantized) {
    if (!c.values.empty()) return channelError(t, c, "quantized storage has float values");
    if (c.quantized.size() != n * c.components)
      return channelError(t, c, "value count does not match entry count");
    if (!(c.step > 0) || !std::isfinite(c.step))
      return channelError(t, c, "quantization step must be positive and finite");
  } else {
    if (!c.quantized.empty()) return channelError(t, c, "float storage has integers");
    if (c.values.size() != n * c.components)
      return channelError(t, c, "value count does not match entry count");
    for (size_t i = 0; i < c.values.size(); ++i)
      if (!std::isfinite(c.values[i]))
        return channelError(t, c, "non-finite delta at vertex " +
                                      std::to_string(c.vertexOf(i / c.components)));
  }
  return Status::ok();
}
}  // namespace

Status validateTargetSet(const TargetSet& set) {
  for (const BaseFingerprint& b : set.bases) MORPHPACK_RETURN_IF_ERROR(checkName("base name", b.name));
  std::set<std::pair<uint32_t, std::string>> names;
  for (const Target& t : set.targets) {
    MORPHPACK_RETURN_IF_ERROR(checkName("target name", t.name));
    if (t.base >= set.bases.size())
      return invalidInput("target " + quotedName(t.name) + " refers to base " + std::to_string(t.base) +
                          " of " + std::to_string(set.bases.size()));
    if (!names.insert({t.base, t.name}).second)
      return invalidInput("duplicate target name " + quotedName(t.name));
    std::set<std::tuple<int, uint32_t, std::string>> channels;
    for (const Channel& c : t.channels) {
      MORPHPACK_RETURN_IF_ERROR(checkName("target " + quotedName(t.name) + " channel name", c.name));
      if (!channels.insert({int(c.semantic), c.set, c.name}).second)
        return channelError(t, c, "appears twice");
      MORPHPACK_RETURN_IF_ERROR(validateChannel(t, c, set.bases[t.base].vertex_count));
    }
  }
  return Status::ok();
}

std::vector<float> denseDeltas(const Channel& channel, uint32_t vertex_count) {
  std::vector<float> out(static_cast<size_t>(vertex_count) * channel.components, 0.0f);
  size_t n = channel.entryCount(vertex_count);
  for (size_t e = 0; e < n; ++e) {
    uint32_t v = channel.vertexOf(e);
    for (uint32_t c = 0; c < channel.components; ++c)
      out[static_cast<size_t>(v) * channel.components + c] = channel.delta(e, c);
  }
  return out;
}

}  // namespace morphpack
