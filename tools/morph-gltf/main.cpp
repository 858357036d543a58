// morph-gltf: export a base mesh and its targets as a standard glTF 2.0 asset with morph targets.
#include <string>

#include "morphpack/blend.h"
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

  if (sameFile(out_path, base_path) || sameFile(out_path, file_path))
    return tool.usage("the output '" + out_path + "' is also an input");
  Result<Mesh> base = tool.readMeshFile(base_path, read_options);
  if (!base) return tool.fail(base_path, base.status());
  tool.addBaseMesh(*base);  // it also gives the graphs of a file packed with --graph faces
  Result<TargetSet> set = tool.readTargets(file_path);
  if (!set) return tool.fail(file_path, set.status());
  Result<uint32_t> index = selectBase(*base, *set, base_index, "'" + file_path + "'");
  if (!index) return tool.fail(base_path, index.status());

  GltfExportReport report;
  Result<MeshWriteResult> written = writeGltfWithTargets(*base, *set, *index, f == "glb", options, &report);
  if (!written) return tool.fail(out_path, written.status());
  for (const std::string& d : written->dropped)
    tool.warn("'" + out_path + "': " + d + " not written (glTF cannot hold it here)");
  tool.note(std::to_string(report.targets) + " targets: " + std::to_string(report.sparse_accessors) + " sparse, " +
            std::to_string(report.dense_accessors) + " dense, " + std::to_string(report.zero_accessors) +
            " zero accessors; " + std::to_string(report.integer_accessors) + " integer, " +
            std::to_string(report.float_accessors) + " float");
  if (Status s = tool.writeFile(out_path, written->bytes.data(), written->bytes.size(), f == "glb"); !s)
    return tool.fail(out_path, s);
  return 0;
}
