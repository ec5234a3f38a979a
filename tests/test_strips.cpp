// Stripification: the strips draw exactly the input triangles with their orientation, in both GPU forms.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli_util.h"
#include "codec_test_util.h"
#include "tessera/codec/strips/stripify.h"
#include "tessera/core/generators.h"
#include "tessera/io/mesh_io.h"

namespace tessera {
namespace {

using strips::kRestartIndex;

void expect_valid(const Mesh& m, const strips::StripifyOptions& opt = {}) {
  auto s = strips::stripify(m, opt);
  ASSERT_TRUE(s.ok()) << s.error().message;
  const auto restart = strips::to_restart_form(*s);
  const auto degen = strips::to_degenerate_form(*s);
  Status a = strips::validate_strips(m, restart, true);
  EXPECT_TRUE(a.ok()) << a.error().message;
  Status b = strips::validate_strips(m, degen, false);
  EXPECT_TRUE(b.ok()) << b.error().message;
  // Each strip on its own is a valid strip too, and the bookkeeping agrees with the index lists.
  std::size_t tris = 0;
  for (std::size_t i = 0; i < s->num_strips(); ++i) {
    tris += strips::expand_strip_indices(s->strip(i), false).size();
  }
  EXPECT_EQ(tris, s->triangles);
  EXPECT_EQ(s->face_order.size(), s->triangles);
  EXPECT_EQ(s->face_begin.size(), s->strip_begin.size());
  // Strip s of n faces with w swaps has n + 2 + w indices.
  std::uint64_t swaps = 0;
  for (std::size_t i = 0; i < s->num_strips(); ++i) {
    const std::uint64_t n = s->face_begin[i + 1] - s->face_begin[i];
    const std::uint64_t len = s->strip_begin[i + 1] - s->strip_begin[i];
    ASSERT_GE(len, n + 2);
    swaps += len - n - 2;
    if (opt.max_strip_triangles) {
      EXPECT_LE(n, opt.max_strip_triangles);
    }
  }
  EXPECT_EQ(swaps, s->swaps);
  const auto st = strips::strip_stats(*s);
  EXPECT_EQ(st.restart_indices, restart.size());
  EXPECT_EQ(st.degenerate_indices, degen.size());
}

TEST(Strips, OneTriangleIsOneStripOfThree) {
  Mesh m;
  for (int i = 0; i < 3; ++i) m.add_vertex({float(i), float(i * i), 0});
  m.add_triangle(0u, 1u, 2u);
  auto s = strips::stripify(m);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->num_strips(), 1u);
  ASSERT_EQ(s->indices.size(), 3u);
  EXPECT_EQ(s->indices, (std::vector<std::uint32_t>{0, 1, 2}));
  const auto st = strips::strip_stats(*s);
  EXPECT_DOUBLE_EQ(st.indices_per_triangle, 3.0);
  EXPECT_DOUBLE_EQ(st.indices_per_triangle_degenerate, 3.0);
  EXPECT_DOUBLE_EQ(st.mean_length, 1.0);
}

TEST(Strips, GridRowIsOneStrip) {
  for (int k : {1, 2, 5, 40}) {
    const Mesh m = gen::grid(k + 1, 2);  // one row of k cells: 2k triangles
    ASSERT_EQ(m.num_faces(), std::size_t(2 * k));
    auto s = strips::stripify(m);
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(s->num_strips(), 1u) << k;
    EXPECT_EQ(s->triangles, std::uint64_t(2 * k));
    EXPECT_EQ(s->swaps, 0u) << k;  // a row of cells with parallel diagonals is a plain zig-zag strip
    EXPECT_EQ(s->indices.size(), std::size_t(2 * k + 2)) << k;
    expect_valid(m);
  }
}

TEST(Strips, TwoTrianglesSharingAnEdgeAreFourIndices) {
  Mesh m;
  for (int i = 0; i < 4; ++i) m.add_vertex({float(i & 1), float(i >> 1), 0});
  m.add_triangle(0u, 1u, 3u);
  m.add_triangle(0u, 3u, 2u);
  auto s = strips::stripify(m);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->num_strips(), 1u);
  EXPECT_EQ(s->indices.size(), 4u);
  EXPECT_EQ(s->swaps, 0u);
  expect_valid(m);
}

TEST(Strips, FanNeedsSwaps) {
  // A fan of 4 triangles around vertex 0: a strip through it turns the same way every time.
  Mesh m;
  m.add_vertex({0, 0, 0});
  for (int i = 0; i < 5; ++i) m.add_vertex({std::cos(0.5f * i), std::sin(0.5f * i), 0});
  for (std::uint32_t i = 1; i < 5; ++i) m.add_triangle(0u, i, i + 1);
  auto s = strips::stripify(m);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->num_strips(), 1u);
  EXPECT_EQ(s->swaps, 1u);  // 4 triangles: 6 vertices + 1 swap
  EXPECT_EQ(s->indices.size(), 7u);
  expect_valid(m);
}

TEST(Strips, GeneratedMeshes) {
  expect_valid(gen::icosphere(3));
  expect_valid(gen::torus(24, 12));
  expect_valid(gen::genus_surface(3, 3));
  expect_valid(gen::grid(30, 17));
  expect_valid(gen::two_parts_one_vertex());
  expect_valid(gen::fin());
  expect_valid(gen::triangle_soup(200, 7));
  strips::StripifyOptions opt;
  opt.max_strip_triangles = 12;
  opt.follow_previous = true;
  opt.grow_backward = false;
  expect_valid(gen::icosphere(3), opt);
  expect_valid(gen::torus(24, 12), opt);
  expect_valid(gen::fin(), opt);
}

TEST(Strips, SoupIsOneStripPerTriangle) {
  const Mesh m = gen::triangle_soup(50, 3);
  auto s = strips::stripify(m);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->num_strips(), 50u);
  EXPECT_EQ(s->indices.size(), 150u);
  EXPECT_EQ(strips::strip_stats(*s).restart_indices, 150u + 49u);
}

TEST(Strips, DegenerateDuplicateAndFlippedFaces) {
  Mesh m = gen::grid(5, 5);
  m.add_triangle(0u, 0u, 1u);  // degenerate: dropped
  m.add_triangle(1u, 2u, 7u);  // a duplicate with a flipped orientation of nothing in particular
  m.add_triangle(2u, 1u, 7u);
  const auto t = m.triangle(FaceId(3));
  m.add_triangle(t[0], t[1], t[2]);  // exact duplicate
  auto s = strips::stripify(m);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->dropped_degenerate, 1u);
  EXPECT_EQ(s->triangles, m.num_faces() - 1);
  expect_valid(m);
}

TEST(Strips, ValidationCatchesErrors) {
  const Mesh m = gen::grid(4, 4);
  auto s = strips::stripify(m);
  ASSERT_TRUE(s.ok());
  auto idx = strips::to_restart_form(*s);
  ASSERT_TRUE(strips::validate_strips(m, idx, true).ok());
  // Flip the winding of the first strip by repeating its first index: orientation differs.
  auto flipped = idx;
  flipped.insert(flipped.begin(), flipped[0]);
  EXPECT_FALSE(strips::validate_strips(m, flipped, true).ok());
  // Drop the last index: one triangle missing.
  auto shorter = idx;
  shorter.pop_back();
  EXPECT_FALSE(strips::validate_strips(m, shorter, true).ok());
  // Out-of-range index.
  auto bad = idx;
  bad[1] = 1000;
  EXPECT_FALSE(strips::validate_strips(m, bad, true).ok());
}

TEST(Strips, RejectsPolygons) {
  auto s = strips::stripify(gen::cube_quads());
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kUnsupported);
}

TEST(Strips, Corpus) {
  if (tessera::testing::corpus_paths().empty()) GTEST_SKIP() << "no corpus";
  const int n = tessera::testing::for_each_corpus_mesh(
      [](const Mesh& m) {
        expect_valid(m);
        auto s = strips::stripify(m);
        ASSERT_TRUE(s.ok());
        EXPECT_LE(strips::strip_stats(*s).indices_per_triangle, 1.6);  // the target
      },
      0);
  EXPECT_GT(n, 0);
}

TEST(StripsCli, WritesBothFormsAndJson) {
  const std::string dir = ::testing::TempDir();
  const std::string in = dir + "/strips_torus.off", out = dir + "/strips_torus.txt";
  const Mesh m = gen::torus(16, 9);
  ASSERT_TRUE(write_mesh(in, m).ok());
  for (bool degenerate : {false, true}) {
    auto r = tessera::testing::run_tessera("strip '" + in + "' -o '" + out + "' --json" +
                                               (degenerate ? " --degenerate" : ""),
                                           dir + "/strips_cli");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const char* key : {"strips", "mean_length", "indices_per_triangle", "indices_per_triangle_degenerate"})
      EXPECT_NE(tessera::testing::json_field(r.out, key), "") << key;
    std::istringstream text(tessera::testing::slurp(out));
    std::string magic, form, w;
    int version = 0;
    std::uint64_t v = 0, t = 0, ns = 0, ni = 0;
    text >> magic >> version >> form >> w >> v >> w >> t >> w >> ns >> w >> ni;
    EXPECT_EQ(magic, "tessera-strips");
    EXPECT_EQ(form, degenerate ? "degenerate" : "restart");
    EXPECT_EQ(v, m.num_vertices());
    EXPECT_EQ(t, m.num_faces());
    EXPECT_EQ(std::to_string(ns), tessera::testing::json_field(r.out, "strips"));
    std::string line;
    std::getline(text, line);
    std::vector<std::uint32_t> idx;
    std::size_t lines = 0;
    while (std::getline(text, line)) {
      if (line.empty()) continue;
      if (lines++ && !degenerate) idx.push_back(kRestartIndex);
      std::istringstream ls(line);
      std::uint32_t x;
      while (ls >> x) idx.push_back(x);
    }
    EXPECT_EQ(lines, degenerate ? 1u : ns);
    EXPECT_EQ(idx.size(), ni);
    Status ok = strips::validate_strips(m, idx, !degenerate);
    EXPECT_TRUE(ok.ok()) << ok.error().message;
  }
  auto bad = tessera::testing::run_tessera("strip '" + dir + "/missing.off' -o '" + out + "'", dir + "/strips_cli");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("tessera: "), std::string::npos);
}

}  // namespace
}  // namespace tessera
