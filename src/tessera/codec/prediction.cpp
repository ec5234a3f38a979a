// Multi-parallelogram position prediction with context-modelled residuals.
//
// The parallelogram rule (Touma & Gotsman, "Triangle mesh compression", GI 1998) predicts a vertex across an
// edge of an already decoded triangle as x + y - z. Like Draco's multi-parallelogram predictor (and Cohen-Or et
// al. 2002's averaging over several neighbouring triangles), we decode the whole connectivity first and then
// average every parallelogram available when vertex v is reached, walking v's fan through the opposite-corner
// table. Residuals (per axis) go through an Exp-Golomb-style adaptive binarisation whose context is the mean
// bit length of the same axis' residuals at the neighbours used (capped at 7: the corpus meshes are small, and
// finer or extra contexts, tried: parallelogram count, normal direction, previous axis, all lost to dilution).
#include "tessera/codec/prediction.h"

#include <algorithm>
#include <memory>

namespace tessera::codec {
namespace {

constexpr std::uint32_t kNone = 0xFFFFFFFFu;
constexpr int kActivity = 8;  // context classes of the neighbours' mean residual bit length

inline std::uint32_t next_c(std::uint32_t c) { return c % 3 == 2 ? c - 2 : c + 1; }
inline std::uint32_t prev_c(std::uint32_t c) { return c % 3 == 0 ? c + 2 : c - 1; }

struct Models {
  entropy::SIntModel<25, 2> r[3][kActivity];
};

using Act = std::array<std::uint8_t, 3>;

// Per-axis activity of a vertex: bit length of its residual, capped.
inline Act activity_of(const IVec3& r) {
  Act a;
  for (int k = 0; k < 3; ++k)
    a[k] = static_cast<std::uint8_t>(std::min(
        entropy::bit_length(static_cast<std::uint32_t>(r[k] < 0 ? -static_cast<std::int64_t>(r[k]) : r[k])), kActivity - 1));
  return a;
}

// floor(num / den) for den > 0.
inline std::int64_t floor_div(std::int64_t num, std::int64_t den) {
  return num >= 0 ? num / den : -((-num + den - 1) / den);
}

// Runs the prediction over vertices 0..n-1 in order; `code(v, pred, act_ctx)` encodes or decodes
// vertex v's residual and must leave q[v] and act[v] set. Returns false on inconsistent corner data.
template <class Code>
bool run(const Mesh& mesh, std::uint64_t manifold_faces, std::span<const std::uint32_t> opp, std::size_t n,
         std::int32_t max_code, bool single, const IVec3* q, const Act* act, Code&& code) {
  const VertexId* V = mesh.indices().data();
  const std::uint32_t nc = static_cast<std::uint32_t>(3 * manifold_faces);
  std::vector<std::uint32_t> v2c(n, kNone);
  for (std::uint32_t c = 0; c < nc; ++c) v2c[V[c].value] = c;
  std::uint64_t budget = 2ull * nc + 16;
  for (std::size_t vi = 0; vi < n; ++vi) {
    const std::uint32_t v = static_cast<std::uint32_t>(vi);
    std::int64_t ps[3] = {0, 0, 0}, ms[3] = {0, 0, 0}, p1[3] = {0, 0, 0};
    std::uint32_t first_corner = kNone;  // smallest corner giving a parallelogram: v's creation triangle
    std::uint32_t np = 0, nm = 0, nb = kNone, nact = 0;
    std::uint32_t actsum[3] = {0, 0, 0};
    auto visit = [&](std::uint32_t c) {
      const std::uint32_t x = V[next_c(c)].value, y = V[prev_c(c)].value;
      if (x < v && y < v) {
        const std::uint32_t oc = opp[c];
        if (oc != kNone) {
          const std::uint32_t z = V[oc].value;
          if (z < v) {
            for (int k = 0; k < 3; ++k) ps[k] += static_cast<std::int64_t>(q[x][k]) + q[y][k] - q[z][k];
            if (c < first_corner) {
              first_corner = c;
              for (int k = 0; k < 3; ++k) p1[k] = static_cast<std::int64_t>(q[x][k]) + q[y][k] - q[z][k];
            }
            ++np;
          }
        }
        for (int k = 0; k < 3; ++k) ms[k] += static_cast<std::int64_t>(q[x][k]) + q[y][k];
        ++nm;
        for (int k = 0; k < 3; ++k) actsum[k] += act[x][k] + act[y][k];
        nact += 2;
      } else if (x < v) {
        nb = x;
      } else if (y < v) {
        nb = y;
      }
    };
    const std::uint32_t s = v2c[v];
    if (s != kNone) {
      std::uint32_t c = s;
      bool open = false;
      for (;;) {
        if (V[c].value != v || budget-- == 0) return false;
        visit(c);
        const std::uint32_t o = opp[prev_c(c)];
        if (o == kNone) {
          open = true;
          break;
        }
        c = prev_c(o);
        if (c == s) break;
      }
      if (open) {
        c = s;
        for (;;) {
          const std::uint32_t o = opp[next_c(c)];
          if (o == kNone) break;
          c = next_c(o);
          if (c == s || V[c].value != v || budget-- == 0) return false;
          visit(c);
        }
      }
    }
    IVec3 pred;
    if (np && single) {
      for (int k = 0; k < 3; ++k) pred[k] = static_cast<std::int32_t>(std::clamp<std::int64_t>(p1[k], 0, max_code));
    } else if (np) {
      for (int k = 0; k < 3; ++k) pred[k] = static_cast<std::int32_t>(std::clamp<std::int64_t>(floor_div(2 * ps[k] + np, 2 * np), 0, max_code));
    } else if (nm) {
      for (int k = 0; k < 3; ++k) pred[k] = static_cast<std::int32_t>(std::clamp<std::int64_t>(floor_div(ms[k] + nm, 2 * nm), 0, max_code));
    } else if (nb != kNone) {
      pred = q[nb];
      for (int k = 0; k < 3; ++k) actsum[k] = act[nb][k];
      nact = 1;
    } else if (v > 0) {
      pred = q[v - 1];
      for (int k = 0; k < 3; ++k) actsum[k] = act[v - 1][k];
      nact = 1;
    } else {
      pred = {max_code / 2, max_code / 2, max_code / 2};
    }
    std::array<int, 3> act_ctx;
    for (int k = 0; k < 3; ++k)
      act_ctx[k] = nact ? std::min(kActivity - 1, static_cast<int>((actsum[k] + nact / 2) / nact)) : kActivity - 1;
    if (!code(v, pred, act_ctx)) return false;
  }
  return true;
}

}  // namespace

namespace {

void encode_mode(const Mesh& mesh, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                 std::span<const IVec3> q, std::int32_t max_code, bool single, entropy::RangeEncoder& enc) {
  auto models = std::make_unique<Models>();
  std::vector<Act> act(q.size(), Act{0, 0, 0});
  enc.encode_direct(single ? 1u : 0u, 1);
  run(mesh, manifold_faces, opposite, q.size(), max_code, single, q.data(), act.data(),
      [&](std::uint32_t v, const IVec3& pred, const std::array<int, 3>& act_ctx) {
        IVec3 r;
        for (int k = 0; k < 3; ++k) {
          r[k] = q[v][k] - pred[k];
          models->r[k][act_ctx[k]].encode(enc, r[k]);
        }
        act[v] = activity_of(r);
        return true;
      });
}

}  // namespace

std::string encode_positions(const Mesh& mesh, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                             std::span<const IVec3> q, std::int32_t max_code) {
  // Try both predictors (mean of all parallelograms; the creation triangle's alone) and keep the smaller.
  std::string best;
  for (bool single : {false, true}) {
    std::string out;
    entropy::RangeEncoder enc(out);
    encode_mode(mesh, manifold_faces, opposite, q, max_code, single, enc);
    enc.finish();
    if (best.empty() || out.size() < best.size()) best = std::move(out);
  }
  return best;
}

void encode_positions(const Mesh& mesh, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                      std::span<const IVec3> q, std::int32_t max_code, entropy::RangeEncoder& enc) {
  encode_mode(mesh, manifold_faces, opposite, q, max_code, false, enc);
}

Status decode_positions(const Mesh& mesh, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                        std::size_t n, std::int32_t max_code, entropy::RangeDecoder& dec, std::vector<IVec3>& q) {
  auto models = std::make_unique<Models>();
  q.assign(n, IVec3{0, 0, 0});
  std::vector<Act> act(n, Act{0, 0, 0});
  bool out_of_grid = false;
  const bool single = dec.decode_direct(1) != 0;
  const bool ok = run(mesh, manifold_faces, opposite, n, max_code, single, q.data(), act.data(),
                      [&](std::uint32_t v, const IVec3& pred, const std::array<int, 3>& act_ctx) {
                        IVec3 r;
                        for (int k = 0; k < 3; ++k) {
                          r[k] = models->r[k][act_ctx[k]].decode(dec);
                          const std::int64_t x = static_cast<std::int64_t>(pred[k]) + r[k];
                          if (x < 0 || x > max_code) {
                            out_of_grid = true;
                            return false;
                          }
                          q[v][k] = static_cast<std::int32_t>(x);
                        }
                        if (dec.overrun()) return false;
                        act[v] = activity_of(r);
                        return true;
                      });
  if (dec.overrun()) return make_error(ErrorCode::kTruncated, "geometry section: stream ends early");
  if (out_of_grid) return make_error(ErrorCode::kCorrupt, "geometry section: a position leaves the quantization grid");
  if (!ok) return make_error(ErrorCode::kCorrupt, "connectivity section: inconsistent corner table");
  return {};
}

}  // namespace tessera::codec
