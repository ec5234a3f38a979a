// Topological surgery geometry: linear prediction of each vertex from its vertex-tree ancestors.
//
// Taubin & Rossignac (1998), section 5 (and seed 004, eq. 3.1): positions are sent in vertex-tree order and
// x_v is predicted as sum_{i=1..K} lambda_i x_{a_i(v)} over its K nearest ancestors a_1 (parent), a_2, ...,
// with the lambdas chosen per mesh to minimise the squared prediction error and stored in the stream.
// Departures: the lambdas are constrained to sum to 1 (x_v ~ x_a1 + sum_{i>=2} mu_i (x_ai - x_a1)), which makes
// the predictor translation invariant and lets 16-bit fixed-point coefficients stay exact at 24-bit coordinates;
// the least-squares fit (normal equations, at most 3 unknowns, Gaussian elimination with partial pivoting) is
// done on the quantized positions, one coefficient set per order k = 2..K (vertices with fewer than K ancestors
// use the set of their own depth); K in 1..4 is chosen by coding the residuals with each and keeping the
// smallest. Dummy vertices (closed holes) have no position and are skipped in the ancestor chain. Residuals
// (integer position minus the rounded prediction) are coded per axis: the magnitude with an adaptive Exp-Golomb
// UIntModel (entropy/range_coder.h) in a context of the parent's residual magnitude, the sign in a context of the
// sign of the parent's residual on the same axis.
#include <algorithm>
#include <cmath>
#include <memory>

#include "tessera/codec/surgery/surgery.h"
#include "tessera/codec/surgery/surgery_parts.h"
#include "tessera/entropy/bytes.h"
#include "tessera/entropy/range_coder.h"

namespace tessera::codec::surgery {
namespace {

constexpr int kCtx = 13;  // 12 magnitude classes of the parent's residual + "no ancestor"
constexpr std::int32_t kCoeffLimit = 1 << 24;

// Magnitude in a context of the parent's residual magnitude; sign in a context of the parent's residual sign on
// the same axis (a spiral that curves keeps erring on the same side).
struct ResidualModels {
  entropy::UIntModel<26, 2> mag[kCtx][3];
  entropy::BitModel sign[3][3];
  void encode(entropy::RangeEncoder& enc, int ctx, int sctx, int axis, std::int32_t r) {
    const std::uint32_t u = r < 0 ? 0u - static_cast<std::uint32_t>(r) : static_cast<std::uint32_t>(r);
    mag[ctx][axis].encode(enc, u);
    if (u) enc.encode(sign[sctx][axis], r < 0);
  }
  std::int32_t decode(entropy::RangeDecoder& dec, int ctx, int sctx, int axis) {
    const std::int64_t u = mag[ctx][axis].decode(dec);
    if (!u) return 0;
    return static_cast<std::int32_t>(dec.decode(sign[sctx][axis]) ? -u : u);
  }
};
int sign_class(const Ancestry& a, std::size_t v, const std::vector<IVec3>& res, int axis) {
  if (a.count[v] == 0) return 1;
  const std::int32_t r = res[a.anc[v][0]][axis];
  return r < 0 ? 0 : r == 0 ? 1 : 2;
}

int context_of(const Ancestry& a, std::size_t v, const std::vector<std::uint32_t>& mag) {
  if (a.count[v] == 0) return kCtx - 1;
  const int b = entropy::bit_length(mag[a.anc[v][0]]);
  return b < kCtx - 2 ? b : kCtx - 2;
}

// coeffs[k] holds the k-1 fixed-point mus of order k (k = 2..order).
IVec3 predict(std::span<const IVec3> q, const Ancestry& a, std::size_t v, int order,
              const std::vector<std::vector<std::int32_t>>& coeffs, std::int32_t max_code) {
  const int k = a.count[v] < order ? a.count[v] : order;
  if (k == 0) {
    if (v > 0) return q[v - 1];
    const std::int32_t mid = (max_code + 1) / 2;
    return {mid, mid, mid};
  }
  const IVec3& base = q[a.anc[v][0]];
  IVec3 p = base;
  if (k >= 2) {
    for (int axis = 0; axis < 3; ++axis) {
      std::int64_t s = 0;
      for (int i = 1; i < k; ++i)
        s += static_cast<std::int64_t>(coeffs[k][i - 1]) * (q[a.anc[v][i]][axis] - base[axis]);
      std::int64_t x = base[axis] + ((s + (std::int64_t{1} << (kCoeffFracBits - 1))) >> kCoeffFracBits);
      x = x < 0 ? 0 : x > max_code ? max_code : x;
      p[axis] = static_cast<std::int32_t>(x);
    }
  }
  return p;
}

std::uint32_t magnitude(const IVec3& r) {
  std::uint64_t m = 0;
  for (int k = 0; k < 3; ++k) m += static_cast<std::uint64_t>(std::llabs(r[k]));
  return m > 0xFFFFFFFFu ? 0xFFFFFFFFu : static_cast<std::uint32_t>(m);
}

void put_svarint(std::string& out, std::int32_t v) {
  entropy::ByteWriter w(out);
  w.varint((static_cast<std::uint32_t>(v) << 1) ^ static_cast<std::uint32_t>(v >> 31));  // zigzag
}

std::string encode_with(std::span<const IVec3> q, const Ancestry& a, std::int32_t max_code, int order,
                        const std::vector<std::vector<std::int32_t>>& coeffs) {
  std::string out;
  out.push_back(static_cast<char>(order));
  for (int k = 2; k <= order; ++k)
    for (const std::int32_t c : coeffs[k]) put_svarint(out, c);
  entropy::RangeEncoder enc(out);
  auto models = std::make_unique<ResidualModels>();
  std::vector<std::uint32_t> mag(q.size(), 0);
  std::vector<IVec3> res(q.size(), IVec3{0, 0, 0});
  for (std::size_t v = 0; v < q.size(); ++v) {
    const IVec3 p = predict(q, a, v, order, coeffs, max_code);
    const int ctx = context_of(a, v, mag);
    IVec3 r{};
    for (int axis = 0; axis < 3; ++axis) {
      r[axis] = q[v][axis] - p[axis];
      models->encode(enc, ctx, sign_class(a, v, res, axis), axis, r[axis]);
    }
    mag[v] = magnitude(r);
    res[v] = r;
  }
  enc.finish();
  return out;
}

// Solves the n x n system m x = rhs (n <= 3) by Gaussian elimination with partial pivoting; false if singular.
bool solve(int n, double m[3][3], double rhs[3], double x[3]) {
  double scale = 0;
  for (int i = 0; i < n; ++i) scale = std::max(scale, std::fabs(m[i][i]));
  if (!(scale > 0)) return false;
  for (int col = 0; col < n; ++col) {
    int piv = col;
    for (int r = col + 1; r < n; ++r)
      if (std::fabs(m[r][col]) > std::fabs(m[piv][col])) piv = r;
    if (std::fabs(m[piv][col]) <= 1e-12 * scale) return false;
    std::swap(m[piv], m[col]);
    std::swap(rhs[piv], rhs[col]);
    for (int r = col + 1; r < n; ++r) {
      const double f = m[r][col] / m[col][col];
      for (int c = col; c < n; ++c) m[r][c] -= f * m[col][c];
      rhs[r] -= f * rhs[col];
    }
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = rhs[i];
    for (int c = i + 1; c < n; ++c) s -= m[i][c] * x[c];
    x[i] = s / m[i][i];
  }
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(x[i])) return false;
  return true;
}

}  // namespace

Ancestry make_ancestry(std::span<const std::uint32_t> parent, std::span<const std::uint32_t> final_of, std::size_t n) {
  Ancestry a;
  a.anc.assign(n, {0, 0, 0, 0});
  a.count.assign(n, 0);
  std::vector<std::uint32_t> first(n, kNone);
  for (std::size_t t = 0; t < final_of.size(); ++t) {
    const std::uint32_t f = final_of[t];
    if (f < n && first[f] == kNone) first[f] = static_cast<std::uint32_t>(t);
  }
  for (std::size_t v = 0; v < n; ++v) {
    if (first[v] == kNone) continue;
    std::uint32_t p = parent[first[v]];
    // Bounded walk (dummy vertices are skipped, but a chain of them cannot make this quadratic).
    for (int steps = 0; steps < 2 * kMaxOrder && p != kNone && a.count[v] < kMaxOrder; ++steps) {
      const std::uint32_t f = final_of[p];
      if (f != kDummy && f < v) a.anc[v][a.count[v]++] = f;
      p = parent[p];
    }
  }
  return a;
}

std::vector<double> fit_coefficients(std::span<const IVec3> q, const Ancestry& a, int k) {
  std::vector<double> mu(static_cast<std::size_t>(k > 1 ? k - 1 : 0), 0.0);
  if (k <= 1) return mu;
  const int n = k - 1;
  double m[3][3] = {}, rhs[3] = {}, x[3] = {};
  for (std::size_t v = 0; v < q.size(); ++v) {
    if (a.count[v] < k) continue;
    const IVec3& base = q[a.anc[v][0]];
    for (int axis = 0; axis < 3; ++axis) {
      double d[3];
      for (int i = 0; i < n; ++i) d[i] = static_cast<double>(q[a.anc[v][i + 1]][axis] - base[axis]);
      const double y = static_cast<double>(q[v][axis] - base[axis]);
      for (int i = 0; i < n; ++i) {
        rhs[i] += d[i] * y;
        for (int j = 0; j < n; ++j) m[i][j] += d[i] * d[j];
      }
    }
  }
  if (solve(n, m, rhs, x))
    for (int i = 0; i < n; ++i) mu[static_cast<std::size_t>(i)] = x[i];
  return mu;
}

std::string encode_tree_geometry(std::span<const IVec3> q, const Ancestry& a, std::int32_t max_code,
                                 int* chosen_order) {
  std::vector<std::vector<std::int32_t>> coeffs(kMaxOrder + 1);
  for (int k = 2; k <= kMaxOrder; ++k)
    for (const double mu : fit_coefficients(q, a, k)) {
      double c = std::round(mu * (1 << kCoeffFracBits));
      c = c < -kCoeffLimit ? -kCoeffLimit : c > kCoeffLimit ? kCoeffLimit : c;
      coeffs[k].push_back(static_cast<std::int32_t>(c));
    }
  std::string best;
  int best_order = 1;
  for (int order = 1; order <= kMaxOrder; ++order) {
    std::string s = encode_with(q, a, max_code, order, coeffs);
    if (best.empty() || s.size() < best.size()) {
      best = std::move(s);
      best_order = order;
    }
  }
  if (chosen_order) *chosen_order = best_order;
  return best;
}

Status decode_tree_geometry(std::span<const std::uint8_t> bytes, const Ancestry& a, std::size_t n,
                            std::int32_t max_code, std::vector<IVec3>& q) {
  auto corrupt = [](const char* what) { return make_error(ErrorCode::kCorrupt, std::string("geometry section: ") + what); };
  auto truncated = [] { return make_error(ErrorCode::kTruncated, "geometry section: truncated"); };
  if (a.count.size() != n) return make_error(ErrorCode::kInternal, "geometry: ancestry size mismatch");
  entropy::ByteReader in(bytes);
  std::uint8_t order_byte = 0;
  if (!in.u8(order_byte)) return truncated();
  const int order = order_byte;
  if (order < 1 || order > kMaxOrder) return corrupt("predictor order out of range");
  std::vector<std::vector<std::int32_t>> coeffs(kMaxOrder + 1);
  for (int k = 2; k <= order; ++k)
    for (int i = 0; i < k - 1; ++i) {
      std::uint64_t u = 0;
      if (!in.varint(u)) return in.remaining() ? corrupt("coefficient varint too long") : truncated();
      if (u > 0xFFFFFFFFu) return corrupt("coefficient out of range");
      const std::int64_t v = static_cast<std::int64_t>(u >> 1) ^ -static_cast<std::int64_t>(u & 1);  // zigzag
      if (v < -kCoeffLimit || v > kCoeffLimit) return corrupt("coefficient out of range");
      coeffs[k].push_back(static_cast<std::int32_t>(v));
    }
  const std::size_t pos = in.offset();
  entropy::RangeDecoder dec(bytes.data() + pos, bytes.size() - pos);
  auto models = std::make_unique<ResidualModels>();
  q.assign(n, {0, 0, 0});
  std::vector<std::uint32_t> mag(n, 0);
  std::vector<IVec3> res(n, IVec3{0, 0, 0});
  for (std::size_t v = 0; v < n; ++v) {
    for (int i = 0; i < a.count[v]; ++i)
      if (a.anc[v][i] >= v) return corrupt("ancestor decoded after its descendant");
    const IVec3 p = predict(q, a, v, order, coeffs, max_code);
    const int ctx = context_of(a, v, mag);
    IVec3 r{};
    for (int axis = 0; axis < 3; ++axis) {
      r[axis] = models->decode(dec, ctx, sign_class(a, v, res, axis), axis);
      const std::int64_t x = static_cast<std::int64_t>(p[axis]) + r[axis];
      if (x < 0 || x > max_code) return corrupt("decoded coordinate out of range");
      q[v][axis] = static_cast<std::int32_t>(x);
    }
    if (dec.overrun()) return truncated();
    mag[v] = magnitude(r);
    res[v] = r;
  }
  return {};
}

}  // namespace tessera::codec::surgery
