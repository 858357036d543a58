// make_synthetic_rig: writes a deterministic synthetic face-like rig as OBJ files, for the
// pipeline benchmarks (scripts/bench-pipeline.sh).
//
//   make_synthetic_rig VERTICES TARGETS OUTDIR
//
// The base is a mirror-symmetric dome of about VERTICES vertices (quads). Targets come in
// left/right pairs: each is one to three smooth, localized bumps (mirrored in x for the right
// twin) plus float noise of ~1e-6 units on about 10% of the vertices, as sculpting tools leave.
// Same arguments, same bytes.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

struct Rng {  // splitmix64
  uint64_t s;
  uint64_t next() {
    uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return (next() >> 11) * (1.0 / 9007199254740992.0); }
};

void appendFloat(std::string& out, float v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

bool writeFile(const std::string& path, const std::string& a, const std::string& b) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  bool ok = std::fwrite(a.data(), 1, a.size(), f) == a.size() &&
            std::fwrite(b.data(), 1, b.size(), f) == b.size();
  return std::fclose(f) == 0 && ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: make_synthetic_rig VERTICES TARGETS OUTDIR\n");
    return 1;
  }
  long want = std::atol(argv[1]);
  long targets = std::atol(argv[2]);
  std::string dir = argv[3];
  if (want < 16 || targets < 1) {
    std::fprintf(stderr, "make_synthetic_rig: VERTICES must be >= 16 and TARGETS >= 1\n");
    return 1;
  }
  // An even grid width keeps the mirror exact: column i mirrors column w-1-i.
  int w = static_cast<int>(std::sqrt(static_cast<double>(want)));
  w += w & 1;
  int h = static_cast<int>((want + w - 1) / w);
  size_t n = static_cast<size_t>(w) * h;
  std::vector<float> base(3 * n);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      double u = (i + 0.5) / w * 2 - 1;   // -1..1, symmetric
      double v = (j + 0.5) / h * 2 - 1;
      size_t k = static_cast<size_t>(j) * w + i;
      base[3 * k] = static_cast<float>(10 * u);
      base[3 * k + 1] = static_cast<float>(12 * v);
      base[3 * k + 2] = static_cast<float>(8 * std::sqrt(std::fmax(0.0, 2 - u * u - v * v)));
    }
  std::string faces;
  faces.reserve(static_cast<size_t>(w) * h * 32);
  for (int j = 0; j + 1 < h; ++j)
    for (int i = 0; i + 1 < w; ++i) {
      size_t a = static_cast<size_t>(j) * w + i + 1;
      faces += "f " + std::to_string(a) + ' ' + std::to_string(a + 1) + ' ' +
               std::to_string(a + 1 + w) + ' ' + std::to_string(a + w) + '\n';
    }
  auto positionsText = [&](const std::vector<float>& p) {
    std::string s;
    s.reserve(n * 36);
    s += "# morphpack synthetic rig\n";
    for (size_t k = 0; k < n; ++k) {
      s += "v ";
      appendFloat(s, p[3 * k]);
      s += ' ';
      appendFloat(s, p[3 * k + 1]);
      s += ' ';
      appendFloat(s, p[3 * k + 2]);
      s += '\n';
    }
    return s;
  };
  if (!writeFile(dir + "/base.obj", positionsText(base), faces)) {
    std::fprintf(stderr, "make_synthetic_rig: error: '%s/base.obj': cannot write\n", dir.c_str());
    return 2;
  }
  Rng rng{0x6d6f72706870616bull};
  std::vector<float> p(3 * n);
  for (long t = 0; t < targets; t += 2) {
    // One shape, then its mirror twin.
    int bumps = 1 + static_cast<int>(rng.next() % 3);
    struct Bump { double cx, cy, r, amp, dx, dy, dz; } b[3];
    for (int k = 0; k < bumps; ++k) {
      b[k].cx = 1 + 8 * rng.uniform();  // left side (x > 0)
      b[k].cy = -11 + 22 * rng.uniform();
      b[k].r = 0.8 + 2.5 * rng.uniform();
      b[k].amp = 0.05 + 0.6 * rng.uniform();
      b[k].dx = rng.uniform() - 0.5;
      b[k].dy = rng.uniform() - 0.5;
      b[k].dz = 0.5 + rng.uniform();
    }
    for (int side = 0; side < 2 && t + side < targets; ++side) {
      double mirror = side == 0 ? 1 : -1;
      p = base;
      for (size_t k = 0; k < n; ++k) {
        double x = base[3 * k], y = base[3 * k + 1];
        for (int m = 0; m < bumps; ++m) {
          double ddx = x - mirror * b[m].cx, ddy = y - b[m].cy;
          double d2 = (ddx * ddx + ddy * ddy) / (b[m].r * b[m].r);
          if (d2 > 9) continue;
          double f = b[m].amp * std::exp(-d2);
          p[3 * k] += static_cast<float>(f * b[m].dx * mirror);
          p[3 * k + 1] += static_cast<float>(f * b[m].dy);
          p[3 * k + 2] += static_cast<float>(f * b[m].dz);
        }
      }
      for (size_t k = 0; k < n; ++k)
        if (rng.next() % 10 == 0) p[3 * k + rng.next() % 3] += static_cast<float>((rng.uniform() - 0.5) * 2e-6);
      char name[64];
      std::snprintf(name, sizeof name, "/shape%04ld_%c.obj", t / 2, side == 0 ? 'L' : 'R');
      if (!writeFile(dir + name, positionsText(p), faces)) {
        std::fprintf(stderr, "make_synthetic_rig: error: '%s%s': cannot write\n", dir.c_str(), name);
        return 2;
      }
    }
  }
  return 0;
}
