// `--codec guided` (codec/guided/): lossless round trips in both modes on generated, awkward and corpus meshes;
// the grid-accelerated ranking gives exactly the brute-force code stream; decoder safety on every prefix and
// on thousands of byte flips; the CLI's extra JSON keys.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "codec_test_util.h"
#include "tessera/codec/codec.h"
#include "tessera/codec/guided/guided.h"
#include "tessera/codec/quantization.h"
#include "tessera/codec/verify.h"
#include "tessera/core/generators.h"
#include "tessera/io/mesh_io.h"

using namespace tessera;
using tessera::testing::as_bytes;
using tessera::testing::extra_value;

namespace {

EncodeStats round_trip(const Mesh& in, bool positions_first, int bits = 12) {
  EncodeOptions opt = tessera::testing::codec_options(CodecId::kGuided, bits);
  opt.guided_positions_first = positions_first;
  return tessera::testing::round_trip_with(in, opt);
}

Mesh with_isolated(Mesh m, int k) {
  for (int i = 0; i < k; ++i) m.add_vertex({0.5f * static_cast<float>(i), -2.0f, 0.25f});
  return m;
}

class Guided : public ::testing::TestWithParam<bool> {};

TEST_P(Guided, GeneratedMeshes) {
  const bool pf = GetParam();
  round_trip(gen::icosphere(3), pf);
  round_trip(gen::torus(30, 12), pf);
  round_trip(gen::genus_surface(3, 3), pf);
  round_trip(gen::grid(20, 13), pf);
  round_trip(gen::two_parts_one_vertex(), pf);
  round_trip(gen::fin(), pf);
  round_trip(gen::triangle_soup(64, 9), pf);
  round_trip(gen::icosphere(1), pf, 4);
  round_trip(gen::icosphere(1), pf, 24);
  round_trip(gen::icosphere(2), pf, 1);
}

TEST_P(Guided, CodeCountsOnClosedAndOpenMeshes) {
  const bool pf = GetParam();
  // A closed mesh: one code per triangle but the seed; an open grid: plus one per boundary edge.
  auto s = round_trip(gen::icosphere(2), pf);
  EXPECT_EQ(extra_value(s, "codes"), 320.0 - 1.0);
  auto g = round_trip(gen::grid(9, 6), pf);
  EXPECT_EQ(extra_value(g, "codes"), 2.0 * 8 * 5 - 1 + 2 * (8 + 5));
  EXPECT_GT(extra_value(s, "share_of_code_0"), 0.5);
}

TEST_P(Guided, AwkwardInputs) {
  const bool pf = GetParam();
  Mesh m = tessera::testing::awkward_grid_mesh();
  round_trip(m, pf);
  round_trip(with_isolated(gen::torus(8, 5), 3), pf);
  Mesh empty;
  round_trip(empty, pf);
  Mesh only_points;
  only_points.add_vertex({1, 2, 3});
  only_points.add_vertex({1, 2, 4});
  round_trip(only_points, pf);
  Mesh one;
  one.add_vertex({0, 0, 0});
  one.add_vertex({1, 0, 0});
  one.add_vertex({0, 1, 0});
  one.add_triangle(0u, 1u, 2u);
  auto st = round_trip(one, pf);
  EXPECT_EQ(extra_value(st, "codes"), 3.0);  // three boundary gates
  // All vertices at one point (zero-length gates, no plane): ranks fall back to ids.
  Mesh flat = gen::icosphere(1);
  for (auto& p : flat.mutable_positions()) p = {1, 1, 1};
  round_trip(flat, pf);
  // Two copies of a sphere on top of each other (coincident candidates from another component).
  Mesh twice = gen::icosphere(2);
  const std::uint32_t nv = static_cast<std::uint32_t>(twice.num_vertices());
  const std::size_t nf = twice.num_faces();
  for (std::uint32_t v = 0; v < nv; ++v) twice.add_vertex(twice.position(VertexId(v)));
  for (std::size_t f = 0; f < nf; ++f) {
    const auto tr = twice.triangle(FaceId(static_cast<std::uint32_t>(f)));
    twice.add_triangle(tr[0].value + nv, tr[1].value + nv, tr[2].value + nv);
  }
  round_trip(twice, pf);
}

TEST_P(Guided, Corpus) {
  if (tessera::testing::corpus_paths().empty()) GTEST_SKIP() << "no corpus";
  const bool pf = GetParam();
  EXPECT_GT(tessera::testing::for_each_corpus_mesh([pf](const Mesh& m) { round_trip(m, pf); }), 0);
}

TEST_P(Guided, GridRankingEqualsBruteForce) {
  Mesh folded = gen::torus(40, 17);
  folded.add_triangle(0u, 1u, 45u);  // a non-manifold edge and a fold
  std::vector<Mesh> meshes;
  meshes.push_back(std::move(folded));
  // Brute force in positions-first mode scans every unvisited vertex at every step: smaller meshes there.
  const bool small = GetParam() || std::getenv("TESSERA_SANITIZER_BUILD");
  meshes.push_back(gen::icosphere(small ? 4 : 5));
  meshes.push_back(gen::genus_surface(2, 3));
  if (const std::string f = std::string(TESSERA_DATA_DIR) + "/fandisk.off"; !small && std::filesystem::exists(f)) {
    auto m = read_mesh(f);
    ASSERT_TRUE(m.ok());
    meshes.push_back(std::move(*m));
  }
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    SCOPED_TRACE(i);
    const auto q = codec::Quantizer::fit(meshes[i].positions(), 12);
    codec::guided::Options o;
    o.positions_first = GetParam();
    auto grid = codec::guided::encode(meshes[i], q, o);
    o.brute_force_ranking = true;
    auto brute = codec::guided::encode(meshes[i], q, o);
    ASSERT_TRUE(grid.ok() && brute.ok());
    EXPECT_EQ(grid->connectivity, brute->connectivity);
    EXPECT_EQ(grid->geometry, brute->geometry);
    EXPECT_GT(brute->scored, 0u);
    if (i == 1) {
      EXPECT_LT(grid->scored * 4, brute->scored) << "the grid should score far fewer candidates";
    }
  }
}

TEST_P(Guided, EveryPrefixAndByteFlipsDecodeCleanly) {
  Mesh m = with_isolated(gen::genus_surface(1, 1), 2);
  m.add_triangle(0, 0, 1);
  EncodeOptions opt;
  opt.codec = CodecId::kGuided;
  opt.guided_positions_first = GetParam();
  auto enc = encode_mesh(m, opt);
  ASSERT_TRUE(enc.ok());
  const auto bytes = as_bytes(*enc);
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    for (bool verify : {true, false}) {
      DecodeOptions o;
      o.verify_checksum = verify;
      EXPECT_FALSE(decode_mesh(bytes.subspan(0, n), o).ok()) << "prefix of " << n << " bytes decoded";
    }
  }
  ASSERT_TRUE(decode_mesh(bytes).ok());
  std::mt19937_64 rng(777);
  const int trials = std::getenv("TESSERA_SANITIZER_BUILD") ? 1500 : 4000;
  DecodeOptions no_crc;
  no_crc.verify_checksum = false;
  for (int i = 0; i < trials; ++i) {
    std::string b = *enc;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < flips; ++k) b[rng() % b.size()] ^= static_cast<char>(1 + rng() % 255);
    auto d = decode_mesh(as_bytes(b), no_crc);
    if (d.ok()) {
      EXPECT_TRUE(d->validate().ok());
    }
  }
}

TEST(GuidedCli, JsonKeysAndModes) {
  const auto tmp = std::filesystem::temp_directory_path() / ("tessera_guided_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(tmp);
  ASSERT_TRUE(write_mesh((tmp / "t.off").string(), gen::torus(12, 6)).ok());
  const std::string in = (tmp / "t.off").string(), tess = (tmp / "t.tess").string();
  for (const char* mode : {"", " --guided-mode interleaved", " --guided-mode positions-first"}) {
    const std::string cmd =
        std::string(TESSERA_BINARY) + " encode " + in + " -o " + tess + " --codec guided --json" + mode;
    FILE* p = popen(cmd.c_str(), "r");
    ASSERT_NE(p, nullptr);
    std::string out;
    char buf[4096];
    std::size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    EXPECT_EQ(pclose(p), 0) << out;
    for (const char* key : {"\"codes\": 143", "\"share_of_code_0\"", "\"E_G\"", "\"E_V\"",
                            "\"connectivity_bits_per_vertex\"", "\"codec\": \"guided\""})
      EXPECT_NE(out.find(key), std::string::npos) << key << " missing in " << out;
  }
  // --guided-mode without --codec guided is refused.
  const std::string bad =
      std::string(TESSERA_BINARY) + " encode " + in + " -o " + tess + " --guided-mode interleaved 2>/dev/null";
  EXPECT_NE(std::system(bad.c_str()), 0);
  std::filesystem::remove_all(tmp);
}

// A 79-byte stream (found by fuzz_decode; moved to format 6's header) announcing 33,021 faces on 1,072
// vertices that all decode to one point: every gate then scores the whole front. Before the ranking budget it
// took 1.9 s (20 s under ASan) to reach the end of its bytes; now it is rejected once the work exceeds what its counts allow.
TEST(GuidedSafety, ClusteredStreamIsRejected) {
  const std::vector<std::uint8_t> bytes = {
      0x54, 0x45, 0x53, 0x53, 0x06, 0x06, 0xf9, 0x82, 0xd6, 0x09, 0x00, 0x0a, 0x00, 0x00, 0x00, 0x00, 0x00,
      0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80, 0x3f, 0xb0, 0x08, 0xfd, 0x81, 0x02, 0x02,
      0x02, 0x0c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
      0x00, 0x80, 0x3f, 0xf9, 0x82, 0xd6, 0x09, 0x02, 0x00, 0x00, 0x00, 0x0c, 0x00, 0x00, 0x00, 0x03, 0x00,
      0x00, 0x00, 0x1e, 0x31, 0xeb, 0x72, 0x5a, 0x1f, 0xc5, 0x2c, 0x00};
  DecodeOptions o;
  o.verify_checksum = false;
  const auto m = decode_mesh(bytes, o);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error().code, ErrorCode::kCorrupt) << m.error().message;
  EXPECT_NE(m.error().message.find("ranking work"), std::string::npos) << m.error().message;
}

// All vertices of a 200 x 200 grid on one point: the ranking would be quadratic, so the guided encoder refuses
// (kLimit) instead of running for minutes; the default codec still round-trips the mesh.
TEST(GuidedSafety, CoincidentVerticesAreRefused) {
  Mesh m = gen::grid(200, 200);
  for (auto& p : m.mutable_positions()) p = {0.25f, 0.5f, 0.75f};
  m.add_vertex({1.0f, 1.0f, 1.0f});  // a non-degenerate bounding box
  EncodeOptions opt = tessera::testing::codec_options(CodecId::kGuided, 12);
  const auto enc = encode_mesh(m, opt);
  ASSERT_FALSE(enc.ok());
  EXPECT_EQ(enc.error().code, ErrorCode::kLimit) << enc.error().message;
  tessera::testing::round_trip_with(m, tessera::testing::codec_options(CodecId::kEdgebreaker, 12));
}

INSTANTIATE_TEST_SUITE_P(Modes, Guided, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "positions_first" : "interleaved"; });

}  // namespace
