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
  Mesh m = tessera::testing::awkward_grid_mesh();
  round_trip(m, c);
  Mesh empty;
  round_trip(empty, c);
  Mesh only_points;
  only_points.add_vertex({1, 2, 3});
  only_points.add_vertex({1, 2, 4});
  round_trip(only_points, c);
}

TEST_P(DirectCodec, Corpus) {
  if (tessera::testing::corpus_paths().empty()) GTEST_SKIP() << "no corpus";
  // Under the sanitizers (make test-asan) only the smaller meshes, to keep the executable fast.
  const CodecId c = GetParam();
  const int seen = tessera::testing::for_each_corpus_mesh([c](const Mesh& m) {
    const auto st = round_trip(m, c);
    if (c == CodecId::kGtm) {
      EXPECT_LE(double(st.connectivity_bits) / double(st.vertices), 11.0);
    }
  });
  EXPECT_GT(seen, 0);
}

TEST_P(DirectCodec, PrefixesAndByteFlips) {
  const Mesh m = gen::torus(9, 7);
  EncodeOptions opt;
  opt.codec = GetParam();
  auto enc = encode_mesh(m, opt);
  ASSERT_TRUE(enc.ok());
  tessera::testing::expect_prefixes_rejected(*enc);
  tessera::testing::expect_flips_handled(*enc, 400, 11);
}

INSTANTIATE_TEST_SUITE_P(Codecs, DirectCodec, ::testing::Values(CodecId::kStrips, CodecId::kGtm),
                         [](const auto& info) { return info.param == CodecId::kGtm ? "gtm" : "strips"; });

}  // namespace
