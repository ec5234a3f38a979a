// Topology analysis and corner table: exact counts on generated meshes, and agreement with an independent
// (map-based) count on the real dev corpus.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "tessera/codec/edgebreaker/closed_mesh.h"
#include "tessera/core/corner_table.h"
#include "tessera/core/edge_index.h"
#include "tessera/core/generators.h"
#include "tessera/core/topology.h"
#include "tessera/io/mesh_io.h"
#include "naive_topology.h"

using namespace tessera;
using tessera::testing::naive;

namespace {

TopologyReport analyze(const Mesh& m) {
  auto r = analyze_topology(m);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? *r : TopologyReport{};
}

Mesh moebius(int n) {
  Mesh m;
  const double pi = 3.14159265358979323846;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * pi * i / n;
    for (int s = -1; s <= 1; s += 2) {
      const double w = 0.3 * s;
      m.add_vertex(Vec3f(Vec3d((1 + w * std::cos(t / 2)) * std::cos(t), (1 + w * std::cos(t / 2)) * std::sin(t),
                               w * std::sin(t / 2))));
    }
  }
  for (int i = 0; i < n; ++i) {
    std::uint32_t a = 2 * i, b = 2 * i + 1, c = 2 * ((i + 1) % n), d = 2 * ((i + 1) % n) + 1;
    if (i == n - 1) std::swap(c, d);  // the half twist
    m.add_triangle(a, c, d);
    m.add_triangle(a, d, b);
  }
  return m;
}

}  // namespace

TEST(Topology, Icosphere) {
  for (int level = 0; level <= 3; ++level) {
    const Mesh m = gen::icosphere(level);
    const auto r = analyze(m);
    const std::uint64_t f = 20ull << (2 * level);
    EXPECT_EQ(r.vertices, f / 2 + 2);
    EXPECT_EQ(r.faces, f);
    EXPECT_EQ(r.edges, 3 * f / 2);
    EXPECT_EQ(r.boundary_edges, 0u);
    EXPECT_EQ(r.boundary_loops, 0u);
    EXPECT_EQ(r.components, 1u);
    EXPECT_EQ(r.euler, 2);
    EXPECT_EQ(r.genus, 0);
    EXPECT_TRUE(r.orientable);
    EXPECT_EQ(r.inconsistent_edges, 0u);
    EXPECT_EQ(r.nonmanifold_edges, 0u);
    EXPECT_EQ(r.nonmanifold_vertices, 0u);
    EXPECT_EQ(r.degenerate_faces, 0u);
    EXPECT_EQ(r.duplicate_faces, 0u);
    EXPECT_EQ(r.valences.at(5), 12u);
    if (level > 0) {
      EXPECT_EQ(r.valences.at(6), r.vertices - 12);
      const double p5 = 12.0 / double(r.vertices), p6 = 1.0 - p5;
      EXPECT_NEAR(r.valence_entropy, -(p5 * std::log2(p5) + p6 * std::log2(p6)), 1e-12);
    } else {
      EXPECT_EQ(r.valence_entropy, 0.0);
    }
  }
}

TEST(Topology, TorusAndGenus) {
  const auto t = analyze(gen::torus(8, 6));
  EXPECT_EQ(t.vertices, 48u);
  EXPECT_EQ(t.faces, 96u);
  EXPECT_EQ(t.edges, 144u);
  EXPECT_EQ(t.euler, 0);
  EXPECT_EQ(t.genus, 1);
  for (int g = 0; g <= 4; ++g) {
    for (int res : {1, 3}) {
      const auto r = analyze(gen::genus_surface(g, res));
      EXPECT_EQ(r.euler, 2 - 2 * g) << "g=" << g << " res=" << res;
      EXPECT_EQ(r.genus, g);
      EXPECT_EQ(r.components, 1u);
      EXPECT_EQ(r.boundary_edges, 0u);
      EXPECT_EQ(r.nonmanifold_edges, 0u);
      EXPECT_EQ(r.nonmanifold_vertices, 0u);
      EXPECT_EQ(r.inconsistent_edges, 0u);
      EXPECT_TRUE(r.orientable);
    }
  }
}

TEST(Topology, GridWithBoundary) {
  const auto r = analyze(gen::grid(4, 3));
  EXPECT_EQ(r.vertices, 12u);
  EXPECT_EQ(r.faces, 12u);
  EXPECT_EQ(r.edges, 23u);
  EXPECT_EQ(r.boundary_edges, 10u);
  EXPECT_EQ(r.boundary_loops, 1u);
  EXPECT_EQ(r.euler, 1);
  EXPECT_EQ(r.genus, 0);
}

TEST(Topology, QuadsKeptAsPolygons) {
  const auto c = analyze(gen::cube_quads());
  EXPECT_EQ(c.vertices, 8u);
  EXPECT_EQ(c.faces, 6u);
  EXPECT_EQ(c.edges, 12u);
  EXPECT_EQ(c.face_degrees.size(), 1u);
  EXPECT_EQ(c.face_degrees.at(4), 6u);
  EXPECT_EQ(c.euler, 2);
  EXPECT_EQ(c.genus, 0);
  EXPECT_TRUE(c.orientable);
  EXPECT_EQ(c.inconsistent_edges, 0u);
  for (int l = 1; l <= 3; ++l) {
    const auto r = analyze(gen::catmull_clark_cube(l));
    const std::uint64_t f = 6ull << (2 * l);
    EXPECT_EQ(r.faces, f);
    EXPECT_EQ(r.vertices, f + 2);
    EXPECT_EQ(r.edges, 2 * f);
    EXPECT_EQ(r.face_degrees.at(4), f);
    EXPECT_EQ(r.euler, 2);
    EXPECT_EQ(r.inconsistent_edges, 0u);
    EXPECT_EQ(r.valences.at(3), 8u);
  }
}

TEST(Topology, NonManifold) {
  const auto two = analyze(gen::two_parts_one_vertex());
  EXPECT_EQ(two.vertices, 7u);
  EXPECT_EQ(two.faces, 8u);
  EXPECT_EQ(two.edges, 12u);
  EXPECT_EQ(two.components, 2u);
  EXPECT_EQ(two.nonmanifold_vertices, 1u);
  EXPECT_EQ(two.nonmanifold_edges, 0u);
  EXPECT_EQ(two.euler, 3);
  EXPECT_EQ(two.genus, 0);
  ASSERT_EQ(two.component_info.size(), 2u);
  EXPECT_EQ(two.component_info[0].euler, 2);
  EXPECT_EQ(two.component_info[0].genus, 0);

  const auto fin = analyze(gen::fin());
  EXPECT_EQ(fin.vertices, 5u);
  EXPECT_EQ(fin.faces, 3u);
  EXPECT_EQ(fin.edges, 7u);
  EXPECT_EQ(fin.nonmanifold_edges, 1u);
  EXPECT_EQ(fin.nonmanifold_vertices, 2u);
  EXPECT_EQ(fin.boundary_edges, 6u);
  EXPECT_EQ(fin.components, 1u);
  EXPECT_EQ(fin.euler, 1);
  ASSERT_EQ(fin.component_info.size(), 1u);
  EXPECT_FALSE(fin.component_info[0].manifold);
  EXPECT_EQ(fin.component_info[0].genus, -1);
}

TEST(Topology, SoupDegenerateDuplicate) {
  const auto s = analyze(gen::triangle_soup(10));
  EXPECT_EQ(s.vertices, 30u);
  EXPECT_EQ(s.edges, 30u);
  EXPECT_EQ(s.components, 10u);
  EXPECT_EQ(s.boundary_loops, 10u);
  EXPECT_EQ(s.euler, 10);

  Mesh m = gen::grid(3, 3);
  m.add_vertex({5, 5, 5});                // unreferenced
  m.add_triangle(0, 0, 1);                // repeated index
  m.add_triangle(0, 1, 2);                // collinear: zero area
  m.add_triangle(4, 0, 1);                // same vertex set as face (0,1,4), opposite orientation
  const auto r = analyze(m);
  EXPECT_EQ(r.vertices, 10u);
  EXPECT_EQ(r.used_vertices, 9u);
  EXPECT_EQ(r.degenerate_faces, 2u);
  EXPECT_EQ(r.duplicate_faces, 1u);
}

TEST(Topology, Orientation) {
  const auto mb = analyze(moebius(12));
  EXPECT_FALSE(mb.orientable);
  EXPECT_EQ(mb.boundary_loops, 1u);
  EXPECT_EQ(mb.euler, 0);

  // Flip one interior triangle of a grid: still orientable, three inconsistently oriented edges.
  const Mesh g = gen::grid(5, 5);
  Mesh m;
  for (auto p : g.positions()) m.add_vertex(p);
  for (std::uint32_t f = 0; f < g.num_faces(); ++f) {
    auto t = g.triangle(FaceId(f));
    if (f == 10) std::swap(t[1], t[2]);
    m.add_triangle(t[0], t[1], t[2]);
  }
  const auto r = analyze(m);
  EXPECT_TRUE(r.orientable);
  EXPECT_EQ(r.inconsistent_edges, 3u);
}

TEST(Topology, StorageCostMatchesSeedFormulas) {
  // Seed 000 slide 31: n = 2^16 vertices, 2n triangles -> 578n, 150n, 252n bits (3 refs per triangle).
  const std::uint64_t n = 1ull << 16;
  const StorageCost s = storage_cost(n, 2 * n, 6 * n);
  EXPECT_EQ(s.triangle_list, 18 * n * 32);
  EXPECT_EQ(s.indexed, 6 * n * 16 + 3 * n * 32);
  EXPECT_EQ(s.indexed_adjacency, 6 * n * 16 + 6 * n * 17 + 3 * n * 32);
}

TEST(CornerTable, ClosedManifold) {
  const Mesh m = gen::icosphere(3);
  auto ct = CornerTable::build(m);
  ASSERT_TRUE(ct.ok());
  for (std::uint32_t c = 0; c < ct->num_corners(); ++c) {
    const CornerId cc(c), o = ct->opposite(cc);
    ASSERT_TRUE(o.valid());
    EXPECT_EQ(ct->opposite(o), cc);
    EXPECT_EQ(ct->vertex(CornerTable::next(cc)), ct->vertex(CornerTable::prev(o)));
    EXPECT_EQ(ct->vertex(CornerTable::prev(cc)), ct->vertex(CornerTable::next(o)));
    EXPECT_EQ(ct->edge_multiplicity(cc), 2u);
  }
  std::size_t total = 0;
  for (std::uint32_t v = 0; v < ct->num_vertices(); ++v) {
    for (CornerId c : ct->vertex_corners(VertexId(v))) EXPECT_EQ(ct->vertex(c).value, v);
    total += ct->vertex_corners(VertexId(v)).size();
  }
  EXPECT_EQ(total, ct->num_corners());
}

TEST(CornerTable, BoundaryAndNonManifold) {
  const Mesh g = gen::grid(4, 3);
  auto ct = CornerTable::build(g);
  ASSERT_TRUE(ct.ok());
  int invalid = 0;
  for (std::uint32_t c = 0; c < ct->num_corners(); ++c) invalid += !ct->opposite(CornerId(c)).valid();
  EXPECT_EQ(invalid, 10);

  auto fin = CornerTable::build(gen::fin());
  ASSERT_TRUE(fin.ok());
  int mult3 = 0;
  for (std::uint32_t c = 0; c < fin->num_corners(); ++c) {
    if (fin->edge_multiplicity(CornerId(c)) == 3) {
      ++mult3;
      EXPECT_FALSE(fin->opposite(CornerId(c)).valid());
    }
  }
  EXPECT_EQ(mult3, 3);
  EXPECT_EQ(fin->vertex_corners(VertexId(0)).size(), 3u);

  EXPECT_FALSE(CornerTable::build(gen::cube_quads()).ok());
}

TEST(Topology, CorpusMatchesIndependentCount) {
  const std::filesystem::path dir = TESSERA_DATA_DIR;
  int checked = 0;
  for (const char* name : {"bunny00", "fandisk", "mannequin-devil", "elephant-with-holes", "bones", "cheese",
                           "knot1", "horizons", "mushroom", "cow", "camel"}) {
    const auto path = dir / (std::string(name) + ".off");
    if (!std::filesystem::exists(path)) continue;
    auto m = read_mesh(path.string());
    ASSERT_TRUE(m.ok()) << m.error().message;
    const auto r = analyze(*m);
    const auto n = naive(*m);
    EXPECT_EQ(r.edges, n.edges) << name;
    EXPECT_EQ(r.boundary_edges, n.boundary) << name;
    EXPECT_EQ(r.nonmanifold_edges, n.nonmanifold) << name;
    EXPECT_EQ(r.components, n.components) << name;
    EXPECT_EQ(r.euler, n.euler) << name;
    EXPECT_EQ(r.face_degrees, n.degrees) << name;
    EXPECT_NEAR(r.valence_entropy, n.valence_entropy, 1e-9) << name;
    ++checked;
  }
  if (checked == 0) GTEST_SKIP() << "dev corpus not extracted (install libcgal-demo)";
}

// build_closed_mesh against an independent reference: edges grouped in a std::map, a pair of opposite half-edges
// glued, fans by a union-find over corners (c with twin(prev(c))), split ids in order of their smallest corner.
// Then the closing fans: twins an involution reversing the edge, one dummy vertex per dummy face.
namespace {

Mesh flipped_face_sphere() {
  Mesh m = gen::icosphere(2);
  Mesh out;
  for (std::size_t v = 0; v < m.num_vertices(); ++v)
    out.add_vertex(m.position(VertexId(static_cast<std::uint32_t>(v))));
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    const auto t = m.triangle(FaceId(static_cast<std::uint32_t>(f)));
    if (f == 7)
      out.add_triangle(t[0].value, t[2].value, t[1].value);
    else
      out.add_triangle(t[0].value, t[1].value, t[2].value);
  }
  out.add_triangle(0, 1, 2);  // a degenerate-free extra face over possibly shared edges
  out.add_triangle(3, 3, 4);  // degenerate
  out.add_vertex(Vec3f(5, 5, 5));  // isolated
  return out;
}

void expect_closed_mesh_matches_reference(const Mesh& mesh, const std::string& name) {
  const codec::eb::ClosedMesh cm = codec::eb::build_closed_mesh(mesh);
  // Reference: the non-degenerate faces' corners.
  std::vector<std::uint32_t> cv;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const auto t = mesh.triangle(FaceId(static_cast<std::uint32_t>(f)));
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) continue;
    for (int k = 0; k < 3; ++k) cv.push_back(t[k].value);
  }
  const std::uint32_t nc = static_cast<std::uint32_t>(cv.size());
  ASSERT_EQ(cm.num_real_faces, nc / 3) << name;
  auto nxt = [](std::uint32_t c) { return c % 3 == 2 ? c - 2 : c + 1; };
  auto prv = [](std::uint32_t c) { return c % 3 == 0 ? c + 2 : c - 1; };
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::uint32_t>> edges;
  for (std::uint32_t c = 0; c < nc; ++c)
    edges[{std::min(cv[c], cv[nxt(c)]), std::max(cv[c], cv[nxt(c)])}].push_back(c);
  std::vector<std::uint32_t> twin(nc, codec::eb::kNone);
  for (const auto& [e, cs] : edges)
    if (cs.size() == 2 && cv[cs[0]] != cv[cs[1]]) twin[cs[0]] = cs[1], twin[cs[1]] = cs[0];
  std::vector<std::uint32_t> parent(nc);
  for (std::uint32_t c = 0; c < nc; ++c) parent[c] = c;
  auto root = [&](std::uint32_t x) {
    while (parent[x] != x) x = parent[x];
    return x;
  };
  for (std::uint32_t c = 0; c < nc; ++c)
    if (twin[prv(c)] != codec::eb::kNone) {
      const std::uint32_t a = root(c), b = root(twin[prv(c)]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  std::map<std::uint32_t, std::uint32_t> id_of_root;  // smallest corner -> split id, ascending
  std::vector<std::uint32_t> ref_vertex(nc), ref_original;
  for (std::uint32_t c = 0; c < nc; ++c) {
    const std::uint32_t r = root(c);
    if (!id_of_root.count(r)) {
      id_of_root[r] = static_cast<std::uint32_t>(ref_original.size());
      ref_original.push_back(cv[r]);
    }
    ref_vertex[c] = id_of_root[r];
  }
  ASSERT_EQ(cm.num_split, ref_original.size()) << name;
  EXPECT_EQ(cm.original, ref_original) << name;
  ASSERT_GE(cm.corner_vertex.size(), nc) << name;
  EXPECT_TRUE(std::equal(ref_vertex.begin(), ref_vertex.end(), cm.corner_vertex.begin())) << name;
  for (std::uint32_t c = 0; c < nc; ++c)
    if (twin[c] != codec::eb::kNone) {
      EXPECT_EQ(cm.twin[c], twin[c]) << name << " corner " << c;
    }
  // Closed: every corner has a twin, twins reverse the edge, dummy faces have exactly one dummy vertex.
  const std::uint32_t n = static_cast<std::uint32_t>(cm.corner_vertex.size());
  ASSERT_EQ(cm.twin.size(), n) << name;
  std::uint32_t bad = 0;
  for (std::uint32_t c = 0; c < n; ++c) {
    const std::uint32_t t = cm.twin[c];
    if (t >= n || cm.twin[t] != c || cm.corner_vertex[t] != cm.corner_vertex[nxt(c)] ||
        cm.corner_vertex[nxt(t)] != cm.corner_vertex[c])
      ++bad;
  }
  EXPECT_EQ(bad, 0u) << name;
  for (std::uint32_t f = cm.num_real_faces; f < n / 3; ++f) {
    int dummies = 0;
    for (int k = 0; k < 3; ++k) dummies += cm.corner_vertex[3 * f + k] >= cm.num_split;
    EXPECT_EQ(dummies, 1) << name << " face " << f;
  }
}

}  // namespace

TEST(ClosedMesh, MatchesUnionFindReference) {
  expect_closed_mesh_matches_reference(gen::two_parts_one_vertex(), "two_parts_one_vertex");
  expect_closed_mesh_matches_reference(gen::fin(), "fin");
  expect_closed_mesh_matches_reference(gen::grid(5, 4), "grid");
  expect_closed_mesh_matches_reference(gen::torus(8, 6), "torus");
  expect_closed_mesh_matches_reference(moebius(9), "moebius");
  expect_closed_mesh_matches_reference(gen::triangle_soup(300, 7), "soup");
  expect_closed_mesh_matches_reference(flipped_face_sphere(), "flipped_face_sphere");
  const std::filesystem::path dir = TESSERA_DATA_DIR;
  for (const char* name : {"elephant-with-holes", "cheese", "bones"}) {
    const auto path = dir / (std::string(name) + ".off");
    if (!std::filesystem::exists(path)) continue;
    auto m = read_mesh(path.string());
    ASSERT_TRUE(m.ok()) << m.error().message;
    expect_closed_mesh_matches_reference(*m, name);
  }
}
