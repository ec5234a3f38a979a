// Range coder and context models: exact round trips, compression close to the source entropy, safe decoding
// of truncated input, CRC-32 check value.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "tessera/entropy/bytes.h"
#include "tessera/entropy/range_coder.h"

using namespace tessera::entropy;

namespace {

const std::uint8_t* u8(const std::string& s) { return reinterpret_cast<const std::uint8_t*>(s.data()); }

double binary_entropy(double p) { return p <= 0 || p >= 1 ? 0 : -(p * std::log2(p) + (1 - p) * std::log2(1 - p)); }

}  // namespace

TEST(RangeCoder, RandomBitsRoundTripWithManyContexts) {
  std::mt19937_64 rng(7);
  std::vector<int> bits(200000), ctx(bits.size());
  for (std::size_t i = 0; i < bits.size(); ++i) {
    ctx[i] = static_cast<int>(rng() % 8);
    const double p1 = 0.05 + 0.12 * ctx[i];
    bits[i] = std::uniform_real_distribution<double>(0, 1)(rng) < p1;
  }
  std::string out;
  {
    RangeEncoder enc(out);
    BitModel m[8];
    for (std::size_t i = 0; i < bits.size(); ++i) enc.encode(m[ctx[i]], bits[i]);
    enc.finish();
  }
  RangeDecoder dec(u8(out), out.size());
  BitModel m[8];
  for (std::size_t i = 0; i < bits.size(); ++i) ASSERT_EQ(dec.decode(m[ctx[i]]), bits[i]) << "bit " << i;
  EXPECT_FALSE(dec.overrun());
  EXPECT_EQ(dec.consumed(), out.size());
}

TEST(RangeCoder, SkewedStreamCompressesNearEntropy) {
  for (double p : {0.5, 0.2, 0.05, 0.01}) {
    std::mt19937_64 rng(11);
    const std::size_t n = 400000;
    std::vector<int> bits(n);
    for (auto& b : bits) b = std::uniform_real_distribution<double>(0, 1)(rng) < p;
    std::string out;
    RangeEncoder enc(out);
    BitModel m;
    for (int b : bits) enc.encode(m, b);
    enc.finish();
    const double ideal = binary_entropy(p) * n / 8;
    // Adaptive estimation costs a little over the entropy: the two-rate model (shifts 4 and 6) is tuned for the
    // small, non-stationary streams of mesh coding and is noisy on long stationary skewed sources: allow 2% at
    // p = 0.5 and 0.2, 6% at 0.05, 12% at 0.01 (+ 64 bytes).
    const double slack = p >= 0.2 ? 1.02 : (p >= 0.05 ? 1.06 : 1.12);
    EXPECT_LE(static_cast<double>(out.size()), ideal * slack + 64) << "p = " << p;
    EXPECT_GE(static_cast<double>(out.size()), ideal * 0.97) << "p = " << p;
    RangeDecoder dec(u8(out), out.size());
    BitModel dm;
    for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(dec.decode(dm), bits[i]);
  }
}

TEST(RangeCoder, DirectBitsAndIntegerModelsRoundTrip) {
  std::mt19937_64 rng(3);
  std::vector<std::uint32_t> u(50000);
  std::vector<std::int32_t> s(u.size());
  std::vector<std::uint32_t> d(u.size());
  for (std::size_t i = 0; i < u.size(); ++i) {
    const int k = static_cast<int>(rng() % 33);
    u[i] = k == 0 ? 0u : static_cast<std::uint32_t>((rng() | (1ull << 63)) >> (64 - k));
    s[i] = static_cast<std::int32_t>(rng() % 2001) - 1000;
    d[i] = static_cast<std::uint32_t>(rng() & 0xFFFFFFu);
  }
  u[0] = 0xFFFFFFFFu;
  std::string out;
  {
    RangeEncoder enc(out);
    UIntModel<32, 3> um;
    SIntModel<25, 2> sm;
    for (std::size_t i = 0; i < u.size(); ++i) {
      um.encode(enc, u[i]);
      sm.encode(enc, s[i]);
      enc.encode_direct(d[i], 24);
    }
    enc.finish();
  }
  RangeDecoder dec(u8(out), out.size());
  UIntModel<32, 3> um;
  SIntModel<25, 2> sm;
  for (std::size_t i = 0; i < u.size(); ++i) {
    ASSERT_EQ(um.decode(dec), u[i]) << i;
    ASSERT_EQ(sm.decode(dec), s[i]) << i;
    ASSERT_EQ(dec.decode_direct(24), d[i]) << i;
  }
  EXPECT_FALSE(dec.overrun());
}

TEST(RangeCoder, SymbolModelRoundTripAndGeometricSourceNearEntropy) {
  std::mt19937_64 rng(5);
  std::geometric_distribution<int> geo(0.3);
  const std::size_t n = 200000;
  std::vector<std::uint32_t> v(n);
  std::vector<double> freq(16, 0);
  for (auto& x : v) {
    x = static_cast<std::uint32_t>(std::min(geo(rng), 15));
    freq[x] += 1;
  }
  double h = 0;
  for (double f : freq)
    if (f > 0) h -= f / n * std::log2(f / n);
  std::string out;
  RangeEncoder enc(out);
  SymbolModel<4> m;
  for (auto x : v) m.encode(enc, x);
  enc.finish();
  EXPECT_LE(out.size() * 8.0, h * n * 1.03 + 512);
  RangeDecoder dec(u8(out), out.size());
  SymbolModel<4> dm;
  for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(dm.decode(dec), v[i]);
}

TEST(RangeCoder, TruncatedInputSetsOverrunAndNeverReadsOutside) {
  std::string out;
  RangeEncoder enc(out);
  BitModel m;
  for (int i = 0; i < 10000; ++i) enc.encode(m, (i * 7919) % 3 == 0);
  enc.finish();
  for (std::size_t cut : {std::size_t{0}, std::size_t{1}, out.size() / 2, out.size() - 1}) {
    std::vector<std::uint8_t> prefix(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(cut));
    RangeDecoder dec(prefix.data(), prefix.size());
    BitModel dm;
    for (int i = 0; i < 10000; ++i) (void)dec.decode(dm);
    EXPECT_TRUE(dec.overrun()) << "cut at " << cut;
  }
}

TEST(Crc32, CheckValueAndChaining) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32(s.data(), s.size()), 0xCBF43926u);
  EXPECT_EQ(crc32(s.data() + 4, 5, crc32(s.data(), 4)), 0xCBF43926u);
  EXPECT_EQ(crc32(nullptr, 0), 0u);
}

TEST(Bytes, WriterReaderRoundTripAndBounds) {
  std::string out;
  ByteWriter w(out);
  w.u8(0xAB);
  w.u16(0xBEEF);
  w.u32(0xDEADBEEFu);
  w.f32(-1.5f);
  std::vector<std::uint8_t> b(out.begin(), out.end());
  ByteReader r(b);
  std::uint8_t a;
  std::uint16_t c;
  std::uint32_t d;
  float f;
  ASSERT_TRUE(r.u8(a) && r.u16(c) && r.u32(d) && r.f32(f));
  EXPECT_EQ(a, 0xAB);
  EXPECT_EQ(c, 0xBEEF);
  EXPECT_EQ(d, 0xDEADBEEFu);
  EXPECT_EQ(f, -1.5f);
  EXPECT_FALSE(r.u8(a));
  EXPECT_EQ(r.remaining(), 0u);
}

TEST(Bytes, VarintRoundTripTruncationAndOverflow) {
  const std::vector<std::uint64_t> values = {0, 1, 127, 128, 300, 16383, 16384, 0xFFFFFFFFull, 1ull << 35,
                                             0xFFFFFFFFFFFFFFFFull};
  std::string s;
  ByteWriter w(s);
  for (auto v : values) w.varint(v);
  EXPECT_EQ(s.size(), 1u + 1 + 1 + 2 + 2 + 2 + 3 + 5 + 6 + 10);
  const auto* data = reinterpret_cast<const std::uint8_t*>(s.data());
  ByteReader r({data, s.size()});
  for (auto v : values) {
    std::uint64_t got = 7;
    ASSERT_TRUE(r.varint(got));
    EXPECT_EQ(got, v);
  }
  std::uint64_t x = 42;
  EXPECT_FALSE(r.varint(x));
  EXPECT_EQ(x, 42u);
  // Every strict prefix of the last (10-byte) varint is truncated and leaves the position alone.
  for (std::size_t n = 0; n < 10; ++n) {
    ByteReader p({data + s.size() - 10, n});
    EXPECT_FALSE(p.varint(x));
    EXPECT_EQ(p.offset(), 0u);
  }
  // 11 continuation bytes, or a 10th byte with bits above 2^64: rejected.
  const std::vector<std::uint8_t> overlong(11, 0x80), too_big = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF,
                                                                 0xFF, 0xFF, 0xFF, 0xFF, 0x02};
  EXPECT_FALSE(ByteReader(overlong).varint(x));
  EXPECT_FALSE(ByteReader(too_big).varint(x));
}
