// Stripification into generalized triangle strips (strips with swaps).
//
// Follows the greedy "SGI" family surveyed by Evans, Skiena & Varshney (1996, "Optimizing triangle strips for fast
// rendering", the Stripe paper): repeatedly start a strip at a least-connected remaining triangle (fewest
// unstripped edge neighbours, found with a bucket queue) and grow it greedily. Departures: (1) from the start
// triangle we grow three candidate strips, one through each edge, each extended forwards and then backwards (six
// growth passes at most, marked with a per-trial stamp so nothing is cleared), and keep the one with the best
// length-minus-swaps score; (2) at each step the walk prefers the alternating exit (no swap), takes the other exit
// at the price of one repeated index only when the alternating one is blocked, and breaks ties between two open
// exits by the lower remaining degree (the SGI rule); (3) the finished triangle path is emitted in whichever
// direction needs fewer swap repeats. Stripe's quadrilateral "patch" pass is not done: on scanned meshes it buys
// little and the local walk already follows quad-like regions. Swaps are written the GPU way (x y x d), so every
// strip is a plain index strip. Edges that are boundary, non-manifold or inconsistently oriented (CornerTable's
// invalid opposites) are never crossed, and triangles with a repeated vertex are dropped (they draw nothing).
#include "tessera/codec/strips/stripify.h"

#include <algorithm>
#include <cassert>
#include <string>

#include "tessera/core/corner_table.h"

namespace tessera::strips {
namespace {

constexpr std::uint32_t kNone = 0xFFFFFFFFu;
inline std::uint32_t nxt(std::uint32_t c) { return c % 3 == 2 ? c - 2 : c + 1; }
inline std::uint32_t prv(std::uint32_t c) { return c % 3 == 0 ? c + 2 : c - 1; }

// A triangle path: faces[i] and entry[i], the corner of faces[i] opposite the edge shared with faces[i-1]
// (entry[0] = kNone).
struct Path {
  std::vector<std::uint32_t> faces, entry;
  void clear() {
    faces.clear();
    entry.clear();
  }
};

class Stripper {
 public:
  Stripper(const CornerTable& ct, const StripifyOptions& opt) : opt_(opt) {
    const std::size_t nc = ct.num_corners(), nf = ct.num_faces();
    vert_.resize(nc);
    for (std::size_t c = 0; c < nc; ++c) vert_[c] = ct.vertex(CornerId(static_cast<std::uint32_t>(c))).value;
    degenerate_.assign(nf, 0);
    for (std::size_t f = 0; f < nf; ++f) {
      const std::uint32_t a = vert_[3 * f], b = vert_[3 * f + 1], c = vert_[3 * f + 2];
      degenerate_[f] = (a == b || b == c || a == c);
    }
    opp_.assign(nc, kNone);
    for (std::size_t c = 0; c < nc; ++c) {
      const CornerId o = ct.opposite(CornerId(static_cast<std::uint32_t>(c)));
      if (!o.valid()) continue;
      const std::uint32_t f = static_cast<std::uint32_t>(c / 3), g = o.value / 3;
      if (f == g || degenerate_[f] || degenerate_[g]) continue;
      opp_[c] = o.value;
    }
    used_.assign(nf, 0);
    mark_.assign(nf, 0);
    deg_.assign(nf, 0);
    for (std::size_t f = 0; f < nf; ++f) {
      if (degenerate_[f]) continue;
      for (int k = 0; k < 3; ++k) deg_[f] += opp_[3 * f + k] != kNone;
      bucket_[deg_[f]].push_back(static_cast<std::uint32_t>(f));
    }
  }

  Strips run() {
    Strips out;
    const std::size_t nf = used_.size();
    for (std::size_t f = 0; f < nf; ++f) out.dropped_degenerate += degenerate_[f];
    out.face_order.reserve(nf);
    out.indices.reserve(nf + nf / 2);
    Path best, trial, back;
    std::vector<std::uint32_t> prev_strip;
    for (;;) {
      std::uint32_t start = opt_.follow_previous ? start_near(prev_strip) : kNone;
      if (start == kNone) start = pop_least_connected();
      if (start == kNone) break;
      choose_strip(start, best, trial, back);
      // Emit in the cheaper direction.
      const bool rev = count_swaps(best, true) < count_swaps(best, false);
      if (rev) reverse_path(best);
      out.swaps += emit(best, out.indices);
      out.strip_begin.push_back(static_cast<std::uint32_t>(out.indices.size()));
      for (std::uint32_t f : best.faces) out.face_order.push_back(FaceId(f));
      out.face_begin.push_back(static_cast<std::uint32_t>(out.face_order.size()));
      commit(best);
      prev_strip = best.faces;
    }
    out.triangles = out.face_order.size();
    return out;
  }

 private:
  bool open(std::uint32_t o) const { return o != kNone && !used_[o / 3] && mark_[o / 3] != stamp_; }

  std::uint32_t pop_least_connected() {
    for (int d = 0; d < 4; ++d) {
      auto& b = bucket_[d];
      while (!b.empty()) {
        const std::uint32_t f = b.back();
        b.pop_back();
        if (!used_[f] && deg_[f] == d) return f;
      }
    }
    return kNone;
  }

  // First unused neighbour of the previous strip, scanning from its first triangle; the least connected of the
  // neighbours of the first triangle that has any.
  std::uint32_t start_near(const std::vector<std::uint32_t>& prev) const {
    for (std::uint32_t f : prev) {
      std::uint32_t best = kNone;
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t o = opp_[3 * f + k];
        if (o == kNone || used_[o / 3]) continue;
        if (best == kNone || deg_[o / 3] < deg_[best]) best = o / 3;
      }
      if (best != kNone) return best;
    }
    return kNone;
  }

  // Grows from the face of entry corner `cin`, appending to p. `last_turn` is the turn taken at the face before
  // (-1: none). Stops at `limit` faces in p.
  void grow(std::uint32_t cin, int last_turn, std::size_t limit, Path& p) {
    while (p.faces.size() < limit) {
      const std::uint32_t ex[2] = {prv(cin), nxt(cin)};  // exit corners for turn 0 / turn 1
      const std::uint32_t o0 = opp_[ex[0]], o1 = opp_[ex[1]];
      const bool a0 = open(o0), a1 = open(o1);
      int turn;
      if (!a0 && !a1) break;
      if (a0 && a1) {
        if (last_turn >= 0) {
          turn = 1 - last_turn;
          const std::uint32_t on = turn ? o1 : o0, oo = turn ? o0 : o1;
          // Ties and near-ties go to the alternating exit; take the swap only to rescue a dead-end neighbour.
          if (deg_[oo / 3] + 1 < deg_[on / 3] && deg_[oo / 3] <= 1) turn = 1 - turn;
        } else {
          turn = deg_[o1 / 3] < deg_[o0 / 3] ? 1 : 0;
        }
      } else {
        turn = a0 ? 0 : 1;
      }
      const std::uint32_t o = turn ? o1 : o0;
      mark_[o / 3] = stamp_;
      p.faces.push_back(o / 3);
      p.entry.push_back(o);
      cin = o;
      last_turn = turn;
    }
  }

  void choose_strip(std::uint32_t t0, Path& best, Path& trial, Path& back) {
    const std::size_t limit = opt_.max_strip_triangles ? opt_.max_strip_triangles : ~std::size_t{0};
    double best_score = -1e300;
    bool have = false;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t ck = 3 * t0 + static_cast<std::uint32_t>(k);
      ++stamp_;
      mark_[t0] = stamp_;
      if (!open(opp_[ck])) continue;
      trial.clear();
      // Forward: t0 then through edge k.
      trial.faces.push_back(t0);
      trial.entry.push_back(kNone);
      const std::uint32_t o = opp_[ck];
      mark_[o / 3] = stamp_;
      trial.faces.push_back(o / 3);
      trial.entry.push_back(o);
      grow(o, 1, limit, trial);
      // Backward from t0 through one of its two other edges, preferring the one that makes the turn at t0
      // alternate with the turn at the second face.
      back.clear();
      if (opt_.grow_backward && trial.faces.size() < limit) {
        int want_t0_turn = -1;
        if (trial.faces.size() >= 3) {
          const std::uint32_t c1 = trial.entry[1], cx1 = opp_[trial.entry[2]];
          const int turn1 = (cx1 == prv(c1)) ? 0 : 1;
          want_t0_turn = 1 - turn1;
        }
        std::uint32_t cand[2] = {nxt(ck), prv(ck)};
        // Forward turn at t0 entered at corner k2, exiting at ck: 0 iff ck == prv(k2).
        auto fwd_turn = [&](std::uint32_t k2) { return ck == prv(k2) ? 0 : 1; };
        if (want_t0_turn >= 0 && fwd_turn(cand[0]) != want_t0_turn) std::swap(cand[0], cand[1]);
        if (want_t0_turn < 0 && open(opp_[cand[1]]) && open(opp_[cand[0]]) &&
            deg_[opp_[cand[1]] / 3] < deg_[opp_[cand[0]] / 3])
          std::swap(cand[0], cand[1]);
        for (std::uint32_t k2 : cand) {
          const std::uint32_t ob = opp_[k2];
          if (!open(ob)) continue;
          mark_[ob / 3] = stamp_;
          back.faces.push_back(ob / 3);
          back.entry.push_back(ob);
          // Turn at t0 in the backward direction: entered at ck, exiting at k2.
          const int bturn = (k2 == prv(ck)) ? 0 : 1;
          grow(ob, bturn, limit - trial.faces.size(), back);
          break;
        }
      }
      if (!back.faces.empty()) {
        // Combined path: back reversed, then trial.
        Path comb;
        const std::size_t m = back.faces.size();
        comb.faces.reserve(m + trial.faces.size());
        comb.faces.push_back(back.faces[m - 1]);
        comb.entry.push_back(kNone);
        for (std::size_t j = m - 1; j-- > 0;) {
          comb.faces.push_back(back.faces[j]);
          comb.entry.push_back(opp_[back.entry[j + 1]]);
        }
        comb.faces.push_back(t0);
        comb.entry.push_back(opp_[back.entry[0]]);
        for (std::size_t i = 1; i < trial.faces.size(); ++i) {
          comb.faces.push_back(trial.faces[i]);
          comb.entry.push_back(trial.entry[i]);
        }
        trial = std::move(comb);
      }
      const std::size_t sw = std::min(count_swaps(trial, false), count_swaps(trial, true));
      const double score = double(trial.faces.size()) - 0.5 * double(sw);
      if (!have || score > best_score) {
        best_score = score;
        std::swap(best, trial);
        have = true;
      }
    }
    if (!have) {
      best.clear();
      best.faces.push_back(t0);
      best.entry.push_back(kNone);
    }
  }

  void reverse_path(Path& p) const {
    const std::size_t n = p.faces.size();
    Path r;
    r.faces.resize(n);
    r.entry.resize(n);
    for (std::size_t i = 0; i < n; ++i) r.faces[i] = p.faces[n - 1 - i];
    r.entry[0] = kNone;
    for (std::size_t i = 1; i < n; ++i) r.entry[i] = opp_[p.entry[n - i]];
    p = std::move(r);
  }

  // Swap repeats needed to emit p (optionally reversed), without emitting.
  std::size_t count_swaps(const Path& p, bool reversed) const {
    const std::size_t n = p.faces.size();
    if (n < 3) return 0;
    auto face = [&](std::size_t i) { return reversed ? p.faces[n - 1 - i] : p.faces[i]; };
    auto entry = [&](std::size_t i) { return reversed ? opp_[p.entry[n - i]] : p.entry[i]; };
    const std::uint32_t x0c = opp_[entry(1)];
    std::uint32_t y = vert_[prv(x0c)];  // the last emitted index (the one before it is never needed here)
    std::size_t swaps = 0;
    for (std::size_t i = 1; i + 1 < n; ++i) {
      const std::uint32_t ei = entry(i), cx = opp_[entry(i + 1)];
      const std::uint32_t w = 3 * face(i) + (3 - ei % 3 - cx % 3);
      if (vert_[w] != y) ++swaps;
      y = vert_[ei];
    }
    return swaps;
  }

  std::size_t emit(const Path& p, std::vector<std::uint32_t>& out) const {
    const std::size_t n = p.faces.size();
    if (n == 1) {
      const std::uint32_t f = p.faces[0];
      out.insert(out.end(), {vert_[3 * f], vert_[3 * f + 1], vert_[3 * f + 2]});
      return 0;
    }
    const std::uint32_t x0c = opp_[p.entry[1]];
    std::uint32_t x = vert_[nxt(x0c)], y = vert_[prv(x0c)];
    out.insert(out.end(), {vert_[x0c], x, y});
    std::size_t swaps = 0;
    for (std::size_t i = 1; i < n; ++i) {
      const std::uint32_t ei = p.entry[i], d = vert_[ei];
      if (i + 1 == n) {
        out.push_back(d);
        break;
      }
      const std::uint32_t cx = opp_[p.entry[i + 1]];
      const std::uint32_t w = 3 * p.faces[i] + (3 - ei % 3 - cx % 3);
      if (vert_[w] == y) {
        out.push_back(d);
        x = y;
      } else {
        assert(vert_[w] == x);
        out.push_back(x);
        out.push_back(d);
        ++swaps;
      }
      y = d;
    }
    return swaps;
  }

  void commit(const Path& p) {
    for (std::uint32_t f : p.faces) used_[f] = 1;
    for (std::uint32_t f : p.faces) {
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t o = opp_[3 * f + static_cast<std::uint32_t>(k)];
        if (o == kNone || used_[o / 3]) continue;
        const std::uint32_t g = o / 3;
        --deg_[g];
        bucket_[deg_[g]].push_back(g);
      }
    }
  }

  const StripifyOptions& opt_;
  std::vector<std::uint32_t> vert_, opp_, mark_;
  std::vector<std::uint8_t> degenerate_, used_, deg_;
  std::vector<std::uint32_t> bucket_[4];
  std::uint32_t stamp_ = 0;
};

}  // namespace

Result<Strips> stripify(const Mesh& mesh, const StripifyOptions& options) {
  if (!mesh.all_triangles()) return make_error(ErrorCode::kUnsupported, "stripify needs a triangle mesh");
  auto ct = CornerTable::build(mesh);
  if (!ct) return ct.take_error();
  Stripper s(*ct, options);
  return s.run();
}

std::vector<std::uint32_t> to_restart_form(const Strips& strips) {
  std::vector<std::uint32_t> out;
  out.reserve(strips.indices.size() + strips.num_strips());
  for (std::size_t s = 0; s < strips.num_strips(); ++s) {
    if (s) out.push_back(kRestartIndex);
    const auto st = strips.strip(s);
    out.insert(out.end(), st.begin(), st.end());
  }
  return out;
}

std::vector<std::uint32_t> to_degenerate_form(const Strips& strips) {
  std::vector<std::uint32_t> out;
  out.reserve(strips.indices.size() + 3 * strips.num_strips());
  for (std::size_t s = 0; s < strips.num_strips(); ++s) {
    const auto st = strips.strip(s);
    if (st.empty()) continue;
    if (!out.empty()) {
      out.push_back(out.back());
      out.push_back(st[0]);
      if (out.size() % 2 == 1) out.push_back(st[0]);  // keep the next strip on an even (unswapped) position
    }
    out.insert(out.end(), st.begin(), st.end());
  }
  return out;
}

std::vector<std::array<std::uint32_t, 3>> expand_strip_indices(std::span<const std::uint32_t> indices, bool restart) {
  std::vector<std::array<std::uint32_t, 3>> tris;
  std::size_t begin = 0;
  const std::size_t n = indices.size();
  while (begin < n) {
    std::size_t end = begin;
    if (restart) {
      while (end < n && indices[end] != kRestartIndex) ++end;
    } else {
      end = n;
    }
    for (std::size_t j = begin; j + 2 < end; ++j) {
      const std::size_t k = j - begin;
      std::uint32_t a = indices[j], b = indices[j + 1];
      const std::uint32_t c = indices[j + 2];
      if (k % 2 == 1) std::swap(a, b);
      if (a == b || b == c || a == c) continue;
      tris.push_back({a, b, c});
    }
    begin = end + 1;
  }
  return tris;
}

namespace {
std::array<std::uint32_t, 3> canonical(std::array<std::uint32_t, 3> t) {
  if (t[1] < t[0] && t[1] <= t[2]) return {t[1], t[2], t[0]};
  if (t[2] < t[0] && t[2] < t[1]) return {t[2], t[0], t[1]};
  return t;
}
}  // namespace

Status validate_strips(const Mesh& mesh, std::span<const std::uint32_t> indices, bool restart) {
  if (!mesh.all_triangles()) return make_error(ErrorCode::kUnsupported, "validate_strips needs a triangle mesh");
  std::vector<std::array<std::uint32_t, 3>> want;
  want.reserve(mesh.num_faces());
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const auto t = mesh.triangle(FaceId(static_cast<std::uint32_t>(f)));
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    want.push_back(canonical({t[0].value, t[1].value, t[2].value}));
  }
  auto got = expand_strip_indices(indices, restart);
  for (auto& t : got) {
    for (std::uint32_t v : t)
      if (v >= mesh.num_vertices())
        return make_error(ErrorCode::kInvalidInput, "strip index " + std::to_string(v) + " out of range");
    t = canonical(t);
  }
  if (got.size() != want.size())
    return make_error(ErrorCode::kInvalidInput, "strips draw " + std::to_string(got.size()) + " triangles, mesh has " +
                                                    std::to_string(want.size()));
  std::sort(want.begin(), want.end());
  std::sort(got.begin(), got.end());
  for (std::size_t i = 0; i < want.size(); ++i) {
    if (want[i] != got[i])
      return make_error(ErrorCode::kInvalidInput,
                        "strip triangle set differs from the mesh (first difference at sorted position " +
                            std::to_string(i) + ")");
  }
  return {};
}

StripStats strip_stats(const Strips& strips) {
  StripStats s;
  s.strips = strips.num_strips();
  s.triangles = strips.triangles;
  s.swaps = strips.swaps;
  s.dropped_degenerate = strips.dropped_degenerate;
  s.restart_indices = strips.indices.size() + (s.strips ? s.strips - 1 : 0);
  s.degenerate_indices = to_degenerate_form(strips).size();
  if (s.strips) s.mean_length = double(s.triangles) / double(s.strips);
  if (s.triangles) {
    s.indices_per_triangle = double(s.restart_indices) / double(s.triangles);
    s.indices_per_triangle_degenerate = double(s.degenerate_indices) / double(s.triangles);
  }
  return s;
}

}  // namespace tessera::strips
