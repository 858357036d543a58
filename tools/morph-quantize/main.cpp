// morph-quantize: quantize deltas to integers within an error bound or a bit budget.
#include <algorithm>
#include <cmath>
#include <string>
#include <thread>

#include "base_meshes.h"
#include "morphpack/prediction_graph.h"
#include "morphpack/quantize.h"
#include "quantize_notes.h"
#include "tool.h"

using namespace morphpack;

int main(int argc, char** argv) {
  Tool tool("morph-quantize", "Quantize target deltas so that every reconstructed delta stays "
                              "within an error bound (or fits a bit budget).");
  QuantizeOptions opt;
  std::string input, output;
  CLI::App& app = tool.app();
  app.add_option("input", input, "Target file ('-' = stdin)")->required();
  app.add_option("-o,--output", output, "Output target file ('-' = stdout)")->required();
  auto* e = app.add_option("--max-error", opt.max_error,
                           "Largest Euclidean error of a reconstructed position delta (model units)");
  app.add_flag("--relative", opt.relative, "--max-error is a fraction of the base bounding-box diagonal");
  auto* b = app.add_option("--bits", opt.bits, "Fixed budget: the largest component maps to 2^(N-1)-1 (2..24)");
  auto* st = app.add_option("--step", opt.step,
                            "Exact step for position deltas, rounding to nearest (deltas already on a "
                            "grid, e.g. KHR_mesh_quantization, re-pack without loss)");
  e->excludes(b);
  st->excludes(e);
  st->excludes(b);
  auto* nme = app.add_option("--normal-max-error", opt.normal_max_error,
                             "Also quantize normal deltas within this bound (0: keep float)")
                  ->capture_default_str();
  app.add_option("--normal-step", opt.normal_step,
                 "Exact step for normal deltas, rounding to nearest (e.g. 0.007874015748 = 1/127 for "
                 "KHR_mesh_quantization byte normals)")
      ->excludes(nme);
  app.add_option("--tangent-max-error", opt.tangent_max_error,
                 "Also quantize tangent deltas within this bound (0: keep float)")->capture_default_str();
  app.add_option("--other-max-error", opt.other_max_error,
                 "Also quantize colour, texcoord and custom deltas within this bound (0: keep float)")
      ->capture_default_str();
  std::string rounding = opt.rounding == Rounding::kRate ? "rate" : "nearest";
  app.add_option("--rounding", rounding,
                 "How --max-error picks the integers: 'rate' drops entries within the bound and "
                 "picks the cheapest lattice point within it, 'nearest' rounds each component")
      ->check(CLI::IsMember({"rate", "nearest"}))
      ->capture_default_str();
  std::string lattice = "cubic";
  app.add_option("--lattice", lattice,
                 "Lattice of --max-error channels of 3 or more components: 'cubic' (each component "
                 "on its own), or 'bcc' (the integers of an entry share one parity: a finer step at "
                 "the same bound; packs as format 4.0), or 'auto' (per channel the one estimated "
                 "smaller: bcc at fine bounds, cubic at coarse ones; with --base, the cubic "
                 "lattice for every channel where that packs smaller)")
      ->check(CLI::IsMember({"cubic", "bcc", "auto"}))
      ->capture_default_str();
  std::string step_rule;
  addStepRuleOption(app, &step_rule);
  bool no_data_grid = false;
  addDataGridOption(app, &no_data_grid);
  std::vector<std::string> base_paths;
  app.add_option("--base", base_paths,
                 "Base mesh (repeatable, one per base; matched by fingerprint) whose prediction graph "
                 "the rate choice aims at, as morph-pack --base will predict from it (needs --rounding rate)");
  std::string graph;
  tool.addGraphOption(&graph,
                      "With --base: how morph-pack will store the prediction graph ('stored' or 'faces', "
                      "as its --graph), so that the choice between aiming at the graph and at the previous "
                      "entry counts the bytes the packed file will hold");
  bool no_graph_contexts = false, no_shared_tables = false, no_two_references = false;
  app.add_flag("--no-graph-contexts", no_graph_contexts,
               "With --base: morph-pack will be given --no-graph-contexts (the same choice)");
  app.add_flag("--no-shared-tables", no_shared_tables,
               "With --base: morph-pack will be given --no-shared-tables (the same choice)");
  app.add_flag("--no-two-references", no_two_references,
               "With --base: morph-pack will be given --no-two-references (the same choice)");
  bool no_plain_payloads = false;
  app.add_flag("--no-plain-payloads", no_plain_payloads,
               "With --base: morph-pack will be given --no-plain-payloads (the same choice)");
  tool.addBaseMeshOption();
  opt.threads = std::max(1u, std::thread::hardware_concurrency());
  app.add_option("--threads", opt.threads,
                 "Targets quantized in parallel (with --base: the aims of a channel and the deciding "
                 "packing; 0 = all cores; output is the same for any value)")
      ->capture_default_str()
      ->check(CLI::Range(0u, 1024u));
  tool.outputIsBinary();
  if (int rc = tool.parse(argc, argv); rc >= 0) return rc;
  tool.allowOutputOverTargets();  // `-o IN` rewrites the target file in place
  opt.rounding = rounding == "nearest" ? Rounding::kNearest : Rounding::kRate;
  opt.lattice = lattice == "bcc" ? Lattice::kBcc : lattice == "auto" ? Lattice::kAuto : Lattice::kCubic;
  opt.step_rule = stepRuleNamed(step_rule);
  opt.data_grid = !no_data_grid;
  bool by_error = app.count("--max-error") > 0;
  bool by_step = app.count("--step") > 0;
  if (!by_error && !by_step && !app.count("--bits")) return tool.usage("give --max-error E, --bits N or --step S");
  if (by_step && !(opt.step > 0 && std::isfinite(float(opt.step)) && float(opt.step) > 0))
    return tool.usage("--step must be a finite float32 > 0, got " + formatFloat(opt.step));
  if (by_error && !(opt.max_error > 0))
    return tool.usage("--max-error must be > 0, got " + formatFloat(opt.max_error));
  if (by_error && !std::isfinite(opt.max_error))
    return tool.usage("--max-error must be finite, got " + formatFloat(opt.max_error));
  if (!base_paths.empty() && opt.rounding != Rounding::kRate) return tool.usage("--base needs --rounding rate");
  for (const char* flag : {"--graph", "--no-graph-contexts", "--no-shared-tables", "--no-two-references",
                           "--no-plain-payloads"})
    if (app.count(flag) && base_paths.empty())
      return tool.usage(std::string(flag) + " describes how the graph of --base will be packed: give --base");
  opt.derived_graphs = graph == "faces";
  opt.graph_contexts = !no_graph_contexts;
  opt.shared_tables = !no_shared_tables;
  opt.two_references = !no_two_references;
  opt.plain_payloads = !no_plain_payloads;
  if (opt.relative && !by_error) return tool.usage("--relative applies to --max-error only");
  if (opt.lattice != Lattice::kCubic && !by_error && !(opt.normal_max_error > 0) && !(opt.tangent_max_error > 0) &&
      !(opt.other_max_error > 0))
    return tool.usage("--lattice " + lattice +
                      " applies to --max-error bounds only (--bits and --step use the cubic lattice)");
  if (app.count("--step-rule") && !by_error && !(opt.normal_max_error > 0) && !(opt.tangent_max_error > 0) &&
      !(opt.other_max_error > 0))
    return tool.usage("--step-rule applies to --max-error bounds only (--bits and --step give the step)");
  if (no_data_grid && !by_error && !(opt.normal_max_error > 0) && !(opt.tangent_max_error > 0) &&
      !(opt.other_max_error > 0))
    return tool.usage("--no-data-grid applies to --max-error bounds only (--bits and --step give the step)");
  if (!by_error && !by_step && (opt.bits < 2 || opt.bits > 24))
    return tool.usage("--bits must be in 2..24, got " + std::to_string(opt.bits));
  for (auto [flag, v] : {std::pair<const char*, double>{"--normal-max-error", opt.normal_max_error},
                         {"--tangent-max-error", opt.tangent_max_error},
                         {"--other-max-error", opt.other_max_error}})
    if (!(v >= 0) || !std::isfinite(v))
      return tool.usage(std::string(flag) + (v >= 0 ? " must be finite" : " must be >= 0") +
                        ", got " + formatFloat(v));

  if (app.count("--normal-step") && !(opt.normal_step > 0 && std::isfinite(float(opt.normal_step)) &&
                                      float(opt.normal_step) > 0))
    return tool.usage("--normal-step must be a finite float32 > 0, got " + formatFloat(opt.normal_step));
  // The rest of the option checks, before any file is read.
  if (Status s = checkQuantizeOptions(opt); !s) return tool.fail("", s);

  // The --base meshes also give the graphs of an input packed with --graph faces.
  std::vector<Mesh> base_files;
  std::vector<Status> unread;  // glTF files whose default primitive cannot be read
  if (int rc = readMeshFiles(tool, base_paths, base_files, &unread); rc >= 0) return rc;
  for (size_t i = 0; i < base_files.size(); ++i)
    if (unread[i]) tool.addBaseMesh(base_files[i]);
  Result<TargetSet> in = tool.readTargets(input);
  if (!in) return tool.fail(input, in.status());
  // Each base takes the graph of the first --base mesh that matches it, as morph-pack does.
  std::vector<Mesh> meshes;
  if (int rc = readBaseMeshes(tool, base_paths, base_files, in->bases, meshes, &unread); rc >= 0) return rc;
  std::vector<PredictionGraph> graphs;
  for (const Mesh& m : meshes) {
    Result<PredictionGraph> g = buildPredictionGraph(m);
    if (!g) return tool.fail(input, g.status());
    graphs.push_back(std::move(g).value());
  }
  opt.graphs.assign(in->bases.size(), nullptr);
  for (size_t b = 0; b < in->bases.size(); ++b)
    for (size_t m = meshes.size(); m-- > 0;)
      if (in->bases[b].sameGeometry(fingerprintMesh(meshes[m]))) opt.graphs[b] = &graphs[m];
  QuantizeReport report;
  opt.report = &report;
  opt.progress = tool.progressFn();
  Result<TargetSet> out = quantizeDeltas(*in, opt);
  if (!out) return tool.fail(input, out.status());
  noteQuantizeChoice(tool, report);
  for (size_t ti = 0; ti < out->targets.size(); ++ti)
    for (size_t ci = 0; ci < out->targets[ti].channels.size(); ++ci) {
      const Channel& c = out->targets[ti].channels[ci];
      if (in->targets[ti].channels[ci].storage == Storage::kSparseQuantized)
        tool.note("target '" + out->targets[ti].name + "' " + c.label() + ": already quantized");
      else if (c.storage == Storage::kSparseQuantized) {
        // Rounding that added (next to) nothing: the deltas were on this step's grid already
        // (the data grid of --max-error, or a --step that matches the data; float32 noise of
        // the positions they were taken from is up to about 2e-4 of a step).
        const bool exact = !c.indices.empty() &&
                           c.error_bound - in->targets[ti].channels[ci].error_bound <= 1e-3 * double(c.step);
        tool.note("target '" + out->targets[ti].name + "' " + c.label() + ": step " + formatFloat(c.step) +
                  ", bound " + formatFloat(c.error_bound) +
                  (exact ? " (the deltas lie on this step's grid: kept to float32)" : ""));
      }
    }
  if (Status s = tool.writeTargets(output, *out); !s) return tool.fail(output, s);
  return 0;
}
