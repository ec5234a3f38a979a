// The geometry models' trained priors (codec/geometry_priors.h, made by bench/train_priors.cpp): the table is well
// formed and non-trivial, encode_positions uses exactly the default priors (what the decoder starts from), and the
// trainer's path (no priors + tally) sees the models of the kept pass.
#include <gtest/gtest.h>

#include <bit>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include "codec_test_util.h"
#include "tessera/codec/container.h"
#include "tessera/codec/edgebreaker/edgebreaker.h"
#include "tessera/codec/prediction.h"
#include "tessera/io/mesh_io.h"

namespace tessera {
namespace {

using testing::as_bytes;

TEST(GeometryPriors, TableIsWellFormed) {
  const codec::GeometryPriors& pr = codec::default_geometry_priors();
  int families[9] = {};
  for (std::size_t s = 0; s < codec::kGeometryPriorSlots; ++s) {
    const int f = codec::geometry_prior_family(s);
    ASSERT_GE(f, 0);
    ASSERT_LT(f, 9);
    ++families[f];
  }
  for (int f = 0; f < 9; ++f) EXPECT_GT(families[f], 0) << "family " << f;
  EXPECT_EQ(codec::geometry_prior_family(codec::kGeometryPriorSlots), -1);
  for (int fr = 0; fr < 2; ++fr) {
    std::size_t trained = 0;
    for (std::size_t s = 0; s < codec::kGeometryPriorSlots; ++s) {
      EXPECT_LT(pr.p[fr][s], 4096u);
      EXPECT_LE(pr.n[fr][s], 127u);
      trained += pr.p[fr][s] != 0;
    }
    // Hundreds of models are used by every training mesh (lengths, mantissas, signs, partners).
    EXPECT_GT(trained, 300u) << "frame " << fr;
  }
}

// The geometry problem of a mesh as the Edgebreaker encoder hands it over (via its own stream).
struct Problem {
  Mesh mesh;
  std::uint64_t manifold_faces = 0;
  std::vector<std::uint32_t> opposite;
  std::vector<codec::IVec3> q;
  std::int32_t max_code = 0;
  std::size_t geometry_bytes = 0;
};

Problem problem_of(const Mesh& in) {
  Problem pr;
  auto bytes = encode_mesh(in);
  EXPECT_TRUE(bytes.ok());
  auto pc = codec::parse_container(as_bytes(*bytes));
  EXPECT_TRUE(pc.ok());
  const codec::SectionView* conn = pc->find(codec::kSectionConnectivity);
  const codec::SectionView* geom = pc->find(codec::kSectionGeometry);
  EXPECT_TRUE(conn && geom);
  auto c = codec::eb::decode_connectivity(conn->bytes, {pc->header.num_vertices, pc->header.num_faces});
  EXPECT_TRUE(c.ok());
  pr.max_code = static_cast<std::int32_t>((1u << pc->header.bits) - 1u);
  std::vector<Vec3f> codes(c->num_vertices);
  entropy::RangeDecoder dec(geom->bytes.data(), geom->bytes.size(), entropy::RangeDecoder::kTrimmed);
  EXPECT_TRUE(codec::decode_position_codes(c->corners, c->manifold_faces, c->opposite, pr.max_code, dec, codes).ok());
  for (const Vec3f& x : codes) {
    pr.q.push_back({});
    for (int k = 0; k < 3; ++k) pr.q.back()[k] = static_cast<std::int32_t>(std::bit_cast<std::uint32_t>(x[k]) & 0xFFFFFFu);
    pr.mesh.add_vertex({0, 0, 0});
  }
  pr.manifold_faces = c->manifold_faces;
  pr.opposite = std::move(c->opposite);
  pr.mesh.assign_triangles(std::move(c->corners));
  pr.geometry_bytes = geom->bytes.size();
  return pr;
}

TEST(GeometryPriors, EncoderUsesTheDefaultPriorsAndTheyPay) {
  const std::filesystem::path dir = TESSERA_DATA_DIR;
  if (!std::filesystem::exists(dir / "bones.off")) GTEST_SKIP() << "no dev corpus at " << dir;
  for (const char* name : {"bones", "horizons"}) {  // rotated frame, world frame
    SCOPED_TRACE(name);
    auto m = read_mesh((dir / (std::string(name) + ".off")).string());
    ASSERT_TRUE(m.ok());
    const Problem pr = problem_of(*m);
    const std::string lib = codec::encode_positions(pr.mesh, pr.manifold_faces, pr.opposite, pr.q, pr.max_code);
    EXPECT_EQ(lib.size(), pr.geometry_bytes + 4);  // the section is the stream trimmed (format.md §7)
    EXPECT_EQ(codec::encode_positions_with(pr.mesh, pr.manifold_faces, pr.opposite, pr.q, pr.max_code,
                                           &codec::default_geometry_priors(), nullptr),
              lib);
    codec::GeometryModelTally t;
    const std::string flat =
        codec::encode_positions_with(pr.mesh, pr.manifold_faces, pr.opposite, pr.q, pr.max_code, nullptr, &t);
    // The priors were trained on other meshes; they still shorten these small ones (bones -1.8 %, horizons -0.4 %).
    EXPECT_LT(lib.size(), flat.size());
    // The tally holds the kept pass's frame only, with the update counts of the models it used.
    const int fr = t.sum_n[0].empty() ? 1 : 0;
    ASSERT_EQ(t.sum_n[fr].size(), codec::kGeometryPriorSlots);
    EXPECT_TRUE(t.sum_n[1 - fr].empty());
    double n = 0;
    for (std::size_t s = 0; s < codec::kGeometryPriorSlots; ++s) {
      n += t.sum_n[fr][s];
      EXPECT_GE(t.sum_pn[fr][s], 0.0);
      EXPECT_LE(t.sum_pn[fr][s], t.sum_n[fr][s]);
    }
    EXPECT_GT(n, 1000.0);
  }
}

// The geometry stream's header (docs/format.md §7): frame bit, blend flag and weights, then the angle flag and
// weight W = 8 (a + 1) (0: off).
int angle_weight_of(const std::string& geom) {
  entropy::RangeDecoder dec(reinterpret_cast<const std::uint8_t*>(geom.data()), geom.size());
  dec.decode_direct(1);  // predictor mode
  if (!dec.decode_direct(1)) return -1;  // world frame: no angle flag
  if (dec.decode_direct(1))
    for (int c = 0; c < 16; ++c) dec.decode_direct(6);
  return dec.decode_direct(1) ? 8 * (static_cast<int>(dec.decode_direct(2)) + 1) : 0;
}

// The angle prediction is the encoder's per-mesh choice: taken on the isotropic scans (bunny00, and
// elephant-with-holes, whose border gates keep the parallelogram), left off on the irregular cow and on the
// CAD cheese (world frame). Its streams decode to the same codes; shortened ones and flipped bytes fail cleanly.
TEST(GeometryAngle, ChosenPerMeshAndDecodesExactly) {
  const std::filesystem::path dir = TESSERA_DATA_DIR;
  if (!std::filesystem::exists(dir / "elephant-with-holes.off")) GTEST_SKIP() << "no dev corpus at " << dir;
  const bool sanitizer = std::getenv("TESSERA_SANITIZER_BUILD") != nullptr;
  struct Case {
    const char* name;
    int angle;
  };
  for (const Case& cs : {Case{"elephant-with-holes", 32}, Case{"bunny00", 32}, Case{"cow", 0}, Case{"cheese", -1}}) {
    if (sanitizer && std::string(cs.name) == "bunny00") continue;
    SCOPED_TRACE(cs.name);
    auto m = read_mesh((dir / (std::string(cs.name) + ".off")).string());
    ASSERT_TRUE(m.ok());
    const Problem pr = problem_of(*m);
    const std::string g = codec::encode_positions(pr.mesh, pr.manifold_faces, pr.opposite, pr.q, pr.max_code);
    EXPECT_EQ(angle_weight_of(g), cs.angle);
    auto decode = [&](const std::string& s, std::vector<Vec3f>& codes) {
      codes.assign(pr.q.size(), Vec3f{});
      entropy::RangeDecoder dec(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
      return codec::decode_position_codes(pr.mesh.indices(), pr.manifold_faces, pr.opposite, pr.max_code, dec, codes);
    };
    std::vector<Vec3f> codes;
    ASSERT_TRUE(decode(g, codes).ok());
    for (std::size_t v = 0; v < pr.q.size(); ++v)
      for (int k = 0; k < 3; ++k)
        ASSERT_EQ(static_cast<std::int32_t>(std::bit_cast<std::uint32_t>(codes[v][k]) & 0xFFFFFFu), pr.q[v][k]) << v;
    if (cs.angle <= 0) continue;
    // Every prefix up to 90 % of the stream runs out of bytes (kTruncated), 64 of them.
    for (int i = 0; i < 64; ++i) {
      const std::size_t n = g.size() * 9 / 10 * static_cast<std::size_t>(i) / 63;
      const Status st = decode(g.substr(0, n), codes);
      EXPECT_FALSE(st.ok()) << "prefix " << n;
    }
    // Flipped bytes after the header: an error or codes on the grid, and never the same codes for all flips.
    std::mt19937_64 rng(7);
    int changed = 0;
    for (int i = 0; i < 64; ++i) {
      std::string b = g;
      b[16 + rng() % (b.size() - 16)] ^= static_cast<char>(1 + rng() % 255);
      const Status st = decode(b, codes);
      bool same = st.ok();
      for (std::size_t v = 0; st.ok() && v < pr.q.size(); ++v)
        for (int k = 0; k < 3; ++k) {
          const auto c = static_cast<std::int32_t>(std::bit_cast<std::uint32_t>(codes[v][k]) & 0xFFFFFFu);
          EXPECT_LE(c, pr.max_code);
          same &= c == pr.q[v][k];
        }
      changed += !same;
    }
    EXPECT_GT(changed, 48);
  }
}

}  // namespace
}  // namespace tessera
