// `--codec shelling` (codec/shelling): exact code counts where the shelling can be derived by hand or from
// Euler's formula, lossless round trips through encode_mesh / decode_mesh (verify_round_trip) on generated,
// awkward and corpus meshes, the seed's bits-per-vertex figures, and decoder safety on prefixes and byte flips.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "codec_test_util.h"
#include "tessera/codec/codec.h"
#include "tessera/codec/shelling/shelling.h"
#include "tessera/codec/verify.h"
#include "tessera/core/generators.h"
#include "tessera/core/topology.h"
#include "tessera/io/mesh_io.h"

using namespace tessera;
using tessera::testing::as_bytes;

namespace {

EncodeStats round_trip(const Mesh& in, int bits = 12) {
  return tessera::testing::round_trip_with(in, tessera::testing::codec_options(CodecId::kShelling, bits));
}

// The coder alone: encode, decode, compare the decoder's statistics with the encoder's, return them.
shelling::ShellingStats coder_stats(const Mesh& m, int context = 2, bool fifo = false) {
  shelling::ShellingOptions opt;
  opt.context = context;
  opt.fifo = fifo;
  auto e = shelling::encode_shelling(m, opt);
  EXPECT_TRUE(e.ok());
  if (!e.ok()) return {};
  auto d = shelling::decode_shelling(as_bytes(e->bytes), m.num_faces(), m.num_vertices());
  EXPECT_TRUE(d.ok()) << (d.ok() ? "" : d.error().message);
  if (!d.ok()) return {};
  const auto& s = e->stats;
  const auto& t = d->stats;
  EXPECT_EQ(d->triangles.size(), m.num_faces());
  EXPECT_EQ(d->vertices, e->vertex_order.size());
  EXPECT_EQ(s.codes, t.codes);
  EXPECT_EQ(s.skip, t.skip);
  EXPECT_EQ(s.vertex, t.vertex);
  EXPECT_EQ(s.left, t.left);
  EXPECT_EQ(s.right, t.right);
  EXPECT_EQ(s.escapes, t.escapes);
  EXPECT_EQ(s.restarts, t.restarts);
  EXPECT_EQ(s.seeds, t.seeds);
  EXPECT_EQ(s.codes, s.skip + s.vertex + s.left + s.right);
  // Every non-degenerate face is a seed or one non-SKIP code.
  EXPECT_EQ(s.seeds + s.vertex + s.left + s.right, m.num_faces() - s.degenerate);
  // Decoded faces are the input's in the encoder's numbering.
  for (std::size_t i = 0; i < d->triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) EXPECT_LT(d->triangles[i][k], d->vertices);
  }
  return s;
}

Mesh tetrahedron() {
  Mesh m;
  m.add_vertex({0, 0, 0});
  m.add_vertex({1, 0, 0});
  m.add_vertex({0, 1, 0});
  m.add_vertex({0, 0, 1});
  m.add_triangle(0u, 2u, 1u);
  m.add_triangle(0u, 1u, 3u);
  m.add_triangle(1u, 2u, 3u);
  m.add_triangle(2u, 0u, 3u);
  return m;
}

TEST(Shelling, TetrahedronCodesByHand) {
  // Seed (0,2,1); its edges are stacked 0->2, 2->1, 1->0. Edge 1->0 sees vertex 3: VERTEX, stacking 1->3 and
  // 3->0. Edge 3->0 sees (2,0,3), which closes with 2 after the edge's end: RIGHT, leaving the cycle 2,1,3 whose
  // edge 3->2 sees the last triangle (1,2,3): a LEFT that closes the cycle. No SKIP, no escape.
  const auto s = coder_stats(tetrahedron());
  EXPECT_EQ(s.seeds, 1u);
  EXPECT_EQ(s.codes, 3u);
  EXPECT_EQ(s.vertex, 1u);
  EXPECT_EQ(s.left, 1u);
  EXPECT_EQ(s.right, 1u);
  EXPECT_EQ(s.skip, 0u);
  EXPECT_EQ(s.escapes, 0u);
}

TEST(Shelling, SphereCountsFollowEuler) {
  // Closed genus 0: one seed (3 vertices), one VERTEX per further vertex, no escape, and the remaining
  // F - 1 - (V - 3) triangles are LEFT / RIGHT closures.
  for (int level = 0; level <= 8; ++level) {
    SCOPED_TRACE(level);
    const Mesh m = gen::icosphere(level % 5);
    const auto s = coder_stats(m, 2, level > 4);  // LIFO and FIFO order
    const std::uint64_t v = m.num_vertices(), f = m.num_faces();
    EXPECT_EQ(s.seeds, 1u);
    EXPECT_EQ(s.restarts, 0u);
    EXPECT_EQ(s.escapes, 0u);
    EXPECT_EQ(s.vertex, v - 3);
    EXPECT_EQ(s.left + s.right, f - 1 - (v - 3));
    EXPECT_EQ(s.vertices, v);
    // The paper's bound: at most 6 bits per vertex with fixed 2-bit codes.
    EXPECT_LE(2.0 * double(s.codes), 6.0 * double(v));
  }
  const auto g0 = coder_stats(gen::genus_surface(0, 3));
  EXPECT_EQ(g0.escapes, 0u);
  EXPECT_EQ(g0.seeds, 1u);
}

TEST(Shelling, DiskAndSoupCounts) {
  // A disk shells like a sphere: one seed, every other vertex by VERTEX, no escape. (Boundary edges cost a
  // SKIP when examined; those still queued when the last face is out are never examined.)
  const Mesh g = gen::grid(9, 6);
  const auto s = coder_stats(g);
  EXPECT_EQ(s.seeds, 1u);
  EXPECT_EQ(s.escapes, 0u);
  EXPECT_EQ(s.vertex, g.num_vertices() - 3);
  EXPECT_EQ(s.left + s.right, g.num_faces() - 1 - (g.num_vertices() - 3));
  // Soup: each triangle is its own piece of three new vertices; the edges of all but the last seed are
  // examined once and skipped.
  const auto t = coder_stats(gen::triangle_soup(50, 3));
  EXPECT_EQ(t.seeds, 50u);
  EXPECT_EQ(t.codes, 3u * 49);
  EXPECT_EQ(t.skip, 3u * 49);
  EXPECT_EQ(t.vertices, 150u);
  // Two tetrahedra sharing a vertex: two pieces of three codes each, the second seed names the shared vertex.
  const auto b = coder_stats(gen::two_parts_one_vertex());
  EXPECT_EQ(b.seeds, 2u);
  EXPECT_EQ(b.codes, 6u);
  EXPECT_EQ(b.vertices, 7u);
}

TEST(Shelling, HandlesCostEscapes) {
  // A handle cannot be shelled: its cycle is split and merged again by escapes (at least two per handle);
  // a sphere needs none. Every vertex is still sent exactly once.
  for (int g = 1; g <= 5; ++g) {
    SCOPED_TRACE(g);
    const Mesh m = gen::genus_surface(g, 3);
    const auto s = coder_stats(m);
    EXPECT_GE(s.escapes, 2u * g);
    EXPECT_EQ(s.vertex - s.escapes + 3 * s.seeds, m.num_vertices());
  }
  const auto t = coder_stats(gen::torus(24, 10));
  EXPECT_GE(t.escapes, 2u);
  EXPECT_EQ(t.vertex - t.escapes + 3, 240u);
}

TEST(Shelling, ContextModesAndOrdersRoundTrip) {
  const Mesh m = gen::genus_surface(2, 3);
  for (int c = 0; c <= 2; ++c) {
    coder_stats(m, c, false);
    coder_stats(m, c, true);
  }
  // FIFO grows rings, which the paper's fixed 2-bit codes like: fewer codes than LIFO on a sphere.
  const Mesh s = gen::icosphere(3);
  EXPECT_LT(coder_stats(s, 2, true).codes, coder_stats(s, 2, false).codes);
  shelling::ShellingOptions bad;
  bad.context = 3;
  EXPECT_FALSE(shelling::encode_shelling(m, bad).ok());
}

TEST(Shelling, GeneratedMeshesRoundTrip) {
  round_trip(gen::icosphere(3));
  round_trip(gen::torus(30, 12));
  for (int g = 0; g <= 5; ++g) round_trip(gen::genus_surface(g, 3));
  round_trip(gen::grid(20, 13));
  round_trip(gen::fin());
  round_trip(gen::two_parts_one_vertex());
  round_trip(gen::triangle_soup(64, 9));
  round_trip(gen::icosphere(1), 4);
  round_trip(gen::icosphere(1), 24);
  round_trip(tetrahedron());
}

TEST(Shelling, AwkwardInputsRoundTrip) {
  Mesh m = gen::grid(7, 5);
  m.add_triangle(0u, 0u, 1u);  // degenerate
  m.add_triangle(2u, 2u, 2u);
  const auto t = m.triangle(FaceId(5));
  m.add_triangle(t[0], t[1], t[2]);  // duplicate
  m.add_triangle(t[0], t[1], t[2]);  // triplicate
  m.add_triangle(t[1], t[0], t[2]);  // flipped duplicate
  m.add_vertex({3, 3, 3});           // isolated
  m.add_vertex({4, 3, 3});
  m.add_triangle(35u, 35u, 36u);     // degenerate face on otherwise unused vertices
  round_trip(m);
  const auto s = coder_stats(m);
  EXPECT_EQ(s.degenerate, 3u);
  // A fin with a fourth sheet and an opposite-orientation pair (a two-triangle "pillow").
  Mesh f = gen::fin();
  f.add_triangle(1u, 0u, 4u);
  f.add_triangle(0u, 2u, 3u);
  round_trip(f);
  coder_stats(f);
  Mesh empty;
  round_trip(empty);
  Mesh one;
  one.add_vertex({0, 0, 0});
  one.add_vertex({1, 0, 0});
  one.add_vertex({0, 1, 0});
  one.add_triangle(0u, 1u, 2u);
  round_trip(one);
  EXPECT_EQ(coder_stats(one).codes, 0u);
  Mesh only_points;
  only_points.add_vertex({1, 2, 3});
  only_points.add_vertex({1, 2, 4});
  round_trip(only_points);
  // Inconsistently oriented neighbours (a Moebius-like flip): the flipped edge is simply not glued.
  Mesh flip = gen::grid(4, 4);
  Mesh flipped;
  for (auto p : flip.positions()) flipped.add_vertex(p);
  for (std::size_t i = 0; i < flip.num_faces(); ++i) {
    const auto x = flip.triangle(FaceId(static_cast<std::uint32_t>(i)));
    if (i % 3 == 1) flipped.add_triangle(x[0], x[2], x[1]);
    else flipped.add_triangle(x[0], x[1], x[2]);
  }
  round_trip(flipped);
  coder_stats(flipped);
}

TEST(Shelling, RandomlyDamagedMeshesRoundTrip) {
  // Holes, flipped and duplicated faces, and vertices welded together (non-manifold edges and vertices, pinches,
  // handles): whatever the damage, every face comes back.
  std::mt19937 rng(21);
  for (int trial = 0; trial < 40; ++trial) {
    SCOPED_TRACE(trial);
    const Mesh base = trial % 2 ? gen::genus_surface(1 + trial % 3, 1) : gen::torus(8 + trial % 5, 5);
    Mesh m;
    for (auto p : base.positions()) m.add_vertex(p);
    std::vector<std::uint32_t> weld(base.num_vertices());
    for (std::uint32_t v = 0; v < weld.size(); ++v) weld[v] = rng() % 9 == 0 ? rng() % weld.size() : v;
    for (std::size_t f = 0; f < base.num_faces(); ++f) {
      const auto t = base.triangle(FaceId(static_cast<std::uint32_t>(f)));
      std::uint32_t a = weld[t[0].value], b = weld[t[1].value], c = weld[t[2].value];
      const unsigned r = rng() % 20;
      if (r == 0) continue;                 // hole
      if (r == 1) std::swap(b, c);          // flipped
      m.add_triangle(a, b, c);
      if (r == 2) m.add_triangle(a, b, c);  // duplicate
    }
    round_trip(m);
    coder_stats(m, 2, trial % 4 == 3);
  }
}

TEST(Shelling, Corpus) {
  if (tessera::testing::corpus_paths().empty()) GTEST_SKIP() << "no corpus";
  const int seen = tessera::testing::for_each_corpus_mesh([](const Mesh& m) {
    const auto st = round_trip(m);
    const auto topo = analyze_topology(m);
    ASSERT_TRUE(topo.ok());
    const double bpv = double(st.connectivity_bits) / double(st.vertices);
    // The seed's figures (slides 50 and 52).
    EXPECT_LE(bpv, topo->genus == 0 && topo->boundary_loops == 0 ? 4.5 : 5.5);
  });
  EXPECT_GT(seen, 0);
}

TEST(Shelling, PrefixesAndByteFlipsDecodeCleanly) {
  Mesh m = gen::genus_surface(2, 1);
  m.add_triangle(0u, 0u, 1u);
  m.add_vertex({5, 5, 5});
  EncodeOptions opt;
  opt.codec = CodecId::kShelling;
  auto enc = encode_mesh(m, opt);
  ASSERT_TRUE(enc.ok());
  tessera::testing::expect_prefixes_rejected(*enc);
  tessera::testing::expect_flips_handled(*enc, 1000, 5, 3);
}

TEST(Shelling, CoderRejectsGarbage) {
  const Mesh m = gen::torus(9, 7);
  auto e = shelling::encode_shelling(m);
  ASSERT_TRUE(e.ok());
  const std::string& s = e->bytes;
  // Every prefix of the bare connectivity stream.
  for (std::size_t n = 0; n < s.size(); ++n) {
    EXPECT_FALSE(shelling::decode_shelling(as_bytes(s.substr(0, n)), m.num_faces(), m.num_vertices()).ok()) << n;
  }
  // Byte flips and random streams: a clean error or triangles within the declared bounds.
  std::mt19937 rng(7);
  for (int i = 0; i < 2000; ++i) {
    std::string b = s;
    if (i % 4 == 3) {
      for (auto& c : b) c = static_cast<char>(rng());
      b[0] = static_cast<char>(rng() % 3);
    } else {
      b[rng() % b.size()] ^= static_cast<char>(1u << (rng() % 8));
    }
    auto d = shelling::decode_shelling(as_bytes(b), m.num_faces(), m.num_vertices());
    if (!d.ok()) continue;
    EXPECT_EQ(d->triangles.size(), m.num_faces());
    for (const auto& t : d->triangles)
      for (auto v : t) EXPECT_LT(v, m.num_vertices());
  }
  // Header counts the stream cannot justify.
  EXPECT_FALSE(shelling::decode_shelling(as_bytes(s), 1u << 30, 1u << 30).ok());
  EXPECT_FALSE(shelling::decode_shelling(as_bytes(s), m.num_faces(), 5).ok());
}

}  // namespace
