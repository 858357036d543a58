// morph-apply: evaluate a blend of targets over their base mesh and write the result.
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "morphpack/blend.h"
#include "morphpack/formats/file_io.h"
#include "morphpack/formats/mesh_io.h"
#include "morphpack/formats/mesh_write.h"
#include "tool.h"

using namespace morphpack;

using Weights = std::vector<std::pair<std::string, float>>;

int main(int argc, char** argv) {
  Tool tool("morph-apply", "Blend targets over their base mesh with the given weights and write the mesh.");
  std::string base_path, file_path, out_path, weights_file, format, mode = "additive";
  std::vector<std::string> weight_args;
  double all = 0;
  int64_t base_index = -1;
  MeshReadOptions read_options;
  bool ply_binary = false;
  CLI::App& app = tool.app();
  app.add_option("base", base_path, "Base mesh (.obj, .ply, .gltf, .glb, .drc)")->required();
  app.add_option("file", file_path, "Target file ('-' = stdin)")->required();
  app.add_option("-o,--output", out_path, "Output mesh; the format follows the extension (.obj, .ply, .gltf, .glb)")
      ->required();
  app.add_option("--weight", weight_args, "NAME=W: weight of one target (repeatable; overrides the others)");
  app.add_option("--weights-file", weights_file, "File of 'name weight' lines ('#' comments); overrides --all");
  auto* all_opt = app.add_option("--all", all, "Weight of every target of the base");
  app.add_option("--mode", mode, "additive, average (weights sum to 1) or convex (in [0,1], sum <= 1)")
      ->check(CLI::IsMember({"additive", "average", "convex"}))
      ->capture_default_str();
  tool.addBaseInputOptions(&read_options, &base_index);
  app.add_option("--format", format, "Output format when -o has no extension (obj, ply, gltf, glb)")
      ->check(CLI::IsMember({"obj", "ply", "gltf", "glb"}));
  app.add_flag("--ply-binary", ply_binary, "Write binary little-endian PLY instead of ASCII");
  tool.addBaseMeshOption();
  if (int rc = tool.parse(argc, argv); rc >= 0) return rc;
  if (out_path == "-" && format.empty()) return tool.usage("-o - (stdout) needs --format (obj, ply, gltf or glb)");

  BlendOptions options;
  options.mode = mode == "average" ? BlendMode::kAverage : mode == "convex" ? BlendMode::kConvex : BlendMode::kAdditive;

  Tool::BaseAndTargets in;
  if (int rc = tool.readBaseAndTargets(base_path, read_options, file_path, base_index, out_path, &in); rc >= 0)
    return rc;

  Weights weights;
  if (*all_opt)
    for (const Target& t : in.set.targets)
      if (t.base == in.base) weights.emplace_back(t.name, static_cast<float>(all));
  if (!weights_file.empty()) {
    Result<std::vector<uint8_t>> bytes = tool.readFile(weights_file);
    if (!bytes) return tool.fail(weights_file, bytes.status());
    std::vector<size_t> lines;
    Result<Weights> from_file = parseWeightsText(std::string(bytes->begin(), bytes->end()), &lines);
    if (!from_file) return tool.fail(weights_file, from_file.status());
    // A name the targets do not have is the file's mistake: named with its line.
    for (size_t i = 0; i < from_file->size(); ++i)
      if (Status s = checkTargetName(in.set, in.base, (*from_file)[i].first); !s)
        return tool.fail(weights_file, Status(s.code(), "line " + std::to_string(lines[i]) + ": " + s.message()));
    for (const auto& [name, w] : *from_file) setWeight(weights, name, w);
  }
  std::map<std::string, bool> flagged;
  for (const std::string& arg : weight_args) {
    size_t eq = arg.rfind('=');
    float w = 0;
    if (eq == std::string::npos || eq == 0 || !parseWeightValue(arg.substr(eq + 1), &w))
      return tool.usage("--weight '" + arg + "': expected NAME=WEIGHT");
    std::string name = arg.substr(0, eq);
    if (flagged[name]) return tool.usage("--weight: weight of '" + name + "' given twice");
    flagged[name] = true;
    setWeight(weights, name, w);
  }

  Result<BlendResult> blended = blendTargets(in.mesh, in.set, in.base, weights, options);
  // A weight that breaks a rule is about the command line; anything else (a channel the base
  // lacks, a blended value beyond float32) is about the targets, so the message names their file.
  if (!blended)
    return tool.fail(blended.status().code() == ErrorCode::kUsage ? std::string()
                     : file_path == "-"                          ? std::string("<stdin>")
                                                                 : file_path,
                     blended.status());
  auto count = [](uint32_t n, const char* what) { return std::to_string(n) + " " + what + (n == 1 ? "" : "s"); };
  if (blended->zero_normals)
    tool.warn(count(blended->zero_normals, "normal") + " blended to zero length kept the base normal");
  if (blended->zero_tangents)
    tool.warn(count(blended->zero_tangents, "tangent") + " blended to zero length kept the base tangent");
  tool.note(std::to_string(blended->blended_targets) + " targets with a nonzero weight, mode " + mode);

  MeshWriteOptions write_options;
  write_options.ply_binary = ply_binary;
  Result<MeshWriteResult> written = writeMesh(out_path, blended->mesh, write_options, format);
  if (!written) return tool.fail(out_path, written.status());
  for (const std::string& d : written->dropped)
    tool.warn("'" + out_path + "': " + d + " not written (the format cannot hold it)");
  for (const std::string& c : written->changed) tool.warn("'" + out_path + "': " + c);
  std::string f = format.empty() ? pathExtension(out_path) : format;
  bool text = f == "obj" || f == "gltf" || (f == "ply" && !ply_binary);
  if (Status s = tool.writeFile(out_path, written->bytes.data(), written->bytes.size(), !text); !s)
    return tool.fail(out_path, s);
  return 0;
}
