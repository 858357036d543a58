// morph-pack: merge target files of one base into one packed (entropy-coded) target file.
#include <algorithm>
#include <string>
#include <thread>
#include <vector>

#include "base_meshes.h"
#include "morphpack/merge.h"
#include "tool.h"

using namespace morphpack;

int main(int argc, char** argv) {
  Tool tool("morph-pack", "Merge target files of the same base into one packed target file.");
  std::vector<std::string> inputs;
  std::string output;
  CLI::App& app = tool.app();
  app.add_option("inputs", inputs, "Target files ('-' = stdin, at most once)")->required();
  app.add_option("-o,--output", output, "Packed output file ('-' = stdout)")->required();
  std::vector<std::string> base_paths;
  app.add_option("--base", base_paths,
                 "Base mesh to predict from (repeatable, one per base; matched by fingerprint): "
                 "writes format 2.0 with its prediction graph (6.0 where graph contexts pay, 7.0 where shared "
                 "tables do, 8.0 where two references do, 9.0 where a payload is plain, 10.0 in the compact "
                 "framing, 11.0 with short plain payloads) when that is smaller than the file without it "
                 "(1.0, 4.0, 9.0, 10.0 or 11.0), else that file");
  std::string graph;
  tool.addGraphOption(&graph,
                      "With --base: 'stored' (the file holds each base's prediction graph) or 'faces' "
                      "(format 5.0: it holds only the mirror map and readers derive the rest from the "
                      "base mesh's faces: smaller, but reading the file needs the base mesh)");
  tool.addBaseMeshOption();
  WriteOptions wo;
  wo.packed = true;
  app.add_flag("--force-v2", wo.force_version2,
               "With --base: write the file with the prediction graph (format 2.0; 4.0 to 11.0 where the "
               "payloads, their framing or --graph need them) even when it is not smaller than the file "
               "without (format 1.0, 4.0, 9.0, 10.0 or 11.0)");
  Tool::PackFeatures features;
  tool.addPackFeatureOptions(&features, true);
  std::string layout = "entropy";
  app.add_option("--layout", layout,
                 "Payload layout: 'entropy' (entropy-coded, formats 1.0, 2.0 and 4.0 to 11.0: smallest) or 'block' "
                 "(format 3.0: bit-packed blocks, fastest to decode and blend)")
      ->capture_default_str()
      ->check(CLI::IsMember({"entropy", "block"}));
  wo.threads = std::max(1u, std::thread::hardware_concurrency());
  app.add_option("--threads", wo.threads,
                 "Channels encoded in parallel (0 = all cores; output is the same for any value)")
      ->capture_default_str()
      ->check(CLI::Range(0u, 1024u));
  tool.outputIsBinary();
  if (int rc = tool.parse(argc, argv); rc >= 0) return rc;
  tool.allowOutputOverTargets();  // `-o IN` rewrites the target file in place
  if (std::count(inputs.begin(), inputs.end(), "-") > 1) return tool.usage("'-' (stdin) can be given only once");
  if (wo.force_version2 && base_paths.empty()) return tool.usage("--force-v2 needs --base MESH");
  if (graph == "faces" && base_paths.empty())
    return tool.usage("--graph faces needs --base MESH (the mesh whose faces give the graph)");
  wo.derive_graphs = graph == "faces";
  features.applyTo(wo);
  if (layout == "block") {
    if (!base_paths.empty()) return tool.usage("--layout block stores no prediction graph: drop --base");
    wo.layout = PackedLayout::kBlock;
  }
  if (std::string why = features.conflict(layout == "block", false); !why.empty()) return tool.usage(why);

  // The --base meshes also give the graphs of inputs packed with --graph faces.
  std::vector<Mesh> base_files;
  std::vector<Status> unread;  // glTF files whose default primitive cannot be read
  if (int rc = readMeshFiles(tool, base_paths, base_files, &unread); rc >= 0) return rc;
  for (size_t i = 0; i < base_files.size(); ++i)
    if (unread[i]) tool.addBaseMesh(base_files[i]);
  std::vector<TargetSet> sets;
  for (size_t i = 0; i < inputs.size(); ++i) {
    tool.progress("reading", i, inputs.size());
    Result<TargetSet> s = tool.readTargets(inputs[i]);
    if (!s) return tool.fail(inputs[i], s.status());
    sets.push_back(std::move(s).value());
  }
  tool.progress("reading", inputs.size(), inputs.size());
  MergeFailure at;
  Result<TargetSet> merged = mergeTargetSets(sets, &at);
  if (!merged) {
    auto shown = [](const std::string& p) { return p == "-" ? std::string("<stdin>") : p; };
    return tool.fail(shown(inputs[at.input]), Status(merged.status().code(), merged.status().message() + " ('" +
                                                                             shown(inputs[at.other]) + "')"));
  }
  // Each --base file gives the meshes (for a glTF, the primitives) that match a base.
  std::vector<Mesh> bases;
  if (int rc = readBaseMeshes(tool, base_paths, base_files, merged->bases, bases, &unread); rc >= 0) return rc;
  for (const Mesh& m : bases) wo.prediction_bases.push_back(&m);
  WriteReport report;
  wo.report = &report;
  wo.progress = tool.progressFn();
  if (Status s = tool.writeTargets(output, *merged, wo); !s) return tool.fail(output, s);
  if (!report.reason.empty()) tool.note("'" + output + "': " + report.reason);
  return 0;
}
