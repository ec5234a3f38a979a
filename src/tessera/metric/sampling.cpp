// Metro-style surface sampling: vertices, edges, similar-triangle face subdivision.
//
// Follows the sampling of Metro (Cignoni, Rocchini, Scopigno, "Metro: measuring error on simplified surfaces",
// CGF 1998) and vcglib's SurfaceSampling: all vertices, then samples spaced evenly along each unique edge in
// proportion to its length (the remainder carried to the next edge, like vcglib's EdgeUniform), then samples
// inside the faces in proportion to area. Departures: Metro's similar-triangles face sampling places a fixed
// lattice per face, so the total depends on rounding; here each triangle gets an exact area-proportional count k
// (carry of the fractional part), is cut into m^2 similar cells with m = ceil(sqrt(k)), and k distinct cells
// chosen by a seeded partial Fisher-Yates shuffle each receive one uniform random point. That keeps Metro's
// stratification while hitting N exactly, and makes the result a deterministic function of (mesh, N, seed).
// Randomness is a per-triangle SplitMix64 stream keyed by (seed, triangle), independent of threads.
#include "tessera/metric/sampling.h"

#include <algorithm>
#include <cmath>

namespace tessera::metric {

namespace {

struct SplitMix {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  std::uint64_t below(std::uint64_t n) { return next() % n; }
};

// Triangle (a, b, c) split into m^2 similar cells on the lattice a + ab*i/m + ac*j/m. Cell index -> corners.
void cell_corners(std::uint32_t cell, std::uint32_t m, std::uint32_t& i0, std::uint32_t& j0, bool& up) {
  // Row j has 2*(m-j)-1 cells: alternately up (i, j) and down triangles.
  std::uint32_t j = 0;
  while (cell >= 2 * (m - j) - 1) {
    cell -= 2 * (m - j) - 1;
    ++j;
  }
  j0 = j;
  i0 = cell / 2;
  up = (cell % 2) == 0;
}

}  // namespace

std::uint64_t default_sample_count(const Mesh& mesh) {
  return mesh.num_faces() > 0 ? 10ull * mesh.num_faces() : mesh.num_vertices();
}

SampleSet sample_surface(const Mesh& mesh, const SampleOptions& options) {
  SampleSet out;
  const auto pos = mesh.positions();
  const std::uint64_t nv = pos.size();
  std::uint64_t target = options.samples == 0 ? default_sample_count(mesh) : options.samples;
  if (mesh.num_faces() == 0) target = nv;
  target = std::max(target, nv);
  const std::uint64_t rest = target - nv;
  const double share = std::clamp(options.edge_share, 0.0, 1.0);
  const auto n_edge = static_cast<std::uint64_t>(std::llround(static_cast<double>(rest) * share));
  const std::uint64_t n_face = rest - n_edge;
  out.points.reserve(target);
  for (const Vec3f& p : pos) out.points.push_back(Vec3d(p));
  out.vertex_samples = nv;

  // --- edges: unique undirected polygon sides ---
  if (n_edge > 0) {
    std::vector<std::uint64_t> keys;
    keys.reserve(mesh.num_corners());
    for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
      const auto vs = mesh.face(FaceId(static_cast<std::uint32_t>(f)));
      for (std::size_t k = 0; k < vs.size(); ++k) {
        std::uint32_t u = vs[k].value, w = vs[(k + 1) % vs.size()].value;
        if (u == w) continue;
        if (u > w) std::swap(u, w);
        keys.push_back((static_cast<std::uint64_t>(u) << 32) | w);
      }
    }
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    double total = 0;
    for (std::uint64_t k : keys) total += norm(Vec3d(pos[k >> 32]) - Vec3d(pos[k & 0xffffffffu]));
    if (total > 0) {
      const double per_length = static_cast<double>(n_edge) / total;
      double carry = 0;
      std::uint64_t placed = 0;
      for (std::size_t e = 0; e < keys.size() && placed < n_edge; ++e) {
        const Vec3d a(pos[keys[e] >> 32]), b(pos[keys[e] & 0xffffffffu]);
        const double want = norm(b - a) * per_length + carry;
        auto k = static_cast<std::uint64_t>(std::floor(want));
        if (e + 1 == keys.size()) k = n_edge - placed;  // absorb rounding on the last edge
        k = std::min(k, n_edge - placed);
        carry = want - static_cast<double>(k);
        for (std::uint64_t i = 1; i <= k; ++i) {
          const double t = static_cast<double>(i) / static_cast<double>(k + 1);
          out.points.push_back(a + (b - a) * t);
        }
        placed += k;
      }
      out.edge_samples = placed;
    }
  }

  // --- faces: fan triangles, area-proportional stratified samples ---
  if (n_face > 0) {
    double total = 0;
    for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
      const auto vs = mesh.face(FaceId(static_cast<std::uint32_t>(f)));
      const Vec3d a(pos[vs[0].value]);
      for (std::size_t k = 1; k + 1 < vs.size(); ++k)
        total += norm(cross(Vec3d(pos[vs[k].value]) - a, Vec3d(pos[vs[k + 1].value]) - a));
    }
    if (total > 0) {
      const double per_area = static_cast<double>(n_face) / total;
      double carry = 0;
      std::uint64_t placed = 0;
      std::uint64_t tri_index = 0;
      std::vector<std::uint32_t> cells;
      const std::size_t nf = mesh.num_faces();
      for (std::size_t f = 0; f < nf; ++f) {
        const auto vs = mesh.face(FaceId(static_cast<std::uint32_t>(f)));
        const Vec3d a(pos[vs[0].value]);
        for (std::size_t s = 1; s + 1 < vs.size(); ++s, ++tri_index) {
          const Vec3d ab = Vec3d(pos[vs[s].value]) - a, ac = Vec3d(pos[vs[s + 1].value]) - a;
          const double want = norm(cross(ab, ac)) * per_area + carry;
          auto k = static_cast<std::uint64_t>(std::floor(want));
          const bool last = (f + 1 == nf) && (s + 2 == vs.size());
          if (last) k = n_face - placed;
          k = std::min(k, n_face - placed);
          carry = want - static_cast<double>(k);
          if (k == 0) continue;
          SplitMix rng{options.seed * 0x9e3779b97f4a7c15ull ^ (tri_index + 1) * 0xd1b54a32d192ed03ull};
          auto m = static_cast<std::uint32_t>(std::ceil(std::sqrt(static_cast<double>(k))));
          while (static_cast<std::uint64_t>(m) * m < k) ++m;
          const std::uint32_t ncell = m * m;
          cells.resize(ncell);
          for (std::uint32_t c = 0; c < ncell; ++c) cells[c] = c;
          const double inv = 1.0 / m;
          for (std::uint64_t i = 0; i < k; ++i) {
            const std::uint64_t r = i + rng.below(ncell - i);
            std::swap(cells[i], cells[r]);
            std::uint32_t ci, cj;
            bool up;
            cell_corners(cells[i], m, ci, cj, up);
            // Cell corners in lattice coordinates (i, j) -> a + ab*i/m + ac*j/m.
            double p0i, p0j, p1i, p1j, p2i, p2j;
            if (up) {
              p0i = ci, p0j = cj, p1i = ci + 1.0, p1j = cj, p2i = ci, p2j = cj + 1.0;
            } else {
              p0i = ci + 1.0, p0j = cj + 1.0, p1i = ci, p1j = cj + 1.0, p2i = ci + 1.0, p2j = cj;
            }
            double u = rng.uniform(), v = rng.uniform();
            if (u + v > 1) u = 1 - u, v = 1 - v;
            const double li = (p0i + (p1i - p0i) * u + (p2i - p0i) * v) * inv;
            const double lj = (p0j + (p1j - p0j) * u + (p2j - p0j) * v) * inv;
            out.points.push_back(a + ab * li + ac * lj);
          }
          placed += k;
        }
      }
      out.face_samples = placed;
    }
  }
  return out;
}

}  // namespace tessera::metric
