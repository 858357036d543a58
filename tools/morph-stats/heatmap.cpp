// morph-stats pictures: per-vertex values (lib/stats) -> colours and rasterized mesh (lib/raster)
// -> PNG bytes (formats/png). Everything in memory; main writes the files.
#include "heatmap.h"

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <system_error>
#include <thread>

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
                                            const RasterOptions& options, std::vector<std::string>* skipped,
                                            unsigned threads, const Progress& progress) {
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

  // One job per picture, in the order of the result; workers take them in turn and each
  // picture depends on its own values alone, so the pictures (and the first error, in picture
  // order) are the same for any thread count.
  struct Job {
    size_t i;
    const char* kind;
    const std::vector<double>* values;
    double scale;
  };
  std::vector<Job> jobs;
  for (size_t i = 0; i < targets.size(); ++i) {
    if (reference) jobs.push_back({i, "error", &errors[i], error_scale});
    jobs.push_back({i, "delta", &deltas[i], *std::max_element(deltas[i].begin(), deltas[i].end())});
  }
  std::vector<Picture> out(jobs.size());
  std::vector<Status> status(jobs.size());
  ProgressCount count(progress, "drawing", jobs.size());
  auto draw = [&](const Job& job, Picture& p) -> Status {
    p.target = targets[job.i];
    p.kind = job.kind;
    p.file = stems[job.i] + "." + job.kind + ".png";
    for (double x : *job.values) p.max = std::max(p.max, x);
    p.scale = job.scale;
    MORPHPACK_ASSIGN_OR_RETURN(Image img, rasterizeMesh(mesh, heatColors(*job.values, job.scale), options));
    p.width = img.width;
    p.height = img.height;
    MORPHPACK_ASSIGN_OR_RETURN(p.png, encodePng(img));
    return Status();
  };
  std::atomic<size_t> next{0};
  auto work = [&]() {
    for (size_t k; (k = next.fetch_add(1)) < jobs.size();) {
      status[k] = draw(jobs[k], out[k]);
      count.finish();
    }
  };
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  const size_t workers = std::min<size_t>(threads, jobs.size());
  std::vector<std::thread> pool;
  for (size_t w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
  for (const Status& st : status) MORPHPACK_RETURN_IF_ERROR(st);
  return out;
}

Result<PictureSet> drawPictures(const TargetSet& file, const TargetSet* reference, const Mesh* mesh,
                                const std::string& view, RasterOptions options, unsigned threads,
                                const Progress& progress) {
  PictureSet out;
  if (!mesh) {
    out.note = "no pictures: --base not given";
    return out;
  }
  if (!parseView(view, *mesh, &options.view)) return usageError("unknown --view '" + view + "'");
  std::vector<std::string> skipped;
  MORPHPACK_ASSIGN_OR_RETURN(out.pictures, renderHeatmaps(file, reference, *mesh, options, &skipped, threads, progress));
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
