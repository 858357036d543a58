// morph-build: base and target meshes in, packed target file out: morph-diff, morph-threshold,
// morph-quantize and morph-pack in one process, with no intermediate files.
#include <algorithm>
#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "diff_inputs.h"
#include "morphpack/codec.h"
#include "morphpack/prediction_graph.h"
#include "morphpack/quantize.h"
#include "morphpack/threshold.h"
#include "quantize_notes.h"
#include "tool.h"

using namespace morphpack;

int main(int argc, char** argv) {
  keepFreedMeshMemory();
  Tool tool("morph-build", "Diff, threshold, quantize and pack target meshes against their base "
                           "into one target file, in one process.");
  DiffFlags flags;
  std::string output;
  CLI::App& app = tool.app();
  flags.addTo(app, output, "Output target file: packed, or plain with --plain ('-' = stdout)");
  bool plain = false;
  app.add_flag("--plain", plain, "Write a plain target file (what morph-quantize writes) instead "
                                 "of a packed one");
  bool no_base_prediction = false;
  app.add_flag("--no-base-prediction", no_base_prediction,
               "Pack without the base mesh's prediction graph: the bytes of morph-pack without --base "
               "(format 9.0 where its shared tables or plain payloads are smaller, 10.0 or 11.0 in their "
               "compact framing and short plain payloads, else 1.0; default: the bytes of morph-pack "
               "--base BASE)");

  // morph-threshold's flags; its --relative is --threshold-relative here.
  ThresholdOptions topt;
  app.add_option("--position", topt.position, "Drop position deltas with length <= EPS (model units)")
      ->capture_default_str();
  app.add_flag("--threshold-relative", topt.relative,
               "--position is a fraction of the base bounding-box diagonal (morph-threshold "
               "--relative)");
  app.add_option("--normal", topt.normal, "Drop normal deltas with length <= EPS")->capture_default_str();
  app.add_option("--tangent", topt.tangent, "Drop tangent deltas with length <= EPS")
      ->capture_default_str();
  app.add_option("--other", topt.other, "Drop colour, texcoord and custom deltas with length <= EPS")
      ->capture_default_str();

  // morph-quantize's flags; without --max-error, --bits or --step nothing is quantized.
  QuantizeOptions qopt;
  auto* e = app.add_option("--max-error", qopt.max_error,
                           "Quantize: largest Euclidean error of a reconstructed position delta "
                           "(model units)");
  app.add_flag("--relative", qopt.relative, "--max-error is a fraction of the base bounding-box diagonal");
  auto* b = app.add_option("--bits", qopt.bits, "Quantize to a fixed budget: the largest component "
                                                "maps to 2^(N-1)-1 (2..24)");
  auto* st = app.add_option("--step", qopt.step, "Quantize positions with exactly this step, "
                                                 "rounding to nearest");
  e->excludes(b);
  st->excludes(e);
  st->excludes(b);
  auto* nme = app.add_option("--normal-max-error", qopt.normal_max_error,
                             "Also quantize normal deltas within this bound (0: keep float)")
                  ->capture_default_str();
  app.add_option("--normal-step", qopt.normal_step,
                 "Exact step for normal deltas, rounding to nearest")
      ->excludes(nme);
  app.add_option("--tangent-max-error", qopt.tangent_max_error,
                 "Also quantize tangent deltas within this bound (0: keep float)")->capture_default_str();
  app.add_option("--other-max-error", qopt.other_max_error,
                 "Also quantize colour, texcoord and custom deltas within this bound (0: keep float)")
      ->capture_default_str();
  std::string rounding = qopt.rounding == Rounding::kRate ? "rate" : "nearest";
  app.add_option("--rounding", rounding,
                 "How --max-error picks the integers: 'rate' or 'nearest' (see morph-quantize)")
      ->check(CLI::IsMember({"rate", "nearest"}))
      ->capture_default_str();

  std::string lattice = "cubic";
  app.add_option("--lattice", lattice,
                 "Lattice of --max-error channels of 3 or more components: 'cubic', 'bcc' or "
                 "'auto' (see morph-quantize; bcc channels pack as format 4.0)")
      ->check(CLI::IsMember({"cubic", "bcc", "auto"}))
      ->capture_default_str();
  std::string step_rule;
  addStepRuleOption(app, &step_rule);
  bool no_data_grid = false;
  addDataGridOption(app, &no_data_grid);

  std::string layout = "entropy";
  app.add_option("--layout", layout,
                 "Payload layout, as morph-pack --layout: 'entropy' (format 2.0 or later with the base's "
                 "prediction graph, or 1.0: smallest) or 'block' (format 3.0: fastest to decode, "
                 "no prediction graph)")
      ->check(CLI::IsMember({"entropy", "block"}))
      ->capture_default_str();

  std::string graph_mode;
  tool.addGraphOption(&graph_mode,
                      "The base's prediction graph, as morph-pack --graph: 'stored' in the file, or "
                      "'faces' (format 5.0: only its mirror map; readers derive the rest from the base "
                      "mesh's faces: smaller, but reading the file needs the base mesh)");

  unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  Tool::PackFeatures features;
  tool.addPackFeatureOptions(&features, false);
  app.add_option("--threads", threads,
                 "Targets read, diffed, thresholded and quantized in parallel, and as many threads "
                 "packing the channels of the targets already diffed (0 = all cores; output is the "
                 "same for any value)")
      ->capture_default_str()
      ->check(CLI::Range(0u, 1024u));
  tool.outputIsBinary();
  if (int rc = tool.parse(argc, argv); rc >= 0) return rc;

  // The options are checked before any file is read: the threshold flags as morph-threshold
  // words it, then by the library's own checks.
  if (int rc = checkThresholdFlags(tool, topt); rc >= 0) return rc;
  if (Status s = checkThresholdOptions(topt); !s) return tool.fail("", s);
  // Without threshold flags there is no threshold stage (as in the staged pipeline, where it
  // would turn dense channels of extracted glTF targets into sparse ones).
  bool threshold = false;
  for (const char* f : {"--position", "--threshold-relative", "--normal", "--tangent", "--other"})
    threshold = threshold || app.count(f) > 0;
  qopt.rounding = rounding == "nearest" ? Rounding::kNearest : Rounding::kRate;
  qopt.lattice = lattice == "bcc" ? Lattice::kBcc : lattice == "auto" ? Lattice::kAuto : Lattice::kCubic;
  qopt.step_rule = stepRuleNamed(step_rule);
  qopt.data_grid = !no_data_grid;
  const bool quantize = app.count("--max-error") + app.count("--bits") + app.count("--step") > 0;
  for (const char* f : {"--relative", "--normal-max-error", "--normal-step", "--tangent-max-error",
                        "--other-max-error", "--rounding", "--lattice", "--step-rule"})
    if (!quantize && app.count(f))
      return tool.usage(std::string(f) + " needs --max-error E, --bits N or --step S");
  // A zero --max-error or --step would read as "not given" to the library: say what is wrong.
  for (auto [flag, v] : {std::pair<const char*, double>{"--max-error", qopt.max_error}, {"--step", qopt.step},
                         {"--normal-step", qopt.normal_step}})
    if (app.count(flag) && !(v > 0)) return tool.usage(std::string(flag) + " must be > 0, got " + formatFloat(v));
  if (qopt.lattice != Lattice::kCubic && !app.count("--max-error") && !(qopt.normal_max_error > 0) &&
      !(qopt.tangent_max_error > 0) && !(qopt.other_max_error > 0))
    return tool.usage("--lattice " + lattice +
                      " applies to --max-error bounds only (--bits and --step use the cubic lattice)");
  if (app.count("--step-rule") && !app.count("--max-error") && !(qopt.normal_max_error > 0) &&
      !(qopt.tangent_max_error > 0) && !(qopt.other_max_error > 0))
    return tool.usage("--step-rule applies to --max-error bounds only (--bits and --step give the step)");
  if (no_data_grid && !app.count("--max-error") && !(qopt.normal_max_error > 0) && !(qopt.tangent_max_error > 0) &&
      !(qopt.other_max_error > 0))
    return tool.usage("--no-data-grid applies to --max-error bounds only (--bits and --step give the step)");
  if (quantize)
    if (Status s = checkQuantizeOptions(qopt); !s) return tool.fail("", s);
  const bool block = layout == "block";
  if (block && plain) return tool.usage("--layout is the layout of a packed file: drop --plain");
  if (std::string why = features.conflict(block, plain); !why.empty()) return tool.usage(why);

  // The packer predicts from the base mesh, as morph-pack --base BASE does. A single glTF/GLB
  // input brings its targets without a base mesh file: packed as morph-pack packs it then.
  // The block layout stores no graph (as morph-pack --layout block without --base).
  const bool graph = !plain && !block && !no_base_prediction && flags.inputs.size() >= 2;
  if (graph_mode == "faces" && !graph) {
    if (plain) return tool.usage("--graph is the prediction graph of a packed file: drop --plain");
    if (block) return tool.usage("--layout block stores no prediction graph: drop --graph faces");
    if (no_base_prediction) return tool.usage("--graph faces needs the base's prediction graph: drop --no-base-prediction");
    return tool.usage("--graph faces needs a base mesh file (BASE TARGET...): a single glTF/GLB input brings none");
  }
  // With --rounding rate and the graph, the rate choice aims at the graph's predictions, as
  // morph-quantize --rounding rate --base BASE does: a target aims at earlier targets and the
  // whole set is compared with the previous-entry aim, so the thresholded set is quantized
  // once every target is read, and the writer encodes it.
  const bool aim_graph = graph && quantize && qopt.rounding == Rounding::kRate;

  // Each target is thresholded and quantized in the worker that diffed it, right after its
  // diff: no dense target and no unquantized set is ever held whole (with aim_graph the
  // thresholded sparse set is).
  TargetStep step = [&](Target& t, const BaseFingerprint& base) -> Status {
    if (threshold) MORPHPACK_RETURN_IF_ERROR(thresholdTargetInPlace(t, base, topt));
    if (!quantize || aim_graph) return Status::ok();
    MORPHPACK_ASSIGN_OR_RETURN(t, quantizeTarget(t, base, qopt));
    return Status::ok();
  };
  // Packing overlaps reading: the main thread builds the base's prediction graph while the
  // workers read targets, then hands each target to the encoder as soon as it is diffed, in
  // input order; the workers encode the targets handed over before they read the next one
  // (a channel only reads the channels before it: the same bytes for any --threads).
  TargetSet set;  // before the encoder, whose threads read its targets: destroyed after it
  Mesh base;
  PredictionGraph base_graph;
  std::unique_ptr<PackedChannelEncoder> encoder;
  std::atomic<PackedChannelEncoder*> encoder_ready{nullptr};  // for the readers' threads
  DiffObserver observer;
  if (!plain && !block && !aim_graph) {
    observer.base_read = [&](const Mesh& mesh, const TargetSet& s) -> Status {
      if (graph) {
        MORPHPACK_ASSIGN_OR_RETURN(base_graph, buildPredictionGraph(mesh));
      }
      encoder = std::make_unique<PackedChannelEncoder>(
          s.bases, graph ? std::vector<const PredictionGraph*>{&base_graph} : std::vector<const PredictionGraph*>{},
          threads, !features.no_graph_contexts,
          // Without a graph the file may share tables in format 9.0 only (with plain payloads).
          !features.no_shared_tables && (graph || !features.no_plain_payloads),
          graph && !features.no_two_references);
      encoder_ready = encoder.get();
      return Status::ok();
    };
    observer.target_added = [&](const TargetSet& s, size_t t) { return encoder->add(s.targets[t]); };
    // The readers encode between targets, so no more threads run than --threads.
    observer.lend_thread = [&]() {
      PackedChannelEncoder* e = encoder_ready.load();
      return e && e->encodeWaiting();
    };
  }
  // Another primitive of a glTF shape file that moves no more than the threshold or the error
  // bound drops is not warned about.
  flags.other_primitive_tolerance = [&](const BaseFingerprint& fp) {
    const double d = fp.diagonal();
    double t = threshold ? (topt.relative ? topt.position * d : topt.position) : 0.0;
    if (qopt.max_error > 0) t = std::max(t, qopt.relative ? qopt.max_error * d : qopt.max_error);
    return t;
  };
  if (int rc = diffInputs(tool, flags, output, threads, step, set, &base, &observer); rc >= 0) return rc;
  if (aim_graph) {
    Result<PredictionGraph> g = buildPredictionGraph(base);
    if (!g) return tool.fail(flags.inputs[0], g.status());
    base_graph = std::move(*g);
    qopt.threads = threads;
    qopt.graphs = {&base_graph};
    qopt.derived_graphs = graph_mode == "faces";
    qopt.graph_contexts = !features.no_graph_contexts;
    qopt.shared_tables = !features.no_shared_tables;
    qopt.two_references = !features.no_two_references;
    qopt.plain_payloads = !features.no_plain_payloads;
    QuantizeReport report;
    qopt.report = &report;
    qopt.progress = tool.progressFn();
    size_t failed = set.targets.size();
    qopt.failed_target = &failed;
    Result<TargetSet> q = quantizeDeltas(set, qopt);
    // A target's failure names its mesh file (the inputs are BASE TARGET...: a graph needs a
    // base mesh file), as the failures of the targets quantized as they are read do.
    if (!q) {
      const std::string path = failed + 1 < flags.inputs.size() ? flags.inputs[failed + 1] : std::string();
      return tool.fail(path == "-" ? "<stdin>" : path, q.status());
    }
    noteQuantizeChoice(tool, report);
    set = std::move(*q);
  }

  WriteOptions wo;
  wo.packed = !plain;
  wo.threads = threads;
  if (block) wo.layout = PackedLayout::kBlock;
  if (graph) {
    wo.prediction_bases = {&base};
    wo.prediction_graphs = {&base_graph};
    wo.derive_graphs = graph_mode == "faces";
  }
  features.applyTo(wo);
  EncodedChannels encoded;
  if (encoder) {  // (a single glTF/GLB input is encoded by the writer)
    Result<EncodedChannels> e = encoder->finish();
    if (!e) return tool.fail("", e.status());
    encoded = std::move(*e);
    wo.encoded = &encoded;
  }
  WriteReport report;
  wo.report = &report;
  wo.progress = tool.progressFn();
  if (Status s = tool.writeTargets(output, std::move(set), wo); !s)
    return tool.fail(output == "-" ? "<stdout>" : output, s);
  if (!report.reason.empty()) tool.note("'" + output + "': " + report.reason);
  return 0;
}
