// `--codec strips` and `--codec gtm` through encode_mesh / decode_mesh: lossless connectivity (decoded triangle
// set == input up to the reported renumbering, orientation kept), coordinates within half a quantization step,
// on generated, awkward and corpus meshes; decoder safety on prefixes and byte flips.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "tessera/codec/codec.h"
#include "tessera/codec/quantization.h"
#include "tessera/core/generators.h"
#include "tessera/io/mesh_io.h"

using namespace tessera;

namespace {

std::span<const std::uint8_t> as_bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

std::vector<std::array<std::uint32_t, 3>> faces(const Mesh& m, const std::vector<std::uint32_t>* map) {
  std::vector<std::array<std::uint32_t, 3>> out;
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    const auto t = m.triangle(FaceId(static_cast<std::uint32_t>(f)));
    std::array<std::uint32_t, 3> a;
    for (int k = 0; k < 3; ++k) a[k] = map ? (*map)[t[k].value] : t[k].value;
    std::rotate(a.begin(), std::min_element(a.begin(), a.end()), a.end());
    out.push_back(a);
  }
  std::sort(out.begin(), out.end());
  return out;
}

EncodeStats round_trip(const Mesh& in, CodecId codec, int bits = 12) {
  EncodeOptions opt;
  opt.codec = codec;
  opt.bits = bits;
  EncodeStats st;
  auto enc = encode_mesh(in, opt, &st);
  EXPECT_TRUE(enc.ok()) << (enc.ok() ? "" : enc.error().message);
  if (!enc.ok()) return st;
  EXPECT_EQ(st.bytes, enc->size());
  auto dec = decode_mesh(as_bytes(*enc));
  EXPECT_TRUE(dec.ok()) << (dec.ok() ? "" : dec.error().message);
  if (!dec.ok()) return st;
  EXPECT_EQ(dec->num_vertices(), in.num_vertices());
  EXPECT_EQ(dec->num_faces(), in.num_faces());
  const auto& map = st.decoded_to_input;
  EXPECT_EQ(map.size(), in.num_vertices());
  if (map.size() != in.num_vertices() || dec->num_vertices() != in.num_vertices()) return st;
  std::vector<std::uint8_t> seen(in.num_vertices(), 0);
  for (auto v : map) {
    EXPECT_LT(v, in.num_vertices());
    if (v < in.num_vertices()) {
      EXPECT_FALSE(seen[v]);
      seen[v] = 1;
    }
  }
  EXPECT_EQ(faces(*dec, &map), faces(in, nullptr));
  const auto q = codec::Quantizer::fit(in.positions(), bits);
  const double tol = q.step() / 2 * (1 + 1e-6) + 1e-6 * std::max(1.0, static_cast<double>(q.side));
  double worst = 0;
  for (std::size_t i = 0; i < dec->num_vertices(); ++i) {
    const Vec3f a = dec->position(VertexId(static_cast<std::uint32_t>(i))), b = in.position(VertexId(map[i]));
    for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(static_cast<double>(a[k]) - b[k]));
  }
  EXPECT_LE(worst, tol);
  return st;
}

class DirectCodec : public ::testing::TestWithParam<CodecId> {};

TEST_P(DirectCodec, GeneratedMeshes) {
  const CodecId c = GetParam();
  round_trip(gen::icosphere(3), c);
  round_trip(gen::torus(30, 12), c);
  round_trip(gen::genus_surface(3, 3), c);
  round_trip(gen::grid(20, 13), c);
  round_trip(gen::two_parts_one_vertex(), c);
  round_trip(gen::fin(), c);
  round_trip(gen::triangle_soup(64, 9), c);
  round_trip(gen::icosphere(1), c, 4);
  round_trip(gen::icosphere(1), c, 24);
}

TEST_P(DirectCodec, AwkwardInputs) {
  const CodecId c = GetParam();
  Mesh m = gen::grid(7, 5);
  m.add_triangle(0u, 0u, 1u);  // degenerate
  m.add_triangle(2u, 2u, 2u);
  const auto t = m.triangle(FaceId(5));
  m.add_triangle(t[0], t[1], t[2]);  // duplicate
  m.add_triangle(t[1], t[0], t[2]);  // flipped duplicate
  m.add_vertex({3, 3, 3});           // isolated
  round_trip(m, c);
  Mesh empty;
  round_trip(empty, c);
  Mesh only_points;
  only_points.add_vertex({1, 2, 3});
  only_points.add_vertex({1, 2, 4});
  round_trip(only_points, c);
}

TEST_P(DirectCodec, Corpus) {
  namespace fs = std::filesystem;
  if (!fs::exists(TESSERA_DATA_DIR)) GTEST_SKIP() << "no corpus";
  for (const auto& e : fs::directory_iterator(TESSERA_DATA_DIR)) {
    if (e.path().extension() != ".off") continue;
    auto m = read_mesh(e.path().string());
    ASSERT_TRUE(m.ok());
    // Under the sanitizers (make test-asan) only the smaller meshes, to keep the executable fast.
    if (std::getenv("TESSERA_SANITIZER_BUILD") && m->num_faces() > 10000) continue;
    SCOPED_TRACE(e.path().filename().string());
    const auto st = round_trip(*m, GetParam());
    if (GetParam() == CodecId::kGtm) {
      EXPECT_LE(double(st.connectivity_bits) / double(st.vertices), 11.0);
    }
  }
}

TEST_P(DirectCodec, PrefixesAndByteFlips) {
  const Mesh m = gen::torus(9, 7);
  EncodeOptions opt;
  opt.codec = GetParam();
  auto enc = encode_mesh(m, opt);
  ASSERT_TRUE(enc.ok());
  for (std::size_t n = 0; n < enc->size(); ++n) {
    EXPECT_FALSE(decode_mesh(as_bytes(enc->substr(0, n))).ok()) << n;
  }
  std::mt19937 rng(11);
  DecodeOptions no_crc;
  no_crc.verify_checksum = false;
  for (int i = 0; i < 400; ++i) {
    std::string b = *enc;
    b[rng() % b.size()] ^= static_cast<char>(1u << (rng() % 8));
    auto r = decode_mesh(as_bytes(b), no_crc);
    if (r.ok()) {
      EXPECT_TRUE(r->validate().ok());
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Codecs, DirectCodec, ::testing::Values(CodecId::kStrips, CodecId::kGtm),
                         [](const auto& info) { return info.param == CodecId::kGtm ? "gtm" : "strips"; });

}  // namespace
