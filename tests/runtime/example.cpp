// Blend the position deltas of a packed target file with the morphpack runtime.
#include <cstdio>
#include <string>
#include <vector>

#include "morphpack/runtime.h"

// Prints the targets, then returns sum_t weights[t] * delta_t for base 0 (3 floats per
// vertex); empty on error. `file` holds the whole target file.
std::vector<float> blendPositions(const std::vector<uint8_t>& file, const std::vector<float>& weights) {
  morphpack::rt::TargetFile f;
  std::string error;
  if (!f.open(file.data(), file.size(), &error) || f.baseCount() == 0) {
    std::fprintf(stderr, "error: %s\n", error.c_str());
    return {};
  }
  for (size_t t = 0; t < f.targetCount(); ++t)
    std::printf("target %zu '%s' base %u\n", t, f.target(t).name.c_str(), f.target(t).base);
  std::vector<uint64_t> scratch((f.scratchBytes() + 7) / 8);  // allocate once, reuse per frame
  std::vector<float> out(size_t(f.base(0).vertex_count) * 3, 0.0f);
  if (weights.size() < f.targetCount() ||
      !f.accumulate(0, morphpack::rt::kPosition, weights.data(), out.data(), scratch.data(),
                    scratch.size() * 8, &error)) {
    std::fprintf(stderr, "error: %s\n", error.empty() ? "one weight per target" : error.c_str());
    return {};
  }
  return out;
}
