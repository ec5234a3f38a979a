// Morton-order gap coding of a point set: the simplest traversal-independent position coder, standing in for
// the "geometry first" half of Kim et al.'s TIN coder that Huang et al. cite (their remark: coding positions
// without connectivity costs more, which docs/guided.md measures). Sorting along the Z-order curve turns the
// point set into increasing 3*bits-bit integers; each gap is sent as its bit length (adaptive, context = the
// previous gap's length) and its mantissa (two adaptive bits, the rest raw). For points spread over a surface
// this is within a few bits of an octree occupancy code without contexts.
#include "tessera/codec/guided/point_order.h"

#include <algorithm>
#include <memory>
#include <numeric>

namespace tessera::codec::guided {
namespace {

__extension__ typedef unsigned __int128 u128;

u128 morton(const IVec3& p, int bits) {
  u128 k = 0;
  for (int i = bits - 1; i >= 0; --i)
    for (int a = 0; a < 3; ++a) k = (k << 1) | static_cast<u128>((static_cast<std::uint32_t>(p[a]) >> i) & 1u);
  return k;
}

IVec3 unmorton(u128 k, int bits) {
  IVec3 p{0, 0, 0};
  for (int i = 0; i < bits; ++i)
    for (int a = 2; a >= 0; --a) {
      p[a] |= static_cast<std::int32_t>(static_cast<std::uint32_t>(k & 1u) << i);
      k >>= 1;
    }
  return p;
}

int bit_length128(u128 v) {
  int k = 0;
  while (v) ++k, v >>= 1;
  return k;
}

struct GapModel {
  entropy::SymbolModel<7> len[8];
  entropy::BitModel top[80][3];
};

inline int len_ctx(int prev_len) { return std::min(prev_len / 4, 7); }

}  // namespace

std::vector<std::uint32_t> morton_order(std::span<const IVec3> q, int bits) {
  std::vector<u128> key(q.size());
  for (std::size_t i = 0; i < q.size(); ++i) key[i] = morton(q[i], bits);
  std::vector<std::uint32_t> order(q.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(),
            [&](std::uint32_t x, std::uint32_t y) { return key[x] != key[y] ? key[x] < key[y] : x < y; });
  return order;
}

void encode_morton_gaps(std::span<const IVec3> q, int bits, entropy::RangeEncoder& enc) {
  auto m = std::make_unique<GapModel>();
  u128 prev = 0;
  int prev_len = 3 * bits;
  for (const IVec3& p : q) {
    const u128 k = morton(p, bits);
    const u128 gap = k - prev;
    prev = k;
    const int len = bit_length128(gap);
    m->len[len_ctx(prev_len)].encode(enc, static_cast<std::uint32_t>(len));
    prev_len = len;
    int pos = len - 2;
    for (int j = 0; j < 3 && pos >= 0; ++j, --pos) enc.encode(m->top[len][j], static_cast<int>((gap >> pos) & 1u));
    while (pos >= 0) {
      const int chunk = std::min(pos + 1, 16);
      enc.encode_direct(static_cast<std::uint32_t>((gap >> (pos + 1 - chunk)) & ((1u << chunk) - 1u)), chunk);
      pos -= chunk;
    }
  }
}

Status decode_morton_gaps(std::size_t n, int bits, entropy::RangeDecoder& dec, std::vector<IVec3>& q) {
  auto m = std::make_unique<GapModel>();
  q.resize(n);
  u128 prev = 0;
  const u128 limit = static_cast<u128>(1) << (3 * bits);
  int prev_len = 3 * bits;
  for (std::size_t i = 0; i < n; ++i) {
    const int len = static_cast<int>(m->len[len_ctx(prev_len)].decode(dec));
    if (len > 3 * bits) return make_error(ErrorCode::kCorrupt, "geometry section: Morton gap longer than the grid");
    prev_len = len;
    u128 gap = len ? 1 : 0;
    int pos = len - 2;
    for (int j = 0; j < 3 && pos >= 0; ++j, --pos) gap = (gap << 1) | static_cast<u128>(dec.decode(m->top[len][j]));
    while (pos >= 0) {
      const int chunk = std::min(pos + 1, 16);
      gap = (gap << chunk) | static_cast<u128>(dec.decode_direct(chunk));
      pos -= chunk;
    }
    if (dec.overrun()) return make_error(ErrorCode::kTruncated, "geometry section: stream ends early");
    prev += gap;
    if (prev >= limit)
      return make_error(ErrorCode::kCorrupt, "geometry section: a position leaves the quantization grid");
    q[i] = unmorton(prev, bits);
  }
  return {};
}

}  // namespace tessera::codec::guided
