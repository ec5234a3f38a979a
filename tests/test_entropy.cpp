// Range coder and context models: exact round trips, compression close to the source entropy, safe decoding
// of truncated input, CRC-32 check value.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "tessera/entropy/bytes.h"
#include "tessera/entropy/logistic.h"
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

// finish_minimal: for every length of random decision sequences (skewed sources, so that carries and 0xFF runs
// occur, and equiprobable direct bits), the minimal flush decodes the same decisions with the decoder padding
// zeros, also with the always-zero first byte left out, and is never longer than finish() (5 bytes).
TEST(RangeCoder, MinimalFlushDecodesTheSameDecisionsAtEveryLength) {
  std::mt19937_64 rng(11);
  std::size_t saved = 0, streams = 0;
  for (const double p1 : {0.5, 0.02, 0.98, 0.3}) {
    std::vector<int> bits(600), kind(bits.size());
    for (std::size_t i = 0; i < bits.size(); ++i) {
      bits[i] = std::uniform_real_distribution<double>(0, 1)(rng) < p1;
      kind[i] = static_cast<int>(rng() % 5 == 0);  // 1: a direct bit
    }
    for (std::size_t len = 0; len <= bits.size(); ++len) {
      std::string full, minimal;
      for (std::string* out : {&full, &minimal}) {
        RangeEncoder enc(*out);
        BitModel m[2];
        for (std::size_t i = 0; i < len; ++i) {
          if (kind[i]) enc.encode_direct(static_cast<std::uint32_t>(bits[i]), 1);
          else enc.encode(m[i & 1], bits[i]);
        }
        if (out == &full) enc.finish();
        else enc.finish_minimal();
      }
      ASSERT_LE(minimal.size(), full.size()) << "p1 " << p1 << " len " << len;
      if (!minimal.empty()) {
        ASSERT_EQ(minimal[0], 0) << "the first byte is always 0";
      }
      saved += full.size() - minimal.size();
      ++streams;
      for (int drop = 0; drop < 2; ++drop) {
        const std::string in = drop && !minimal.empty() ? minimal.substr(1) : minimal;
        RangeDecoder dec = drop ? RangeDecoder(u8(in), in.size(), RangeDecoder::kNoLeadByte) : RangeDecoder(u8(in), in.size());
        BitModel m[2];
        for (std::size_t i = 0; i < len; ++i) {
          const int b = kind[i] ? static_cast<int>(dec.decode_direct(1)) : dec.decode(m[i & 1]);
          ASSERT_EQ(b, bits[i]) << "p1 " << p1 << " len " << len << " decision " << i << " drop " << drop;
        }
      }
    }
  }
  // A full flush writes 5 bytes; the minimal one the pending cache byte plus at most one more (range >= 2^24).
  EXPECT_GE(static_cast<double>(saved) / static_cast<double>(streams), 3.0);
}

// trim_finished: exactly 4 bytes shorter than finish()'s stream, the same decisions back through kTrimmed and no
// overrun, whether or not the flush needed rounding up; a stream cut by one more byte overruns once all of it is
// needed (the decoder still needs the last real byte).
TEST(RangeCoder, TrimmedStreamDecodesTheSameWithoutOverrun) {
  std::mt19937 rng(11);
  int rounded = 0;
  for (const double p1 : {0.5, 0.01, 0.999, 0.3}) {
    for (int len : {0, 1, 7, 100, 2000}) {
      for (int rep = 0; rep < 20; ++rep) {
        std::vector<int> bits(static_cast<std::size_t>(len));
        for (auto& b : bits) b = std::uniform_real_distribution<double>(0, 1)(rng) < p1;
        std::string s;
        RangeEncoder enc(s);
        BitModel m;
        for (int b : bits) enc.encode(m, b);
        enc.encode_direct(rng() & 0xFFFFu, 16);  // a tail the decoder must read in full
        enc.finish();
        const std::string full = s;
        trim_finished(s);
        ASSERT_EQ(s.size() + 4, full.size());
        rounded += s != full.substr(1, s.size());
        RangeDecoder dec(u8(s), s.size(), RangeDecoder::kTrimmed);
        BitModel d;
        for (std::size_t i = 0; i < bits.size(); ++i) ASSERT_EQ(dec.decode(d), bits[i]) << p1 << " " << len << " " << i;
        dec.decode_direct(16);
        EXPECT_FALSE(dec.overrun()) << p1 << " " << len;
        if (!s.empty()) {
          RangeDecoder cut(u8(s), s.size() - 1, RangeDecoder::kTrimmed);
          BitModel c;
          for (std::size_t i = 0; i < bits.size(); ++i) cut.decode(c);
          cut.decode_direct(16);
          EXPECT_TRUE(cut.overrun()) << p1 << " " << len;
        }
      }
    }
  }
  EXPECT_GT(rounded, 0);  // the rounding path ran
}

// Reference: the straightforward coder the optimised one replaced (bit-by-bit, branchy models with a clz-derived
// warm-up rate). The optimised RangeEncoder/RangeDecoder and models must give exactly its bytes and decisions.
namespace ref {
struct Warm {
  std::uint16_t fast = kProbOne / 2, slow = kProbOne / 2;
  std::uint8_t n = 0;
  std::uint32_t p0() const { return (static_cast<std::uint32_t>(fast) + slow) >> 1; }
  void update(int bit) {
    const int t = 32 - __builtin_clz(static_cast<std::uint32_t>(n) + 1u);
    const int fs = t < 5 ? t : 5, ss = t;
    n = static_cast<std::uint8_t>(n + (n < 127));
    if (bit) {
      fast = static_cast<std::uint16_t>(fast - (fast >> fs));
      slow = static_cast<std::uint16_t>(slow - (slow >> ss));
    } else {
      fast = static_cast<std::uint16_t>(fast + ((kProbOne - fast) >> fs));
      slow = static_cast<std::uint16_t>(slow + ((kProbOne - slow) >> ss));
    }
  }
};
struct Plain {
  std::uint16_t fast = kProbOne / 2, slow = kProbOne / 2;
  std::uint32_t p0() const { return (static_cast<std::uint32_t>(fast) + slow) >> 1; }
  void update(int bit) {
    if (bit) {
      fast = static_cast<std::uint16_t>(fast - (fast >> 4));
      slow = static_cast<std::uint16_t>(slow - (slow >> 6));
    } else {
      fast = static_cast<std::uint16_t>(fast + ((kProbOne - fast) >> 4));
      slow = static_cast<std::uint16_t>(slow + ((kProbOne - slow) >> 6));
    }
  }
};
struct Decoder {
  const std::uint8_t *p, *end;
  std::uint32_t code = 0, range = 0xFFFFFFFFu;
  bool over = false;
  Decoder(const std::uint8_t* d, std::size_t n) : p(d), end(d + n) {
    for (int i = 0; i < 5; ++i) code = (code << 8) | next();
  }
  std::uint8_t next() {
    if (p < end) return *p++;
    over = true;
    return 0;
  }
  void norm() {
    while (range < kTopValue) range <<= 8, code = (code << 8) | next();
  }
  template <class M>
  int bit(M& m) {
    const std::uint32_t bound = (range >> kProbBits) * m.p0();
    int b;
    if (code < bound) {
      range = bound, b = 0;
    } else {
      code -= bound, range -= bound, b = 1;
    }
    m.update(b);
    norm();
    return b;
  }
  std::uint32_t direct(int n) {
    std::uint32_t v = 0;
    for (int i = 0; i < n; ++i) {
      range >>= 1;
      std::uint32_t b = 0;
      if (code >= range) code -= range, b = 1;
      v = (v << 1) | b;
      norm();
    }
    return v;
  }
};
struct Encoder {
  std::string& out;
  std::uint64_t low = 0;
  std::uint32_t range = 0xFFFFFFFFu;
  std::uint8_t cache = 0;
  std::uint64_t cache_size = 1;
  void shift_low() {
    if (static_cast<std::uint32_t>(low) < 0xFF000000u || (low >> 32) != 0) {
      const std::uint8_t carry = static_cast<std::uint8_t>(low >> 32);
      std::uint8_t temp = cache;
      do {
        out.push_back(static_cast<char>(static_cast<std::uint8_t>(temp + carry)));
        temp = 0xFF;
      } while (--cache_size != 0);
      cache = static_cast<std::uint8_t>(low >> 24);
    }
    ++cache_size;
    low = (low & 0x00FFFFFFu) << 8;
  }
  void norm() {
    while (range < kTopValue) range <<= 8, shift_low();
  }
  template <class M>
  void bit(M& m, int b) {
    const std::uint32_t bound = (range >> kProbBits) * m.p0();
    if (!b) {
      range = bound;
    } else {
      low += bound, range -= bound;
    }
    m.update(b);
    norm();
  }
  void direct(std::uint32_t v, int n) {
    for (int i = n - 1; i >= 0; --i) {
      range >>= 1;
      if ((v >> i) & 1u) low += range;
      norm();
    }
  }
  void uint(Warm* prefix, Warm (*mant)[2], int max_bits, std::uint32_t u) {
    const int k = bit_length(u);
    for (int i = 0; i < k; ++i) bit(prefix[i], 1);
    if (k < max_bits) bit(prefix[k], 0);
    if (k <= 1) return;
    int pos = k - 2;
    for (int j = 0; j < 2 && pos >= 0; ++j, --pos) bit(mant[k][j], (u >> pos) & 1u);
    if (pos >= 0) {
      const int n = pos + 1;
      if (n > 16) {
        direct((u >> 16) & ((1u << (n - 16)) - 1u), n - 16);
        direct(u & 0xFFFFu, 16);
      } else {
        direct(u & ((1u << n) - 1u), n);
      }
    }
  }
  void finish() {
    for (int i = 0; i < 5; ++i) shift_low();
  }
};
}  // namespace ref

// The optimised encoder and models write exactly the reference coder's bytes on a random mix of all operations.
TEST(RangeCoder, OptimisedEncoderBytesEqualReferenceEncoder) {
  std::mt19937_64 rng(31);
  for (int trial = 0; trial < 20; ++trial) {
    std::string a, b;
    RangeEncoder enc(a);
    ref::Encoder re{b};
    WarmBitModel wm[8];
    BitModel bm[8];
    UIntModel<32, 2, WarmBitModel> um;
    SIntModel<25, 2, WarmBitModel> sm;
    SymbolModel<4, WarmBitModel> sym;
    ref::Warm rwm[8], rprefix[33], rmant[33][2], rsign, rsprefix[26], rsmant[26][2], rnode[16];
    ref::Plain rbm[8];
    for (int i = 0; i < 4000; ++i) {
      const std::uint64_t r = rng();
      switch (r % 6) {
        case 0: {
          const int bit = static_cast<int>(r >> 8) & ((r >> 20) % 3 != 0);
          enc.encode(wm[(r >> 3) % 8], bit), re.bit(rwm[(r >> 3) % 8], bit);
          break;
        }
        case 1: enc.encode(bm[(r >> 3) % 8], static_cast<int>(r >> 8) & 1), re.bit(rbm[(r >> 3) % 8], static_cast<int>(r >> 8) & 1); break;
        case 2: {
          const int n = 1 + static_cast<int>((r >> 3) % 24);
          const std::uint32_t v = static_cast<std::uint32_t>(r >> 8) & ((1u << n) - 1u);
          enc.encode_direct(v, n), re.direct(v, n);
          break;
        }
        case 3: {
          const std::uint32_t u = static_cast<std::uint32_t>(r >> 32) >> ((r >> 3) % 32);
          um.encode(enc, u), re.uint(rprefix, rmant, 32, u);
          break;
        }
        case 4: {
          const std::int32_t v = static_cast<std::int32_t>(static_cast<std::int64_t>(r >> 40) - (1 << 23)) >> ((r >> 3) % 24);
          sm.encode(enc, v);
          const std::uint32_t u = v < 0 ? 0u - static_cast<std::uint32_t>(v) : static_cast<std::uint32_t>(v);
          re.uint(rsprefix, rsmant, 25, u);
          if (u) re.bit(rsign, v < 0);
          break;
        }
        default: {
          const std::uint32_t sv = static_cast<std::uint32_t>((r >> 3) % 16);
          sym.encode(enc, sv);
          std::uint32_t idx = 1;
          for (int k = 3; k >= 0; --k) {
            const int bit = (sv >> k) & 1u;
            re.bit(rnode[idx], bit);
            idx = (idx << 1) | static_cast<std::uint32_t>(bit);
          }
          break;
        }
      }
      ASSERT_EQ(enc.bytes_so_far(), b.size() + re.cache_size) << trial << " op " << i;
    }
    enc.finish();
    re.finish();
    ASSERT_EQ(a, b) << trial;
  }
}

TEST(RangeCoder, ModelUpdatesEqualTheReferenceFormulas) {
  std::mt19937_64 rng(17);
  for (int run = 0; run < 50; ++run) {
    WarmBitModel w;
    BitModel b;
    ref::Warm rw;
    ref::Plain rb;
    const std::uint64_t skew = rng() % 64;  // runs from always-0 to always-1 sources
    for (int i = 0; i < 400; ++i) {
      const int bit = (rng() % 64) < skew;
      w.update(bit), rw.update(bit), b.update(bit), rb.update(bit);
      ASSERT_EQ(w.fast, rw.fast) << run << " " << i;
      ASSERT_EQ(w.slow, rw.slow) << run << " " << i;
      ASSERT_EQ(b.p0(), rb.p0()) << run << " " << i;
    }
  }
}

// Random interleaving of adaptive bits (two model kinds), direct bits and integer / symbol models: the optimised
// decoder returns what the reference decoder returns on the same bytes, decision by decision, including on
// random (corrupt) input, and ends at the same position with the same overrun state.
TEST(RangeCoder, OptimisedDecoderEqualsReferenceDecoderOnAnyInput) {
  std::mt19937_64 rng(23);
  for (int trial = 0; trial < 40; ++trial) {
    // Half the trials decode a valid stream, half random bytes (decisions then still agree).
    std::string bytes;
    std::vector<int> ops(4000);
    for (auto& o : ops) o = static_cast<int>(rng() % 6);
    if (trial % 2 == 0) {
      RangeEncoder enc(bytes);
      WarmBitModel wm[8];
      BitModel bm[8];
      UIntModel<32, 2, WarmBitModel> um;
      SIntModel<25, 2, WarmBitModel> sm;
      SymbolModel<4, WarmBitModel> sym;
      std::mt19937_64 vals(trial);
      for (int o : ops) {
        const std::uint64_t r = vals();
        switch (o) {
          case 0: enc.encode(wm[r % 8], static_cast<int>(r >> 8) & ((r >> 20) % 3 != 0)); break;
          case 1: enc.encode(bm[r % 8], static_cast<int>(r >> 8) & 1); break;
          case 2: enc.encode_direct(static_cast<std::uint32_t>(r >> 8) & 0xFFFFFFu, 1 + static_cast<int>(r % 24)); break;
          case 3: um.encode(enc, static_cast<std::uint32_t>(r >> 32) >> (r % 32)); break;
          case 4: sm.encode(enc, static_cast<std::int32_t>(static_cast<std::int64_t>(r >> 40) - (1 << 23)) >> (r % 24)); break;
          default: sym.encode(enc, static_cast<std::uint32_t>(r % 16)); break;
        }
      }
      enc.finish();
    } else {
      bytes.resize(1 + rng() % 3000);
      for (auto& c : bytes) c = static_cast<char>(rng());
    }
    RangeDecoder dec(u8(bytes), bytes.size());
    ref::Decoder rd(u8(bytes), bytes.size());
    WarmBitModel wm[8];
    BitModel bm[8];
    ref::Warm rwm[8];
    ref::Plain rbm[8];
    UIntModel<32, 2, WarmBitModel> um;
    SIntModel<25, 2, WarmBitModel> sm;
    SymbolModel<4, WarmBitModel> sym;
    ref::Warm rprefix[33], rmant[33][2], rsign, rsprefix[26], rsmant[26][2], rnode[16];
    auto ref_uint = [&](ref::Warm* prefix, ref::Warm (*mant)[2], int max_bits) {
      int k = 0;
      while (k < max_bits && rd.bit(prefix[k])) ++k;
      if (k == 0) return 0u;
      std::uint32_t u = 1;
      int pos = k - 2;
      for (int j = 0; j < 2 && pos >= 0; ++j, --pos) u = (u << 1) | static_cast<std::uint32_t>(rd.bit(mant[k][j]));
      if (pos >= 0) {
        const int n = pos + 1;
        if (n > 16) {
          u = (u << (n - 16)) | rd.direct(n - 16);
          u = (u << 16) | rd.direct(16);
        } else {
          u = (u << n) | rd.direct(n);
        }
      }
      return u;
    };
    std::mt19937_64 vals(trial);
    for (std::size_t i = 0; i < ops.size(); ++i) {
      const std::uint64_t r = vals();
      switch (ops[i]) {
        case 0: ASSERT_EQ(dec.decode(wm[r % 8]), rd.bit(rwm[r % 8])) << trial << " op " << i; break;
        case 1: ASSERT_EQ(dec.decode(bm[r % 8]), rd.bit(rbm[r % 8])) << trial << " op " << i; break;
        case 2: {
          const int n = 1 + static_cast<int>(r % 24);
          ASSERT_EQ(dec.decode_direct(n), rd.direct(n)) << trial << " op " << i;
          break;
        }
        case 3: ASSERT_EQ(um.decode(dec), ref_uint(rprefix, rmant, 32)) << trial << " op " << i; break;
        case 4: {
          const std::uint32_t u = ref_uint(rsprefix, rsmant, 25);
          const std::int64_t want = u == 0 ? 0 : (rd.bit(rsign) ? -static_cast<std::int64_t>(u) : u);
          ASSERT_EQ(sm.decode(dec), static_cast<std::int32_t>(want)) << trial << " op " << i;
          break;
        }
        default: {
          std::uint32_t idx = 1;
          for (int b = 0; b < 4; ++b) idx = (idx << 1) | static_cast<std::uint32_t>(rd.bit(rnode[idx]));
          ASSERT_EQ(sym.decode(dec), idx - 16) << trial << " op " << i;
          break;
        }
      }
    }
    EXPECT_EQ(dec.consumed(), static_cast<std::size_t>(rd.p - u8(bytes))) << trial;
    EXPECT_EQ(dec.overrun(), rd.over) << trial;
    if (trial % 2 == 0) {
      EXPECT_FALSE(dec.overrun()) << trial;
    }
  }
}

// entropy/logistic.h: the tabulated squash (the geometry mixer's) equals squash() at every input, the map's
// identity start is squash of its knots, and stretch inverts squash from below.
TEST(Logistic, SquashTableEqualsSquashAndStretchInvertsIt) {
  for (std::int32_t d = -2047; d <= 2047; ++d)
    ASSERT_EQ(kSquash[static_cast<std::size_t>(d + 2047)], squash(d)) << d;
  for (std::size_t i = 1; i < kSquash.size(); ++i) ASSERT_LE(kSquash[i - 1], kSquash[i]) << i;
  EXPECT_EQ(kSquash[2047], 2047);
  for (int i = 0; i < 33; ++i) {
    const ApmTable t;
    ASSERT_EQ(t.t[i], squash((i - 16) * 128) * 16) << i;
  }
  for (std::int32_t q = 1; q < 4094; ++q) {
    const std::int32_t x = kStretch[static_cast<std::size_t>(q)];
    ASSERT_GE(squash(x), q) << q;
    ASSERT_TRUE(x == -2047 || squash(x - 1) < q) << q;  // the smallest such x
  }
}

TEST(Crc32, CheckValueAndChaining) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32(s.data(), s.size()), 0xCBF43926u);
  EXPECT_EQ(crc32(s.data() + 4, 5, crc32(s.data(), 4)), 0xCBF43926u);
  EXPECT_EQ(crc32(nullptr, 0), 0u);
}

TEST(Crc32, SlicedEqualsBytewiseAtEveryLengthAndAlignment) {
  std::mt19937_64 rng(29);
  std::vector<std::uint8_t> buf(300);
  for (auto& b : buf) b = static_cast<std::uint8_t>(rng());
  auto bytewise = [](const std::uint8_t* p, std::size_t n, std::uint32_t crc) {
    crc = ~crc;
    for (std::size_t i = 0; i < n; ++i) {
      crc ^= p[i];
      for (int k = 0; k < 8; ++k) crc = (crc & 1u) ? 0xEDB88320u ^ (crc >> 1) : crc >> 1;
    }
    return ~crc;
  };
  for (std::size_t off = 0; off < 8; ++off)
    for (std::size_t n = 0; n + off <= 280; n += 1 + n / 16)
      ASSERT_EQ(crc32(buf.data() + off, n, 0x1234u), bytewise(buf.data() + off, n, 0x1234u)) << off << " " << n;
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
