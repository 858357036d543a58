// morph-stats --heatmap / --html: pictures of the base mesh coloured per target.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "morphpack/mesh.h"
#include "morphpack/progress.h"
#include "morphpack/raster.h"
#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {

/// One rendered picture of one target.
struct Picture {
  uint32_t target = 0;   ///< index into the file's targets
  std::string kind;      ///< "error" or "delta"
  std::string file;      ///< file name in the heatmap folder: "<stem>.<kind>.png"
  double max = 0;        ///< largest value over the target's vertices (model units)
  double scale = 0;      ///< the value drawn red (the colour scale's top)
  uint32_t width = 0;
  uint32_t height = 0;
  std::vector<uint8_t> png;
};

/// The pictures of every target on the base `mesh` matches, in file order: "delta" (the length
/// of the position delta, scaled to the target's own maximum) and, with a reference, "error"
/// (the position error against it, scaled to the largest error of any target so that the
/// pictures compare). Targets of other bases are listed in `skipped`. kInvalidInput when the
/// mesh matches no base of the file. `threads` pictures are drawn at once (0 = one per hardware
/// thread); the pictures are the same for any count. `progress`, when set, is told each picture
/// drawn (step "drawing").
Result<std::vector<Picture>> renderHeatmaps(const TargetSet& file, const TargetSet* reference, const Mesh& mesh,
                                            const RasterOptions& options, std::vector<std::string>* skipped,
                                            unsigned threads = 1, const Progress& progress = {});

/// The pictures of a run, and what to say about them.
struct PictureSet {
  std::vector<Picture> pictures;  ///< grouped by target, file order
  std::string view;               ///< the view axis, e.g. "+z"
  std::string note;               ///< why there are none, or which targets have none
  size_t skipped = 0;             ///< targets on other bases than the mesh's
};

/// The pictures for morph-stats: none when `mesh` is null (the note says --base is missing),
/// else renderHeatmaps seen from `view` ("auto" or a viewAxisName()).
Result<PictureSet> drawPictures(const TargetSet& file, const TargetSet* reference, const Mesh* mesh,
                                const std::string& view, RasterOptions options, unsigned threads = 1,
                                const Progress& progress = {});

/// "--view" values: "auto" (the base's thinnest axis) or one of viewAxisName().
/// Returns false for an unknown name.
bool parseView(const std::string& name, const Mesh& mesh, ViewAxis* out);

/// Creates the heatmap folder `dir` (and its parents) if needed; on failure `failed_path` names
/// it. The pictures are written there with the report (Tool::writeFiles; not recorded as the
/// --depfile target: that stays the report).
Status makePictureFolder(const std::string& dir, std::string* failed_path);

}  // namespace morphpack
