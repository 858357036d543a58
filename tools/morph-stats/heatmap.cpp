// morph-stats pictures: per-vertex values (lib/stats) -> colours and rasterized mesh (lib/raster)
// -> PNG bytes (formats/png). Everything in memory; main writes the files.
#include "heatmap.h"

#include <algorithm>
#include <filesystem>
#include <system_error>

#include "morphpack/formats/file_io.h"
#include "morphpack/formats/png.h"
#include "morphpack/stats.h"

namespace morphpack {

bool parseView(const std::string& name, const Mesh& mesh, ViewAxis* out) {
  if (name == "auto") {
    *out = thinnestAxis(mesh);
    return true;
  }
  for (ViewAxis a : {ViewAxis::kPosX, ViewAxis::kNegX, ViewAxis::kPosY, ViewAxis::kNegY, ViewAxis::kPosZ,
                     ViewAxis::kNegZ})
    if (name == viewAxisName(a)) {
      *out = a;
      return true;
    }
  return false;
}

Result<std::vector<Picture>> renderHeatmaps(const TargetSet& file, const TargetSet* reference, const Mesh& mesh,
                                            const RasterOptions& options, std::vector<std::string>* skipped) {
  const BaseFingerprint fp = fingerprintMesh(mesh);
  int base = -1;
  for (size_t i = 0; i < file.bases.size() && base < 0; ++i)
    if (file.bases[i].sameGeometry(fp)) base = int(i);
  if (base < 0)
    return invalidInput("the base mesh (" + std::to_string(fp.vertex_count) + " vertices) matches no base of the file");

  // Values per picture, first, so that the error pictures share one scale.
  std::vector<uint32_t> targets;
  std::vector<std::string> names;
  std::vector<std::vector<double>> deltas, errors;
  double error_scale = 0;
  for (uint32_t ti = 0; ti < file.targets.size(); ++ti) {
    const Target& t = file.targets[ti];
    if (int(t.base) != base) {
      if (skipped) skipped->push_back(t.name);
      continue;
    }
    targets.push_back(ti);
    names.push_back(t.name);
    deltas.push_back(positionDeltaLengths(file, ti));
    if (reference) {
      MORPHPACK_ASSIGN_OR_RETURN(std::vector<double> e, positionErrors(file, ti, *reference));
      for (double x : e) error_scale = std::max(error_scale, x);
      errors.push_back(std::move(e));
    }
  }
  const std::vector<std::string> stems = uniqueFileStems(names);

  std::vector<Picture> out;
  auto draw = [&](size_t i, const char* kind, const std::vector<double>& values, double scale) -> Status {
    Picture p;
    p.target = targets[i];
    p.kind = kind;
    p.file = stems[i] + "." + kind + ".png";
    for (double x : values) p.max = std::max(p.max, x);
    p.scale = scale;
    MORPHPACK_ASSIGN_OR_RETURN(Image img, rasterizeMesh(mesh, heatColors(values, scale), options));
    p.width = img.width;
    p.height = img.height;
    MORPHPACK_ASSIGN_OR_RETURN(p.png, encodePng(img));
    out.push_back(std::move(p));
    return Status();
  };
  for (size_t i = 0; i < targets.size(); ++i) {
    if (reference) MORPHPACK_RETURN_IF_ERROR(draw(i, "error", errors[i], error_scale));
    double delta_scale = *std::max_element(deltas[i].begin(), deltas[i].end());
    MORPHPACK_RETURN_IF_ERROR(draw(i, "delta", deltas[i], delta_scale));
  }
  return out;
}

Result<PictureSet> drawPictures(const TargetSet& file, const TargetSet* reference, const Mesh* mesh,
                                const std::string& view, RasterOptions options) {
  PictureSet out;
  if (!mesh) {
    out.note = "no pictures: --base not given";
    return out;
  }
  if (!parseView(view, *mesh, &options.view)) return usageError("unknown --view '" + view + "'");
  std::vector<std::string> skipped;
  MORPHPACK_ASSIGN_OR_RETURN(out.pictures, renderHeatmaps(file, reference, *mesh, options, &skipped));
  out.view = viewAxisName(options.view);
  out.skipped = skipped.size();
  if (!skipped.empty()) out.note = std::to_string(skipped.size()) + " target(s) of other bases are not drawn";
  return out;
}

Status makePictureFolder(const std::string& dir, std::string* failed_path) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    *failed_path = dir;
    return ioError("cannot create the heatmap folder: " + (ec ? ec.message() : "not a folder"));
  }
  return Status();
}

}  // namespace morphpack
