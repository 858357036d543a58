// morph-diff: diff target meshes against their base into one plain target file.
#include <string>
#include <vector>

#include "morphpack/diff.h"
#include "morphpack/formats/file_io.h"  // pathStem, sameFile
#include "morphpack/formats/mesh_io.h"
#include "tool.h"

using namespace morphpack;

namespace {
std::string shownPath(const std::string& p) { return p == "-" ? "<stdin>" : p; }
}  // namespace

int main(int argc, char** argv) {
  Tool tool("morph-diff", "Diff target meshes against their base mesh into one target file.");
  std::vector<std::string> inputs, names;
  std::string output, channels = "all", format;
  MeshReadOptions read_options;
  CLI::App& app = tool.app();
  app.add_option("inputs", inputs, "BASE then TARGET... meshes ('-' = stdin, at most once)")
      ->required();
  app.add_option("-o,--output", output, "Output target file ('-' = stdout)")->required();
  app.add_option("--name", names, "Target name, once per TARGET in order (default: file stems)")
      ->allow_extra_args(false);
  app.add_option("--channels", channels,
                 "Channels to diff: all, or a comma list of position, normal, tangent, "
                 "texcoordN, colorN, custom:NAME")
      ->capture_default_str();
  app.add_option("--format", format, "Format of every input (default: each file's extension; "
                                     "required for '-')")
      ->check(CLI::IsMember({"obj", "gltf", "glb", "ply", "drc"}));
  app.add_flag("--allow-external", read_options.allow_external,
               "glTF: allow buffers outside the file's own folder");
  app.add_option("--mesh", read_options.mesh_index,
                 "glTF: the mesh to read (-1 = the first with targets, else 0; when extracting "
                 "targets: every mesh)")
      ->capture_default_str()
      ->check(CLI::Range(-1, 1 << 30));
  app.add_option("--primitive", read_options.primitive_index,
                 "glTF: the primitive of that mesh (-1 = the first with targets, else 0; when "
                 "extracting targets: every primitive)")
      ->capture_default_str()
      ->check(CLI::Range(-1, 1 << 30));
  if (int rc = tool.parse(argc, argv); rc >= 0) return rc;

  DiffOptions opt;
  if (Status s = parseDiffChannels(channels, opt); !s) return tool.usage("--channels: " + s.message());
  size_t stdin_count = 0;
  for (const std::string& in : inputs) {
    stdin_count += in == "-";
    if (sameFile(in, output)) return tool.usage("the output '" + output + "' is also an input");
  }
  if (stdin_count > 1) return tool.usage("'-' (stdin) can be given only once");
  if (stdin_count == 1 && format.empty()) return tool.usage("reading '-' (stdin) needs --format");

  std::vector<std::string> warnings;
  read_options.warnings = &warnings;
  auto flushWarnings = [&](const std::string& path) {
    for (const std::string& w : warnings) tool.warn("'" + shownPath(path) + "': " + w);
    warnings.clear();
  };

  TargetSet set;
  if (inputs.size() == 1) {
    // A glTF/GLB that already carries morph targets: extract them as they are.
    const std::string& in = inputs[0];
    if (!formatCarriesTargets(in, format))
      return tool.usage("no target meshes given (usage: morph-diff BASE TARGET... -o OUT)");
    Result<std::vector<uint8_t>> bytes = tool.readFile(in);
    if (!bytes) return tool.fail(shownPath(in), bytes.status());
    Result<TargetSet> embedded = readEmbeddedTargets(in, *bytes, format, read_options);
    flushWarnings(in);
    if (!embedded) return tool.fail(shownPath(in), embedded.status());
    set = std::move(*embedded);
  } else {
    std::vector<std::string> targets(inputs.begin() + 1, inputs.end());
    if (!names.empty() && names.size() != targets.size())
      return tool.usage("--name given " + std::to_string(names.size()) + " times for " +
                        std::to_string(targets.size()) + " targets");
    if (names.empty())
      for (const std::string& t : targets) names.push_back(t == "-" ? "stdin" : pathStem(t));
    for (size_t i = 0; i < targets.size(); ++i) {
      if (names[i].empty()) return tool.usage("target " + std::to_string(i + 1) + " has an empty name");
      for (size_t j = 0; j < i; ++j)
        if (names[j] == names[i])
          return tool.usage("targets " + std::to_string(j + 1) + " and " + std::to_string(i + 1) +
                            " are both named '" + names[i] + "' (use --name)");
    }

    const std::string& base_path = inputs[0];
    Result<std::vector<uint8_t>> base_bytes = tool.readFile(base_path);
    if (!base_bytes) return tool.fail(shownPath(base_path), base_bytes.status());
    Result<Mesh> base = readMesh(base_path, *base_bytes, format, read_options);
    flushWarnings(base_path);
    if (!base) return tool.fail(shownPath(base_path), base.status());
    if (Status s = checkDiffChannels(*base, opt); !s) return tool.fail(shownPath(base_path), s);
    set.bases.push_back(fingerprintMesh(*base));
    opt.base_name = shownPath(base_path);

    for (size_t i = 0; i < targets.size(); ++i) {
      Result<std::vector<uint8_t>> bytes = tool.readFile(targets[i]);
      if (!bytes) return tool.fail(shownPath(targets[i]), bytes.status());
      Result<Mesh> mesh = readMesh(targets[i], *bytes, format, read_options);
      flushWarnings(targets[i]);
      if (!mesh) return tool.fail(shownPath(targets[i]), mesh.status());
      Result<Target> t = diffMeshes(*base, *mesh, names[i], opt);
      if (!t) return tool.fail(shownPath(targets[i]), t.status());
      for (const Channel& c : t->channels)
        tool.note("target '" + t->name + "' " + c.label() + ": " + std::to_string(c.indices.size()) +
                  " of " + std::to_string(base->vertexCount()) + " vertices differ");
      set.targets.push_back(std::move(*t));
      if (targets.size() > 1) tool.progress("diffing", i + 1, targets.size());
    }
  }

  if (Status s = tool.writeTargets(output, set); !s) return tool.fail(shownPath(output), s);
  return 0;
}
