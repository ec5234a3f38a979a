// `--codec surgery` (codec/surgery/): lossless round trips on generated, awkward and corpus meshes, the exact
// topological figures of the cut (2g jump edges on a genus-g surface, one piece per component), the least-squares
// tree predictor on sequences with an analytic answer, and decoder safety on every prefix and on byte flips.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "codec_test_util.h"
#include "tessera/codec/codec.h"
#include "tessera/codec/surgery/surgery.h"
#include "tessera/codec/verify.h"
#include "tessera/core/generators.h"
#include "tessera/io/mesh_io.h"

using namespace tessera;
using tessera::testing::as_bytes;
using tessera::testing::extra_value;

namespace {

EncodeStats round_trip(const Mesh& in, int bits = 12) {
  return tessera::testing::round_trip_with(in, tessera::testing::codec_options(CodecId::kSurgery, bits));
}

TEST(Surgery, ClosedSurfacesOfAnyGenus) {
  auto st = round_trip(gen::icosphere(3));
  EXPECT_EQ(extra_value(st, "pieces"), 1);
  EXPECT_EQ(extra_value(st, "jump_edges"), 0);
  st = round_trip(gen::torus(30, 12));
  EXPECT_EQ(extra_value(st, "jump_edges"), 2);
  // The reported split covers the connectivity section exactly.
  const double split = extra_value(st, "vst_bits_per_vertex") + extra_value(st, "jump_bits_per_vertex") +
                       extra_value(st, "triangle_tree_bits_per_vertex") + extra_value(st, "marching_bits_per_vertex") +
                       extra_value(st, "meta_bits_per_vertex");
  EXPECT_NEAR(split * double(st.vertices), double(st.connectivity_bits), 1e-6);
  EXPECT_GT(extra_value(st, "parallelogram_geometry_bits_per_vertex"), 0);
  for (int g = 0; g <= 5; ++g) {
    SCOPED_TRACE(g);
    st = round_trip(gen::genus_surface(g, 3));
    EXPECT_EQ(extra_value(st, "pieces"), 1);
    EXPECT_EQ(extra_value(st, "jump_edges"), 2 * g);
  }
  round_trip(gen::icosphere(1), 1);
  round_trip(gen::icosphere(1), 4);
  round_trip(gen::icosphere(1), 24);
}

TEST(Surgery, BoundariesAndNonManifoldInput) {
  auto st = round_trip(gen::grid(20, 13));
  EXPECT_EQ(extra_value(st, "pieces"), 1);  // the hole closed by a dummy vertex: a sphere
  EXPECT_EQ(extra_value(st, "jump_edges"), 0);
  st = round_trip(gen::two_parts_one_vertex());
  EXPECT_EQ(extra_value(st, "pieces"), 2);
  st = round_trip(gen::fin());
  EXPECT_EQ(extra_value(st, "pieces"), 3);  // every fin triangle is cut free
  st = round_trip(gen::triangle_soup(64, 9));
  EXPECT_EQ(extra_value(st, "pieces"), 64);
  Mesh one;
  one.add_vertex({0, 0, 0});
  one.add_vertex({1, 0, 0});
  one.add_vertex({0, 1, 0});
  one.add_triangle(0u, 1u, 2u);
  st = round_trip(one);
  EXPECT_EQ(extra_value(st, "pieces"), 1);
}

TEST(Surgery, AwkwardInputs) {
  Mesh m = tessera::testing::awkward_grid_mesh();
  m.add_vertex({-3, 3, 3});
  round_trip(m);
  Mesh torus = gen::torus(8, 6);
  for (std::uint32_t f = 0; f < 6; ++f) {
    const auto x = torus.triangle(FaceId(f));
    torus.add_triangle(x[0], x[1], x[2]);  // duplicated band of a genus-1 surface
  }
  round_trip(torus);
  Mesh empty;
  const auto st = round_trip(empty);
  EXPECT_EQ(st.vertices, 0u);
  Mesh only_points;
  only_points.add_vertex({1, 2, 3});
  only_points.add_vertex({1, 2, 4});
  round_trip(only_points);
  Mesh only_degenerate;
  for (int i = 0; i < 3; ++i) only_degenerate.add_vertex({float(i), 0, 0});
  only_degenerate.add_triangle(0u, 1u, 1u);
  round_trip(only_degenerate);
}

TEST(Surgery, Corpus) {
  if (tessera::testing::corpus_paths().empty()) GTEST_SKIP() << "no corpus";
  const int n = tessera::testing::for_each_corpus_mesh([](const Mesh& m) {
    const auto st = round_trip(m);
    // The seed's range for topological surgery is 2.5-7 bits/vertex; we must not be above it.
    EXPECT_LE(double(st.connectivity_bits) / double(st.vertices), 7.0);
  });
  EXPECT_GT(n, 0);
}

// A chain 0 <- 1 <- 2 <- ... as vertex tree, positions given per vertex.
codec::surgery::Ancestry chain(std::size_t n) {
  std::vector<std::uint32_t> parent(n), final_of(n);
  for (std::size_t v = 0; v < n; ++v) {
    parent[v] = v ? static_cast<std::uint32_t>(v - 1) : 0xFFFFFFFFu;
    final_of[v] = static_cast<std::uint32_t>(v);
  }
  return codec::surgery::make_ancestry(parent, final_of, n);
}

TEST(Surgery, TreePredictorLinearExtrapolationIsExact) {
  // Vertices on a line: x_v = 2 x_parent - x_grandparent, i.e. mu_2 = -1 in x_v = x_a1 + mu_2 (x_a2 - x_a1).
  const std::size_t n = 50;
  std::vector<codec::IVec3> q(n);
  for (std::size_t v = 0; v < n; ++v)
    q[v] = {static_cast<std::int32_t>(5 + 3 * v), static_cast<std::int32_t>(2 * v), 7};
  const auto a = chain(n);
  EXPECT_EQ(a.count[0], 0);
  EXPECT_EQ(a.count[1], 1);
  EXPECT_EQ(a.count[2], 2);
  EXPECT_EQ(a.count[10], 4);
  EXPECT_EQ(a.anc[10][0], 9u);
  EXPECT_EQ(a.anc[10][3], 6u);
  const auto mu = codec::surgery::fit_coefficients(q, a, 2);
  ASSERT_EQ(mu.size(), 1u);
  EXPECT_NEAR(mu[0], -1.0, 1e-12);
  EXPECT_TRUE(codec::surgery::fit_coefficients(q, a, 1).empty());
  // Collinear ancestors make the order-3 system singular: zeros, not garbage.
  const auto mu3 = codec::surgery::fit_coefficients(q, a, 3);
  ASSERT_EQ(mu3.size(), 2u);
  EXPECT_EQ(mu3[0], 0.0);
  EXPECT_EQ(mu3[1], 0.0);
}

TEST(Surgery, TreePredictorQuadraticExtrapolationIsExact) {
  // (v, v^2, 3v): every coordinate obeys x_v = 3 x_{v-1} - 3 x_{v-2} + x_{v-3}: mu_2 = -3, mu_3 = 1.
  const std::size_t n = 40;
  std::vector<codec::IVec3> q(n);
  for (std::size_t v = 0; v < n; ++v)
    q[v] = {static_cast<std::int32_t>(v), static_cast<std::int32_t>(v * v), static_cast<std::int32_t>(3 * v)};
  const auto a = chain(n);
  const auto mu = codec::surgery::fit_coefficients(q, a, 3);
  ASSERT_EQ(mu.size(), 2u);
  EXPECT_NEAR(mu[0], -3.0, 1e-9);
  EXPECT_NEAR(mu[1], 1.0, 1e-9);
  int order = 0;
  const std::string s = codec::surgery::encode_tree_geometry(q, a, 4095, &order);
  EXPECT_GE(order, 3);
  std::vector<codec::IVec3> back;
  ASSERT_TRUE(codec::surgery::decode_tree_geometry(as_bytes(s), a, n, 4095, back).ok());
  EXPECT_EQ(back, q);
  // Exact prediction: all but the first three vertices cost almost nothing.
  EXPECT_LT(s.size(), 40u);
}

TEST(Surgery, PrefixesAndByteFlips) {
  Mesh m = gen::genus_surface(2, 1);
  m.add_triangle(0u, 0u, 1u);
  m.add_vertex({9, 9, 9});
  const Mesh fin = gen::fin();
  for (const Mesh* mesh : std::vector<const Mesh*>{&m, &fin}) {
    EncodeOptions opt;
    opt.codec = CodecId::kSurgery;
    auto enc = encode_mesh(*mesh, opt);
    ASSERT_TRUE(enc.ok());
    tessera::testing::expect_prefixes_rejected(*enc);
    tessera::testing::expect_flips_handled(*enc, 3000, 5, 3);
  }
}

}  // namespace
