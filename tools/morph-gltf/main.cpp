// morph-gltf: export a base mesh and its targets as a standard glTF 2.0 asset with morph targets.
#include <string>

#include "morphpack/formats/file_io.h"
#include "morphpack/formats/mesh_io.h"
#include "morphpack/formats/mesh_write.h"
#include "tool.h"

using namespace morphpack;

int main(int argc, char** argv) {
  Tool tool("morph-gltf", "Write a base mesh and its targets as a glTF 2.0 asset with standard morph targets.");
  std::string base_path, file_path, out_path, format;
  int64_t base_index = -1;
  MeshReadOptions read_options;
  bool dense = false, no_quantize = false;
  CLI::App& app = tool.app();
  app.add_option("base", base_path, "Base mesh (.obj, .ply, .gltf, .glb, .drc)")->required();
  app.add_option("file", file_path, "Target file ('-' = stdin)")->required();
  app.add_option("-o,--output", out_path, "Output asset: .glb (binary) or .gltf (JSON, embedded buffer)")->required();
  app.add_option("--format", format, "Output format when -o has no .glb/.gltf extension")
      ->check(CLI::IsMember({"gltf", "glb"}));
  tool.addBaseInputOptions(&read_options, &base_index);
  app.add_flag("--dense", dense, "Never use sparse accessors");
  app.add_flag("--no-quantize", no_quantize, "Always write float deltas (no KHR_mesh_quantization)");
  tool.addBaseMeshOption();
  if (int rc = tool.parse(argc, argv); rc >= 0) return rc;

  std::string f = format.empty() ? pathExtension(out_path) : format;
  if (f != "glb" && f != "gltf")
    return tool.usage("-o '" + out_path + "': the output must end in .glb or .gltf (or give --format)");
  GltfExportOptions options;
  options.sparse = !dense;
  options.quantize = !no_quantize;

  Tool::BaseAndTargets in;
  if (int rc = tool.readBaseAndTargets(base_path, read_options, file_path, base_index, out_path, &in); rc >= 0)
    return rc;

  GltfExportReport report;
  Result<MeshWriteResult> written = writeGltfWithTargets(in.mesh, in.set, in.base, f == "glb", options, &report);
  if (!written) return tool.fail(out_path, written.status());
  for (const std::string& d : written->dropped)
    tool.warn("'" + out_path + "': " + d + " not written (glTF cannot hold it here)");
  for (const std::string& m : written->missing_attributes)
    tool.warn("'" + out_path + "': target channel " + m + " not written: the base mesh has no " + m + " attribute" +
              (m == "normal" ? " (--normals recompute gives it the normals of its faces)" : ""));
  for (const std::string& c : written->changed) tool.warn("'" + out_path + "': " + c);
  tool.note(std::to_string(report.targets) + " targets: " + std::to_string(report.sparse_accessors) + " sparse, " +
            std::to_string(report.dense_accessors) + " dense, " + std::to_string(report.zero_accessors) +
            " zero accessors; " + std::to_string(report.integer_accessors) + " integer, " +
            std::to_string(report.float_accessors) + " float");
  if (Status s = tool.writeFile(out_path, written->bytes.data(), written->bytes.size(), f == "glb"); !s)
    return tool.fail(out_path, s);
  return 0;
}
