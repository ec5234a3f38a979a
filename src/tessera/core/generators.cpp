// Procedural meshes with known topology: subdivided icosahedron, torus, voxel-plate genus-g surface, grid, quad
// cube and its Catmull-Clark refinement (Catmull & Clark 1978), non-manifold fixtures and random soup.
// Vertices are welded through integer keys (never by float comparison), so counts are exact.
#include "tessera/core/generators.h"

#include <cmath>
#include <numbers>
#include <unordered_map>
#include <vector>

namespace tessera::gen {
namespace {

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | b;
}

std::uint64_t splitmix64(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

Vec3f normalized(Vec3d v, float radius) {
  const double n = norm(v);
  return Vec3f(v * (radius / n));
}

}  // namespace

Mesh icosphere(int level, float radius) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3d> pos = {{-1, t, 0}, {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                            {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : pos) p = p / norm(p);
  std::vector<std::uint32_t> tris = {0, 11, 5, 0, 5,  1, 0, 1, 7, 0, 7,  10, 0, 10, 11, 1, 5, 9, 5, 11,
                                     4, 11, 10, 2, 10, 7, 6, 7, 1, 8, 3,  9,  4, 3,  4,  2, 3, 2, 6, 3,
                                     6, 8,  3, 8, 9,  4, 9, 5, 2, 4, 11, 6,  2, 10, 8,  6, 7, 9, 8, 1};
  for (int l = 0; l < level; ++l) {
    std::unordered_map<std::uint64_t, std::uint32_t> mid;
    mid.reserve(tris.size());
    std::vector<std::uint32_t> next;
    next.reserve(tris.size() * 4);
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      auto [it, inserted] = mid.try_emplace(edge_key(a, b), static_cast<std::uint32_t>(pos.size()));
      if (inserted) {
        Vec3d m = (pos[a] + pos[b]) * 0.5;
        pos.push_back(m / norm(m));
      }
      return it->second;
    };
    for (std::size_t i = 0; i < tris.size(); i += 3) {
      const std::uint32_t a = tris[i], b = tris[i + 1], c = tris[i + 2];
      const std::uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      next.insert(next.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
    }
    tris.swap(next);
  }
  Mesh m;
  m.reserve_vertices(pos.size());
  m.reserve_faces(tris.size() / 3, tris.size());
  for (const auto& p : pos) m.add_vertex(normalized(p, radius));
  for (std::size_t i = 0; i < tris.size(); i += 3) m.add_triangle(tris[i], tris[i + 1], tris[i + 2]);
  return m;
}

Mesh torus(int nu, int nv, float R, float r) {
  Mesh m;
  const double two_pi = 2.0 * std::numbers::pi;
  for (int i = 0; i < nu; ++i) {
    const double u = two_pi * i / nu;
    for (int j = 0; j < nv; ++j) {
      const double v = two_pi * j / nv;
      m.add_vertex(Vec3f(Vec3d((R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u),
                               r * std::sin(v))));
    }
  }
  auto id = [&](int i, int j) { return static_cast<std::uint32_t>(((i % nu) * nv) + (j % nv)); };
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      m.add_triangle(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      m.add_triangle(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  }
  return m;
}

Mesh genus_surface(int g, int resolution) {
  // Boundary of a one-voxel-thick plate of (2g+1) x 3 voxels with g single-voxel holes at (2i+1, 1).
  // Every voxel face on the boundary is split into resolution^2 quads, each into two triangles.
  if (g < 0) g = 0;
  if (resolution < 1) resolution = 1;
  const int nx = 2 * g + 1, ny = 3, nz = 1;
  auto solid = [&](int x, int y, int z) {
    if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz) return false;
    return !(y == 1 && (x % 2) == 1);
  };
  const int res = resolution;
  Mesh m;
  std::unordered_map<std::uint64_t, std::uint32_t> vid;
  auto vertex = [&](int X, int Y, int Z) {  // lattice coordinates in units of 1/res
    const std::uint64_t key = (static_cast<std::uint64_t>(X) << 42) | (static_cast<std::uint64_t>(Y) << 21) |
                              static_cast<std::uint64_t>(Z);
    auto [it, inserted] = vid.try_emplace(key, static_cast<std::uint32_t>(m.num_vertices()));
    if (inserted) m.add_vertex(Vec3f(float(X) / float(res), float(Y) / float(res), float(Z) / float(res)));
    return it->second;
  };
  // For each axis-aligned direction: the face of voxel (x,y,z) towards d is emitted when the neighbour is empty.
  for (int x = 0; x < nx; ++x)
    for (int y = 0; y < ny; ++y)
      for (int z = 0; z < nz; ++z) {
        if (!solid(x, y, z)) continue;
        for (int axis = 0; axis < 3; ++axis)
          for (int sgn = -1; sgn <= 1; sgn += 2) {
            int n[3] = {x, y, z};
            n[axis] += sgn;
            if (solid(n[0], n[1], n[2])) continue;
            const int u = (axis + 1) % 3, w = (axis + 2) % 3;
            int base[3] = {x * res, y * res, z * res};
            if (sgn > 0) base[axis] += res;
            for (int a = 0; a < res; ++a)
              for (int b = 0; b < res; ++b) {
                std::uint32_t q[4];
                const int du[4] = {a, a + 1, a + 1, a}, dw[4] = {b, b, b + 1, b + 1};
                for (int k = 0; k < 4; ++k) {
                  int p[3] = {base[0], base[1], base[2]};
                  p[u] += du[k];
                  p[w] += dw[k];
                  q[k] = vertex(p[0], p[1], p[2]);
                }
                // (u, w, axis) is a right-handed frame, so q is CCW seen from +axis.
                if (sgn > 0) {
                  m.add_triangle(q[0], q[1], q[2]);
                  m.add_triangle(q[0], q[2], q[3]);
                } else {
                  m.add_triangle(q[0], q[2], q[1]);
                  m.add_triangle(q[0], q[3], q[2]);
                }
              }
          }
      }
  return m;
}

Mesh grid(int nx, int ny, float spacing) {
  Mesh m;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) m.add_vertex({float(i) * spacing, float(j) * spacing, 0.0f});
  auto id = [&](int i, int j) { return static_cast<std::uint32_t>(j * nx + i); };
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      m.add_triangle(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      m.add_triangle(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  return m;
}

Mesh cube_quads() {
  Mesh m;
  for (int i = 0; i < 8; ++i) m.add_vertex({float(i & 1), float((i >> 1) & 1), float((i >> 2) & 1)});
  const std::uint32_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                     {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    const VertexId f[4] = {VertexId(q[0]), VertexId(q[1]), VertexId(q[2]), VertexId(q[3])};
    m.add_face(f);
  }
  return m;
}

Mesh catmull_clark_cube(int levels) {
  Mesh m = cube_quads();
  for (int l = 0; l < levels; ++l) {
    const std::size_t nv = m.num_vertices(), nf = m.num_faces();
    std::vector<Vec3d> P(nv);
    for (std::size_t i = 0; i < nv; ++i) P[i] = Vec3d(m.positions()[i]);
    // Face points.
    std::vector<Vec3d> fp(nf);
    for (std::size_t f = 0; f < nf; ++f) {
      Vec3d s;
      auto fv = m.face(FaceId(static_cast<std::uint32_t>(f)));
      for (VertexId v : fv) s += P[v.value];
      fp[f] = s / double(fv.size());
    }
    // Edges: index, adjacent faces (closed mesh: exactly two).
    std::unordered_map<std::uint64_t, std::uint32_t> eid;
    std::vector<std::array<std::uint32_t, 4>> edges;  // a, b, f0, f1
    for (std::size_t f = 0; f < nf; ++f) {
      auto fv = m.face(FaceId(static_cast<std::uint32_t>(f)));
      for (std::size_t k = 0; k < fv.size(); ++k) {
        const std::uint32_t a = fv[k].value, b = fv[(k + 1) % fv.size()].value;
        auto [it, inserted] = eid.try_emplace(edge_key(a, b), static_cast<std::uint32_t>(edges.size()));
        if (inserted) edges.push_back({a, b, std::uint32_t(f), std::uint32_t(f)});
        else edges[it->second][3] = std::uint32_t(f);
      }
    }
    std::vector<Vec3d> ep(edges.size());
    std::vector<Vec3d> fsum(nv), esum(nv);
    std::vector<int> valence(nv, 0), fcount(nv, 0);
    for (std::size_t e = 0; e < edges.size(); ++e) {
      const auto& E = edges[e];
      ep[e] = (P[E[0]] + P[E[1]] + fp[E[2]] + fp[E[3]]) * 0.25;
      for (int k = 0; k < 2; ++k) {
        esum[E[k]] += (P[E[0]] + P[E[1]]) * 0.5;
        valence[E[k]]++;
      }
    }
    for (std::size_t f = 0; f < nf; ++f)
      for (VertexId v : m.face(FaceId(static_cast<std::uint32_t>(f)))) {
        fsum[v.value] += fp[f];
        fcount[v.value]++;
      }
    Mesh out;
    for (std::size_t i = 0; i < nv; ++i) {
      const double n = valence[i];
      const Vec3d F = fsum[i] / double(fcount[i]), R = esum[i] / n;
      out.add_vertex(Vec3f((F + R * 2.0 + P[i] * (n - 3.0)) / n));
    }
    const auto ebase = static_cast<std::uint32_t>(nv);
    for (const auto& p : ep) out.add_vertex(Vec3f(p));
    const auto fbase = static_cast<std::uint32_t>(nv + ep.size());
    for (const auto& p : fp) out.add_vertex(Vec3f(p));
    for (std::size_t f = 0; f < nf; ++f) {
      auto fv = m.face(FaceId(static_cast<std::uint32_t>(f)));
      const std::size_t d = fv.size();
      for (std::size_t k = 0; k < d; ++k) {
        const std::uint32_t prev = fv[(k + d - 1) % d].value, cur = fv[k].value, next = fv[(k + 1) % d].value;
        const VertexId q[4] = {VertexId(cur), VertexId(ebase + eid[edge_key(cur, next)]),
                               VertexId(fbase + static_cast<std::uint32_t>(f)),
                               VertexId(ebase + eid[edge_key(prev, cur)])};
        out.add_face(q);
      }
    }
    m = std::move(out);
  }
  return m;
}

Mesh two_parts_one_vertex() {
  Mesh m;
  m.add_vertex({0, 0, 0});  // shared apex
  m.add_vertex({1, 0, 0});
  m.add_vertex({0, 1, 0});
  m.add_vertex({0, 0, 1});
  m.add_vertex({-1, 0, 0});
  m.add_vertex({0, -1, 0});
  m.add_vertex({0, 0, -1});
  // Tetrahedron (0,1,2,3) and tetrahedron (0,4,5,6), outward orientation.
  m.add_triangle(0, 2, 1);
  m.add_triangle(0, 1, 3);
  m.add_triangle(0, 3, 2);
  m.add_triangle(1, 2, 3);
  m.add_triangle(0, 5, 4);
  m.add_triangle(0, 4, 6);
  m.add_triangle(0, 6, 5);
  m.add_triangle(4, 5, 6);
  return m;
}

Mesh fin() {
  Mesh m;
  m.add_vertex({0, 0, 0});
  m.add_vertex({1, 0, 0});
  m.add_vertex({0.5f, 1, 0});
  m.add_vertex({0.5f, -1, 0});
  m.add_vertex({0.5f, 0, 1});
  m.add_triangle(0, 1, 2);
  m.add_triangle(1, 0, 3);
  m.add_triangle(0, 1, 4);
  return m;
}

Mesh triangle_soup(std::uint32_t n, std::uint64_t seed) {
  Mesh m;
  m.reserve_vertices(3ull * n);
  m.reserve_faces(n, 3ull * n);
  std::uint64_t s = seed;
  auto unit = [&] { return float(double(splitmix64(s) >> 11) * (1.0 / 9007199254740992.0)); };
  for (std::uint32_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) m.add_vertex({unit(), unit(), unit()});
    m.add_triangle(3 * i, 3 * i + 1, 3 * i + 2);
  }
  return m;
}

}  // namespace tessera::gen
