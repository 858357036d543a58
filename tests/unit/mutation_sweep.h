// morphpack unit tests: the repaired-checksum mutation sweep shared by the corruption tests of
// the packed formats (corruption_test.cpp, block_layout_test.cpp).
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "../fuzz/check.h"
#include "../fuzz/targets.h"
#include "morphpack/formats/target_file.h"

namespace morphpack {

/// How many mutants a sweep saw rejected and how many decoded to another valid set.
struct MutationCounts {
  size_t rejected = 0;
  size_t accepted = 0;
};

/// `rounds` times: flips 1 to 3 bytes of a copy of `file` inside the byte range range(i)
/// gives for round i (seeded: the same mutants on every run), repairs every size and checksum
/// (so that the decoders, not the CRCs, must catch the damage) and reads it. The library must
/// return a valid set or a clean kInvalidInput error; the runtime reader, when built, must
/// agree with it (fuzzcheck::fuzzRuntime aborts otherwise). `what` names the file in failures.
inline MutationCounts sweepRepairedMutations(const std::vector<uint8_t>& file, int rounds,
                                             const std::function<std::pair<size_t, size_t>(int)>& range,
                                             const std::string& what) {
  std::mt19937 rng(2026);
  MutationCounts counts;
  for (int i = 0; i < rounds; ++i) {
    std::vector<uint8_t> m = file;
    const auto [lo, hi] = range(i);
    for (int k = 0, n = 1 + int(rng() % 3); k < n; ++k) m[lo + rng() % (hi - lo)] ^= uint8_t(1 + rng() % 255);
    fuzzcheck::fixChecksums(m);
    Result<TargetSet> r = readTargetFile(m.data(), m.size());
    if (r.isOk()) {
      ++counts.accepted;
      EXPECT_TRUE(validateTargetSet(*r).isOk()) << what << " " << i;
    } else {
      ++counts.rejected;
      EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput) << what << " " << i << ": " << r.status().message();
      EXPECT_EQ(fuzzcheck::cleanErrorProblem(r.status()), "") << what << " " << i;
    }
#ifdef MORPHPACK_HAVE_RUNTIME
    fuzzcheck::fuzzRuntime(m.data(), m.size(), false);
#endif
  }
  return counts;
}

}  // namespace morphpack
