// QEM simplification: exact face targets, preserved topology (genus, boundary loops, components), no flipped
// normals, exact area/plane preservation on a flat grid, the error bound, non-manifold and bad input, and the CLI.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <map>

#include "cli_util.h"
#include "tessera/codec/progressive/simplify.h"
#include "tessera/core/generators.h"
#include "tessera/core/topology.h"
#include "tessera/io/mesh_io.h"
#include "tessera/metric/hausdorff.h"

using namespace tessera;
using namespace tessera::testing;
namespace fs = std::filesystem;

namespace {

TopologyReport topo(const Mesh& m) {
  auto r = analyze_topology(m);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? *r : TopologyReport{};
}

Mesh run(const Mesh& m, std::uint64_t target, double max_error = 0, SimplifyStats* st = nullptr,
         bool greedy = false) {
  SimplifyOptions o;
  o.greedy = greedy;
  o.target_faces = target;
  o.max_error = max_error;
  auto r = simplify(m, o, st);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(r).value() : Mesh{};
}

void expect_same_topology(const Mesh& a, const Mesh& b, const char* label) {
  const TopologyReport ra = topo(a), rb = topo(b);
  EXPECT_EQ(rb.genus, ra.genus) << label;
  EXPECT_EQ(rb.boundary_loops, ra.boundary_loops) << label;
  EXPECT_EQ(rb.components, ra.components) << label;
  EXPECT_EQ(rb.euler, ra.euler) << label;
  EXPECT_EQ(rb.nonmanifold_edges, ra.nonmanifold_edges) << label;
  EXPECT_EQ(rb.nonmanifold_vertices, ra.nonmanifold_vertices) << label;
  EXPECT_EQ(rb.orientable, ra.orientable) << label;
  EXPECT_EQ(rb.inconsistent_edges, 0u) << label;
  EXPECT_EQ(rb.degenerate_faces, 0u) << label;
}

Vec3d face_normal(const Mesh& m, FaceId f) {
  const auto t = m.triangle(f);
  const Vec3d a(m.position(t[0])), b(m.position(t[1])), c(m.position(t[2]));
  return cross(b - a, c - a);
}
Vec3d centroid(const Mesh& m, FaceId f) {
  const auto t = m.triangle(f);
  return (Vec3d(m.position(t[0])) + Vec3d(m.position(t[1])) + Vec3d(m.position(t[2]))) / 3.0;
}

fs::path temp_dir() {
  fs::path d = fs::temp_directory_path() / ("tessera_simplify_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(Simplify, FaceTargetReachedOnIcosphereAndGrid) {
  const Mesh sphere = gen::icosphere(4);  // 5120 faces
  for (bool greedy : {false, true})
  for (std::uint64_t target : {2000u, 500u, 100u, 20u}) {
    SimplifyStats st;
    const Mesh out = run(sphere, target, 0, &st, greedy);
    EXPECT_LE(out.num_faces(), target);
    EXPECT_GE(out.num_faces() + 2, target) << target;
    EXPECT_EQ(st.output_faces, out.num_faces());
    EXPECT_EQ(st.input_faces, 5120u);
    EXPECT_EQ(out.num_vertices(), out.num_faces() / 2 + 2);  // closed genus 0: V = F/2 + 2
  }
  const Mesh g = gen::grid(30, 30);  // 1682 faces, boundary collapses remove one face
  for (bool greedy : {false, true})
  for (std::uint64_t target : {800u, 201u, 50u}) {
    const Mesh out = run(g, target, 0, nullptr, greedy);
    EXPECT_LE(out.num_faces(), target);
    EXPECT_GE(out.num_faces() + 2, target) << target;
  }
}

TEST(Simplify, TopologyPreserved) {
  struct Case {
    const char* name;
    Mesh mesh;
  } cases[] = {{"torus", gen::torus(48, 24)},
               {"genus3", gen::genus_surface(3, 4)},
               {"grid", gen::grid(25, 17)},
               {"icosphere", gen::icosphere(3)}};
  for (bool greedy : {false, true})
  for (const Case& c : cases) {
    for (double keep : {0.25, 0.05, 0.0}) {
      const auto target = static_cast<std::uint64_t>(keep * double(c.mesh.num_faces()));
      const Mesh out = run(c.mesh, target, 0, nullptr, greedy);
      ASSERT_GT(out.num_faces(), 0u) << c.name;
      expect_same_topology(c.mesh, out, c.name);
      if (target > 0) {
        EXPECT_LE(out.num_faces(), target) << c.name;
      }
    }
  }
  // All the way down: the sphere stops at the tetrahedron, the torus at a small torus.
  for (bool greedy : {false, true}) {
    const Mesh tet = run(gen::icosphere(2), 0, 0, nullptr, greedy);
    EXPECT_EQ(tet.num_faces(), 4u);
    EXPECT_EQ(tet.num_vertices(), 4u);
  }
}

TEST(Simplify, NoFlippedNormals) {
  // Sphere: every face of the simplified mesh still faces away from the centre.
  const Mesh sphere = gen::icosphere(4);
  for (bool greedy : {false, true})
  for (std::uint64_t target : {1000u, 100u, 8u}) {
    const Mesh out = run(sphere, target, 0, nullptr, greedy);
    for (std::uint32_t f = 0; f < out.num_faces(); ++f)
      EXPECT_GT(dot(face_normal(out, FaceId(f)), centroid(out, FaceId(f))), 0.0) << "face " << f;
  }
  // Torus (R = 1 around z): every normal points away from the core circle.
  const Mesh torus = gen::torus(64, 32);
  for (bool greedy : {false, true}) {
  const Mesh out = run(torus, 400, 0, nullptr, greedy);
  std::size_t bad = 0;
  for (std::uint32_t f = 0; f < out.num_faces(); ++f) {
    const Vec3d c = centroid(out, FaceId(f));
    const double rho = std::hypot(c.x, c.y);
    const Vec3d core{c.x / rho, c.y / rho, 0.0};
    if (dot(face_normal(out, FaceId(f)), c - core) <= 0) ++bad;
  }
  EXPECT_EQ(bad, 0u);
  }
}

TEST(Simplify, FlatGridCollapsesWithZeroError) {
  const Mesh g = gen::grid(41, 31);  // 40 x 30 unit cells, 2400 faces
  SimplifyStats st;
  const Mesh out = run(g, 0, 1e-6, &st);
  EXPECT_LT(out.num_faces(), g.num_faces() / 20);
  double area = 0;
  for (std::uint32_t f = 0; f < out.num_faces(); ++f) {
    const Vec3d n = face_normal(out, FaceId(f));
    EXPECT_GT(n.z, 0.0);  // same orientation as the input (+z), so the triangles cannot overlap
    area += 0.5 * n.z;
  }
  EXPECT_NEAR(area, 40.0 * 30.0, 1e-6);  // covers exactly the original rectangle
  for (std::size_t v = 0; v < out.num_vertices(); ++v) {
    EXPECT_EQ(out.positions()[v].z, 0.0f);
  }
  const Box3 a = g.bounding_box(), b = out.bounding_box();
  EXPECT_EQ(a.min, b.min);
  EXPECT_EQ(a.max, b.max);
  expect_same_topology(g, out, "flat grid");
  metric::MeasureOptions mo;
  mo.samples = 20000;
  mo.tolerance = 0;
  auto h = metric::measure_distance(g, out, mo);
  ASSERT_TRUE(h.ok()) << h.error().message;
  EXPECT_LT(h->hausdorff, 1e-5);
}

TEST(Simplify, MaxErrorRespected) {
  const Mesh sphere = gen::icosphere(4);
  const Mesh torus = gen::torus(64, 32);
  for (const Mesh* m : {&sphere, &torus}) {
    std::uint64_t prev_faces = 0;
    for (double rel : {0.02, 0.005, 0.001}) {
      const double e = rel * m->bounding_box().diagonal();
      SimplifyStats st;
      const Mesh out = run(*m, 0, e, &st);
      EXPECT_LT(out.num_faces(), m->num_faces());
      EXPECT_LE(st.max_collapse_error, e);
      EXPECT_GE(out.num_faces(), prev_faces);  // a tighter bound never keeps fewer faces
      prev_faces = out.num_faces();
      metric::MeasureOptions mo;
      mo.tolerance = 0;
      auto h = metric::measure_distance(*m, out, mo);
      ASSERT_TRUE(h.ok()) << h.error().message;
      EXPECT_LE(h->hausdorff, e) << "rel " << rel;
    }
  }
}

TEST(Simplify, NonManifoldAndOddInput) {
  // Non-manifold parts never move; the rest of the topology is untouched; no crash.
  for (const Mesh& m : {gen::fin(), gen::two_parts_one_vertex()}) {
    SimplifyStats st;
    const Mesh out = run(m, 0, 0, &st);
    EXPECT_GT(st.locked_vertices, 0u);
    const TopologyReport a = topo(m), b = topo(out);
    EXPECT_EQ(b.nonmanifold_edges, a.nonmanifold_edges);
    EXPECT_EQ(b.nonmanifold_vertices, a.nonmanifold_vertices);
    EXPECT_EQ(b.components, a.components);
  }
  // A sphere glued to a reversed copy of itself: every edge has four faces, nothing may move.
  Mesh twice = gen::icosphere(2);
  const std::size_t nf = twice.num_faces();
  for (std::uint32_t f = 0; f < nf; ++f) {
    const auto t = twice.triangle(FaceId(f));
    twice.add_triangle(t[0], t[2], t[1]);
  }
  EXPECT_EQ(run(twice, 10).num_faces(), twice.num_faces());
  // Moebius strip: stays one non-orientable strip with one boundary loop.
  Mesh mb;
  const int n = 60;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * 3.14159265358979323846 * i / n;
    for (int s = -1; s <= 1; s += 2) {
      const double w = 0.3 * s;
      mb.add_vertex(Vec3f(Vec3d((1 + w * std::cos(t / 2)) * std::cos(t), (1 + w * std::cos(t / 2)) * std::sin(t),
                                w * std::sin(t / 2))));
    }
  }
  for (int i = 0; i < n; ++i) {
    std::uint32_t a = 2 * i, b = 2 * i + 1, c = 2 * ((i + 1) % n), e = 2 * ((i + 1) % n) + 1;
    if (i == n - 1) std::swap(c, e);
    mb.add_triangle(a, c, e);
    mb.add_triangle(a, e, b);
  }
  const TopologyReport rm = topo(run(mb, 10));
  EXPECT_FALSE(rm.orientable);
  EXPECT_EQ(rm.boundary_loops, 1u);
  EXPECT_EQ(rm.components, 1u);
  EXPECT_EQ(rm.faces, 10u);
  // Triangle soup: every triangle is its own component, nothing can collapse.
  const Mesh soup = gen::triangle_soup(200);
  EXPECT_EQ(run(soup, 10).num_faces(), 200u);
  // Quads are fan-triangulated and reported.
  SimplifyStats st;
  const Mesh cube = run(gen::catmull_clark_cube(2), 40, 0, &st);
  EXPECT_EQ(st.triangulated_faces, 96u);
  EXPECT_TRUE(cube.all_triangles());
  EXPECT_LE(cube.num_faces(), 40u);
  EXPECT_EQ(topo(cube).genus, 0);
  // A degenerate face (repeated index) is kept verbatim; the input's other faces still simplify.
  Mesh d = gen::icosphere(3);
  d.add_triangle(0, 0, 1);
  const Mesh dout = run(d, 100);
  EXPECT_LE(dout.num_faces(), 101u);
  // A target above the face count returns the mesh unchanged (unreferenced vertices dropped).
  Mesh extra = gen::icosphere(1);
  extra.add_vertex({5, 5, 5});
  const Mesh same = run(extra, 1000);
  EXPECT_EQ(same.num_faces(), extra.num_faces());
  EXPECT_EQ(same.num_vertices(), extra.num_vertices() - 1);
}

// A flat 40 x 30 grid with four rectangular holes: boundary loops stay, every boundary edge of the result runs
// along the input's boundary (both ends and the midpoint on it), and no face covers a hole (the area is exact).
TEST(Simplify, BoundariesStayOnTheInputBoundary) {
  const int nx = 40, ny = 30;
  struct Hole {
    int x0, y0, x1, y1;  // cells [x0, x1) x [y0, y1)
  };
  const Hole holes[] = {{5, 5, 10, 10}, {20, 8, 25, 12}, {30, 18, 35, 24}, {10, 20, 14, 26}};
  Mesh m;
  for (int y = 0; y <= ny; ++y)
    for (int x = 0; x <= nx; ++x) m.add_vertex({float(x), float(y), 0.0f});
  double area = 0;
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      bool in_hole = false;
      for (const Hole& h : holes) in_hole |= x >= h.x0 && x < h.x1 && y >= h.y0 && y < h.y1;
      if (in_hole) continue;
      const std::uint32_t a = y * (nx + 1) + x, b = a + 1, c = a + nx + 1, d = c + 1;
      m.add_triangle(a, b, d);
      m.add_triangle(a, d, c);
      area += 1;
    }
  auto on_boundary = [&](double x, double y) {
    const double eps = 1e-4;
    auto on_rect = [&](double x0, double y0, double x1, double y1) {
      const bool in_x = x >= x0 - eps && x <= x1 + eps, in_y = y >= y0 - eps && y <= y1 + eps;
      return (in_y && (std::fabs(x - x0) < eps || std::fabs(x - x1) < eps)) ||
             (in_x && (std::fabs(y - y0) < eps || std::fabs(y - y1) < eps));
    };
    if (on_rect(0, 0, nx, ny)) return true;
    for (const Hole& h : holes)
      if (on_rect(h.x0, h.y0, h.x1, h.y1)) return true;
    return false;
  };
  for (bool greedy : {false, true})
    for (std::uint64_t target : {600u, 250u}) {
      const Mesh out = run(m, target, 0, nullptr, greedy);
      EXPECT_LE(out.num_faces(), target);
      expect_same_topology(m, out, "grid with holes");
      EXPECT_EQ(topo(out).boundary_loops, 5u);
      double out_area = 0;
      std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
      for (std::uint32_t f = 0; f < out.num_faces(); ++f) {
        const Vec3d n = face_normal(out, FaceId(f));
        EXPECT_GT(n.z, 0.0);
        out_area += 0.5 * n.z;
        const auto t = out.triangle(FaceId(f));
        for (int j = 0; j < 3; ++j) {
          const std::uint32_t a = t[j].value, b = t[(j + 1) % 3].value;
          ++edges[{std::min(a, b), std::max(a, b)}];
        }
      }
      EXPECT_NEAR(out_area, area, 1e-3);
      std::size_t boundary_edges = 0;
      for (const auto& [e, count] : edges) {
        if (count != 1) continue;
        ++boundary_edges;
        const Vec3f pa = out.positions()[e.first], pb = out.positions()[e.second];
        EXPECT_TRUE(on_boundary(pa.x, pa.y)) << pa.x << ", " << pa.y;
        EXPECT_TRUE(on_boundary(pb.x, pb.y)) << pb.x << ", " << pb.y;
        EXPECT_TRUE(on_boundary(0.5 * (pa.x + pb.x), 0.5 * (pa.y + pb.y))) << "edge " << e.first << "-" << e.second;
      }
      EXPECT_GE(boundary_edges, 4u * 5u);  // at least the corners of the five rectangles
    }
}

// Vertices of valence 120, more faces than the batched scheme's stack copy of a star holds (the general path takes
// their edges): a closed double cone and a flat fan keep their topology and orientation at the exact target.
TEST(Simplify, HighValenceVerticesCollapseCorrectly) {
  Mesh m;
  const int n = 120;
  m.add_vertex({0, 0, 1});
  m.add_vertex({0, 0, -1});
  for (int i = 0; i < n; ++i) {
    const double t = 2 * 3.14159265358979323846 * i / n;
    m.add_vertex({float(std::cos(t)), float(std::sin(t)), 0.0f});
  }
  for (int i = 0; i < n; ++i) {
    const std::uint32_t a = 2 + i, b = 2 + (i + 1) % n;
    m.add_triangle(0, a, b);
    m.add_triangle(1, b, a);
  }
  for (bool greedy : {false, true})
    for (std::uint64_t target : {120u, 40u}) {
      SimplifyStats st;
      const Mesh out = run(m, target, 0, &st, greedy);
      EXPECT_LE(out.num_faces(), target);
      EXPECT_GE(out.num_faces() + 2, target);
      expect_same_topology(m, out, "double cone");
      for (std::uint32_t f = 0; f < out.num_faces(); ++f)
        EXPECT_GT(dot(face_normal(out, FaceId(f)), centroid(out, FaceId(f))), 0.0) << "face " << f;
    }
  // A flat fan of 120 triangles around one interior vertex: its edges to the boundary are the cheapest (they
  // cost nothing), so the first collapses take the general path; one disk, every normal still +z.
  Mesh fan;
  fan.add_vertex({0, 0, 0});
  for (int i = 0; i < n; ++i) {
    const double t = 2 * 3.14159265358979323846 * i / n;
    fan.add_vertex({float(std::cos(t)), float(std::sin(t)), 0.0f});
  }
  for (int i = 0; i < n; ++i) fan.add_triangle(0, 1 + i, 1 + (i + 1) % n);
  for (bool greedy : {false, true}) {
    SimplifyStats st;
    const Mesh out = run(fan, 30, 0, &st, greedy);
    EXPECT_LE(out.num_faces(), 30u);
    EXPECT_GE(out.num_faces() + 1, 30u);
    expect_same_topology(fan, out, "fan");
    for (std::uint32_t f = 0; f < out.num_faces(); ++f) EXPECT_GT(face_normal(out, FaceId(f)).z, 0.0);
  }
}

TEST(Simplify, BadInputIsACleanError) {
  Mesh empty;
  auto r = simplify(empty, {}, nullptr);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput);
  Mesh bad = gen::icosphere(1);
  bad.add_triangle(0, 1, 9999);
  r = simplify(bad, {}, nullptr);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput);
  Mesh nan = gen::icosphere(1);
  nan.position(VertexId(3)).x = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(simplify(nan, {}, nullptr).ok());
  SimplifyOptions o;
  o.max_error = -1;
  r = simplify(gen::icosphere(1), o, nullptr);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput);
}

TEST(Simplify, Deterministic) {
  const Mesh m = gen::genus_surface(2, 4);
  EXPECT_TRUE(run(m, 300) == run(m, 300));
}

TEST(Simplify, CorpusBunnyTenfold) {
  const fs::path p = fs::path(TESSERA_DATA_DIR) / "bunny00.off";
  if (!fs::exists(p)) GTEST_SKIP() << "no dev corpus";
  auto m = read_mesh(p.string());
  ASSERT_TRUE(m.ok()) << m.error().message;
  const std::uint64_t target = m->num_faces() / 10;
  const Mesh out = run(*m, target);
  EXPECT_LE(out.num_faces(), target);
  EXPECT_GE(out.num_faces() + 2, target);
  const TopologyReport a = topo(*m), b = topo(out);
  EXPECT_EQ(b.boundary_loops, a.boundary_loops);
  EXPECT_EQ(b.components, a.components);
  EXPECT_EQ(b.genus, a.genus);
}

TEST(SimplifyCli, WritesTargetAndReportsJson) {
  const fs::path dir = temp_dir();
  const fs::path in = dir / "sphere.off", out = dir / "small.ply";
  ASSERT_TRUE(write_mesh(in.string(), gen::icosphere(4)).ok());
  RunResult r = run_tessera("simplify '" + in.string() + "' -o '" + out.string() + "' --faces 300 --json",
                            (dir / "a").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json_field(r.out, "input_faces"), "5120");
  auto back = read_mesh(out.string());
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(json_field(r.out, "output_faces"), std::to_string(back->num_faces()));
  EXPECT_LE(back->num_faces(), 300u);
  EXPECT_GE(back->num_faces(), 298u);

  r = run_tessera("simplify '" + in.string() + "' -o '" + out.string() + "' --ratio 0.1", (dir / "b").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  back = read_mesh(out.string());
  ASSERT_TRUE(back.ok());
  EXPECT_LE(back->num_faces(), 512u);
  EXPECT_GE(back->num_faces(), 510u);

  r = run_tessera("simplify '" + in.string() + "' -o '" + out.string() + "' --max-error 0.01 --json",
                  (dir / "c").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(json_field(r.out, "max_collapse_error_rel").empty());
  EXPECT_LE(std::stod(json_field(r.out, "max_collapse_error_rel")), 0.01);
  fs::remove_all(dir);
}

TEST(SimplifyCli, CleanFailures) {
  const fs::path dir = temp_dir();
  const fs::path in = dir / "sphere.off", out = dir / "never.off";
  ASSERT_TRUE(write_mesh(in.string(), gen::icosphere(2)).ok());
  const std::string base = "simplify '" + in.string() + "' -o '" + out.string() + "'";
  for (const std::string& args : {base, base + " --ratio 0", base + " --ratio 1.5", base + " --max-error -2",
                                  std::string("simplify '") + (dir / "missing.off").string() + "' -o '" +
                                      out.string() + "' --faces 10"}) {
    const RunResult r = run_tessera(args, (dir / "x").string());
    EXPECT_EQ(r.exit_code, 1) << args;
    EXPECT_EQ(r.err.rfind("tessera: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  const RunResult both = run_tessera(base + " --ratio 0.5 --faces 10", (dir / "y").string());
  EXPECT_NE(both.exit_code, 0);
  EXPECT_FALSE(fs::exists(out));
  fs::remove_all(dir);
}
