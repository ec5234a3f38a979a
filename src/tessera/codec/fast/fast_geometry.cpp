// Fast codec geometry: multi-parallelogram prediction in vertex creation order, residuals as rANS symbols.
//
// Vertex v (final ids follow the traversal's creation order) is predicted from every triangle (v, x, y) around it
// whose neighbour across the edge x-y, (x, y, z), has x, y, z < v: the mean of the parallelograms x + y - z, as
// in Touma & Gotsman (1998) for one parallelogram and Cohen-Or, Cohen & Irony ("Multi-way geometry encoding",
// 2002) / Draco's multi-parallelogram for several; without one, the mean of v's decoded neighbours, else the
// previous vertex. The fan is walked through the opposite-corner table from the vertex's first corner (both ways
// at a boundary, at most kMaxFan corners each way). Each coordinate's residual r is zigzagged to z and coded as
// one symbol of an adaptive rANS model (z itself below 16, else its bit length and the bit after the leading one)
// plus the bits below those, raw. The model is chosen per axis by the number of parallelograms (0, 1, 2), whether
// the mean activity (bit length of the largest residual) of the vertices the prediction used is >= 4 (a cheap form
// of the default codec's neighbour-magnitude contexts, prediction.cpp) and a scale read from the slots already
// loaded: with two parallelograms the bit length of their spread |p1 - p2| on the coordinate's axis (a direct
// estimate of the residual's scale, as in the default codec's contexts), with one the bit length of the extent of
// the neighbour triangle (x, y, o) on that axis. Both are 0 on faces normal to an axis, which makes CAD meshes'
// residuals there nearly always 0 (a cheap stand-in for the default codec's snap). Departures from that codec, for
// speed: no greedy coding order, no parallelogram selection, no rotated frame or blend, no mixing.
#include <algorithm>
#include <bit>

#include <fmt/format.h>

#include "tessera/codec/fast/fast_common.h"
#include "tessera/entropy/bytes.h"

namespace tessera::codec::fast {
namespace {

using IVec3 = std::array<std::int32_t, 3>;
// Pipelined decode: vertices kept between the two threads (64 vertices = 512 B of slots; 256 before session 10,
// fast_decoder.cpp's kPublishStep has the figures).
constexpr std::uint64_t kLag = 64;
constexpr int kSpread = 12;       // spread / extent classes (a bit length, clamped to 11)
constexpr int kSpreadAct = 4;     // the activity only splits below / from 4
// Models: 1 without a parallelogram (its activity is fixed), 2 x kSpread with one, 2 x kSpread with two.
constexpr int kOne = 1, kTwo = 1 + 2 * kSpread, kCtx = 1 + 4 * kSpread;
// Built once from its prior (Models), not first flat and then again from the prior.
struct TokenModel : entropy::RansModel<64> {
  TokenModel() : RansModel(Deferred{}) {}
};

inline std::uint32_t zigzag(std::int32_t r) {
  return (static_cast<std::uint32_t>(r) << 1) ^ static_cast<std::uint32_t>(r >> 31);
}
inline std::int32_t unzigzag(std::uint32_t z) { return static_cast<std::int32_t>(z >> 1) ^ -static_cast<std::int32_t>(z & 1); }
inline std::uint32_t token_of(std::uint32_t z) {
  if (z < 16) return z;
  const int bl = bit_length(z);
  return 16 + 2 * static_cast<std::uint32_t>(bl - 5) + ((z >> (bl - 2)) & 1u);
}
// Per symbol: the value of z without its raw bits, and how many raw bits follow (the decoder's inverse).
struct TokenTables {
  std::uint32_t base[64];
  std::uint8_t raw[64];
};
constexpr TokenTables kTokens = [] {
  TokenTables t{};
  for (std::uint32_t s = 0; s < 64; ++s) {
    if (s < 16) {
      t.base[s] = s;
      t.raw[s] = 0;
    } else {
      const int bl = static_cast<int>((s - 16) >> 1) + 5;  // up to 28 for s = 63: z < 2^28
      t.base[s] = (2u | (s & 1u)) << (bl - 2);
      t.raw[s] = static_cast<std::uint8_t>(bl - 2);
    }
  }
  return t;
}();
// Symbols of the token alphabet for `bits`-bit codes (|r| <= 2^bits - 1), at least 16.
int num_tokens(int bits) {
  const std::uint32_t zmax = 2u * ((1u << bits) - 1u);
  return std::max<int>(16, static_cast<int>(token_of(zmax)) + 1);
}

// Priors: each model starts from the counts of a geometric distribution of z, P(z) ~ theta^z with theta = mu / (mu
// + 1), whose mean mu follows the context's scale class e (the spread or extent bit length): mu = 2^(e - 1), at
// least 1/2 below activity 4 and 7 from it; 64 without a parallelogram. A token's count is 1 + kPriorWeight x its
// mass (the flat start it replaces weighed 16 per token, 544 for 12 bits). Integer only (Q32 powers), so both sides
// build the same tables; kTail[c][t] = P(z >= the token's lowest z) in Q32, and the last active token takes the
// tail. Measured: corpus 199,212 -> 197,776 B (weights 600 / 1200: 197,886 / 197,808; floors 3 and 5 at high
// activity 198,000 / 197,822; mu = 2^(e - 2) with one parallelogram 198,128). Classes clamped at 11 instead of 15:
// +8 B, 16 fewer models to set up (-4 % of the decode of horizons, 1,682 vertices).
constexpr std::uint64_t kPriorWeight = 800;
constexpr std::uint64_t qpow(std::uint64_t th, std::uint64_t e) {  // th^e, Q32
  std::uint64_t r = std::uint64_t{1} << 32;
  for (; e; e >>= 1) {
    if (e & 1) r = (r * th) >> 32;
    th = (th * th) >> 32;
  }
  return r;
}
constexpr std::uint64_t prior_mean_quarters(int c) {
  if (c == 0) return 4 * 64;
  const int cc = c - (c >= kTwo ? kTwo : kOne);
  const int e = cc % kSpread;
  const std::uint64_t floor = cc >= kSpread ? 4 * 7 : 2;
  return std::max(floor, e >= 1 ? std::uint64_t{4} << (e - 1) : std::uint64_t{2});
}
using TailTable = std::array<std::array<std::uint64_t, 64>, kCtx>;
constexpr TailTable kTail = [] {
  TailTable t{};
  for (int c = 0; c < kCtx; ++c) {
    const std::uint64_t mq = prior_mean_quarters(c);
    const std::uint64_t th = (mq << 32) / (mq + 4);
    for (int s = 0; s < 64; ++s) t[c][s] = qpow(th, kTokens.base[s]);
  }
  return t;
}();

struct Models {
  TokenModel tok[kCtx];
  explicit Models(int bits) {
    const int n = num_tokens(bits);
    std::uint32_t cnt[64];
    for (int c = 0; c < kCtx; ++c) {
      for (int s = 0; s < n; ++s) {
        const std::uint64_t mass = kTail[c][s] - (s + 1 < n ? kTail[c][s + 1] : 0);
        cnt[s] = 1 + static_cast<std::uint32_t>((kPriorWeight * mass) >> 32);
      }
      tok[c].init_counts(n, cnt);
    }
  }
};

// Branch-free forms for the per-axis work (the library forms compiled to data-dependent branches here, measured
// with callgrind's branch simulation): the bit length of v < 2^63 (std::bit_width tests v = 0 without lzcnt), and
// v clamped to [0, max_code] (std::clamp).
inline int bit_width_nb(std::uint64_t v) { return 63 - __builtin_clzll(v << 1 | 1); }
inline std::int32_t clamp_code(std::int32_t v, std::int32_t max_code) {
  v = v < 0 ? 0 : v;  // two conditional moves
  return v > max_code ? max_code : v;
}

// The prediction of vertex v and the context of its residual symbols. `P(i)` returns vertex i's code (i < v).
struct Prediction {
  IVec3 pred;
  int ctx[3];  // the model of each coordinate's symbol
};
// Measured (corpus bytes; 205,570 with 12 activity classes x 0/1/2 parallelograms): folding in the bit length of
// the coordinate before it, +0.3 %. Two parallelograms by their spread sp alone (one model set for all
// activities) 201,208, (act + 3 sp) / 4 201,622, (act / 2) x (sp / 2) 201,596, the largest axis's spread averaged
// with act 203,924, sp x (act >= 4) 200,972 (kept; act >= 3 or 5: 201,056, 201,144). Then one parallelogram by
// the triangle's extent e x (act >= 4) 199,212 (kept; (act + e) / 2 199,824, only e = 0 apart 200,696, act x
// (e / 4) 200,506, the extent of x, y only 200,236).
// A parallelogram record (fast_common.h): the corner of o; x and y are the other two corners of its face.
struct Pg {
  std::uint32_t x, y, o;
};
inline Pg pg_of(const VertexId* corners, std::uint32_t c) {
  const std::uint32_t f3 = c / 3 * 3, k = c - f3;  // a multiply and a shift, no division
  return {corners[f3 + (k == 2 ? 0 : k + 1)].value, corners[f3 + (k == 0 ? 2 : k - 1)].value, corners[c].value};
}
static_assert(kMaxPg == 2, "predict() is written for at most two parallelograms per vertex");
template <class Get>
Prediction predict(const PgView& c, std::uint32_t v, const std::uint8_t* act, Get P, std::int32_t max_code) {
  const std::uint32_t* rec = c.pg + kMaxPg * static_cast<std::size_t>(v);
  const int cnt = c.count[v];
  Prediction r;
  if (cnt == 2) {
    // The mean of the two parallelograms; each axis's model by their spread there.
    const Pg q0 = pg_of(c.corners, rec[0]), q1 = pg_of(c.corners, rec[1]);
    const IVec3 a0 = P(q0.x), b0 = P(q0.y), o0 = P(q0.o), a1 = P(q1.x), b1 = P(q1.y), o1 = P(q1.o);
    // round(sum / 4) >= 4 (halves away from zero), i.e. sum >= 14.
    const int base = kTwo + (act[q0.x] + act[q0.y] + act[q1.x] + act[q1.y] >= 4 * kSpreadAct - 2 ? kSpread : 0);
    for (int k = 0; k < 3; ++k) {
      const std::int64_t p0 = static_cast<std::int64_t>(a0[k]) + b0[k] - o0[k];
      const std::int64_t p1 = static_cast<std::int64_t>(a1[k]) + b1[k] - o1[k];
      const std::int64_t sum = p0 + p1;
      r.pred[k] = static_cast<std::int32_t>((sum + (sum >= 0)) >> 1);  // sum / 2 rounded, halves away from zero
      const std::int64_t sd = p1 - p0, m = sd >> 63;
      const std::uint64_t d = static_cast<std::uint64_t>((sd ^ m) - m);  // |p1 - p0| < 2^33, branch-free
      r.ctx[k] = base + std::min(bit_width_nb(d), kSpread - 1);
    }
  } else if (cnt == 1) {
    const Pg q0 = pg_of(c.corners, rec[0]);
    const IVec3 a0 = P(q0.x), b0 = P(q0.y), o0 = P(q0.o);
    for (int k = 0; k < 3; ++k) r.pred[k] = static_cast<std::int32_t>(static_cast<std::int64_t>(a0[k]) + b0[k] - o0[k]);
    // Each axis's model by the extent of the neighbour triangle (x, y, o) there: 0 on a face normal to the axis.
    // round(sum / 2) >= 4, i.e. sum >= 7.
    const int base = kOne + (act[q0.x] + act[q0.y] >= 2 * kSpreadAct - 1 ? kSpread : 0);
    for (int k = 0; k < 3; ++k) {
      // max - min of three codes in [0, 2^bits): branch-free (the comparisons are data-dependent coin flips).
      const std::int32_t x = a0[k], y = b0[k], o = o0[k];
      const std::int32_t hxy = x ^ ((x ^ y) & -(x < y)), lxy = y ^ ((x ^ y) & -(x < y));
      const std::int32_t hi = hxy ^ ((hxy ^ o) & -(hxy < o)), lo = lxy ^ ((lxy ^ o) & -(o < lxy));
      r.ctx[k] = base + std::min(bit_width_nb(static_cast<std::uint32_t>(hi - lo)), kSpread - 1);
    }
  } else {
    // No parallelogram: an older neighbour, else the previous vertex.
    const std::uint32_t a = c.anchor[v];
    r.pred = a != kNone ? P(a) : v > 0 ? P(v - 1) : IVec3{0, 0, 0};
    r.ctx[0] = r.ctx[1] = r.ctx[2] = 0;
    return r;  // a decoded code (or 0): on the grid already
  }
  for (int k = 0; k < 3; ++k) r.pred[k] = clamp_code(r.pred[k], max_code);
  return r;
}

// The bit length of the largest z, as that of their OR (std::max over an initializer list compiled to
// data-dependent branches).
inline std::uint8_t activity(const std::uint32_t z[3]) {
  return static_cast<std::uint8_t>(bit_width_nb(z[0] | z[1] | z[2]));
}

}  // namespace

std::string encode_positions(const Connectivity& conn, std::span<const std::array<std::int32_t, 3>> q, int bits) {
  const std::size_t n = static_cast<std::size_t>(conn.num_vertices);
  const PgView c = view(conn);
  const std::int32_t max_code = static_cast<std::int32_t>((1u << bits) - 1u);
  Models models(bits);
  std::vector<std::uint8_t> act(n, 0);
  entropy::RansEncoder<1> enc;
  std::string raw_bytes;
  entropy::BitWriter raw(raw_bytes);
  auto P = [&](std::uint32_t i) { return q[i]; };
  for (std::uint32_t v = 0; v < n; ++v) {
    const auto pr = predict(c, v, act.data(), P, max_code);
    std::uint32_t z[3];
    for (int k = 0; k < 3; ++k) {
      z[k] = zigzag(q[v][k] - pr.pred[k]);
      const std::uint32_t t = token_of(z[k]);
      enc.put(models.tok[pr.ctx[k]], t, 0);
      if (t >= 16) {
        const int bl = bit_length(z[k]);
        raw.put(z[k], bl - 2);
      }
    }
    act[v] = activity(z);
  }
  raw.finish();
  std::string rans;
  enc.finish(rans);
  std::string out;
  entropy::ByteWriter bw(out);
  bw.varint(rans.size());
  out += rans;
  out += raw_bytes;
  return out;
}

Status decode_positions(PgView c, std::span<const std::uint8_t> bytes, int bits, std::span<Vec3f> out,
                        const std::atomic<std::uint64_t>* frontier) {
  entropy::ByteReader br(bytes);
  std::uint64_t rans_size;
  if (!br.varint(rans_size) || rans_size > br.remaining())
    return make_error(ErrorCode::kTruncated, "geometry section: stream ends early");
  const std::uint8_t* base = bytes.data() + br.offset();
  entropy::RansDecoder<1> dec(base, static_cast<std::size_t>(rans_size));
  entropy::BitReader raw(base + rans_size, br.remaining() - static_cast<std::size_t>(rans_size));
  const std::size_t n = out.size();
  const std::int32_t max_code = static_cast<std::int32_t>((1u << bits) - 1u);
  Models models(bits);
  std::vector<std::uint8_t> act(n, 0);
  // Named members, not Vec3::operator[] (a chain of selects on the index).
  auto P = [&](std::uint32_t i) {
    return IVec3{std::bit_cast<std::int32_t>(out[i].x), std::bit_cast<std::int32_t>(out[i].y),
                 std::bit_cast<std::int32_t>(out[i].z)};
  };
  // Raw bits per coordinate: at most those of the last active token (the models decode no other).
  const int raw_max = kTokens.raw[num_tokens(bits) - 1];
  const bool few_raw = 3 * raw_max <= 56;
  std::uint64_t avail = frontier ? 0 : n;
  for (std::uint32_t v = 0; v < n; ++v) {
    for (int spins = 0; v >= avail; ++spins) {  // wait for the connectivity pass (pipelined decode)
      const std::uint64_t f = frontier->load(std::memory_order_acquire);
      if (f == kAborted) return make_error(ErrorCode::kCorrupt, "geometry section: connectivity failed");
      // Stay kLag vertices behind the frontier: the cache lines of the per-vertex arrays near it may still be
      // written by the connectivity thread.
      avail = f >= n ? n : f > kLag ? f - kLag : 0;
      if (v >= avail) spin_wait_step(spins);
    }
    const auto pr = predict(c, v, act.data(), P, max_code);
    std::uint32_t z[3];
    std::int32_t code[3];
    // The raw bits of the three coordinates fit one refill (12-bit codes: 3 x 11): one check per vertex.
    const bool one_refill = few_raw && raw.ensure(3 * raw_max);
#pragma GCC unroll 3
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t t = dec.get(models.tok[pr.ctx[k]], 0);
      const int nr = kTokens.raw[t];
      z[k] = kTokens.base[t] | (one_refill ? raw.take(nr) : raw.get(nr));  // branch-free: get(0) is 0
      // A code outside the grid is corrupt (the encoder's residuals land on it); wrap-free in 64 bits.
      const std::int64_t x = static_cast<std::int64_t>(pr.pred[k]) + unzigzag(z[k]);
      if (static_cast<std::uint64_t>(x) > static_cast<std::uint64_t>(max_code))  // x < 0 or above the grid
        return make_error(ErrorCode::kCorrupt, "geometry section: position off the grid");
      code[k] = static_cast<std::int32_t>(x);
    }
    out[v] = Vec3f{std::bit_cast<float>(code[0]), std::bit_cast<float>(code[1]), std::bit_cast<float>(code[2])};
    act[v] = activity(z);
    if (dec.overrun() || raw.overrun()) return make_error(ErrorCode::kTruncated, "geometry section: stream ends early");
  }
  return {};
}

}  // namespace tessera::codec::fast
