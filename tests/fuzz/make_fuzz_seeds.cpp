// Writes the sample target sets (sample_sets.h) as plain, packed (by default: format 11.0 where a
// plain payload is shorter so, else 10.0 where a payload is entropy-coded, else 9.0), packed without plain payloads or the compact framing (1.0)
// and block-layout (format 3.0)
// target files into a folder: the generated part of fuzz_target_file's seed corpus (scripts/fuzz.sh).
#include <cstdio>
#include <string>

#include "morphpack/formats/file_io.h"
#include "morphpack/formats/target_file.h"
#include "sample_sets.h"

using namespace morphpack;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_fuzz_seeds DIR\n");
    return 1;
  }
  for (const auto& [name, set] : samples::sampleSets())
    for (int layout = 0; layout < 4; ++layout) {  // plain, packed, packed (block, 3.0), packed (1.0)
      const bool packed = layout > 0;
      WriteOptions options{packed};
      if (layout == 2) options.layout = PackedLayout::kBlock;
      if (layout == 3) {
        options.plain_payloads = false;
        options.compact_framing = false;
      }
      Result<std::vector<uint8_t>> bytes = writeTargetFile(set, options);
      if (!bytes) {
        std::fprintf(stderr, "make_fuzz_seeds: error: %s: %s\n", name.c_str(), bytes.status().message().c_str());
        return int(bytes.status().code());
      }
      std::string path = std::string(argv[1]) + "/" + name + (layout == 3 ? ".packed1" : layout == 2 ? ".block" : packed ? ".packed" : ".plain") + ".mtp";
      if (Status s = writeOutput(path, bytes->data(), bytes->size()); !s) {
        std::fprintf(stderr, "make_fuzz_seeds: error: '%s': %s\n", path.c_str(), s.message().c_str());
        return int(s.code());
      }
    }
  return 0;
}
