// metric/: exact point-triangle distances, BVH == brute force, Metro sampling counts, one-sided and symmetric
// distances with analytic answers, certified bounds (L <= true <= U, U - L <= tolerance, dense sampling never
// above U), determinism across thread counts, bad input, colour map, renderer and the `tessera measure` CLI.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <set>

#include "cli_util.h"
#include "tessera/core/generators.h"
#include "tessera/io/mesh_io.h"
#include "tessera/metric/bvh.h"
#include "tessera/metric/colormap.h"
#include "tessera/metric/hausdorff.h"
#include "tessera/metric/render.h"
#include "tessera/metric/sampling.h"

using namespace tessera;
using namespace tessera::metric;
namespace fs = std::filesystem;

namespace {

Mesh translated(Mesh m, Vec3f t) {
  for (Vec3f& p : m.mutable_positions()) p = p + t;
  return m;
}

Mesh perturbed(Mesh m, double rel, std::uint64_t seed) {
  const double amp = rel * m.bounding_box().diagonal();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-amp, amp);
  for (Vec3f& p : m.mutable_positions()) {
    p.x = static_cast<float>(p.x + u(rng));
    p.y = static_cast<float>(p.y + u(rng));
    p.z = static_cast<float>(p.z + u(rng));
  }
  return m;
}

Mesh single_triangle(Vec3f a, Vec3f b, Vec3f c) {
  Mesh m;
  m.add_vertex(a);
  m.add_vertex(b);
  m.add_vertex(c);
  m.add_triangle(0, 1, 2);
  return m;
}

double brute_distance2(const Mesh& m, const Vec3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    const auto t = m.triangle(FaceId(static_cast<std::uint32_t>(f)));
    best = std::min(best, point_triangle_distance2(p, Vec3d(m.position(t[0])), Vec3d(m.position(t[1])),
                                                   Vec3d(m.position(t[2]))));
  }
  return best;
}

fs::path temp_dir() {
  fs::path d = fs::temp_directory_path() / ("tessera_metric_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

bool corpus(const std::string& name, Mesh& out) {
  const std::string path = std::string(TESSERA_DATA_DIR) + "/" + name;
  if (!fs::exists(path)) return false;
  Result<Mesh> m = read_mesh(path);
  if (!m.ok()) return false;
  out = std::move(*m);
  return true;
}

}  // namespace

// --- exact point-triangle distance ---

TEST(PointTriangle, VoronoiRegions) {
  const Vec3d a{0, 0, 0}, b{1, 0, 0}, c{0, 1, 0};
  Vec3d q;
  EXPECT_DOUBLE_EQ(point_triangle_distance2({0.25, 0.25, 2}, a, b, c, &q), 4.0);  // face interior
  EXPECT_EQ(q, Vec3d(0.25, 0.25, 0));
  EXPECT_DOUBLE_EQ(point_triangle_distance2({-1, -1, 0}, a, b, c), 2.0);  // vertex a
  EXPECT_DOUBLE_EQ(point_triangle_distance2({3, 0, 0}, a, b, c), 4.0);    // vertex b
  EXPECT_DOUBLE_EQ(point_triangle_distance2({0.5, -2, 0}, a, b, c), 4.0); // edge ab
  EXPECT_DOUBLE_EQ(point_triangle_distance2({-3, 0.5, 0}, a, b, c), 9.0); // edge ca
  // Edge bc: (2, 2, 3) projects to (0.5, 0.5, 0): 1.5^2 + 1.5^2 + 9.
  EXPECT_DOUBLE_EQ(point_triangle_distance2({2, 2, 3}, a, b, c), 13.5);
}

TEST(PointTriangle, DegenerateTriangles) {
  // Collinear corners: the distance is to the segment [0, 2] on the x axis.
  EXPECT_DOUBLE_EQ(point_triangle_distance2({1, 3, 0}, {0, 0, 0}, {1, 0, 0}, {2, 0, 0}), 9.0);
  EXPECT_DOUBLE_EQ(point_triangle_distance2({4, 0, 0}, {0, 0, 0}, {2, 0, 0}, {1, 0, 0}), 4.0);
  // All corners equal: a point.
  EXPECT_DOUBLE_EQ(point_triangle_distance2({1, 2, 2}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}), 9.0);
  // Two equal corners.
  EXPECT_DOUBLE_EQ(point_triangle_distance2({0, 5, 0}, {0, 0, 0}, {0, 0, 0}, {0, 1, 0}), 16.0);
  EXPECT_TRUE(std::isfinite(point_triangle_distance2({0.3, 0.1, 1e-9}, {0, 0, 0}, {1, 0, 0}, {1, 1e-30, 0})));
}

TEST(Bvh, MatchesBruteForceOnSoupAndSphere) {
  for (const Mesh& m : {gen::triangle_soup(500, 3), gen::icosphere(3)}) {
    const TriangleBvh bvh = TriangleBvh::from_mesh_faces(m);
    ASSERT_EQ(bvh.num_triangles(), m.num_faces());
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-1.5, 1.5);
    std::uint32_t hint = TriangleBvh::kNoHint;
    for (int i = 0; i < 2000; ++i) {
      const Vec3d p{u(rng), u(rng), u(rng)};
      const ClosestHit h = bvh.closest(p, hint);
      EXPECT_EQ(h.distance2, brute_distance2(m, p)) << i;  // same kernel: bit-identical minimum
      EXPECT_EQ(bvh.distance2_to(h.triangle, p), h.distance2);
      hint = (i % 3 == 0) ? TriangleBvh::kNoHint : h.triangle * 7 % m.num_faces();  // any hint is allowed
    }
  }
}

// A fan of long slivers (a tilted double cone: two hubs joined to every rim vertex), whose boxes all overlap near
// the hubs: the BVH splits them into several boxes per triangle, which must not change any distance.
TEST(Bvh, SliverFanMatchesBruteForce) {
  constexpr std::uint32_t n = 3000;
  Mesh m;
  auto tilt = [](double x, double y, double z) {  // a fixed rotation, so no box is axis-aligned with a sliver
    const double c = 0.8, s = 0.6;
    const double x1 = c * x - s * z, z1 = s * x + c * z;
    return Vec3f{static_cast<float>(x1), static_cast<float>(c * y - s * z1), static_cast<float>(s * y + c * z1)};
  };
  m.add_vertex(tilt(0, 0, 1));
  m.add_vertex(tilt(0, 0, -1));
  for (std::uint32_t i = 0; i < n; ++i) {
    const double a = 6.283185307179586 * i / n;
    m.add_vertex(tilt(std::cos(a), std::sin(a), 0));
  }
  for (std::uint32_t i = 0; i < n; ++i) {
    m.add_triangle(0u, 2 + i, 2 + (i + 1) % n);
    m.add_triangle(1u, 2 + (i + 1) % n, 2 + i);
  }
  const TriangleBvh bvh = TriangleBvh::from_mesh_faces(m);
  ASSERT_EQ(bvh.num_triangles(), m.num_faces());
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.3, 1.3), w(0, 1), off(-0.02, 0.02);
  std::uniform_int_distribution<std::uint32_t> face(0, 2 * n - 1);
  std::uint32_t hint = TriangleBvh::kNoHint;
  for (int i = 0; i < 1500; ++i) {
    Vec3d p{u(rng), u(rng), u(rng)};
    if (i % 2) {  // near the surface: a point of a random triangle, moved a little
      const auto t = m.triangle(FaceId(face(rng)));
      double r = w(rng), q = w(rng);
      if (r + q > 1) r = 1 - r, q = 1 - q;
      const Vec3d a(m.position(t[0])), b(m.position(t[1])), c(m.position(t[2]));
      p = a + (b - a) * r + (c - a) * q + Vec3d{off(rng), off(rng), off(rng)};
    }
    const ClosestHit h = bvh.closest(p, hint);
    ASSERT_EQ(h.distance2, brute_distance2(m, p)) << i;  // exact: the same kernel over every triangle
    ASSERT_EQ(bvh.distance2_to(h.triangle, p), h.distance2);
    hint = (i % 4 == 0) ? TriangleBvh::kNoHint : (h.triangle * 31 + 7) % m.num_faces();
  }
}

TEST(Bvh, PointSetAndQuads) {
  Mesh pts;
  pts.add_vertex({0, 0, 0});
  pts.add_vertex({10, 0, 0});
  const TriangleBvh bvh = TriangleBvh::from_points(pts);
  EXPECT_DOUBLE_EQ(bvh.closest({7, 4, 0}).distance2, 9.0 + 16.0);
  EXPECT_EQ(bvh.source_face(bvh.closest({7, 4, 0}).triangle), 1u);
  const Mesh cube = gen::cube_quads();
  const TriangleBvh cb = TriangleBvh::from_mesh_faces(cube);
  EXPECT_EQ(cb.num_triangles(), 12u);
  EXPECT_DOUBLE_EQ(cb.closest({0.5, 0.5, 3}).distance2, 4.0);
  EXPECT_DOUBLE_EQ(cb.closest({0.5, 0.5, 0.4}).distance2, 0.4 * 0.4);  // inside: to the nearest face
}

// --- sampling ---

TEST(Sampling, ExactCountsAndPointsOnSurface) {
  const Mesh m = gen::torus(12, 8);
  SampleOptions o;
  o.samples = 5000;
  const SampleSet s = sample_surface(m, o);
  EXPECT_EQ(s.points.size(), 5000u);
  EXPECT_EQ(s.vertex_samples, m.num_vertices());
  EXPECT_EQ(s.vertex_samples + s.edge_samples + s.face_samples, 5000u);
  EXPECT_EQ(s.edge_samples, (5000u - m.num_vertices()) / 2);
  for (std::size_t i = 0; i < m.num_vertices(); ++i) EXPECT_EQ(s.points[i], Vec3d(m.positions()[i]));
  const TriangleBvh bvh = TriangleBvh::from_mesh_faces(m);
  for (const Vec3d& p : s.points) EXPECT_LT(bvh.closest(p).distance2, 1e-24);
  // Default N = 10 x faces; deterministic; the seed changes face samples only.
  EXPECT_EQ(sample_surface(m).points.size(), 10 * m.num_faces());
  const SampleSet again = sample_surface(m, o);
  EXPECT_EQ(again.points, s.points);
  o.seed = 2;
  const SampleSet other = sample_surface(m, o);
  EXPECT_NE(other.points, s.points);
  EXPECT_TRUE(std::equal(s.points.begin(), s.points.begin() + static_cast<long>(s.vertex_samples + s.edge_samples),
                         other.points.begin()));
}

TEST(Sampling, AreaProportional) {
  // Two squares of areas 1 and 9 side by side: face samples split 1:9 exactly (carry keeps the total).
  Mesh m;
  for (float x : {0.f, 1.f}) for (float y : {0.f, 1.f}) m.add_vertex({x, y, 0});
  for (float x : {5.f, 8.f}) for (float y : {0.f, 3.f}) m.add_vertex({x, y, 0});
  m.add_triangle(0, 2, 3), m.add_triangle(0, 3, 1), m.add_triangle(4, 6, 7), m.add_triangle(4, 7, 5);
  SampleOptions o;
  o.samples = 8 + 2000;
  o.edge_share = 0;
  const SampleSet s = sample_surface(m, o);
  ASSERT_EQ(s.face_samples, 2000u);
  std::size_t small = 0;
  for (std::size_t i = s.vertex_samples; i < s.points.size(); ++i) small += s.points[i].x <= 1.0;
  EXPECT_EQ(small, 200u);
}

TEST(Sampling, PointCloudIsItsVertices) {
  Mesh pc;
  for (int i = 0; i < 10; ++i) pc.add_vertex({float(i), 0, 0});
  SampleOptions o;
  o.samples = 1000;
  EXPECT_EQ(sample_surface(pc, o).points.size(), 10u);
}

// --- distances with analytic answers ---

TEST(Measure, MeshAgainstItselfIsZero) {
  const Mesh m = gen::icosphere(3);
  auto r = measure_distance(m, m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LE(r->hausdorff, 1e-12);
  EXPECT_LE(r->a_to_b.mean, 1e-12);
  EXPECT_LE(r->a_to_b.upper_bound, 1e-9);
  EXPECT_LE(r->b_to_a.upper_bound, 1e-9);
  EXPECT_TRUE(r->a_to_b.bounds_converged);
  EXPECT_EQ(r->a_to_b.samples, 10 * m.num_faces());
}

TEST(Measure, ParallelShiftedPlane) {
  const Mesh a = gen::grid(5, 5);                                    // [0,4]^2, z = 0
  const Mesh b = translated(gen::grid(9, 9, 0.5f), {0, 0, 0.5f});   // same square, other triangulation
  MeasureOptions o;
  o.vertex_distances = true;
  o.tolerance = 1e-6;
  auto r = measure_distance(a, b, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  for (const auto* d : {&r->a_to_b, &r->b_to_a}) {
    EXPECT_TRUE(d->bounds_converged);
    EXPECT_LT(d->bound_subdivisions, 200000u);
    EXPECT_NEAR(d->max, 0.5, 1e-12);
    EXPECT_NEAR(d->mean, 0.5, 1e-12);
    EXPECT_NEAR(d->rms, 0.5, 1e-12);
    EXPECT_NEAR(d->min, 0.5, 1e-12);
    EXPECT_NEAR(d->lower_bound, 0.5, 1e-12);
    EXPECT_GE(d->upper_bound, 0.5);
    EXPECT_LE(d->upper_bound, 0.5 + o.tolerance * r->diagonal);
  }
  EXPECT_NEAR(r->diagonal, std::sqrt(32.0), 1e-12);
  EXPECT_NEAR(r->a_to_b.max_rel, 0.5 / std::sqrt(32.0), 1e-12);
  ASSERT_EQ(r->a_vertex_distance.size(), a.num_vertices());
  for (float d : r->a_vertex_distance) EXPECT_NEAR(d, 0.5f, 1e-6f);
}

TEST(Measure, IcosphereAgainstScaledCopy) {
  // A: icosphere of radius 1, B: the same polyhedron with its vertices at radius 1.1 (B contains A).
  const Mesh a = gen::icosphere(2, 1.0f), b = gen::icosphere(2, 1.1f);
  MeasureOptions o;
  o.vertex_distances = true;
  o.tolerance = 1e-5;
  auto r = measure_distance(a, b, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const double tol = o.tolerance * r->diagonal;
  // B -> A: A is convex with all vertices on the unit sphere, so the point of A closest to 1.1 v is v: every
  // vertex of B is at exactly 0.1; d(., A) is convex outside A, so the maximum over B's faces is at a vertex.
  EXPECT_NEAR(r->b_to_a.max, 0.1, 1e-6);
  EXPECT_LE(r->b_to_a.lower_bound, 0.1 + 1e-6);
  EXPECT_GE(r->b_to_a.upper_bound, 0.1 - 1e-6);
  EXPECT_LE(r->b_to_a.upper_bound - r->b_to_a.lower_bound, tol);
  // A -> B: A lies inside the convex B, so d(p, B) = min over B's face planes of (offset - n . p), exactly.
  std::vector<std::pair<Vec3d, double>> planes;
  for (std::size_t f = 0; f < b.num_faces(); ++f) {
    const auto t = b.triangle(FaceId(static_cast<std::uint32_t>(f)));
    const Vec3d p0(b.position(t[0])), p1(b.position(t[1])), p2(b.position(t[2]));
    Vec3d n = cross(p1 - p0, p2 - p0);
    n = n / norm(n);
    planes.emplace_back(n, dot(n, p0));
  }
  auto oracle = [&](const Vec3d& p) {
    double d = std::numeric_limits<double>::infinity();
    for (const auto& [n, off] : planes) d = std::min(d, off - dot(n, p));
    return d;
  };
  for (std::size_t v = 0; v < a.num_vertices(); ++v)
    EXPECT_NEAR(r->a_vertex_distance[v], oracle(Vec3d(a.positions()[v])), 2e-6) << v;
  SampleOptions so;
  so.samples = 60000;
  so.seed = 99;
  double dense = 0;
  for (const Vec3d& p : sample_surface(a, so).points) dense = std::max(dense, oracle(p));
  EXPECT_LE(dense, r->a_to_b.upper_bound + 1e-6);    // dense sampling never exceeds U
  EXPECT_GE(r->a_to_b.max, dense - tol - 1e-6);       // and L is within the tolerance of the truth
  EXPECT_LE(r->a_to_b.lower_bound, r->a_to_b.upper_bound);
  EXPECT_LE(r->a_to_b.upper_bound - r->a_to_b.lower_bound, tol);
  EXPECT_LT(r->a_to_b.max, 0.1);                      // the inner polyhedron never reaches B's vertices
  EXPECT_GT(r->a_to_b.max, 0.09);
}

TEST(Measure, PrebuiltTreeGivesTheSameReport) {
  // measure_distance(a, tree of a, b) is the same computation as measure_distance(a, b) without A's tree rebuild:
  // every field equal, for several B against one tree, with and without bounds.
  const Mesh a = gen::icosphere(3, 1.0f);
  const TriangleBvh tree = target_bvh(a);
  for (const Mesh& b : {gen::icosphere(1, 1.05f), gen::icosphere(2, 0.97f), gen::torus(20, 8)}) {
    for (const double tol : {0.0, 1e-4}) {
      MeasureOptions o;
      o.samples = 3000;
      o.tolerance = tol;
      o.threads = 1;
      auto r0 = measure_distance(a, b, o);
      auto r1 = measure_distance(a, tree, b, o);
      ASSERT_TRUE(r0.ok() && r1.ok());
      EXPECT_EQ(r0->hausdorff, r1->hausdorff);
      EXPECT_EQ(r0->a_to_b.max, r1->a_to_b.max);
      EXPECT_EQ(r0->b_to_a.max, r1->b_to_a.max);
      EXPECT_EQ(r0->a_to_b.mean, r1->a_to_b.mean);
      EXPECT_EQ(r0->b_to_a.mean, r1->b_to_a.mean);
      EXPECT_EQ(r0->hausdorff_upper, r1->hausdorff_upper);
      EXPECT_GT(r1->hausdorff, 0.0);
    }
  }
}

TEST(Measure, TriangleAgainstDistantPoint) {
  Mesh point;
  point.add_vertex({2, 2, 3});
  const Mesh tri = single_triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  auto r = measure_distance(point, tri);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->a_to_b.samples, 1u);
  EXPECT_NEAR(r->a_to_b.max, std::sqrt(13.5), 1e-12);
  EXPECT_NEAR(r->a_to_b.upper_bound, std::sqrt(13.5), 1e-12);
  // Triangle -> point: the distance to a point is convex, so the farthest point of the triangle is corner 0.
  EXPECT_NEAR(r->b_to_a.max, std::sqrt(17.0), 1e-12);
  EXPECT_NEAR(r->b_to_a.upper_bound, std::sqrt(17.0), 1e-9);
  EXPECT_NEAR(r->hausdorff, std::sqrt(17.0), 1e-12);
  EXPECT_EQ(r->diagonal, 0.0);  // A is one point: relative values are 0, not a division by zero
  EXPECT_EQ(r->a_to_b.max_rel, 0.0);
}

TEST(Measure, AsymmetricPatchAndSheet) {
  const Mesh patch = gen::grid(3, 3);   // [0,2]^2
  const Mesh sheet = gen::grid(11, 11);  // [0,10]^2, same plane
  auto r = measure_distance(patch, sheet);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LE(r->a_to_b.max, 1e-12);
  EXPECT_LE(r->a_to_b.upper_bound, 1e-9);
  // The farthest point of the sheet from the (convex) patch is the corner (10, 10): sqrt(8^2 + 8^2).
  EXPECT_NEAR(r->b_to_a.max, std::sqrt(128.0), 1e-12);
  EXPECT_NEAR(r->b_to_a.upper_bound, std::sqrt(128.0), 1e-4 * r->diagonal + 1e-9);
  EXPECT_NEAR(r->hausdorff, std::sqrt(128.0), 1e-12);
  EXPECT_GT(r->b_to_a.mean, 1.0);
}

TEST(Measure, DegenerateTrianglesAreHandled) {
  Mesh b = gen::grid(4, 4);
  const auto v = b.add_vertex({1, 1, 0});
  b.add_triangle(v, v, v);                              // collapsed triangle
  b.add_triangle(VertexId(0), VertexId(1), VertexId(2));  // collinear sliver
  Mesh a = translated(gen::grid(4, 4), {0, 0, 1});
  a.add_triangle(VertexId(0), VertexId(0), VertexId(5));
  auto r = measure_distance(a, b);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR(r->a_to_b.max, 1.0, 1e-12);
  EXPECT_NEAR(r->a_to_b.upper_bound, 1.0, 1e-9);
  EXPECT_NEAR(r->b_to_a.max, 1.0, 1e-12);
}

// --- certified bounds on corpus pairs ---

TEST(Bounds, CorpusPairsBracketDenseSampling) {
  Mesh cow, elephant;
  if (!corpus("cow.off", cow) || !corpus("elephant-with-holes.off", elephant)) GTEST_SKIP() << "no corpus";
  struct Pair {
    const Mesh* a;
    Mesh b;
  };
  const Pair pairs[] = {{&cow, perturbed(cow, 2e-3, 5)}, {&elephant, perturbed(elephant, 1e-2, 6)}};
  for (const Pair& p : pairs) {
    MeasureOptions o;
    auto r = measure_distance(*p.a, p.b, o);
    ASSERT_TRUE(r.ok()) << r.error().message;
    const double tol = o.tolerance * r->diagonal;
    for (const auto* d : {&r->a_to_b, &r->b_to_a}) {
      EXPECT_TRUE(d->bounds_converged);
      EXPECT_LE(d->lower_bound, d->upper_bound);
      EXPECT_LE(d->upper_bound - d->lower_bound, tol);
      EXPECT_GE(d->lower_bound, d->max - 1e-15);
      EXPECT_GT(d->mean, 0);
      EXPECT_LE(d->mean, d->rms);
      EXPECT_LE(d->rms, d->max);
    }
    // Five times denser sampling (other seed) never exceeds the certified upper bound.
    MeasureOptions dense;
    dense.samples = 5 * 10 * p.a->num_faces();
    dense.seed = 12345;
    dense.tolerance = 0;
    auto dr = one_sided_distance(*p.a, p.b, dense, r->diagonal);
    ASSERT_TRUE(dr.ok());
    EXPECT_LE(dr->max, r->a_to_b.upper_bound);
    EXPECT_NEAR(dr->mean, r->a_to_b.mean, 0.02 * r->a_to_b.mean);  // the estimate is stable
  }
}

TEST(Bounds, FarApartMeshesConverge) {
  // Shapes that do not match at all: maxima sit on medial ridges where the convex bound is loose.
  const Mesh a = gen::torus(24, 12), b = translated(gen::icosphere(2, 0.7f), {0.3f, 0.2f, 0.1f});
  MeasureOptions o;
  auto r = measure_distance(a, b, o);
  ASSERT_TRUE(r.ok());
  for (const auto* d : {&r->a_to_b, &r->b_to_a}) {
    EXPECT_TRUE(d->bounds_converged);
    EXPECT_LE(d->upper_bound - d->lower_bound, o.tolerance * r->diagonal);
  }
  MeasureOptions dense;
  dense.samples = 150000;
  dense.tolerance = 0;
  dense.seed = 3;
  auto dr = measure_distance(a, b, dense);
  ASSERT_TRUE(dr.ok());
  EXPECT_LE(dr->a_to_b.max, r->a_to_b.upper_bound);
  EXPECT_LE(dr->b_to_a.max, r->b_to_a.upper_bound);
}

TEST(Measure, DeterministicAcrossThreadCounts) {
  const Mesh a = gen::torus(40, 20), b = perturbed(gen::torus(40, 20), 3e-3, 9);
  MeasureOptions o;
  o.samples = 50000;
  o.threads = 1;
  auto r1 = measure_distance(a, b, o);
  o.threads = 3;
  auto r3 = measure_distance(a, b, o);
  ASSERT_TRUE(r1.ok() && r3.ok());
  EXPECT_EQ(r1->a_to_b.max, r3->a_to_b.max);
  EXPECT_EQ(r1->a_to_b.mean, r3->a_to_b.mean);  // bit-identical: fixed blocks, summed in order
  EXPECT_EQ(r1->a_to_b.rms, r3->a_to_b.rms);
  EXPECT_EQ(r1->b_to_a.mean, r3->b_to_a.mean);
  EXPECT_EQ(r1->a_to_b.upper_bound, r3->a_to_b.upper_bound);
}

// --- bad input ---

TEST(Measure, BadInputIsACleanError) {
  const Mesh good = gen::icosphere(1);
  EXPECT_EQ(measure_distance(Mesh{}, good).error().code, ErrorCode::kInvalidInput);
  EXPECT_EQ(measure_distance(good, Mesh{}).error().code, ErrorCode::kInvalidInput);
  Mesh cloud;
  cloud.add_vertex({0, 0, 0});
  EXPECT_EQ(measure_distance(good, cloud).error().code, ErrorCode::kInvalidInput);  // B needs faces
  Mesh nan = good;
  nan.mutable_positions()[3].y = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(measure_distance(nan, good).error().code, ErrorCode::kInvalidInput);
  Mesh inf = good;
  inf.mutable_positions()[0].x = std::numeric_limits<float>::infinity();
  EXPECT_EQ(measure_distance(good, inf).error().code, ErrorCode::kInvalidInput);
  Mesh bad_index = good;
  bad_index.add_triangle(0, 1, 999);
  EXPECT_EQ(measure_distance(good, bad_index).error().code, ErrorCode::kInvalidInput);
  EXPECT_EQ(one_sided_distance(Mesh{}, good, {}, 1.0).error().code, ErrorCode::kInvalidInput);
  MeasureOptions huge;
  huge.samples = 1ull << 40;
  EXPECT_EQ(measure_distance(good, good, huge).error().code, ErrorCode::kLimit);
}

// --- colour map and renderer ---

TEST(Colormap, RampEndsAndQualityArrays) {
  EXPECT_EQ(ramp_color(0.0), (std::array<std::uint8_t, 3>{0, 0, 255}));
  EXPECT_EQ(ramp_color(1.0), (std::array<std::uint8_t, 3>{255, 0, 0}));
  EXPECT_EQ(ramp_color(0.5), (std::array<std::uint8_t, 3>{0, 255, 0}));
  EXPECT_EQ(ramp_color(-3), ramp_color(0));
  EXPECT_EQ(ramp_color(std::nan("")), ramp_color(0));
  Mesh m = gen::grid(2, 2);
  const float q[4] = {0, 1, 2, 3};
  apply_quality_colors(m, q, 1, 3);
  ASSERT_EQ(m.vertex_quality().size(), 4u);
  EXPECT_EQ(m.vertex_quality()[2], 2.0f);
  EXPECT_EQ(m.vertex_colors()[0], ramp_color(0));
  EXPECT_EQ(m.vertex_colors()[2], ramp_color(0.5));
  EXPECT_EQ(m.vertex_colors()[3], ramp_color(1));
  EXPECT_TRUE(m.validate().ok());
}

TEST(Render, DrawsTheMeshAndEncodesPng) {
  Mesh m = gen::icosphere(2);
  m.vertex_colors().assign(m.num_vertices(), {255, 0, 0});
  RenderOptions o;
  o.width = 64;
  o.height = 48;
  auto img = render_mesh(m, o);
  ASSERT_TRUE(img.ok());
  ASSERT_EQ(img->rgb.size(), 64u * 48 * 3);
  const std::size_t centre = (24 * 64 + 32) * 3;
  EXPECT_GT(img->rgb[centre], 100);   // red, lit head-on
  EXPECT_EQ(img->rgb[centre + 1], 0);
  EXPECT_EQ(img->rgb[0], 255);        // corner is background (white)
  EXPECT_EQ(img->rgb[1], 255);
  auto png = encode_png(*img);
  ASSERT_TRUE(png.ok());
  EXPECT_EQ(png->substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  o.width = 0;
  EXPECT_FALSE(render_mesh(m, o).ok());
}

// --- CLI ---

TEST(MeasureCli, JsonKeysColorAndErrors) {
  using tessera::testing::json_field;
  using tessera::testing::run_tessera;
  const fs::path dir = temp_dir();
  const std::string a = (dir / "a.off").string(), b = (dir / "b.off").string(), c = (dir / "c.ply").string();
  const std::string cloud = (dir / "cloud.off").string(), png = (dir / "c.png").string();
  ASSERT_TRUE(write_mesh(a, gen::grid(5, 5)).ok());
  ASSERT_TRUE(write_mesh(b, translated(gen::grid(9, 9, 0.5f), {0, 0, 0.5f})).ok());
  Mesh pc;
  pc.add_vertex({0, 0, 0});
  pc.add_vertex({1, 0, 0});
  ASSERT_TRUE(write_mesh(cloud, pc).ok());

  auto r = run_tessera("measure --json '" + a + "' '" + b + "' --color '" + c + "'", (dir / "r1").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* key : {"hausdorff", "diagonal", "a_to_b", "b_to_a", "max", "mean", "rms", "samples",
                          "lower_bound", "upper_bound", "seconds"})
    EXPECT_NE(r.out.find(std::string("\"") + key + "\""), std::string::npos) << key;
  std::set<std::string> keys;
  for (std::size_t p = r.out.find('"'); p != std::string::npos; p = r.out.find('"', r.out.find('"', p + 1) + 1))
    keys.insert(r.out.substr(p + 1, r.out.find('"', p + 1) - p - 1));
  EXPECT_EQ(keys, (std::set<std::string>{"hausdorff", "diagonal", "a_to_b", "b_to_a", "max", "mean", "rms",
                                         "samples", "lower_bound", "upper_bound", "seconds"}));
  EXPECT_NEAR(std::stod(json_field(r.out, "hausdorff")), 0.5, 1e-9);
  EXPECT_EQ(std::stoull(json_field(r.out, "samples")), 10u * 32);
  auto colored = read_mesh(c);
  ASSERT_TRUE(colored.ok()) << colored.error().message;
  ASSERT_EQ(colored->vertex_quality().size(), 25u);
  ASSERT_EQ(colored->vertex_colors().size(), 25u);
  for (float q : colored->vertex_quality()) EXPECT_NEAR(q, 0.5f, 1e-6f);
  EXPECT_EQ(colored->vertex_colors()[0], ramp_color(1.0));  // every vertex is at the maximum

  auto rr = run_tessera("render '" + c + "' -o '" + png + "' --width 100 --height 80 --view iso",
                        (dir / "r2").string());
  EXPECT_EQ(rr.exit_code, 0) << rr.err;
  EXPECT_EQ(tessera::testing::slurp(png).substr(0, 4), std::string("\x89PNG", 4));

  // Point cloud as A is fine; as B it is an error.
  auto pa = run_tessera("measure --json '" + cloud + "' '" + a + "'", (dir / "r3").string());
  EXPECT_EQ(pa.exit_code, 0) << pa.err;
  auto pb = run_tessera("measure '" + a + "' '" + cloud + "'", (dir / "r4").string());
  EXPECT_NE(pb.exit_code, 0);
  EXPECT_EQ(pb.err.rfind("tessera: " + cloud + ": ", 0), 0u) << pb.err;
  EXPECT_EQ(std::count(pb.err.begin(), pb.err.end(), '\n'), 1);

  const std::string missing = (dir / "missing.off").string();
  auto pm = run_tessera("measure '" + missing + "' '" + a + "'", (dir / "r5").string());
  EXPECT_NE(pm.exit_code, 0);
  EXPECT_EQ(pm.err.rfind("tessera: " + missing, 0), 0u) << pm.err;
  EXPECT_EQ(std::count(pm.err.begin(), pm.err.end(), '\n'), 1);

  // A NaN coordinate in the file: rejected with one line, no output file.
  const std::string nanfile = (dir / "nan.off").string();
  {
    std::FILE* f = std::fopen(nanfile.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("OFF\n3 1 0\n0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n", f);
    std::fclose(f);
  }
  const std::string out2 = (dir / "never.ply").string();
  auto pn = run_tessera("measure '" + nanfile + "' '" + a + "' --color '" + out2 + "'", (dir / "r6").string());
  EXPECT_NE(pn.exit_code, 0);
  EXPECT_EQ(pn.err.rfind("tessera: " + nanfile, 0), 0u) << pn.err;
  EXPECT_FALSE(fs::exists(out2));

  auto ph = run_tessera("measure --help", (dir / "r7").string());
  EXPECT_EQ(ph.exit_code, 0);
  EXPECT_NE(ph.out.find("--tolerance"), std::string::npos);
  fs::remove_all(dir);
}
