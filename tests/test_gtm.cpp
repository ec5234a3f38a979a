// Deering's generalized triangle mesh: command semantics, lossless round trips, bits/vertex, hostile streams.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "codec_test_util.h"
#include "tessera/codec/gtm/gtm.h"
#include "tessera/core/generators.h"
#include "tessera/io/mesh_io.h"

namespace tessera {
namespace {

using Tri = std::array<std::uint32_t, 3>;

Tri canonical(Tri t) {
  std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
  return t;
}

std::vector<Tri> mesh_triangles(const Mesh& m) {
  std::vector<Tri> out;
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    const auto t = m.triangle(FaceId(static_cast<std::uint32_t>(f)));
    out.push_back(canonical({t[0].value, t[1].value, t[2].value}));
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<Tri> mapped(const std::vector<Tri>& tris, const std::vector<std::uint32_t>& order) {
  std::vector<Tri> out;
  for (const Tri& t : tris) out.push_back(canonical({order.at(t[0]), order.at(t[1]), order.at(t[2])}));
  std::sort(out.begin(), out.end());
  return out;
}

// Encodes, decodes and checks the triangles (with orientation) come back; returns the coded bits per vertex.
double round_trip(const Mesh& m, const gtm::GtmOptions& opt = {}) {
  auto prog = gtm::build_gtm(m, opt);
  EXPECT_TRUE(prog.ok()) << prog.error().message;
  if (!prog.ok()) return 0;
  EXPECT_EQ(prog->triangles, m.num_faces());
  auto replay = gtm::run_gtm(prog->commands);
  EXPECT_TRUE(replay.ok()) << replay.error().message;
  if (!replay.ok()) return 0;
  const auto want = mesh_triangles(m);
  EXPECT_EQ(mapped(*replay, prog->vertex_order), want);
  std::string bytes;
  gtm::write_gtm(*prog, bytes);
  const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
  auto dec = gtm::read_gtm({data, bytes.size()}, m.num_faces(), m.num_vertices());
  EXPECT_TRUE(dec.ok()) << dec.error().message;
  if (!dec.ok()) return 0;
  EXPECT_EQ(dec->vertices, prog->vertex_order.size());
  EXPECT_EQ(mapped(dec->triangles, prog->vertex_order), want);
  EXPECT_EQ(dec->commands.size(), prog->commands.size());
  for (std::size_t i = 0; i < std::min(dec->commands.size(), prog->commands.size()); ++i) {
    EXPECT_EQ(dec->commands[i].ref, prog->commands[i].ref) << i;
    EXPECT_EQ(dec->commands[i].push, prog->commands[i].push) << i;
  }
  // The buffer is only ever referenced at a depth below 16, and every vertex is new exactly once.
  std::size_t news = 0;
  for (const auto& c : prog->commands) {
    EXPECT_LT(c.depth, gtm::kBufferSize);
    news += c.ref == gtm::Ref::kNew;
  }
  EXPECT_EQ(news, prog->vertex_order.size());
  return prog->vertex_order.empty() ? 0.0 : 8.0 * double(bytes.size()) / double(prog->vertex_order.size());
}

gtm::Command cmd(gtm::Code code, gtm::Ref ref, bool push, std::uint32_t vertex_or_depth = 0) {
  gtm::Command c;
  c.code = code;
  c.ref = ref;
  c.push = push;
  if (ref == gtm::Ref::kBuffer) c.depth = static_cast<std::uint8_t>(vertex_or_depth);
  else c.vertex = vertex_or_depth;
  return c;
}

TEST(Gtm, CommandSemanticsLikeSlide42) {
  using gtm::Code;
  using gtm::Ref;
  // R 0 P RO 1 RO 2 P RO 3 RO 4 RM 5 RM -2 ("-1" is the top of the buffer, vertex 2; "-2" is vertex 0)
  const std::vector<gtm::Command> cmds = {
      cmd(Code::kRestart, Ref::kNew, true, 0),       cmd(Code::kReplaceOldest, Ref::kNew, false, 1),
      cmd(Code::kReplaceOldest, Ref::kNew, true, 2), cmd(Code::kReplaceOldest, Ref::kNew, false, 3),
      cmd(Code::kReplaceOldest, Ref::kNew, false, 4), cmd(Code::kReplaceMiddle, Ref::kNew, false, 5),
      cmd(Code::kReplaceMiddle, Ref::kBuffer, false, 1)};
  auto tris = gtm::run_gtm(cmds);
  ASSERT_TRUE(tris.ok()) << tris.error().message;
  // (0,1,2); RO 3 -> regs (1,2,3) flipped -> (2,1,3); RO 4 -> (2,3,4); RM 5 -> (2,4,5); RM -2 = vertex 0 -> (2,5,0)
  const std::vector<Tri> want = {{0, 1, 2}, {2, 1, 3}, {2, 3, 4}, {2, 4, 5}, {2, 5, 0}};
  EXPECT_EQ(*tris, want);
  EXPECT_EQ(gtm::format_gtm(cmds), "R 0 P RO 1 RO 2 P RO 3 RO 4 RM 5 RM -2");
  // The flipped restart draws its first triangle as (1, 0, 2).
  auto flipped = gtm::run_gtm(std::vector<gtm::Command>{cmd(Code::kRestartFlipped, Ref::kNew, false),
                                                        cmd(Code::kReplaceOldest, Ref::kNew, false),
                                                        cmd(Code::kReplaceOldest, Ref::kNew, false)});
  ASSERT_TRUE(flipped.ok());
  EXPECT_EQ(*flipped, (std::vector<Tri>{{1, 0, 2}}));
}

TEST(Gtm, ImpossibleCommandsAreErrors) {
  using gtm::Code;
  using gtm::Ref;
  // Continuation with no strip.
  EXPECT_FALSE(gtm::run_gtm(std::vector<gtm::Command>{cmd(Code::kReplaceOldest, Ref::kNew, false)}).ok());
  // Buffer reference to an empty slot.
  EXPECT_FALSE(gtm::run_gtm(std::vector<gtm::Command>{cmd(Code::kRestart, Ref::kBuffer, false, 0)}).ok());
  // Global reference to a vertex not yet decoded.
  EXPECT_FALSE(gtm::run_gtm(std::vector<gtm::Command>{cmd(Code::kRestart, Ref::kGlobal, false, 0)}).ok());
  // Stream ending inside a restart.
  EXPECT_FALSE(gtm::run_gtm(std::vector<gtm::Command>{cmd(Code::kRestart, Ref::kNew, false)}).ok());
}

TEST(Gtm, OneTriangle) {
  Mesh m;
  for (int i = 0; i < 3; ++i) m.add_vertex({float(i), 0, float(i % 2)});
  m.add_triangle(2u, 0u, 1u);
  auto prog = gtm::build_gtm(m);
  ASSERT_TRUE(prog.ok());
  ASSERT_EQ(prog->commands.size(), 3u);
  EXPECT_EQ(gtm::gtm_stats(*prog).strips, 1u);
  round_trip(m);
}

TEST(Gtm, GeneratedMeshesRoundTrip) {
  round_trip(gen::icosphere(3));
  round_trip(gen::torus(30, 14));
  round_trip(gen::genus_surface(2, 3));
  round_trip(gen::grid(25, 19));
  round_trip(gen::two_parts_one_vertex());
  round_trip(gen::fin());
  round_trip(gen::triangle_soup(100, 5));
  // Degenerate, duplicate and flipped-duplicate faces, and an unreferenced vertex.
  round_trip(tessera::testing::awkward_grid_mesh());
  // Other option settings stay lossless.
  gtm::GtmOptions o;
  o.strip_triangles = 0;
  o.push_window = 1000;
  o.refresh_depth = 16;
  round_trip(gen::icosphere(2), o);
  o.strip_triangles = 3;
  o.push_window = 0;
  round_trip(gen::torus(12, 9), o);
}

TEST(Gtm, CorpusBitsPerVertex) {
  if (tessera::testing::corpus_paths().empty()) GTEST_SKIP() << "no corpus";
  const int n = tessera::testing::for_each_corpus_mesh(
      [](const Mesh& m, const std::string& name) {
        const double bpv = round_trip(m);
        std::printf("  %-24s gtm %.2f bits/vertex\n", name.c_str(), bpv);
        EXPECT_LE(bpv, 11.0);  // the seed's figure for Deering's method
      },
      0);
  EXPECT_GT(n, 0);
}

TEST(Gtm, TruncatedAndCorruptedStreams) {
  const Mesh m = gen::torus(10, 8);
  auto prog = gtm::build_gtm(m);
  ASSERT_TRUE(prog.ok());
  std::string bytes;
  gtm::write_gtm(*prog, bytes);
  const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
  for (std::size_t len = 0; len < bytes.size(); ++len) {
    auto r = gtm::read_gtm({data, len}, m.num_faces(), m.num_vertices());
    // A prefix may still decode when only the coder's flush bytes are missing, but never to the wrong size.
    if (r.ok()) {
      EXPECT_EQ(r->triangles.size(), m.num_faces());
    }
  }
  EXPECT_FALSE(gtm::read_gtm({data, 1}, m.num_faces(), m.num_vertices()).ok());
  // Limits from the caller are enforced.
  EXPECT_FALSE(gtm::read_gtm({data, bytes.size()}, m.num_faces() - 1, m.num_vertices()).ok());
  EXPECT_FALSE(gtm::read_gtm({data, bytes.size()}, m.num_faces(), m.num_vertices() - 1).ok());
  // Byte flips: an error or some mesh, never a crash or an out-of-range vertex.
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    for (int bit : {0, 3, 7}) {
      std::string b = bytes;
      b[i] = static_cast<char>(b[i] ^ (1 << bit));
      auto r = gtm::read_gtm({reinterpret_cast<const std::uint8_t*>(b.data()), b.size()}, m.num_faces(),
                             m.num_vertices());
      if (!r.ok()) continue;
      for (const Tri& t : r->triangles)
        for (std::uint32_t v : t) ASSERT_LT(v, r->vertices);
    }
  }
  // A forged header declaring a huge mesh in a few bytes is refused up front.
  std::string forged = "\xff\xff\xff\x0f\x03";
  EXPECT_FALSE(gtm::read_gtm({reinterpret_cast<const std::uint8_t*>(forged.data()), forged.size()}, 1u << 30,
                             1u << 30)
                   .ok());
}

}  // namespace
}  // namespace tessera
