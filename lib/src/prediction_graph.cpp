// The prediction graph of a base mesh: lower-index neighbours and the mirror map.
#include "morphpack/prediction_graph.h"

#include "morphpack/runtime.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <string>
#include <unordered_map>

namespace morphpack {

namespace {

// Squared distance from q to vertex j, as every search below computes it.
double distance2(const std::vector<float>& pos, uint32_t j, const double q[3]) {
  double d = 0;
  for (int a = 0; a < 3; ++a) {
    const double t = double(pos[3 * size_t(j) + a]) - q[a];
    d += t * t;
  }
  return d;
}

// Takes vertex j at squared distance d when it beats (best, best_d): nearer, or as near with a
// lower index. The result is the minimum of (distance, index), whatever the order of the calls.
void consider(uint32_t j, double d, uint32_t& best, double& best_d) {
  if (d < best_d || (d == best_d && (best == kNoMirror || j < best))) {
    best = j;
    best_d = d;
  }
}

// A k-d tree over some vertices (the crowded cells of the grid below). Each split halves its
// vertices (by the coordinate of the box's longest axis, ties by index), so the tree is
// balanced whatever the positions, a cluster of nearly coincident vertices included.
class KdTree {
 public:
  KdTree(const std::vector<float>& pos, std::vector<uint32_t> vertices) : order_(std::move(vertices)) {
    if (!order_.empty()) build(pos);
  }

  // consider() for every vertex of the tree within sqrt(best_d) of q (ties included).
  void search(const std::vector<float>& pos, const double q[3], uint32_t& best, double& best_d) const {
    if (nodes_.empty()) return;
    uint32_t stack[64];
    uint32_t top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes_[stack[--top]];
      // Ties must be visited (a lower index may be there), so only a box strictly farther goes.
      if (boxDistance(n, q) > best_d) continue;
      if (n.left == 0) {
        for (uint32_t k = n.begin; k < n.end; ++k) consider(order_[k], distance2(pos, order_[k], q), best, best_d);
        continue;
      }
      // The nearer child last, so that it is visited first.
      const bool left_first = boxDistance(nodes_[n.left], q) <= boxDistance(nodes_[n.left + 1], q);
      stack[top++] = left_first ? n.left + 1 : n.left;
      stack[top++] = left_first ? n.left : n.left + 1;
    }
  }

 private:
  struct Node {
    float lo[3], hi[3];   // the box of its vertices' positions
    uint32_t begin, end;  // its vertices in order_
    uint32_t left = 0;    // its children left and left + 1; 0 for a leaf
  };
  static constexpr uint32_t kLeafSize = 8;

  // A lower bound of the squared distance from q to any vertex of the node: each term is no
  // larger than that of a vertex in the box, and rounding is monotonic, so the bound holds for
  // the distances distance2() computes as well.
  static double boxDistance(const Node& n, const double q[3]) {
    double d = 0;
    for (int a = 0; a < 3; ++a) {
      double t = 0;
      if (q[a] < double(n.lo[a])) t = double(n.lo[a]) - q[a];
      else if (q[a] > double(n.hi[a])) t = q[a] - double(n.hi[a]);
      d += t * t;
    }
    return d;
  }

  void build(const std::vector<float>& pos) {
    // Breadth-first: each node's children are appended together. The depth is at most
    // log2(2^32 / kLeafSize) + 1, so the search stack (one pending sibling a level) fits in 64.
    nodes_.push_back(Node{});
    std::vector<std::array<uint32_t, 3>> todo{{0, 0, uint32_t(order_.size())}};
    for (size_t w = 0; w < todo.size(); ++w) {
      const uint32_t id = todo[w][0], b = todo[w][1], e = todo[w][2];
      Node n;
      n.begin = b;
      n.end = e;
      for (int a = 0; a < 3; ++a) n.lo[a] = n.hi[a] = pos[3 * size_t(order_[b]) + a];
      for (uint32_t k = b; k < e; ++k)
        for (int a = 0; a < 3; ++a) {
          const float v = pos[3 * size_t(order_[k]) + a];
          n.lo[a] = std::min(n.lo[a], v);
          n.hi[a] = std::max(n.hi[a], v);
        }
      if (e - b > kLeafSize) {
        int axis = 0;
        for (int a = 1; a < 3; ++a)
          if (double(n.hi[a]) - n.lo[a] > double(n.hi[axis]) - n.lo[axis]) axis = a;
        const uint32_t mid = b + (e - b) / 2;
        std::nth_element(order_.begin() + b, order_.begin() + mid, order_.begin() + e, [&](uint32_t x, uint32_t y) {
          const float px = pos[3 * size_t(x) + axis], py = pos[3 * size_t(y) + axis];
          return px != py ? px < py : x < y;
        });
        n.left = uint32_t(nodes_.size());
        nodes_.push_back(Node{});
        nodes_.push_back(Node{});
        todo.push_back({n.left, b, mid});
        todo.push_back({n.left + 1, mid, e});
      }
      nodes_[id] = n;
    }
  }

  std::vector<uint32_t> order_;
  std::vector<Node> nodes_;
};

// A uniform grid over the positions: vertices sorted by cell, a map from cell to its range; a
// cell of more than kCrowded vertices is searched through a k-d tree of its own instead.
struct Grid {
  static constexpr uint32_t kCrowded = 64;
  static constexpr uint32_t kNoTree = 0xffffffffu;
  struct Cell {
    uint32_t begin, end;
    uint32_t tree = kNoTree;
  };
  double cell = 1;
  std::vector<uint32_t> order;
  std::unordered_map<uint64_t, Cell> cells;
  std::vector<KdTree> trees;

  static uint64_t key(int64_t x, int64_t y, int64_t z) {
    return (uint64_t(x) & 0x1fffff) | (uint64_t(y) & 0x1fffff) << 21 | (uint64_t(z) & 0x1fffff) << 42;
  }
  int64_t coord(double v) const { return int64_t(std::floor(v / cell)); }
};

// Of the vertices at one position (the same three float bit patterns), the grid holds only the
// lowest index: the others are exactly as far from any point and lose the tie to it, so
// nearest() gives the same answers, without scanning a cluster of coincident vertices (unused
// vertices parked at the origin, a triangle soup) once per vertex. Nearly coincident vertices
// (within a cell of each other, but not the same floats) fill one cell, which its k-d tree
// searches in logarithmic time instead of scanning it once per query: quadratic time otherwise.
Grid makeGrid(const std::vector<float>& pos, uint32_t vc, double cell) {
  Grid g;
  g.cell = cell;
  auto bits = [&pos](uint32_t i) {
    uint32_t b[3];
    std::memcpy(b, &pos[3 * size_t(i)], 12);
    return std::array<uint32_t, 3>{b[0], b[1], b[2]};
  };
  std::vector<uint32_t> by_position(vc);
  for (uint32_t i = 0; i < vc; ++i) by_position[i] = i;
  std::sort(by_position.begin(), by_position.end(), [&](uint32_t x, uint32_t y) {
    const auto bx = bits(x), by = bits(y);
    return bx != by ? bx < by : x < y;
  });
  std::vector<std::pair<uint64_t, uint32_t>> keyed;
  keyed.reserve(vc);
  for (uint32_t k = 0; k < vc; ++k) {
    const uint32_t i = by_position[k];
    if (k > 0 && bits(by_position[k - 1]) == bits(i)) continue;  // a lower index is there already
    keyed.push_back({Grid::key(g.coord(pos[3 * size_t(i)]), g.coord(pos[3 * size_t(i) + 1]), g.coord(pos[3 * size_t(i) + 2])), i});
  }
  std::sort(keyed.begin(), keyed.end());
  const uint32_t n = uint32_t(keyed.size());
  g.order.resize(n);
  for (uint32_t k = 0; k < n;) {
    uint32_t e = k;
    while (e < n && keyed[e].first == keyed[k].first) {
      g.order[e] = keyed[e].second;
      ++e;
    }
    Grid::Cell c{k, e};
    if (e - k > Grid::kCrowded) {
      c.tree = uint32_t(g.trees.size());
      g.trees.emplace_back(pos, std::vector<uint32_t>(g.order.begin() + k, g.order.begin() + e));
    }
    g.cells[keyed[k].first] = c;
    k = e;
  }
  return g;
}

// The vertex nearest to q within `tol` (ties to the lower index), or kNoMirror.
uint32_t nearest(const Grid& g, const std::vector<float>& pos, const double q[3], double tol) {
  int64_t lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = g.coord(q[a] - tol);
    hi[a] = g.coord(q[a] + tol);
  }
  uint32_t best = kNoMirror;
  double best_d = tol * tol;  // a vertex farther than this never counts
  for (int64_t x = lo[0]; x <= hi[0]; ++x)
    for (int64_t y = lo[1]; y <= hi[1]; ++y)
      for (int64_t z = lo[2]; z <= hi[2]; ++z) {
        auto it = g.cells.find(Grid::key(x, y, z));
        if (it == g.cells.end()) continue;
        const Grid::Cell& c = it->second;
        if (c.tree != Grid::kNoTree) {
          g.trees[c.tree].search(pos, q, best, best_d);
          continue;
        }
        for (uint32_t k = c.begin; k < c.end; ++k) consider(g.order[k], distance2(pos, g.order[k], q), best, best_d);
      }
  return best;
}

// The mirror vertex of i through the plane (coordinate `axis`) = centre, or kNoMirror.
uint32_t mirrorOf(const Grid& g, const std::vector<float>& pos, uint32_t i, int axis, double centre, double tol) {
  double q[3] = {pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]};
  q[axis] = 2 * centre - q[axis];
  return nearest(g, pos, q, tol);
}

}  // namespace

Status buildGraphNeighbours(const Mesh& mesh, PredictionGraph& g) {
  g.vertex_count = mesh.vertexCount();
  if (mesh.positions.size() != size_t(g.vertex_count) * 3)
    return invalidInput("prediction graph: positions do not match the vertex count");
  if (const char* err = rt::buildNeighbours(mesh.positions.data(), g.vertex_count, mesh.face_sizes.data(),
                                            mesh.face_sizes.size(), mesh.face_indices.data(),
                                            mesh.face_indices.size(), &g.first, &g.neighbours))
    return invalidInput(err);
  return Status::ok();
}

Result<PredictionGraph> buildPredictionGraph(const Mesh& mesh, const PredictionGraphOptions& options) {
  if (!(options.mirror_tolerance > 0) || !std::isfinite(options.mirror_tolerance))
    return usageError("prediction graph: mirror tolerance must be > 0");
  if (!(options.min_mirror_fraction >= 0 && options.min_mirror_fraction <= 1))
    return usageError("prediction graph: minimum mirror fraction must be between 0 and 1");
  const uint32_t vc = mesh.vertexCount();
  PredictionGraph g;
  g.vertex_count = vc;

  // Lower-index neighbours along polygon edges (the rule decoders of derived graphs apply).
  MORPHPACK_RETURN_IF_ERROR(buildGraphNeighbours(mesh, g));

  // Mirror map: the axis plane (through the bounding-box centre, the centroid or the median)
  // that matches the most vertices of a sample, then every vertex through it.
  g.mirror.assign(vc, kNoMirror);
  if (vc < 2) return g;
  double lo[3], hi[3], mean[3] = {0, 0, 0};
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = mesh.positions[a];
  for (uint32_t i = 0; i < vc; ++i)
    for (int a = 0; a < 3; ++a) {
      double v = mesh.positions[3 * i + a];
      if (!std::isfinite(v)) return g;  // no mirror map for non-finite positions
      lo[a] = std::min(lo[a], v);
      hi[a] = std::max(hi[a], v);
      mean[a] += v;
    }
  double diag = 0;
  for (int a = 0; a < 3; ++a) diag += (hi[a] - lo[a]) * (hi[a] - lo[a]);
  diag = std::sqrt(diag);
  if (!(diag > 0)) return g;
  const double tol = options.mirror_tolerance * diag;
  const Grid grid = makeGrid(mesh.positions, vc, 2 * tol);
  const uint32_t stride = std::max<uint32_t>(1, vc / 2048);
  int best_axis = -1;
  double best_centre = 0;
  uint32_t best_count = 0;
  for (int a = 0; a < 3; ++a) {
    std::vector<float> coord(vc);
    for (uint32_t i = 0; i < vc; ++i) coord[i] = mesh.positions[3 * i + a];
    std::nth_element(coord.begin(), coord.begin() + vc / 2, coord.end());
    const double centres[3] = {(lo[a] + hi[a]) / 2, mean[a] / vc, coord[vc / 2]};
    for (double c : centres) {
      uint32_t count = 0;
      for (uint32_t i = 0; i < vc; i += stride) count += mirrorOf(grid, mesh.positions, i, a, c, tol) != kNoMirror;
      if (count > best_count) {
        best_count = count;
        best_axis = a;
        best_centre = c;
      }
    }
  }
  if (best_axis < 0) return g;
  uint32_t matched = 0;
  for (uint32_t i = 0; i < vc; ++i) {
    g.mirror[i] = mirrorOf(grid, mesh.positions, i, best_axis, best_centre, tol);
    matched += g.mirror[i] != kNoMirror;
  }
  if (matched < options.min_mirror_fraction * vc) g.mirror.assign(vc, kNoMirror);
  return g;
}

Status validatePredictionGraph(const PredictionGraph& g) {
  const uint32_t vc = g.vertex_count;
  if (g.first.size() != size_t(vc) + 1 || g.mirror.size() != vc || g.first[0] != 0 ||
      g.first[vc] != g.neighbours.size())
    return invalidInput("prediction graph: array sizes do not match its vertex count");
  for (uint32_t i = 0; i < vc; ++i) {
    if (g.first[i + 1] < g.first[i] || g.first[i + 1] - g.first[i] > kMaxGraphNeighbours)
      return invalidInput("prediction graph: vertex " + std::to_string(i) + " has a bad neighbour count");
    for (uint32_t k = g.first[i]; k < g.first[i + 1]; ++k)
      if (g.neighbours[k] >= i || (k > g.first[i] && g.neighbours[k] >= g.neighbours[k - 1]))
        return invalidInput("prediction graph: neighbours of vertex " + std::to_string(i) +
                            " are not lower, distinct and descending");
    if (g.mirror[i] != kNoMirror && g.mirror[i] >= vc)
      return invalidInput("prediction graph: mirror of vertex " + std::to_string(i) + " is out of range");
  }
  return Status::ok();
}

}  // namespace morphpack
