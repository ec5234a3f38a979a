// The geometry models' trained priors (codec/geometry_priors.h, made by bench/train_priors.cpp): the table is well
// formed and non-trivial, encode_positions uses exactly the default priors (what the decoder starts from), and the
// trainer's path (no priors + tally) sees the models of the kept pass.
#include <gtest/gtest.h>

#include <bit>
#include <filesystem>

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
  const codec::SectionView* meta = pc->find(codec::kSectionMeta);
  const codec::SectionView* conn = pc->find(codec::kSectionConnectivity);
  const codec::SectionView* geom = pc->find(codec::kSectionGeometry);
  EXPECT_TRUE(meta && conn && geom);
  auto c = codec::eb::decode_connectivity(meta->bytes, conn->bytes, {pc->header.num_vertices, pc->header.num_faces});
  EXPECT_TRUE(c.ok());
  pr.max_code = static_cast<std::int32_t>((1u << pc->header.bits) - 1u);
  std::vector<Vec3f> codes(c->num_vertices);
  entropy::RangeDecoder dec(geom->bytes.data(), geom->bytes.size());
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
    EXPECT_EQ(lib.size(), pr.geometry_bytes);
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

}  // namespace
}  // namespace tessera
