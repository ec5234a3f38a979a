// Adaptive multi-symbol rANS coder and a raw bit stream, for the decoders that trade a little size for speed.
//
// rANS (range asymmetric numeral systems, Duda 2013, "Asymmetric numeral systems: entropy coding combining speed
// of Huffman coding with compression rate of arithmetic coding") with a 32-bit state renormalised by 16-bit words,
// as in Giesen's public-domain ryg_rans "rans_word" variant: probabilities are 12-bit, so one word refills the
// state after every symbol and the decoder's step is a table lookup, a multiply-add and one predictable branch.
// Departure: the models adapt. rANS decodes in the reverse order of encoding, so the encoder first runs forward
// through the symbols with the same model updates as the decoder, recording each symbol's (start, frequency),
// and writes the state backwards in finish(). A RansModel counts its symbols and rebuilds its 12-bit frequency
// table and the decoder's slot -> symbol table every `period` updates (16 at first, doubling up to 1024), like the
// periodic rescaling of semi-adaptive Huffman/range coders: one table lookup per decoded symbol, the update an
// increment and a countdown.
//
// Contract:
// - RansModel<K> codes symbols 0..n-1 of an alphabet declared with n <= K active symbols (init(n)); every active
//   symbol keeps a frequency >= 1, so any of them stays codable; symbols >= n must not be coded. The default
//   constructor is init(K); RansModel(Deferred{}) leaves the model unset until init() / init_counts().
// - RansEncoder<L>: put(model, s, lane) in forward order, then finish() appends the stream (L 4-byte states +
//   16-bit words, little-endian) to a std::string. The decoder must use the same lane for each symbol.
// - RansDecoder never reads outside [data, data + size): past the end it feeds zero words and sets overrun(),
//   which callers turn into ErrorCode::kTruncated. get(model) returns a symbol < n whatever the input bytes.
// - BitWriter / BitReader: raw bits, LSB first, up to 32 per call; the reader feeds zeros past the end and sets
//   overrun(). ensure(m) then take() calls of at most m bits in all read without a check per call.
// - All operations are O(1) per symbol (amortised O(K + 4096 / period) for the rebuilds), allocation-free but
//   for the encoder's record vector and the output strings.
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace tessera::entropy {

constexpr int kRansScaleBits = 11;
constexpr std::uint32_t kRansScale = 1u << kRansScaleBits;
constexpr std::uint32_t kRansLow = 1u << 16;  // the state stays in [2^16, 2^32)

template <int K, int kScaleBits = kRansScaleBits>
struct RansModel {
  static_assert(K >= 2 && K <= 256, "RansModel: 2..256 symbols");
  static_assert(kScaleBits >= 8 && kScaleBits <= kRansScaleBits, "RansModel: 8..11 probability bits");
  static constexpr int kBits = kScaleBits;
  static constexpr std::uint32_t kScale = 1u << kScaleBits;
  static_assert(K < static_cast<int>(kScale) / 2, "RansModel: too many symbols for the scale");
  // A symbol's decoding step reads its frequency and start and bumps its count: one record, one cache line
  // (three separate arrays put them on three lines).
  struct Sym {
    std::uint16_t freq, start;
    std::uint32_t count;
  };
  std::uint32_t total = 0;
  std::uint16_t n = K;
  std::uint16_t left = 0, period = 0;
  Sym sym[K];
  std::uint8_t slot[kScale + 16];  // 16 bytes of slack for rebuild()'s short fills

  RansModel() { init(K); }
  // Left unset: init() or init_counts() must come before any use (for arrays of models that start from counts,
  // which would otherwise build every table twice).
  struct Deferred {};
  explicit RansModel(Deferred) {}
  // Active symbols 0..active-1, each with count `c0` (a flat start).
  void init(int active, std::uint32_t c0 = 16) {
    n = static_cast<std::uint16_t>(std::clamp(active, 2, K));
    for (int i = 0; i < K; ++i) sym[i].count = i < n ? c0 : 0;
    total = static_cast<std::uint32_t>(c0) * n;
    period = 16;
    rebuild();
  }
  // Starts from given counts (active symbols only; each >= 1 is enforced).
  void init_counts(int active, const std::uint32_t* counts) {
    n = static_cast<std::uint16_t>(std::clamp(active, 2, K));
    total = 0;
    for (int i = 0; i < K; ++i) {
      sym[i].count = i < n ? std::clamp<std::uint32_t>(counts[i], 1, kMaxTotal / K) : 0;
      total += sym[i].count;
    }
    period = 16;
    rebuild();
  }
  void update(std::uint32_t s) {
    sym[s].count += kIncrement;  // the total is summed at the rebuild
    if (--left == 0) rebuild();
  }

 private:
  // Counts halve at the first rebuild after their total passes kMaxTotal (so at most kMaxTotal + 1024 x 32).
  static constexpr std::uint32_t kIncrement = 32;
  static constexpr std::uint32_t kMaxTotal = 1u << 16;
  void rebuild() {
    total = 0;
    for (int i = 0; i < n; ++i) total += sym[i].count;
    if (total > kMaxTotal) {
      total = 0;
      for (int i = 0; i < n; ++i) {
        sym[i].count = (sym[i].count + 1) >> 1;
        total += sym[i].count;
      }
    }
    // freq_i = 1 + count_i * (4096 - n) / total (floor, by a 32-bit reciprocal), the rest to the largest count.
    const std::uint32_t spare = kScale - n;
    const std::uint64_t recip = (static_cast<std::uint64_t>(spare) << 32) / total;
    std::uint32_t sum = 0, best = 0;
    for (int i = 0; i < n; ++i) {
      const std::uint32_t f = 1 + static_cast<std::uint32_t>((sym[i].count * recip) >> 32);
      sym[i].freq = static_cast<std::uint16_t>(f);
      sum += f;
      if (sym[i].count > sym[best].count) best = static_cast<std::uint32_t>(i);
    }
    sym[best].freq = static_cast<std::uint16_t>(sym[best].freq + (kScale - sum));
    std::uint32_t c = 0;
    for (int i = 0; i < n; ++i) {
      sym[i].start = static_cast<std::uint16_t>(c);
      const std::uint32_t f = sym[i].freq;
      if (f <= 16) {  // two 8-byte stores instead of a memset call (the overshoot is overwritten next, or slack)
        const std::uint64_t pattern = 0x0101010101010101ull * static_cast<std::uint64_t>(i);
        std::memcpy(slot + c, &pattern, 8);
        std::memcpy(slot + c + 8, &pattern, 8);
      } else {
        std::memset(slot + c, i, f);
      }
      c += f;
    }
    left = period;
    if (period < 1024) period = static_cast<std::uint16_t>(period * 2);
  }
};

// kLanes interleaved states over one word stream (Giesen's interleaved rANS): symbol i goes to the lane its
// caller names, and independent symbols on different lanes decode in parallel in the CPU's pipeline.
template <int kLanes = 1>
class RansEncoder {
  static_assert(kLanes >= 1 && kLanes <= 4, "RansEncoder: 1..4 lanes");

 public:
  template <class Model>
  void put(Model& m, std::uint32_t s, int lane = 0) {
    ops_.push_back(static_cast<std::uint32_t>(lane) << 28 | static_cast<std::uint32_t>(Model::kBits) << 24 |
                   static_cast<std::uint32_t>(m.sym[s].start) << 12 | m.sym[s].freq);
    m.update(s);
  }
  std::size_t symbols() const { return ops_.size(); }
  // Appends the lanes' final states (4 bytes each, lane 0 first) and the words in decoding order.
  void finish(std::string& out) {
    std::vector<std::uint16_t> words;
    words.reserve(ops_.size() / 2 + 4);
    std::uint32_t x[kLanes];
    for (auto& v : x) v = kRansLow;
    for (std::size_t i = ops_.size(); i-- > 0;) {
      const std::uint32_t f = ops_[i] & 0xFFFu, st = (ops_[i] >> 12) & 0xFFFu, sb = (ops_[i] >> 24) & 0xFu;
      std::uint32_t& xl = x[ops_[i] >> 28];
      const std::uint32_t x_max = (kRansLow >> sb << 16) * f;
      if (xl >= x_max) {
        words.push_back(static_cast<std::uint16_t>(xl));
        xl >>= 16;
      }
      xl = ((xl / f) << sb) + (xl % f) + st;
    }
    for (const std::uint32_t v : x)
      for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>(v >> (8 * i)));
    for (std::size_t i = words.size(); i-- > 0;) {
      out.push_back(static_cast<char>(words[i]));
      out.push_back(static_cast<char>(words[i] >> 8));
    }
    ops_.clear();
  }

 private:
  std::vector<std::uint32_t> ops_;
};

template <int kLanes = 1>
class RansDecoder {
 public:
  RansDecoder() = default;
  RansDecoder(const std::uint8_t* data, std::size_t size) : p_(data), end_(data + size) {
    for (auto& v : x_) {
      v = 0;
      for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(byte()) << (8 * i);
      if (v < kRansLow) v = kRansLow, overrun_ = true;  // not a state the encoder ends in
    }
  }
  template <class Model>
  __attribute__((always_inline)) std::uint32_t get(Model& m, int lane = 0) {
    std::uint32_t x = x_[lane];
    const std::uint32_t sl = x & (Model::kScale - 1);
    const std::uint32_t s = m.slot[sl];
    const auto e = m.sym[s];
    x = e.freq * (x >> Model::kBits) + sl - e.start;
    if (x < kRansLow) {
      if (end_ - p_ >= 2) {
        x = (x << 16) | static_cast<std::uint32_t>(p_[0] | p_[1] << 8);
        p_ += 2;
      } else {
        x = (x << 16) | byte();
        overrun_ = true;
      }
    }
    x_[lane] = x;
    m.update(s);
    return s;
  }
  bool overrun() const { return overrun_; }
  // True if the stream was consumed exactly and every state is back at the encoder's initial value.
  bool at_end() const {
    bool ok = !overrun_ && p_ == end_;
    for (const std::uint32_t v : x_) ok = ok && v == kRansLow;
    return ok;
  }

 private:
  std::uint32_t byte() {
    if (p_ < end_) return *p_++;
    overrun_ = true;
    return 0;
  }
  const std::uint8_t* p_ = nullptr;
  const std::uint8_t* end_ = nullptr;
  std::uint32_t x_[kLanes] = {};
  bool overrun_ = false;
};

class BitWriter {
 public:
  explicit BitWriter(std::string& out) : out_(out) {}
  // The n low bits of v (n <= 32).
  void put(std::uint32_t v, int n) {
    if (n == 0) return;
    acc_ |= static_cast<std::uint64_t>(v & (n == 32 ? 0xFFFFFFFFu : (1u << n) - 1u)) << fill_;
    fill_ += n;
    while (fill_ >= 8) {
      out_.push_back(static_cast<char>(acc_));
      acc_ >>= 8;
      fill_ -= 8;
    }
  }
  void finish() {
    if (fill_ > 0) out_.push_back(static_cast<char>(acc_));
    acc_ = 0, fill_ = 0;
  }

 private:
  std::string& out_;
  std::uint64_t acc_ = 0;
  int fill_ = 0;
};

class BitReader {
 public:
  BitReader() = default;
  BitReader(const std::uint8_t* data, std::size_t size) : p_(data), end_(data + size) { refill(); }
  // n <= 32 bits; n = 0 returns 0 (no branch for it).
  __attribute__((always_inline)) std::uint32_t get(int n) {
    if (fill_ < n) refill();
    if (fill_ < n) {  // past the end: zeros
      overrun_ = true;
      const std::uint32_t v = static_cast<std::uint32_t>(acc_);
      acc_ = 0, fill_ = 0;
      return v & (n == 32 ? 0xFFFFFFFFu : (1u << n) - 1u);
    }
    const std::uint32_t v = static_cast<std::uint32_t>(acc_ & ((std::uint64_t{1} << n) - 1));
    acc_ >>= n;
    fill_ -= n;
    return v;
  }
  // Makes n <= 56 bits available to take() (false near the end of the stream: use get() there).
  __attribute__((always_inline)) bool ensure(int n) {
    if (fill_ < n) refill();
    return fill_ >= n;
  }
  // n bits after ensure(m) with n summed over the takes since then <= m; n = 0 returns 0.
  __attribute__((always_inline)) std::uint32_t take(int n) {
    const std::uint32_t v = static_cast<std::uint32_t>(acc_ & ((std::uint64_t{1} << n) - 1));
    acc_ >>= n;
    fill_ -= n;
    return v;
  }
  bool overrun() const { return overrun_; }

 private:
  void refill() {
    if (end_ - p_ >= 8 && fill_ <= 56) {
      std::uint64_t w;
      std::memcpy(&w, p_, 8);  // little-endian hosts; the byte loop below is the portable path
      if constexpr (std::endian::native == std::endian::little) {
        acc_ |= w << fill_;
        const int take = (63 - fill_) >> 3;
        p_ += take;
        fill_ += 8 * take;
        acc_ &= fill_ == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << fill_) - 1;
        return;
      }
    }
    while (fill_ <= 56 && p_ < end_) {
      acc_ |= static_cast<std::uint64_t>(*p_++) << fill_;
      fill_ += 8;
    }
  }
  const std::uint8_t* p_ = nullptr;
  const std::uint8_t* end_ = nullptr;
  std::uint64_t acc_ = 0;
  int fill_ = 0;
  bool overrun_ = false;
};

}  // namespace tessera::entropy
