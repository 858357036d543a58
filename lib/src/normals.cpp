#include "morphpack/normals.h"

#include <cmath>
#include <vector>

namespace morphpack {

size_t recomputeNormals(Mesh& mesh) {
  const uint32_t n = mesh.vertexCount();
  std::vector<double> sum(static_cast<size_t>(n) * 3, 0.0);
  const float* p = mesh.positions.data();
  size_t k = 0;
  for (uint32_t size : mesh.face_sizes) {
    const uint32_t* f = &mesh.face_indices[k];
    k += size;
    double nx = 0, ny = 0, nz = 0;  // Newell's method, in double, in face order
    for (uint32_t i = 0; i < size; ++i) {
      const float* a = p + 3 * static_cast<size_t>(f[i]);
      const float* b = p + 3 * static_cast<size_t>(f[(i + 1) % size]);
      nx += (static_cast<double>(a[1]) - b[1]) * (static_cast<double>(a[2]) + b[2]);
      ny += (static_cast<double>(a[2]) - b[2]) * (static_cast<double>(a[0]) + b[0]);
      nz += (static_cast<double>(a[0]) - b[0]) * (static_cast<double>(a[1]) + b[1]);
    }
    for (uint32_t i = 0; i < size; ++i) {
      double* s = &sum[3 * static_cast<size_t>(f[i])];
      s[0] += nx;
      s[1] += ny;
      s[2] += nz;
    }
  }
  VertexAttribute normals;
  normals.semantic = Semantic::kNormal;
  normals.components = 3;
  normals.values.resize(static_cast<size_t>(n) * 3, 0.0f);
  size_t degenerate = 0;
  for (uint32_t v = 0; v < n; ++v) {
    const double* s = &sum[3 * static_cast<size_t>(v)];
    double len = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    if (!(len > 0) || !std::isfinite(len)) {
      ++degenerate;
      continue;
    }
    for (int c = 0; c < 3; ++c) normals.values[3 * static_cast<size_t>(v) + c] = static_cast<float>(s[c] / len);
  }
  for (VertexAttribute& a : mesh.attributes)
    if (a.semantic == Semantic::kNormal && a.set == 0) {
      a = std::move(normals);
      return degenerate;
    }
  mesh.attributes.push_back(std::move(normals));
  return degenerate;
}

}  // namespace morphpack
