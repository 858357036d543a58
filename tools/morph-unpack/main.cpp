// morph-unpack: turn a packed target file back into the plain layout.
#include <string>

#include "tool.h"

using namespace morphpack;

int main(int argc, char** argv) {
  Tool tool("morph-unpack", "Turn a packed target file back into a plain target file (exactly).");
  std::string input, output;
  CLI::App& app = tool.app();
  app.add_option("input", input, "Packed target file ('-' = stdin)")->required();
  app.add_option("-o,--output", output, "Plain output file ('-' = stdout)")->required();
  tool.addBaseMeshOption();
  tool.outputIsBinary();
  if (int rc = tool.parse(argc, argv); rc >= 0) return rc;
  tool.allowOutputOverTargets();  // `-o IN` rewrites the target file in place
  Result<TargetSet> set = tool.readTargets(input);
  if (!set) return tool.fail(input, set.status());
  if (Status s = tool.writeTargets(output, *set); !s) return tool.fail(output, s);
  return 0;
}
