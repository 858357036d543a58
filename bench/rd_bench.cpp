// rd_bench: the in-process measurements of the rate-distortion benchmark (scripts/bench-rd.py).
//
//   rd_bench meshopt Q.mtf
//     The quantized position deltas of a target file (morph-quantize output) through
//     meshoptimizer's vertex codec (meshopt_encodeVertexBuffer), per target, in two layouts:
//     "sparse" = the stored entries as {index, qx, qy, qz} int32 (16-byte vertices), and
//     "dense" = every vertex of the base as {qx, qy, qz, 0}, int16 when every integer of the
//     target fits, else int32 (how a glTF file with KHR_mesh_quantization would hold it).
//     Prints one JSON object: {"targets": T, "entries": N, "sparse": bytes, "dense": bytes}.
//
//   rd_bench peer-error INPUT.glb PEER.glb M00 M01 M02 M03 M10 ... M23 [normal]
//     The position error (with `normal`: the normal-delta error) of a peer's output against the
//     float targets it was given. INPUT.glb
//     and PEER.glb must each have one primitive with targets; M is the 3x4 world matrix
//     (row-major) of the peer's node, which carries the dequantization of KHR_mesh_quantization
//     positions. Peers may reorder and deduplicate vertices, so every input vertex is matched to
//     the peer vertex nearest to it after M (ties within 1e-6 x diagonal broken by the
//     neighbours' positions, then by the nearest normal and texcoord0); targets correspond by order. For every target and input vertex the
//     error is |L * peer_delta - input_delta| (L = the linear part of M), in double. Normal
//     deltas are mapped by N = cofactor(L) / (sign(det L) |det L|^(2/3)), the inverse transpose
//     scaled to a determinant of magnitude 1 (the rotation when the peer's scale is uniform, which is what a renderer's
//     renormalization sees). Input
//     vertices that no face uses are invisible (and peers drop them): they are left out.
//     Prints {"targets", "vertices" (measured), "peer_vertices", "max", "rms",
//     "match_max_distance", "ties", "ambiguous", "unused"} where "ambiguous" counts ties whose
//     candidates carry different deltas.
//
//   rd_bench meshopt-part FILE OFFSET LENGTH COUNT STRIDE FIRST:END[,FIRST:END...]
//     For a meshopt ATTRIBUTES stream (LENGTH bytes at OFFSET of FILE, COUNT elements of STRIDE
//     bytes) that a peer shared between morph-target and other accessors: decodes it and
//     re-encodes only the listed element ranges (the non-target accessors) on their own, so
//     that the target share of the stream can be told. Prints {"stream": LENGTH, "part": bytes}.
#include <meshoptimizer.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unordered_map>
#include <vector>

#include "morphpack/formats/file_io.h"
#include "morphpack/formats/gltf.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/target_set.h"

using namespace morphpack;

namespace {

int fail(const std::string& what) {
  std::fprintf(stderr, "rd_bench: error: %s\n", what.c_str());
  return 3;
}

size_t meshoptBytes(const void* vertices, size_t count, size_t stride) {
  if (count == 0) return 0;
  std::vector<unsigned char> buf(meshopt_encodeVertexBufferBound(count, stride));
  return meshopt_encodeVertexBuffer(buf.data(), buf.size(), vertices, count, stride);
}

int runMeshopt(const std::string& path) {
  Result<std::vector<uint8_t>> bytes = readInput(path);
  if (!bytes) return fail("'" + path + "': " + bytes.status().message());
  Result<TargetSet> set = readTargetFile(bytes->data(), bytes->size());
  if (!set) return fail("'" + path + "': " + set.status().message());
  size_t sparse = 0, dense = 0, entries = 0, targets = 0;
  for (const Target& t : set->targets) {
    const Channel* c = t.findChannel(Semantic::kPosition);
    if (!c) continue;
    if (c->storage != Storage::kSparseQuantized)
      return fail("'" + path + "': target '" + t.name + "' position is not quantized");
    ++targets;
    size_t n = c->indices.size();
    entries += n;
    std::vector<int32_t> vb(n * 4);
    bool fits16 = true;
    for (size_t e = 0; e < n; ++e) {
      vb[e * 4] = int32_t(c->indices[e]);
      for (int k = 0; k < 3; ++k) {
        int32_t q = c->quantized[e * 3 + k];
        vb[e * 4 + 1 + k] = q;
        fits16 = fits16 && q >= -32768 && q <= 32767;
      }
    }
    sparse += meshoptBytes(vb.data(), n, 16);
    uint32_t vertex_count = set->bases[t.base].vertex_count;
    if (fits16) {
      std::vector<int16_t> d(size_t(vertex_count) * 4, 0);
      for (size_t e = 0; e < n; ++e)
        for (int k = 0; k < 3; ++k) d[size_t(c->indices[e]) * 4 + k] = int16_t(c->quantized[e * 3 + k]);
      dense += meshoptBytes(d.data(), vertex_count, 8);
    } else {
      std::vector<int32_t> d(size_t(vertex_count) * 4, 0);
      for (size_t e = 0; e < n; ++e)
        for (int k = 0; k < 3; ++k) d[size_t(c->indices[e]) * 4 + k] = c->quantized[e * 3 + k];
      dense += meshoptBytes(d.data(), vertex_count, 16);
    }
  }
  std::printf("{\"targets\": %zu, \"entries\": %zu, \"sparse\": %zu, \"dense\": %zu}\n", targets,
              entries, sparse, dense);
  return 0;
}

struct Primitive {
  Mesh mesh;
  TargetSet targets;
};

int readPrimitive(const std::string& path, Primitive* out) {
  Result<std::vector<uint8_t>> bytes = readInput(path);
  if (!bytes) return fail("'" + path + "': " + bytes.status().message());
  Result<Mesh> mesh = readGltfMesh(path, *bytes);
  if (!mesh) return fail("'" + path + "': " + mesh.status().message());
  Result<TargetSet> targets = readGltfTargets(path, *bytes);
  if (!targets) return fail("'" + path + "': " + targets.status().message());
  if (targets->bases.size() != 1) return fail("'" + path + "': needs exactly one primitive with targets");
  out->mesh = std::move(*mesh);
  out->targets = std::move(*targets);
  return 0;
}

// Dense double deltas of one target's position (or normal) channel (zeros when absent).
std::vector<double> denseDeltas(const Target& t, uint32_t vertex_count, Semantic semantic) {
  std::vector<double> d(size_t(vertex_count) * 3, 0.0);
  if (const Channel* c = t.findChannel(semantic))
    for (size_t e = 0; e < c->entryCount(vertex_count); ++e)
      for (uint32_t k = 0; k < 3; ++k) d[size_t(c->vertexOf(e)) * 3 + k] = c->delta(e, k);
  return d;
}

// Vertex neighbours over the polygon edges.
std::vector<std::vector<uint32_t>> neighbours(const Mesh& m) {
  std::vector<std::vector<uint32_t>> nb(m.vertexCount());
  size_t at = 0;
  for (uint32_t size : m.face_sizes) {
    for (uint32_t c = 0; c < size; ++c) {
      uint32_t a = m.face_indices[at + c], b = m.face_indices[at + (c + 1) % size];
      nb[a].push_back(b);
      nb[b].push_back(a);
    }
    at += size;
  }
  return nb;
}

double attributeDistance(const Mesh& a, uint32_t i, const Mesh& b, uint32_t j) {
  double s = 0;
  for (Semantic sem : {Semantic::kNormal, Semantic::kTexCoord}) {
    const VertexAttribute* x = a.findAttribute(sem);
    const VertexAttribute* y = b.findAttribute(sem);
    if (!x || !y || x->components != y->components) continue;
    for (uint32_t k = 0; k < x->components; ++k) {
      double d = double(x->values[size_t(i) * x->components + k]) - y->values[size_t(j) * y->components + k];
      s += d * d;
    }
  }
  return s;
}

int runPeerError(const std::string& input_path, const std::string& peer_path, const double m[12], Semantic semantic) {
  Primitive in, peer;
  if (int rc = readPrimitive(input_path, &in)) return rc;
  if (int rc = readPrimitive(peer_path, &peer)) return rc;
  if (in.targets.targets.size() != peer.targets.targets.size())
    return fail("'" + peer_path + "': has " + std::to_string(peer.targets.targets.size()) +
                " targets, the input " + std::to_string(in.targets.targets.size()));
  const uint32_t n = in.mesh.vertexCount(), pn = peer.mesh.vertexCount();
  if (pn == 0) return fail("'" + peer_path + "': no vertices");
  // Peer positions in the input's space.
  std::vector<double> q(size_t(pn) * 3);
  for (uint32_t j = 0; j < pn; ++j)
    for (int r = 0; r < 3; ++r)
      q[size_t(j) * 3 + r] = m[r * 4] * peer.mesh.positions[j * 3] + m[r * 4 + 1] * peer.mesh.positions[j * 3 + 1] +
                             m[r * 4 + 2] * peer.mesh.positions[j * 3 + 2] + m[r * 4 + 3];
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (uint32_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], double(in.mesh.positions[i * 3 + k]));
      hi[k] = std::max(hi[k], double(in.mesh.positions[i * 3 + k]));
    }
  double diag = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                          (hi[2] - lo[2]) * (hi[2] - lo[2]));
  double cell = std::max(diag / 256.0, 1e-30);
  auto key = [&](double x, double y, double z) {
    auto c = [&](double v, int k) { return int64_t(std::floor((v - lo[k]) / cell)) & 0x1fffff; };
    return (c(x, 0) << 42) | (c(y, 1) << 21) | c(z, 2);
  };
  std::unordered_map<int64_t, std::vector<uint32_t>> grid;
  for (uint32_t j = 0; j < pn; ++j) grid[key(q[j * 3], q[j * 3 + 1], q[j * 3 + 2])].push_back(j);
  std::vector<std::vector<double>> in_d, peer_d;
  for (const Target& t : in.targets.targets) in_d.push_back(denseDeltas(t, n, semantic));
  for (const Target& t : peer.targets.targets) peer_d.push_back(denseDeltas(t, pn, semantic));
  // The map of peer deltas into the input's space: L for positions, the unit-determinant
  // inverse transpose of L for normals.
  double map[9];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) map[r * 3 + c] = m[r * 4 + c];
  if (semantic == Semantic::kNormal) {
    auto at = [&](int r, int c) { return m[r * 4 + c]; };
    double cof[9];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        cof[r * 3 + c] = at((r + 1) % 3, (c + 1) % 3) * at((r + 2) % 3, (c + 2) % 3) -
                         at((r + 1) % 3, (c + 2) % 3) * at((r + 2) % 3, (c + 1) % 3);
    double det = at(0, 0) * cof[0] + at(0, 1) * cof[1] + at(0, 2) * cof[2];
    if (det == 0) return fail("'" + peer_path + "': singular node matrix");
    // inverse transpose = cof / det; times |det|^(1/3) for unit determinant magnitude.
    double norm = std::pow(std::fabs(det), 2.0 / 3.0) * (det < 0 ? -1.0 : 1.0);
    for (int k = 0; k < 9; ++k) map[k] = cof[k] / norm;
  }
  // Vertices no face uses are invisible, and peers drop them: they are not measured.
  std::vector<bool> used(n, in.mesh.faceCount() == 0);
  for (uint32_t v : in.mesh.face_indices) used[v] = true;
  size_t unused = size_t(std::count(used.begin(), used.end(), false));
  const std::vector<std::vector<uint32_t>> in_nb = neighbours(in.mesh), peer_nb = neighbours(peer.mesh);
  std::vector<uint32_t> match(n);
  double match_max = 0;
  size_t ties = 0, ambiguous = 0;
  const double tie = 1e-6 * diag;
  for (uint32_t i = 0; i < n; ++i) {
    if (!used[i]) continue;
    const float* p = &in.mesh.positions[size_t(i) * 3];
    std::vector<std::pair<double, uint32_t>> cand;
    // Points outside the cells within `ring` of p's cell are more than ring * cell away, so a
    // candidate that near is the nearest; otherwise widen the search, finally to every vertex.
    for (int ring = 1; ring <= 4; ring *= 2) {
      cand.clear();
      for (int dx = -ring; dx <= ring; ++dx)
        for (int dy = -ring; dy <= ring; ++dy)
          for (int dz = -ring; dz <= ring; ++dz) {
            auto it = grid.find(key(p[0] + dx * cell, p[1] + dy * cell, p[2] + dz * cell));
            if (it == grid.end()) continue;
            for (uint32_t j : it->second)
              cand.push_back({std::hypot(q[j * 3] - p[0], q[j * 3 + 1] - p[1], q[j * 3 + 2] - p[2]), j});
          }
      if (!cand.empty() && std::min_element(cand.begin(), cand.end())->first <= ring * cell) break;
      if (ring == 4) {
        cand.clear();
        for (uint32_t j = 0; j < pn; ++j)
          cand.push_back({std::hypot(q[j * 3] - p[0], q[j * 3 + 1] - p[1], q[j * 3 + 2] - p[2]), j});
      }
    }
    if (cand.empty()) return fail("no peer vertex near input vertex " + std::to_string(i));
    std::sort(cand.begin(), cand.end());
    cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
    size_t k = 1;
    while (k < cand.size() && cand[k].first <= cand[0].first + tie) ++k;
    uint32_t best = cand[0].second;
    if (k > 1) {
      ++ties;
      // Coincident vertices (seams, separate sub-meshes) are told apart by their neighbours:
      // the sum over the input vertex's neighbours of the distance to the nearest neighbour of
      // the candidate, then by normal and texcoord0.
      std::vector<std::pair<double, double>> score(k);
      for (size_t c = 0; c < k; ++c) {
        uint32_t j = cand[c].second;
        double sum = 0;
        for (uint32_t a : in_nb[i]) {
          double nearest = 1e300;
          for (uint32_t b : peer_nb[j])
            nearest = std::min(nearest, std::hypot(q[b * 3] - in.mesh.positions[a * 3], q[b * 3 + 1] - in.mesh.positions[a * 3 + 1],
                                                   q[b * 3 + 2] - in.mesh.positions[a * 3 + 2]));
          sum += std::min(nearest, diag);
        }
        score[c] = {sum, attributeDistance(in.mesh, i, peer.mesh, j)};
      }
      size_t pick = size_t(std::min_element(score.begin(), score.end()) - score.begin());
      best = cand[pick].second;
      // Ambiguous: another candidate scores the same (within the tie distance per neighbour)
      // but carries other deltas.
      for (size_t c = 0; c < k; ++c) {
        if (c == pick || score[c].first > score[pick].first + tie * double(in_nb[i].size() + 1)) continue;
        bool differ = false;
        for (const auto& d : peer_d)
          for (int x = 0; x < 3; ++x) differ = differ || d[size_t(cand[c].second) * 3 + x] != d[size_t(best) * 3 + x];
        if (differ) {
          ++ambiguous;
          break;
        }
      }
    }
    match[i] = best;
    match_max = std::max(match_max, cand[0].first);
  }
  double max_err = 0, sum_sq = 0;
  for (size_t t = 0; t < in_d.size(); ++t)
    for (uint32_t i = 0; i < n; ++i) {
      if (!used[i]) continue;
      const double* pd = &peer_d[t][size_t(match[i]) * 3];
      double e2 = 0;
      for (int r = 0; r < 3; ++r) {
        double v = map[r * 3] * pd[0] + map[r * 3 + 1] * pd[1] + map[r * 3 + 2] * pd[2] - in_d[t][size_t(i) * 3 + r];
        e2 += v * v;
      }
      max_err = std::max(max_err, std::sqrt(e2));
      sum_sq += e2;
    }
  double count = double(in_d.size()) * double(n - unused);
  std::printf("{\"targets\": %zu, \"vertices\": %u, \"peer_vertices\": %u, \"max\": %.9g, \"rms\": %.9g, "
              "\"match_max_distance\": %.9g, \"ties\": %zu, \"ambiguous\": %zu, \"unused\": %zu}\n",
              in_d.size(), uint32_t(n - unused), pn, max_err, count > 0 ? std::sqrt(sum_sq / count) : 0.0, match_max, ties,
              ambiguous, unused);
  return 0;
}

int runMeshoptPart(char** argv) {
  Result<std::vector<uint8_t>> bytes = readInput(argv[2]);
  if (!bytes) return fail(std::string("'") + argv[2] + "': " + bytes.status().message());
  size_t offset = std::strtoull(argv[3], nullptr, 10), length = std::strtoull(argv[4], nullptr, 10);
  size_t count = std::strtoull(argv[5], nullptr, 10), stride = std::strtoull(argv[6], nullptr, 10);
  if (offset + length > bytes->size() || stride == 0) return fail("stream out of range");
  std::vector<unsigned char> raw(count * stride);
  if (meshopt_decodeVertexBuffer(raw.data(), count, stride, bytes->data() + offset, length) != 0)
    return fail("meshopt_decodeVertexBuffer failed (codec version not supported?)");
  std::vector<unsigned char> part;
  std::string ranges = argv[7];
  for (size_t pos = 0; pos < ranges.size();) {
    size_t comma = ranges.find(',', pos);
    std::string r = ranges.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    size_t colon = r.find(':');
    size_t first = std::strtoull(r.substr(0, colon).c_str(), nullptr, 10);
    size_t end = std::strtoull(r.substr(colon + 1).c_str(), nullptr, 10);
    if (colon == std::string::npos || first > end || end > count) return fail("bad range '" + r + "'");
    part.insert(part.end(), raw.begin() + first * stride, raw.begin() + end * stride);
    pos = comma == std::string::npos ? ranges.size() : comma + 1;
  }
  std::printf("{\"stream\": %zu, \"part\": %zu}\n", length, meshoptBytes(part.data(), part.size() / stride, stride));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string cmd = argc > 1 ? argv[1] : "";
  if (cmd == "meshopt" && argc == 3) return runMeshopt(argv[2]);
  if (cmd == "meshopt-part" && argc == 8) return runMeshoptPart(argv);
  if (cmd == "peer-error" && (argc == 16 || (argc == 17 && std::string(argv[16]) == "normal"))) {
    double m[12];
    for (int k = 0; k < 12; ++k) m[k] = std::strtod(argv[4 + k], nullptr);
    return runPeerError(argv[2], argv[3], m, argc == 17 ? Semantic::kNormal : Semantic::kPosition);
  }
  std::fprintf(stderr,
               "usage: rd_bench meshopt Q.mtf\n"
               "       rd_bench peer-error INPUT.glb PEER.glb M00 M01 M02 M03 M10 ... M23 [normal]\n"
               "       rd_bench meshopt-part FILE OFFSET LENGTH COUNT STRIDE FIRST:END[,...]\n");
  return 1;
}
