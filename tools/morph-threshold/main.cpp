// morph-threshold: drop deltas too small to matter.
#include <algorithm>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include "morphpack/threshold.h"
#include "tool.h"

using namespace morphpack;

int main(int argc, char** argv) {
  Tool tool("morph-threshold", "Drop target entries whose delta is no longer than a threshold.");
  ThresholdOptions opt;
  opt.threads = std::max(1u, std::thread::hardware_concurrency());
  std::string input, output;
  CLI::App& app = tool.app();
  app.add_option("input", input, "Target file ('-' = stdin)")->required();
  app.add_option("-o,--output", output, "Output target file ('-' = stdout)")->required();
  app.add_option("--position", opt.position,
                 "Drop position deltas with length <= EPS (model units)")
      ->capture_default_str();
  app.add_flag("--relative", opt.relative, "--position is a fraction of the base bounding-box diagonal");
  app.add_option("--normal", opt.normal, "Drop normal deltas with length <= EPS")
      ->capture_default_str();
  app.add_option("--tangent", opt.tangent, "Drop tangent deltas with length <= EPS")
      ->capture_default_str();
  app.add_option("--other", opt.other,
                 "Drop colour, texcoord and custom deltas with length <= EPS")
      ->capture_default_str();
  app.add_option("--threads", opt.threads,
                 "Targets thresholded in parallel (0 = all cores; output is the same for any "
                 "value)")
      ->capture_default_str()
      ->check(CLI::Range(0u, 1024u));
  tool.addBaseMeshOption();
  tool.outputIsBinary();
  if (int rc = tool.parse(argc, argv); rc >= 0) return rc;
  tool.allowOutputOverTargets();  // `-o IN` rewrites the target file in place
  if (int rc = checkThresholdFlags(tool, opt); rc >= 0) return rc;

  // One copy of the deltas: the set is thresholded where it is (the file's bytes are gone once
  // it is read), then written.
  Result<TargetSet> set = tool.readTargets(input);
  if (!set) return tool.fail(input, set.status());
  std::vector<size_t> before;  // entries per channel, for --verbose
  if (tool.verbose())
    for (const Target& t : set->targets)
      for (const Channel& c : t.channels) before.push_back(c.entryCount(set->bases[t.base].vertex_count));
  if (Status s = thresholdDeltasInPlace(*set, opt); !s) return tool.fail(input, s);
  if (tool.verbose()) {
    size_t k = 0;
    for (const Target& t : set->targets)
      for (const Channel& c : t.channels)
        tool.note("target " + quotedName(t.name) + " " + c.label() + ": kept " +
                  std::to_string(c.entryCount(set->bases[t.base].vertex_count)) + " of " +
                  std::to_string(before[k++]) + " entries, bound " + formatFloat(c.error_bound));
  }
  if (Status s = tool.writeTargets(output, std::move(*set)); !s) return tool.fail(output, s);
  return 0;
}
