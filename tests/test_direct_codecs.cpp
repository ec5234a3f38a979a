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

#include "codec_test_util.h"
#include "tessera/codec/codec.h"
#include "tessera/codec/quantization.h"
#include "tessera/codec/verify.h"
#include "tessera/core/generators.h"
#include "tessera/io/mesh_io.h"

using namespace tessera;
using tessera::testing::as_bytes;

namespace {

EncodeStats round_trip(const Mesh& in, CodecId codec, int bits = 12) {
  return tessera::testing::round_trip_with(in, tessera::testing::codec_options(codec, bits));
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
