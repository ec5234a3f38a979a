// Adaptive binary range coder and the context models built on it.
//
// The coder follows the LZMA range coder design (Igor Pavlov, LZMA SDK): 32-bit range, carry propagation through
// a cached byte, byte-wise renormalisation when the range drops below 2^24. Departures: probabilities are 16-bit
// and every BitModel mixes two estimators adapting at different rates (shift 4 and shift 6, tuned on the
// dev corpus: its streams are short, so fast adaptation wins), which tracks both
// fast-changing and stationary statistics (the "two-rate" counters of e.g. Bloom / Mahoney's lpaq family).
// WarmBitModel (used by the Edgebreaker symbol and geometry models) adds a per-model update count: its first
// updates use rates 1/2, 1/4, ... (a running average of the bits seen so far, like the state-counting of CABAC
// or lpaq's adaptive-rate counters) until they settle at 2^-5 / 2^-8 after 127 updates, so the many sparse
// contexts of a small mesh learn fast and the dense ones still converge to a steady estimate.
// On top: a bit-length (Elias-gamma / Exp-Golomb style) binarisation of unsigned and signed integers where the
// length prefix and every mantissa bit have their own adaptive contexts.
//
// Contract:
// - RangeEncoder appends to a std::string; finish() flushes (5 bytes) and must be called once at the end.
//   finish_minimal() instead writes only the bytes a decoder that reads zeros past the end needs (0..5), for
//   streams whose length is known from elsewhere (the progressive codec's LODs). The first byte a RangeEncoder
//   writes is always 0; a writer may leave it out and read with RangeDecoder(data, size, kNoLeadByte).
//   trim_finished() shortens a stream that finish() ended by 4 bytes (the lead byte and three flush bytes that
//   can be made 0); RangeDecoder(data, size, kTrimmed) reads it, with the same overrun() guarantee.
// - RangeDecoder never reads outside [data, data+size): past the end it feeds zero bytes and sets overrun(),
//   which callers turn into ErrorCode::kTruncated. A stream written by RangeEncoder is consumed exactly
//   (no overrun) by a decoder that decodes the same decisions.
// - All operations are O(1) per binary decision, allocation-free; models are plain value types.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace tessera::entropy {

constexpr int kProbBits = 16;
constexpr std::uint32_t kProbOne = 1u << kProbBits;
constexpr std::uint32_t kTopValue = 1u << 24;

// Adaptive probability that the next bit is 0, as the mean of a fast and a slow estimator.
struct BitModel {
  std::uint16_t fast = kProbOne / 2;
  std::uint16_t slow = kProbOne / 2;
  std::uint32_t p0() const { return (static_cast<std::uint32_t>(fast) + slow) >> 1; }  // in [39, 65497]
  void update(int bit) {  // select form, like WarmBitModel::update
    const std::uint32_t f = fast, s = slow;
    const std::uint32_t f1 = f - (f >> 4), f0 = f + ((kProbOne - f) >> 4);
    const std::uint32_t s1 = s - (s >> 6), s0 = s + ((kProbOne - s) >> 6);
    fast = static_cast<std::uint16_t>(bit ? f1 : f0);
    slow = static_cast<std::uint16_t>(bit ? s1 : s0);
  }
};

namespace detail {
// WarmBitModel's shifts after n updates: bit_length(n + 1) (1..8) as the slow shift in the high nibble, capped
// at 5 as the fast shift in the low nibble.
constexpr std::array<std::uint8_t, 128> make_warm_shifts() {
  std::array<std::uint8_t, 128> t{};
  for (int n = 0; n < 128; ++n) {
    int b = 0;
    for (unsigned x = static_cast<unsigned>(n) + 1u; x; x >>= 1) ++b;
    t[static_cast<std::size_t>(n)] = static_cast<std::uint8_t>((b < 5 ? b : 5) | b << 4);
  }
  return t;
}
inline constexpr std::array<std::uint8_t, 128> kWarmShifts = make_warm_shifts();
// One entry per update count n: the two shifts (kWarmShifts) in the low byte and the next count min(n + 1, 127)
// in the high byte, so an update reads one table entry instead of a shift entry plus a saturating increment.
constexpr std::array<std::uint16_t, 128> make_warm_steps() {
  std::array<std::uint16_t, 128> t{};
  for (int n = 0; n < 128; ++n)
    t[static_cast<std::size_t>(n)] =
        static_cast<std::uint16_t>((n < 127 ? n + 1 : 127) << 8 | kWarmShifts[static_cast<std::size_t>(n)]);
  return t;
}
inline constexpr std::array<std::uint16_t, 128> kWarmSteps = make_warm_steps();
}  // namespace detail

// Two-rate model with a warm-up: rate 2^-min(bit_length(n+1), limit) after n updates (n saturates at 127).
// The shifts and the next count come from a 128-entry table (kWarmSteps) instead of a clz and two compares per
// update; both candidate probabilities are computed and the bit selects.
struct WarmBitModel {
  std::uint16_t fast = kProbOne / 2;
  std::uint16_t slow = kProbOne / 2;
  // Update count. 16-bit rather than 8: a store through a char-sized type may alias anything, which would force
  // the coder to reload its state after every model update.
  std::uint16_t n = 0;
  std::uint32_t p0() const { return (static_cast<std::uint32_t>(fast) + slow) >> 1; }  // in [143, 65393]
  void update(int bit) {
    const unsigned step = detail::kWarmSteps[n];
    const unsigned fs = step & 15u, ss = step >> 4 & 15u;
    n = static_cast<std::uint16_t>(step >> 8);
    const std::uint32_t f = fast, s = slow;
    const std::uint32_t f1 = f - (f >> fs), f0 = f + ((kProbOne - f) >> fs);
    const std::uint32_t s1 = s - (s >> ss), s0 = s + ((kProbOne - s) >> ss);
    fast = static_cast<std::uint16_t>(bit ? f1 : f0);
    slow = static_cast<std::uint16_t>(bit ? s1 : s0);
  }
};

class RangeEncoder {
 public:
  explicit RangeEncoder(std::string& out) : out_(out) {}
  template <class Model>
  void encode(Model& m, int bit) {
    const std::uint32_t bound = (range_ >> kProbBits) * m.p0();
    if (!bit) {
      range_ = bound;
    } else {
      low_ += bound;
      range_ -= bound;
    }
    m.update(bit);
    while (range_ < kTopValue) {
      range_ <<= 8;
      shift_low();
    }
  }
  // Equiprobable bits (no model): the n low bits of value, most significant first. n <= 24.
  void encode_direct(std::uint32_t value, int n) {
    for (int i = n - 1; i >= 0; --i) {
      range_ >>= 1;
      if ((value >> i) & 1u) low_ += range_;
      while (range_ < kTopValue) {
        range_ <<= 8;
        shift_low();
      }
    }
  }
  // The n low bits of value, n <= 32 (two encode_direct runs when n > 16: the high n - 16 bits, then 16).
  void encode_direct_wide(std::uint32_t value, int n) {
    if (n > 16) {
      encode_direct((value >> 16) & ((1u << (n - 16)) - 1u), n - 16);
      encode_direct(value & 0xFFFFu, 16);
    } else {
      encode_direct(value & ((1u << n) - 1u), n);
    }
  }
  void finish() {
    for (int i = 0; i < 5; ++i) shift_low();
  }
  // Minimal flush: the final code value is the number in [low, low + range) with the most trailing zero bytes,
  // and only its bytes up to the last non-zero one are written (trailing zero bytes of this flush are dropped).
  // A RangeDecoder given these bytes, which reads 0 past the end, decodes the same decisions (it reports
  // overrun(), which the caller must then not treat as an error). Call once, at the end, instead of finish().
  void finish_minimal() {
    const std::size_t start = out_.size();
    const std::uint64_t hi = low_ + range_ - 1;  // low_ < 2^33 (with the carry), range_ < 2^32
    int low_bytes = 4;                           // bytes of the 32-bit low to write after the pending ones
    for (int zero = 4; zero >= 1; --zero) {
      const std::uint64_t v = hi & ~((std::uint64_t{1} << (8 * zero)) - 1);
      if (v >= low_) {
        low_ = v;
        low_bytes = 4 - zero;
        break;
      }
    }
    for (int i = 0; i <= low_bytes; ++i) shift_low();
    while (out_.size() > start && out_.back() == 0) out_.pop_back();
  }
  std::size_t bytes_so_far() const { return out_.size() + cache_size_; }
  // Continues from a copy of this encoder (same output string) that has encoded further.
  void take_state(const RangeEncoder& e) {
    low_ = e.low_;
    range_ = e.range_;
    cache_ = e.cache_;
    cache_size_ = e.cache_size_;
  }

 private:
  void shift_low() {
    if (static_cast<std::uint32_t>(low_) < 0xFF000000u || (low_ >> 32) != 0) {
      const std::uint8_t carry = static_cast<std::uint8_t>(low_ >> 32);
      std::uint8_t temp = cache_;
      do {
        out_.push_back(static_cast<char>(static_cast<std::uint8_t>(temp + carry)));
        temp = 0xFF;
      } while (--cache_size_ != 0);
      cache_ = static_cast<std::uint8_t>(low_ >> 24);
    }
    ++cache_size_;
    low_ = (low_ & 0x00FFFFFFu) << 8;
  }
  std::string& out_;
  std::uint64_t low_ = 0;
  std::uint32_t range_ = 0xFFFFFFFFu;
  std::uint8_t cache_ = 0;
  std::uint64_t cache_size_ = 1;
};

class RangeDecoder {
 public:
  RangeDecoder() = default;
  RangeDecoder(const std::uint8_t* data, std::size_t size) : p_(data), end_(data + size), begin_(data) {
    for (int i = 0; i < 5; ++i) code_ = (code_ << 8) | next_byte();
  }
  // A stream whose first byte (always 0, see RangeEncoder) the writer left out: the first of the five bytes
  // read at the start is shifted out of the 32-bit code anyway, so four are read.
  struct NoLeadByte {};
  static constexpr NoLeadByte kNoLeadByte{};
  RangeDecoder(const std::uint8_t* data, std::size_t size, NoLeadByte) : p_(data), end_(data + size), begin_(data) {
    for (int i = 0; i < 4; ++i) code_ = (code_ << 8) | next_byte();
  }
  // A stream shortened by trim_finished(): no lead byte, and three zero bytes past the end that are part of the
  // stream (overrun() only past those).
  struct Trimmed {};
  static constexpr Trimmed kTrimmed{};
  RangeDecoder(const std::uint8_t* data, std::size_t size, Trimmed)
      : p_(data), end_(data + size), begin_(data), tail_(kTrimmedTail) {
    for (int i = 0; i < 4; ++i) code_ = (code_ << 8) | next_byte();
  }
  static constexpr int kTrimmedTail = 3;
  // One binary decision. (A mask-select form without the branch measured ~10 % slower per integer than this:
  // the branch is the caller's loop exit anyway, and a predicted branch keeps the compare off the range chain.)
  template <class Model>
  int decode(Model& m) {
    const std::uint32_t bound = (range_ >> kProbBits) * m.p0();
    int bit;
    if (code_ < bound) {
      range_ = bound;
      bit = 0;
    } else {
      code_ -= bound;
      range_ -= bound;
      bit = 1;
    }
    m.update(bit);
    normalize();
    return bit;
  }
  // n equiprobable bits, most significant first (the encoder's encode_direct). Bit by bit: each step halves the
  // range with a floor, so a single division by range >> n would not give the same intervals.
  std::uint32_t decode_direct(int n) {
    std::uint32_t v = 0;
    for (int i = 0; i < n; ++i) {
      range_ >>= 1;
      const std::uint32_t b = code_ >= range_;
      code_ -= range_ & (0u - b);
      v = (v << 1) | b;
      normalize();
    }
    return v;
  }
  // n <= 32 equiprobable bits as written by encode_direct_wide.
  std::uint32_t decode_direct_wide(int n) {
    if (n <= 16) return decode_direct(n);
    const std::uint32_t hi = decode_direct(n - 16);
    return hi << 16 | decode_direct(16);
  }
  // Continues from a copy of this decoder that has decoded further (same input). Field by field: a whole-object
  // copy back is compiled into wide loads of just-written narrow stores, which stall store forwarding.
  void take_state(const RangeDecoder& d) {
    p_ = d.p_;
    code_ = d.code_;
    range_ = d.range_;
    overrun_ = d.overrun_;
    tail_ = d.tail_;
  }
  // True once the decoder needed bytes beyond the end of its input.
  bool overrun() const { return overrun_; }
  std::size_t consumed() const { return static_cast<std::size_t>(p_ - begin_); }

 private:
  void normalize() {
    while (range_ < kTopValue) {
      range_ <<= 8;
      code_ = (code_ << 8) | next_byte();
    }
  }
  std::uint8_t next_byte() {
    if (p_ < end_) return *p_++;
    if (tail_ > 0)
      --tail_;
    else
      overrun_ = true;
    return 0;
  }
  const std::uint8_t* p_ = nullptr;
  const std::uint8_t* end_ = nullptr;
  const std::uint8_t* begin_ = nullptr;
  std::uint32_t code_ = 0;
  std::uint32_t range_ = 0xFFFFFFFFu;
  int tail_ = 0;  // zero bytes past the end that belong to the stream (kTrimmed)
  bool overrun_ = false;
};

// Shortens `s`, one whole stream that RangeEncoder::finish() ended (>= 5 bytes), by four bytes: finish() wrote
// the final low L in the last four bytes and the final range is at least 2^24, so L rounded up to a multiple of
// 2^24 still lies in the final interval and decodes the same. The rounding carries into the bytes before; the
// three zero bytes it leaves are dropped, and so is the first byte (always 0, see RangeEncoder). Read the result
// with RangeDecoder(data, size, RangeDecoder::kTrimmed). O(1) but for a carry through a run of 0xFF bytes.
inline void trim_finished(std::string& s) {
  const std::size_t nb = s.size();
  if (s[nb - 1] != 0 || s[nb - 2] != 0 || s[nb - 3] != 0) {
    for (std::size_t i = nb - 4;; --i) {  // the carry stops before byte 0 (the value stays below 1)
      const auto x = static_cast<std::uint8_t>(s[i]);
      s[i] = static_cast<char>(static_cast<std::uint8_t>(x + 1));
      if (x != 0xFF || i == 1) break;
    }
  }
  s.resize(nb - 3);
  s.erase(0, 1);
}

// Bit length of v: 0 for 0, else floor(log2 v) + 1.
inline int bit_length(std::uint32_t v) { return v == 0 ? 0 : 32 - __builtin_clz(v); }

// Adaptive model of an unsigned integer in [0, 2^kMaxBits): the bit length k = bit_length(u) is sent in unary
// (one context per step), then the k-1 bits below the leading one, each with a context per (k, position) for
// the top kAdaptiveMantissa positions and equiprobable below. kMaxBits <= 32.
template <int kMaxBits = 32, int kAdaptiveMantissa = 3, class Bit = BitModel>
struct UIntModel {
  Bit prefix[kMaxBits + 1];
  Bit mantissa[kMaxBits + 1][kAdaptiveMantissa];

  void encode(RangeEncoder& enc, std::uint32_t u) {
    RangeEncoder e = enc;  // register copy, as in decode(); the output string is shared
    encode_local(e, u);
    enc.take_state(e);
  }
  void encode_local(RangeEncoder& enc, std::uint32_t u) {
    const int k = bit_length(u);
    for (int i = 0; i < k; ++i) enc.encode(prefix[i], 1);
    if (k < kMaxBits) enc.encode(prefix[k], 0);
    encode_mantissa(enc, u, k);
  }
  // Decodes a value; never returns more than kMaxBits bits of magnitude.
  std::uint32_t decode(RangeDecoder& dec) {
    RangeDecoder d = dec;  // register copy of the coder state for the whole integer (see decode_local)
    const std::uint32_t u = decode_local(d);
    dec.take_state(d);
    return u;
  }
  // decode() on a decoder the caller keeps in a local variable: the compiler can then hold code and range in
  // registers across the decisions instead of storing and reloading them around every model update (a
  // decoder reached through a reference may alias the models).
  std::uint32_t decode_local(RangeDecoder& d) {
    int k = 0;
    while (k < kMaxBits && d.decode(prefix[k])) ++k;
    return decode_mantissa(d, k);
  }

  void encode_mantissa(RangeEncoder& enc, std::uint32_t u, int k) {
    if (k <= 1) return;
    int pos = k - 2;  // bit index below the leading one
    for (int j = 0; j < kAdaptiveMantissa && pos >= 0; ++j, --pos) enc.encode(mantissa[k][j], (u >> pos) & 1u);
    if (pos >= 0) enc.encode_direct_wide(u, pos + 1);
  }
  std::uint32_t decode_mantissa(RangeDecoder& dec, int k) {
    if (k == 0) return 0;
    std::uint32_t u = 1;
    int pos = k - 2;
    for (int j = 0; j < kAdaptiveMantissa && pos >= 0; ++j, --pos) u = (u << 1) | static_cast<std::uint32_t>(dec.decode(mantissa[k][j]));
    if (pos >= 0) u = (u << (pos + 1)) | dec.decode_direct_wide(pos + 1);
    return u;
  }
};

// Signed integer: magnitude with a UIntModel, then an adaptive sign bit when non-zero.
template <int kMaxBits = 32, int kAdaptiveMantissa = 3, class Bit = BitModel>
struct SIntModel {
  UIntModel<kMaxBits, kAdaptiveMantissa, Bit> mag;
  Bit sign;
  void encode(RangeEncoder& enc, std::int32_t v) {
    const std::uint32_t u = v < 0 ? 0u - static_cast<std::uint32_t>(v) : static_cast<std::uint32_t>(v);
    RangeEncoder e = enc;  // see UIntModel::encode
    mag.encode_local(e, u);
    if (u) e.encode(sign, v < 0);
    enc.take_state(e);
  }
  std::int32_t decode(RangeDecoder& dec) {
    RangeDecoder d = dec;  // see UIntModel::decode_local
    const std::uint32_t u = mag.decode_local(d);
    std::int32_t v = 0;
    if (u) {
      const std::int64_t s = static_cast<std::int64_t>(u);
      const std::int64_t neg = -static_cast<std::int64_t>(d.decode(sign));  // 0 or -1
      v = static_cast<std::int32_t>((s ^ neg) - neg);
    }
    dec.take_state(d);
    return v;
  }
};

// Finite alphabet of up to 2^kBits symbols coded with a binary context tree (one BitModel per tree node).
template <int kBits, class Bit = BitModel>
struct SymbolModel {
  Bit node[1u << kBits];
  void encode(RangeEncoder& enc_ref, std::uint32_t s) {
    RangeEncoder enc = enc_ref;  // see UIntModel::encode
    std::uint32_t idx = 1;
    for (int i = kBits - 1; i >= 0; --i) {
      const int b = (s >> i) & 1u;
      enc.encode(node[idx], b);
      idx = (idx << 1) | static_cast<std::uint32_t>(b);
    }
    enc_ref.take_state(enc);
  }
  std::uint32_t decode(RangeDecoder& dec) {
    RangeDecoder d = dec;  // see UIntModel::decode_local
    std::uint32_t idx = 1;
    for (int i = 0; i < kBits; ++i) idx = (idx << 1) | static_cast<std::uint32_t>(d.decode(node[idx]));
    dec.take_state(d);
    return idx - (1u << kBits);
  }
};

}  // namespace tessera::entropy
