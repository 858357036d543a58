// morph-threshold: drop deltas too small to matter.
#include <cmath>
#include <string>

#include "morphpack/threshold.h"
#include "tool.h"

using namespace morphpack;

int main(int argc, char** argv) {
  Tool tool("morph-threshold", "Drop target entries whose delta is no longer than a threshold.");
  ThresholdOptions opt;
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
  if (int rc = tool.parse(argc, argv); rc >= 0) return rc;
  for (auto [flag, v] : {std::pair<const char*, double>{"--position", opt.position},
                         {"--normal", opt.normal}, {"--tangent", opt.tangent}, {"--other", opt.other}})
    if (!(v >= 0) || !std::isfinite(v))
      return tool.usage(std::string(flag) + (v >= 0 ? " must be finite" : " must be >= 0") +
                        ", got " + formatFloat(v));

  Result<TargetSet> in = tool.readTargets(input);
  if (!in) return tool.fail(input, in.status());
  Result<TargetSet> out = thresholdDeltas(*in, opt);
  if (!out) return tool.fail(input, out.status());
  if (tool.verbose())
    for (size_t t = 0; t < in->targets.size(); ++t)
      for (size_t c = 0; c < in->targets[t].channels.size(); ++c) {
        const Channel& a = in->targets[t].channels[c];
        const Channel& b = out->targets[t].channels[c];
        uint32_t vc = in->bases[in->targets[t].base].vertex_count;
        tool.note("target '" + in->targets[t].name + "' " + a.label() + ": kept " +
                  std::to_string(b.entryCount(vc)) + " of " + std::to_string(a.entryCount(vc)) +
                  " entries, bound " + formatFloat(b.error_bound));
      }
  if (Status s = tool.writeTargets(output, *out); !s) return tool.fail(output, s);
  return 0;
}
