// morph-diff: diff target meshes against their base into one plain target file.
#include <algorithm>
#include <string>
#include <thread>

#include "diff_inputs.h"
#include "tool.h"

using namespace morphpack;

int main(int argc, char** argv) {
  keepFreedMeshMemory();
  Tool tool("morph-diff", "Diff target meshes against their base mesh into one target file.");
  DiffFlags flags;
  std::string output;
  CLI::App& app = tool.app();
  flags.addTo(app, output, "Output target file ('-' = stdout)");
  unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  app.add_option("--threads", threads,
                 "Targets read and diffed in parallel (0 = all cores; output is the same for "
                 "any value)")
      ->capture_default_str()
      ->check(CLI::Range(0u, 1024u));
  tool.outputIsBinary();
  if (int rc = tool.parse(argc, argv); rc >= 0) return rc;

  TargetSet set;
  if (int rc = diffInputs(tool, flags, output, threads, nullptr, set); rc >= 0) return rc;
  if (Status s = tool.writeTargets(output, std::move(set)); !s)
    return tool.fail(output == "-" ? "<stdout>" : output, s);
  return 0;
}
