// `--codec fast` (codec/fast) and its entropy coder (entropy/rans.h): rANS round trips over adaptive models,
// lanes and scales; the codec lossless up to renumbering on generated, awkward and corpus meshes; decoder safety
// on every prefix and on byte flips.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "codec_test_util.h"
#include "tessera/codec/codec.h"
#include "tessera/codec/container.h"
#include "tessera/codec/fast/fast.h"
#include "tessera/core/generators.h"
#include "tessera/entropy/rans.h"
#include "tessera/io/mesh_io.h"

using namespace tessera;
using tessera::testing::as_bytes;

namespace {

// Symbols from a skewed, drifting source over several models and lanes, coded and decoded back.
template <int kLanes>
void rans_round_trip(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<std::uint32_t> sym(static_cast<std::size_t>(n)), which(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    which[i] = rng() % 3;
    const int k = which[i] == 0 ? 6 : which[i] == 1 ? 2 : 40;
    // Geometric-ish with a drift half way, so the models must adapt.
    std::uint32_t s = 0;
    while (s + 1 < static_cast<std::uint32_t>(k) && rng() % 100 < (i < n / 2 ? 30u : 70u)) ++s;
    sym[i] = s;
  }
  entropy::RansModel<6, 9> m6;
  entropy::RansModel<2> m2;
  entropy::RansModel<64> m40;
  m6.init(6), m2.init(2), m40.init(40);
  entropy::RansEncoder<kLanes> enc;
  std::string raw_bytes;
  entropy::BitWriter raw(raw_bytes);
  for (int i = 0; i < n; ++i) {
    const int lane = i % kLanes;
    if (which[i] == 0) enc.put(m6, sym[i], lane);
    else if (which[i] == 1) enc.put(m2, sym[i], lane);
    else enc.put(m40, sym[i], lane);
    raw.put(static_cast<std::uint32_t>(i) * 2654435761u, i % 33);
  }
  raw.finish();
  std::string bytes;
  enc.finish(bytes);
  entropy::RansModel<6, 9> d6;
  entropy::RansModel<2> d2;
  entropy::RansModel<64> d40;
  d6.init(6), d2.init(2), d40.init(40);
  entropy::RansDecoder<kLanes> dec(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  entropy::BitReader rr(reinterpret_cast<const std::uint8_t*>(raw_bytes.data()), raw_bytes.size());
  for (int i = 0; i < n; ++i) {
    const int lane = i % kLanes;
    const std::uint32_t s = which[i] == 0 ? dec.get(d6, lane) : which[i] == 1 ? dec.get(d2, lane) : dec.get(d40, lane);
    ASSERT_EQ(s, sym[i]) << i;
    const int nb = i % 33;
    const std::uint32_t mask = nb == 32 ? 0xFFFFFFFFu : (1u << nb) - 1u;
    ASSERT_EQ(rr.get(nb), (static_cast<std::uint32_t>(i) * 2654435761u) & mask) << i;
  }
  EXPECT_TRUE(dec.at_end());
  EXPECT_FALSE(rr.overrun());
}

TEST(Rans, RoundTripsAcrossModelsLanesAndScales) {
  for (int n : {0, 1, 2, 17, 1000, 40000}) {
    rans_round_trip<1>(n, 7u + static_cast<unsigned>(n));
    rans_round_trip<3>(n, 9u + static_cast<unsigned>(n));
  }
}

TEST(Rans, SkewedSourceCostsCloseToItsEntropy) {
  // p(1) = 1/64 over 200000 binary symbols: entropy 0.1161 bits each; the adaptive coder within 3 %.
  std::mt19937 rng(3);
  entropy::RansModel<2> m;
  m.init(2);
  entropy::RansEncoder<> enc;
  const int n = 200000;
  for (int i = 0; i < n; ++i) enc.put(m, rng() % 64 == 0 ? 1u : 0u);
  std::string bytes;
  enc.finish(bytes);
  const double bits = 8.0 * static_cast<double>(bytes.size());
  EXPECT_LT(bits, 1.03 * 0.1161 * n);
  EXPECT_GT(bits, 0.97 * 0.1161 * n);
}

TEST(Rans, TruncatedOrGarbledStreamsStayBounded) {
  entropy::RansModel<6> m;
  m.init(6);
  entropy::RansEncoder<> enc;
  for (int i = 0; i < 5000; ++i) enc.put(m, static_cast<std::uint32_t>(i % 6));
  std::string bytes;
  enc.finish(bytes);
  std::mt19937 rng(5);
  for (std::size_t cut : {std::size_t{0}, std::size_t{3}, bytes.size() / 2, bytes.size() - 1}) {
    std::string b = bytes.substr(0, cut);
    if (!b.empty()) b[rng() % b.size()] ^= 0x5A;
    entropy::RansModel<6> d;
    d.init(6);
    entropy::RansDecoder<> dec(reinterpret_cast<const std::uint8_t*>(b.data()), b.size());
    for (int i = 0; i < 5000; ++i) ASSERT_LT(dec.get(d), 6u);
    EXPECT_TRUE(dec.overrun() || !dec.at_end());
  }
}

// The checked reads (get) and the unchecked ones after ensure (take) return the same bits from the same positions,
// including next to the end of the stream, where ensure() declines and get() feeds zeros.
TEST(Rans, BitReaderTakeAfterEnsureMatchesGet) {
  std::mt19937 rng(9);
  std::vector<int> widths;
  std::string bytes;
  entropy::BitWriter w(bytes);
  std::vector<std::uint32_t> values;
  for (int i = 0; i < 3000; ++i) {
    const int n = static_cast<int>(rng() % 12);  // 0..11: the geometry pass's raw bits for 12-bit codes
    const std::uint32_t v = n == 0 ? 0 : rng() & ((1u << n) - 1u);
    widths.push_back(n), values.push_back(v);
    w.put(v, n);
  }
  w.finish();
  entropy::BitReader a(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  entropy::BitReader b(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  int declined = 0;
  for (std::size_t i = 0; i + 3 <= widths.size(); i += 3) {
    const bool fast = b.ensure(33);
    declined += !fast;
    for (std::size_t k = i; k < i + 3; ++k) {
      const std::uint32_t x = a.get(widths[k]), y = fast ? b.take(widths[k]) : b.get(widths[k]);
      ASSERT_EQ(x, values[k]) << k;
      ASSERT_EQ(y, values[k]) << k;
    }
  }
  EXPECT_GT(declined, 0);  // the last few vertices' worth of bits took the checked path
  EXPECT_FALSE(a.overrun());
  EXPECT_FALSE(b.overrun());
  EXPECT_EQ(a.get(32), b.get(32));  // both at the same position: the zero tail
}

EncodeStats round_trip(const Mesh& in, int bits = 12) {
  return tessera::testing::round_trip_with(in, tessera::testing::codec_options(CodecId::kFast, bits));
}

TEST(FastCodec, GeneratedMeshes) {
  round_trip(gen::icosphere(3));
  round_trip(gen::torus(30, 12));
  round_trip(gen::genus_surface(3, 3));  // handles: M symbols
  round_trip(gen::grid(20, 13));         // a boundary: a hole's dummy vertex
  round_trip(gen::two_parts_one_vertex());
  round_trip(gen::fin());                // a non-manifold edge
  round_trip(gen::triangle_soup(64, 9)); // many components
  round_trip(gen::icosphere(1), 1);
  round_trip(gen::icosphere(1), 4);
  round_trip(gen::icosphere(2), 24);
}

TEST(FastCodec, AwkwardInputs) {
  Mesh m = tessera::testing::awkward_grid_mesh();
  round_trip(m);
  Mesh empty;
  round_trip(empty);
  Mesh one;
  one.add_vertex({0, 0, 0}), one.add_vertex({1, 0, 0}), one.add_vertex({0, 1, 0});
  one.add_triangle(0u, 1u, 2u);
  const auto st = round_trip(one);
  EXPECT_EQ(st.faces, 1u);
  Mesh only_points;
  only_points.add_vertex({1, 2, 3});
  only_points.add_vertex({1, 2, 4});
  round_trip(only_points);
}

TEST(FastCodec, Corpus) {
  if (tessera::testing::corpus_paths().empty()) GTEST_SKIP() << "no corpus";
  const int seen = tessera::testing::for_each_corpus_mesh([](const Mesh& m) {
    const auto st = round_trip(m);
    // Edgebreaker's worst case is 3.67 bits per vertex on a closed manifold (Rossignac's bound, before holes and
    // handles); the adaptive contexts stay well under 4.
    EXPECT_LT(double(st.connectivity_bits) / double(st.vertices), 4.0);
  });
  EXPECT_GT(seen, 0);
}

TEST(FastCodec, PrefixesAndByteFlips) {
  for (const Mesh& m : {gen::torus(9, 7), gen::genus_surface(2, 2), gen::fin()}) {
    EncodeOptions opt;
    opt.codec = CodecId::kFast;
    auto enc = encode_mesh(m, opt);
    ASSERT_TRUE(enc.ok());
    tessera::testing::expect_prefixes_rejected(*enc);
    tessera::testing::expect_flips_handled(*enc, 2000, 11);
  }
}

// The pipelined decode (geometry on a second thread behind the connectivity frontier) gives what one thread
// gives, on valid streams and on damaged ones (same success, same mesh, same error code).
TEST(FastCodec, PipelinedDecodeMatchesOneThread) {
  for (const Mesh& m : {gen::icosphere(6), gen::torus(200, 100)}) {
    ASSERT_GE(m.num_vertices(), codec::fast::kPipelineMinVertices);
    EncodeOptions opt;
    opt.codec = CodecId::kFast;
    auto enc = encode_mesh(m, opt);
    ASSERT_TRUE(enc.ok());
    DecodeOptions one, two;
    one.threads = 1, two.threads = 2;
    one.verify_checksum = two.verify_checksum = false;
    auto a = decode_mesh(as_bytes(*enc), one), b = decode_mesh(as_bytes(*enc), two);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_TRUE(*a == *b);
    std::mt19937 rng(17);
    for (int i = 0; i < 150; ++i) {
      std::string d = *enc;
      if (i % 3 == 0) d.resize(rng() % d.size());
      else d[rng() % d.size()] ^= static_cast<char>(1u << (rng() % 8));
      auto x = decode_mesh(as_bytes(d), one), y = decode_mesh(as_bytes(d), two);
      ASSERT_EQ(x.ok(), y.ok()) << i;
      if (x.ok()) {
        EXPECT_TRUE(*x == *y) << i;
      } else {
        EXPECT_EQ(x.error().code, y.error().code) << i << ": " << x.error().message << " / " << y.error().message;
      }
    }
  }
}

// A reused decoder context gives exactly what a fresh one-thread decode gives, mesh after mesh and on damaged
// streams (same success, same mesh, same error code): fast::Decoder with a threshold of 0, so that every decode,
// even a failing or tiny one, goes through its parked thread, and MeshDecoder at its default threshold.
Result<Mesh> decode_with(codec::fast::Decoder& ctx, const std::string& bytes) {
  auto pc = codec::parse_container(as_bytes(bytes), false);
  if (!pc.ok()) return pc.take_error();
  const auto* c = pc->find(codec::kSectionConnectivity);
  const auto* g = pc->find(codec::kSectionGeometry);
  if (!c || !g || pc->sections.size() != 2 || pc->header.codec != codec::kCodecFast)
    return make_error(ErrorCode::kCorrupt, "not a fast stream");
  codec::Quantizer q;
  q.origin = pc->header.origin, q.side = pc->header.side, q.bits = pc->header.bits;
  return ctx.decode(c->bytes, g->bytes, q, {pc->header.num_vertices, pc->header.num_faces}, 2);
}

TEST(FastCodec, ReusedDecoderMatchesFreshDecode) {
  std::vector<std::string> streams;
  for (const Mesh& m : {gen::icosphere(6), gen::torus(9, 7), gen::genus_surface(2, 2), gen::fin(), gen::torus(60, 50),
                        gen::icosphere(4)}) {
    EncodeOptions opt;
    opt.codec = CodecId::kFast;
    auto enc = encode_mesh(m, opt);
    ASSERT_TRUE(enc.ok());
    streams.push_back(*enc);
  }
  ASSERT_GE(gen::torus(60, 50).num_vertices(), codec::fast::kDecoderPipelineMinVertices);
  DecodeOptions one, two;
  one.threads = 1, two.threads = 2;
  one.verify_checksum = two.verify_checksum = false;
  codec::fast::Decoder every(0);
  MeshDecoder reused;
  std::mt19937 rng(29);
  int failures = 0;
  for (int i = 0; i < 6 * 60; ++i) {
    std::string d = streams[static_cast<std::size_t>(i) % streams.size()];
    if (i >= 2 * static_cast<int>(streams.size())) {  // two clean rounds first, then damaged streams
      if (i % 3 == 0) d.resize(rng() % d.size());
      else d[rng() % d.size()] ^= static_cast<char>(1u << (rng() % 8));
    }
    auto x = decode_mesh(as_bytes(d), one);
    auto y = decode_with(every, d);
    auto z = reused.decode(as_bytes(d), two);
    if (i < 2 * static_cast<int>(streams.size())) {
      ASSERT_TRUE(x.ok()) << i;
    }
    ASSERT_EQ(x.ok(), y.ok()) << i;
    ASSERT_EQ(x.ok(), z.ok()) << i;
    if (x.ok()) {
      EXPECT_TRUE(*x == *y) << i;
      EXPECT_TRUE(*x == *z) << i;
    } else {
      ++failures;
      EXPECT_EQ(x.error().code, y.error().code) << i << ": " << x.error().message << " / " << y.error().message;
      EXPECT_EQ(x.error().code, z.error().code) << i << ": " << x.error().message << " / " << z.error().message;
    }
  }
  EXPECT_GT(failures, 100);  // the damaged streams did reach the failure paths
}

}  // namespace
