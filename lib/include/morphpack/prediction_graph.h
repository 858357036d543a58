// morphpack: the prediction graph of a base mesh, which packed encoding version 2 stores in a
// target file (section GRPH, docs/format.md) so that decoders can predict a vertex's delta from
// its mesh neighbours and its mirror vertex (docs/format-packed.md).
#pragma once

#include <cstdint>
#include <vector>

#include "morphpack/mesh.h"
#include "morphpack/status.h"

namespace morphpack {

/// A vertex's mirror entry when it has no mirror vertex.
constexpr uint32_t kNoMirror = 0xffffffffu;
/// At most this many lower-index neighbours per vertex (the nearest in index order are kept).
constexpr uint32_t kMaxGraphNeighbours = 16;

/// Per vertex i of a base: its lower-index neighbours (j < i, descending, at most
/// kMaxGraphNeighbours) and its mirror vertex (or kNoMirror). Any graph is valid for
/// prediction (decoding is exact whatever it holds); a good one makes the file smaller.
struct PredictionGraph {
  uint32_t vertex_count = 0;
  std::vector<uint32_t> first;       ///< vertex_count + 1 offsets into `neighbours`
  std::vector<uint32_t> neighbours;  ///< lower-index neighbours of vertex i at [first[i], first[i+1])
  std::vector<uint32_t> mirror;      ///< vertex_count entries: mirror vertex or kNoMirror
};

/// How buildPredictionGraph finds the mirror map.
struct PredictionGraphOptions {
  /// Two vertices mirror each other when one reflected through the plane lies within this
  /// distance of the other, as a fraction of the bounding-box diagonal. > 0.
  double mirror_tolerance = 1e-4;
  /// No mirror map unless at least this fraction of the vertices finds a mirror vertex. 0..1.
  double min_mirror_fraction = 0.25;
};

/// Builds the prediction graph of `mesh`: the lower-index neighbours along the polygon edges
/// of its faces (where vertices share the very same position: a vertex's coincident lower-index
/// vertices, and for the first vertex of a position the first vertices of the positions it
/// shares an edge with; docs/format-packed.md), and a geometric mirror map through the best of the three axis-aligned planes
/// (through the bounding-box centre or the centroid, whichever matches more vertices; each
/// vertex is matched to the nearest reflected vertex within the tolerance, ties to the lower
/// index). Deterministic. Fails with kUsage on bad options, kInvalidInput on face indices out
/// of range.
Result<PredictionGraph> buildPredictionGraph(const Mesh& mesh, const PredictionGraphOptions& options = {});

/// Fills the lower-index neighbours of `graph` (vertex_count, first, neighbours; the mirror map
/// is left as it is) from `mesh` by the rule above, which is rt::buildNeighbours: the one the
/// decoders of derived graphs (format 5.0) apply to the base mesh they are given. Fails with
/// kInvalidInput on face indices out of range.
Status buildGraphNeighbours(const Mesh& mesh, PredictionGraph& graph);

/// Checks the invariants above (offsets, order, ranges). The message says what is wrong.
Status validatePredictionGraph(const PredictionGraph& graph);

}  // namespace morphpack
