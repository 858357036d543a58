// morph-apply: evaluate a blend of targets over their base mesh and write the result.
#include <cstdlib>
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

namespace {

using Weights = std::vector<std::pair<std::string, float>>;

bool parseWeight(const std::string& text, float* w) {
  char* end = nullptr;
  double d = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0') return false;
  *w = static_cast<float>(d);
  return true;
}

/// Sets `name` to `w` in `out`, replacing an earlier source's value.
void setWeight(Weights& out, const std::string& name, float w) {
  for (auto& [n, v] : out)
    if (n == name) { v = w; return; }
  out.emplace_back(name, w);
}

/// Parses `name weight` lines ('#' starts a comment) into `out`.
Status parseWeightsFile(const std::vector<uint8_t>& bytes, Weights& out) {
  std::string text(bytes.begin(), bytes.end());
  std::map<std::string, int> seen;
  size_t pos = 0;
  for (int line = 1; pos < text.size(); ++line) {
    size_t eol = text.find('\n', pos);
    std::string l = text.substr(pos, eol == std::string::npos ? std::string::npos : eol - pos);
    pos = eol == std::string::npos ? text.size() : eol + 1;
    if (size_t hash = l.find('#'); hash != std::string::npos) l.erase(hash);
    while (!l.empty() && (l.back() == ' ' || l.back() == '\t' || l.back() == '\r')) l.pop_back();
    std::vector<std::string> words;
    for (size_t i = 0; i < l.size();) {
      size_t b = l.find_first_not_of(" \t", i);
      if (b == std::string::npos) break;
      size_t e = l.find_first_of(" \t", b);
      words.push_back(l.substr(b, e == std::string::npos ? std::string::npos : e - b));
      i = e == std::string::npos ? l.size() : e;
    }
    if (words.empty()) continue;
    float w = 0;
    if (words.size() != 2 || !parseWeight(words[1], &w))
      return invalidInput("line " + std::to_string(line) + ": expected 'name weight'");
    const std::string& name = words[0];
    if (seen.count(name))
      return usageError("line " + std::to_string(line) + ": weight of '" + name + "' given twice (first on line " +
                        std::to_string(seen[name]) + ")");
    seen[name] = line;
    setWeight(out, name, w);
  }
  return Status::ok();
}

}  // namespace

int main(int argc, char** argv) {
  Tool tool("morph-apply", "Blend targets over their base mesh with the given weights and write the mesh.");
  std::string base_path, file_path, out_path, weights_file, format, mode = "additive";
  std::vector<std::string> weight_args;
  double all = 0;
  int64_t base_index = -1;
  MeshReadOptions read_options;
  std::vector<std::string> read_warnings;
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
  app.add_flag("--allow-external", read_options.allow_external, "glTF base: allow buffers outside the file's own folder");
  app.add_option("--mesh", read_options.mesh_index, "glTF base: the mesh to read (-1 = the first with targets, else 0)")
      ->capture_default_str()
      ->check(CLI::Range(-1, 1 << 30));
  app.add_option("--primitive", read_options.primitive_index,
                 "glTF base: the primitive of that mesh (-1 = the first with targets, else 0)")
      ->capture_default_str()
      ->check(CLI::Range(-1, 1 << 30));
  app.add_option("--base", base_index, "Base index in the target file (default: the base the mesh matches)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--format", format, "Output format when -o has no extension (obj, ply, gltf, glb)")
      ->check(CLI::IsMember({"obj", "ply", "gltf", "glb"}));
  app.add_flag("--ply-binary", ply_binary, "Write binary little-endian PLY instead of ASCII");
  if (int rc = tool.parse(argc, argv); rc >= 0) return rc;

  BlendOptions options;
  options.mode = mode == "average" ? BlendMode::kAverage : mode == "convex" ? BlendMode::kConvex : BlendMode::kAdditive;

  if (sameFile(out_path, base_path) || sameFile(out_path, file_path))
    return tool.usage("the output '" + out_path + "' is also an input");
  Result<std::vector<uint8_t>> base_bytes = tool.readFile(base_path);
  if (!base_bytes) return tool.fail(base_path, base_bytes.status());
  read_options.warnings = &read_warnings;
  Result<Mesh> base = readMesh(base_path, *base_bytes, {}, read_options);
  for (const std::string& w : read_warnings) tool.warn("'" + base_path + "': " + w);
  if (!base) return tool.fail(base_path, base.status());
  Result<TargetSet> set = tool.readTargets(file_path);
  if (!set) return tool.fail(file_path, set.status());
  Result<uint32_t> index = selectBase(*base, *set, base_index, "'" + file_path + "'");
  if (!index) return tool.fail(base_path, index.status());

  Weights weights;
  if (*all_opt)
    for (const Target& t : set->targets)
      if (t.base == *index) weights.emplace_back(t.name, static_cast<float>(all));
  if (!weights_file.empty()) {
    Result<std::vector<uint8_t>> bytes = tool.readFile(weights_file);
    if (!bytes) return tool.fail(weights_file, bytes.status());
    if (Status s = parseWeightsFile(*bytes, weights); !s) return tool.fail(weights_file, s);
  }
  std::map<std::string, bool> flagged;
  for (const std::string& arg : weight_args) {
    size_t eq = arg.rfind('=');
    float w = 0;
    if (eq == std::string::npos || eq == 0 || !parseWeight(arg.substr(eq + 1), &w))
      return tool.usage("--weight '" + arg + "': expected NAME=WEIGHT");
    std::string name = arg.substr(0, eq);
    if (flagged[name]) return tool.usage("--weight: weight of '" + name + "' given twice");
    flagged[name] = true;
    setWeight(weights, name, w);
  }

  Result<BlendResult> blended = blendTargets(*base, *set, *index, weights, options);
  if (!blended) return tool.fail("", blended.status());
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
  std::string f = format.empty() ? pathExtension(out_path) : format;
  bool text = f == "obj" || f == "gltf" || (f == "ply" && !ply_binary);
  if (Status s = tool.writeFile(out_path, written->bytes.data(), written->bytes.size(), !text); !s)
    return tool.fail(out_path, s);
  return 0;
}
