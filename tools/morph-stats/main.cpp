// morph-stats: where the bytes of a target file go and how far it is from its reference.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "morphpack/formats/file_io.h"
#include "morphpack/formats/mesh_io.h"
#include "morphpack/stats.h"
#include "heatmap.h"
#include "html.h"
#include "render.h"
#include "tool.h"

using namespace morphpack;

int main(int argc, char** argv) {
  Tool tool("morph-stats", "Report the sizes of a target file and, against a reference, its "
                           "measured errors; optionally fail (exit 6) when an error exceeds a limit.");
  std::string input, reference, base_path, output, sort = "file", heatmap_dir, html_path, view_name = "+z";
  std::vector<std::string> inputs;
  bool json = false, csv = false;
  double max_error = 0, max_angle = 0, blend_max_error = 0;
  GateOptions gate;
  ErrorOptions eo;
  CLI::App& app = tool.app();
  app.add_option("file", input, "Target file to report on ('-' = stdin)")->required();
  app.add_option("--reference", reference, "Target file to measure errors against (normally the "
                 "float output of morph-diff over the same bases)");
  app.add_option("--base", base_path, "Base mesh: its normals for angle errors (with --reference), its faces for pictures");
  app.add_option("--input", inputs, "A file to compare the size with (repeatable; e.g. the source meshes)");
  auto* j = app.add_flag("--json", json, "Print JSON (schema morphpack-stats/1, docs/stats-schema.json)");
  auto* c = app.add_flag("--csv", csv, "Print CSV, one row per target and channel");
  j->excludes(c);
  app.add_option("--max-error", max_error, "Fail (exit 6) when a position error exceeds this (model units)");
  app.add_flag("--relative", gate.relative, "--max-error is a fraction of the base bounding-box diagonal");
  app.add_option("--blend-max-error", blend_max_error,
                 "Absolute limit for blend samples (default: --max-error x the sample's weight sum)");
  app.add_option("--max-angle", max_angle, "Fail (exit 6) when a normal angle error exceeds this (degrees; needs --base)");
  app.add_flag("--check-bounds", gate.check_bounds, "Fail (exit 6) when a measured error exceeds the recorded bound");
  app.add_option("--sort", sort, "Row order of the text and CSV tables")
      ->check(CLI::IsMember({"file", "name", "error", "size"}))->capture_default_str();
  app.add_option("--samples", eo.samples, "Random sparse blend samples (0..1000000)")->capture_default_str();
  std::string seed_text = std::to_string(eo.seed);  // parsed below: CLI11 would wrap "-1" around
  app.add_option("--seed", seed_text, "Seed of the blend sample generator, 0..2^64-1")
      ->type_name("UINT")
      ->capture_default_str();
  app.add_option("-o,--output", output, "Write the report here instead of stdout");
  app.add_option("--heatmap", heatmap_dir, "Write PNG pictures of the base per target into this folder (needs --base)");
  app.add_option("--html", html_path, "Also write the report as one self-contained HTML page (pictures with --base)");
  app.add_option("--view", view_name, "Side the pictures look from ('auto' = the base's thinnest axis)")
      ->check(CLI::IsMember({"auto", "+x", "-x", "+y", "-y", "+z", "-z"}))->capture_default_str();
  RasterOptions ro;
  app.add_option("--heatmap-size", ro.size, "Pixels along the longer side of a picture (16..4096)")->capture_default_str();
  unsigned threads = 0;
  app.add_option("--threads", threads,
                 "Pictures drawn in parallel (default: all cores, as many as 1 GiB of picture buffers allows; "
                 "0 = all cores; output is the same for any value)")
      ->check(CLI::Range(0u, 1024u));
  tool.addBaseMeshOption();
  if (int rc = tool.parse(argc, argv); rc >= 0) return rc;

  auto positive = [&](const char* flag, double v) {
    return app.count(flag) && !(v > 0 && std::isfinite(v));
  };
  for (auto [flag, v] : {std::pair<const char*, double>{"--max-error", max_error},
                         {"--max-angle", max_angle}, {"--blend-max-error", blend_max_error}})
    if (positive(flag, v)) return tool.usage(std::string(flag) + " must be > 0, got " + formatFloat(v));
  if (gate.relative && !app.count("--max-error")) return tool.usage("--relative needs --max-error");
  const bool pictures = !heatmap_dir.empty() || !html_path.empty();
  if (!base_path.empty() && reference.empty() && !pictures)
    return tool.usage("--base needs --reference, --heatmap or --html");
  if (!heatmap_dir.empty() && base_path.empty()) return tool.usage("--heatmap needs --base (the mesh to draw)");
  if ((app.count("--view") || app.count("--heatmap-size")) && base_path.empty())
    return tool.usage("--view and --heatmap-size need --base");
  if (ro.size < 16 || ro.size > 4096) return tool.usage("--heatmap-size must be in 16..4096, got " + std::to_string(ro.size));
  // Each thread holds one picture's buffers, about 20 bytes per sample (depth, colour, coverage):
  // by default as many threads as cores and 1 GiB of them allow (512 pixels: 21 MB each; 4096
  // pixels: 1.3 GB, one thread).
  if (!app.count("--threads")) {
    const uint64_t samples = uint64_t(ro.size) * ro.supersample * ro.size * ro.supersample;
    const uint64_t fit = std::max<uint64_t>(1, (uint64_t(1) << 30) / std::max<uint64_t>(1, samples * 20));
    threads = unsigned(std::min<uint64_t>(std::max(1u, std::thread::hardware_concurrency()), fit));
  }
  if (app.count("--max-angle") && base_path.empty()) return tool.usage("--max-angle needs --reference and --base");
  if (app.count("--blend-max-error") && reference.empty()) return tool.usage("--blend-max-error needs --reference");
  if ((app.count("--samples") || app.count("--seed")) && reference.empty())
    return tool.usage("--samples and --seed need --reference");
  {
    errno = 0;
    char* end = nullptr;
    const unsigned long long v = std::strtoull(seed_text.c_str(), &end, 10);
    const bool digits = !seed_text.empty() && std::all_of(seed_text.begin(), seed_text.end(), [](char c) {
      return c >= '0' && c <= '9';
    });
    if (!digits || errno == ERANGE || *end != '\0')
      return tool.usage("--seed must be an integer in 0..18446744073709551615, got " + seed_text);
    eo.seed = uint64_t(v);
  }
  if (eo.samples > 1000000) return tool.usage("--samples must be in 0..1000000, got " + std::to_string(eo.samples));
  if (app.count("--max-error")) gate.max_error = max_error;
  if (app.count("--max-angle")) gate.max_angle = max_angle;
  if (app.count("--blend-max-error")) gate.blend_max_error = blend_max_error;

  // The base mesh is read first: it also gives the graphs of files packed with --graph faces.
  Result<Mesh> mesh = Status(ErrorCode::kInternal, "unused");
  if (!base_path.empty()) {
    mesh = tool.readMeshFile(base_path, MeshReadOptions{});
    if (!mesh) return tool.fail(base_path, mesh.status());
    tool.addBaseMesh(*mesh);
  }
  TargetFileInfo info;
  Result<TargetSet> set = tool.readTargets(input, &info);
  if (!set) return tool.fail(input, set.status());
  FileLayout layout{info.file_size, info.packed(), {}, info.channel_sections};
  for (const SectionInfo& s : info.sections) layout.sections.push_back({s.type, s.offset, s.size});

  StatsView view;
  view.path = input;
  view.version_major = info.version_major;
  view.version_minor = info.version_minor;
  view.set = &*set;
  view.samples = eo.samples;
  view.seed = eo.seed;
  view.sort = std::map<std::string, SortOrder>{{"file", SortOrder::kFile}, {"name", SortOrder::kName},
                                               {"error", SortOrder::kError}, {"size", SortOrder::kSize}}[sort];
  for (const std::string& p : inputs) {
    Result<std::vector<uint8_t>> bytes = tool.readFile(p);
    if (!bytes) return tool.fail(p, bytes.status());
    view.inputs.push_back({p, bytes->size()});
  }

  TargetFileInfo ref_info;
  Result<TargetSet> ref = Status(ErrorCode::kInternal, "unused");
  if (!reference.empty()) {
    ref = tool.readTargets(reference, &ref_info);
    if (!ref) return tool.fail(reference, ref.status());
    view.reference_path = reference;
    view.reference_size = ref_info.file_size;
  }
  if (mesh && ref) eo.base_mesh = &*mesh;

  SizeOptions so;
  if (ref) so.reference = &*ref;
  Result<SizeReport> sizes = measureSizes(*set, layout, so);
  if (!sizes) return tool.fail(input, sizes.status());
  view.sizes = &*sizes;
  Result<ErrorReport> errors = Status(ErrorCode::kInternal, "unused");
  if (ref) {
    errors = measureErrors(*set, *ref, eo);
    if (!errors) {
      if (errors.status().message().rfind("the base mesh", 0) == 0) return tool.fail(base_path, errors.status());
      return tool.fail(input, Status(errors.status().code(),
                                     "reference '" + reference + "': " + errors.status().message()));
    }
    view.errors = &*errors;
    for (const TargetError& t : errors->targets)
      for (const ChannelError& ce : t.channels)
        if (ce.bound_exceeded)
          tool.warn("'" + input + "': target '" + t.name + "' " + ce.label + ": measured error " +
                    formatFloat(ce.max_error) + " exceeds the recorded bound " +
                    formatFloat(*ce.recorded_bound) + " (a morphpack bug)");
  }

  view.gate = gate;
  view.gate_requested = gate.max_error || gate.max_angle || gate.blend_max_error || gate.check_bounds;
  view.failures = checkGates(*set, view.errors, gate);

  // Pictures only when asked for: --base alone (normal angles) draws none.
  Result<PictureSet> pics = drawPictures(*set, ref ? &*ref : nullptr, pictures && mesh ? &*mesh : nullptr, view_name,
                                         ro, threads, tool.progressFn());
  if (!pics) return tool.fail(base_path, pics.status());
  if (pics->skipped && !heatmap_dir.empty()) tool.warn("'" + base_path + "': " + pics->note);
  std::string text = json ? renderJson(view) : csv ? renderCsv(view) : renderText(view);
  // The report, the pictures, the page and the depfile are put in place together, only when
  // every one of them could be written.
  std::vector<Tool::ExtraOutput> extras;
  // The folders this run makes (the heatmap folder and any missing parents, deepest first) go
  // again when it fails; they hold nothing then.
  // Each prefix of the path as written ("x/../y/pics": x, x/../y, x/../y/pics; a '.' or '..'
  // names no new folder) that does not exist yet is a folder create_directories makes.
  std::vector<std::filesystem::path> made;
  if (!heatmap_dir.empty()) {
    std::filesystem::path prefix;
    for (const std::filesystem::path& part : std::filesystem::path(heatmap_dir)) {
      prefix /= part;
      std::error_code ec;
      if (part.empty() || part == "." || part == ".." || part == prefix.root_path() ||
          std::filesystem::exists(prefix, ec) || ec)
        continue;
      made.push_back(prefix);
    }
    std::reverse(made.begin(), made.end());  // deepest first
  }
  auto removeMade = [&made] {
    std::error_code ec;
    for (const std::filesystem::path& p : made) std::filesystem::remove(p, ec);
  };
  if (!heatmap_dir.empty()) {
    std::string failed;
    if (Status s = makePictureFolder(heatmap_dir, &failed); !s) {
      removeMade();
      return tool.fail(failed, s);
    }
    for (const Picture& p : pics->pictures)
      extras.push_back({(std::filesystem::path(heatmap_dir) / p.file).string(), p.png.data(), p.png.size(), true});
  }
  std::string page;
  if (!html_path.empty()) {
    page = renderHtml(view, *pics);
    extras.push_back({html_path, page.data(), page.size(), false});
  }
  const bool to_stdout = output.empty() || output == "-";
  auto print = [&]() -> Status {
    errno = 0;  // what a failed write sets
    std::fwrite(text.data(), 1, text.size(), stdout);
    return Tool::flushStdout();
  };
  if (Status s = tool.writeFiles(to_stdout ? "-" : output, text.data(), text.size(), false, extras,
                                 to_stdout ? std::function<Status()>(print) : std::function<Status()>());
      !s) {
    removeMade();
    return tool.fail(to_stdout ? "" : output, s);
  }
  for (const GateFailure& f : view.failures) tool.fail(input, Status(ErrorCode::kCheckFailed, f.message));
  return view.failures.empty() ? 0 : static_cast<int>(ErrorCode::kCheckFailed);
}
