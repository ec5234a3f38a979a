// Candidate ranking at a gate: the simplified ball-pivoting rule of Huang, Hua, Wang & Bao ("Geometry Based
// Connectivity Compression of Triangle Mesh", after Bernardini, Mittleman, Rushmeier, Silva & Taubin, "The
// Ball-Pivoting Algorithm for Surface Reconstruction", IEEE TVCG 1999), with the document's local rescaling.
//
// The document scores every front vertex at every step (O(N^1.5), minutes for the bunny). Here candidates live
// in uniform hash grids (front.h, PointGrid) and a query scores only the cells around the gate that can hold a
// candidate at least as good as the one asked for: a point that sees the rescaled gate a'b' (length r) under an
// angle >= theta lies within max(r/2, r / (2 tan(theta/2))) of its midpoint, and the affine rescaling shrinks
// in-plane distances by at most its smallest singular value. Ranks are therefore exactly those of the exhaustive
// scan (tests/test_guided.cpp checks the code streams are identical). Departure from the document: candidates
// behind the gate (on the active triangle's own side, within 45 degrees of its plane) rank after all others —
// the plain angle rule would rank the active triangle's own neighbourhood on a par with the real third vertex.
#include "tessera/codec/guided/ranking.h"

#include <algorithm>
#include <cmath>

namespace tessera::codec::guided {

void PointGrid::build(const IVec3* positions, std::uint32_t count, int cell_shift, int bits) {
  pos = positions;
  n = count;
  levels.clear();
  std::vector<std::uint32_t> slot(count);
  for (int shift = cell_shift;; shift += 2) {
    Level& L = levels.emplace_back();
    L.shift = shift;
    for (std::uint32_t v = 0; v < count; ++v) {
      const IVec3& p = pos[v];
      slot[v] =
          L.cells.slot(cell_key(static_cast<std::uint32_t>(p[0]) >> shift, static_cast<std::uint32_t>(p[1]) >> shift,
                                static_cast<std::uint32_t>(p[2]) >> shift));
    }
    L.begin.assign(L.cells.size() + 1, 0);
    for (std::uint32_t v = 0; v < count; ++v) ++L.begin[slot[v] + 1];
    for (std::size_t c = 0; c < L.cells.size(); ++c) L.begin[c + 1] += L.begin[c];
    L.items.resize(count);
    std::vector<std::uint32_t> fill(L.begin.begin(), L.begin.end() - 1);
    for (std::uint32_t v = 0; v < count; ++v) L.items[fill[slot[v]]++] = v;
    if (shift + 2 > bits || levels.size() == 4 || L.cells.size() <= 1) break;
  }
  live.assign(count, 1);
  live_count = count;
}

namespace {
inline double dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
}  // namespace

void Frame::init(const IVec3& a, const IVec3& b, const IVec3& c) {
  double ab[3], ac[3];
  for (int k = 0; k < 3; ++k) {
    A[k] = a[k];
    ab[k] = static_cast<double>(b[k]) - a[k];
    ac[k] = static_cast<double>(c[k]) - a[k];
    mid[k] = 0.5 * (static_cast<double>(a[k]) + b[k]);
  }
  const double L = std::sqrt(dot3(ab, ab));
  zero = L == 0;
  flat = true;
  m00 = 1, m01 = 0, m11 = 1, inv_smin = 1;
  r = L;
  if (zero) return;
  for (int k = 0; k < 3; ++k) e1[k] = ab[k] / L;
  double nr[3] = {ab[1] * ac[2] - ab[2] * ac[1], ab[2] * ac[0] - ab[0] * ac[2], ab[0] * ac[1] - ab[1] * ac[0]};
  const double nl = std::sqrt(dot3(nr, nr));
  // twice the area = L * height of c; treat slivers (height < L / 1000) as having no usable plane
  if (nl * 1000.0 > L * L) {
    for (int k = 0; k < 3; ++k) nn[k] = nr[k] / nl;
    flat = false;
  } else {
    // any plane through the gate: the axis least aligned with it, made orthogonal
    int ax = 0;
    for (int k = 1; k < 3; ++k)
      if (std::fabs(e1[k]) < std::fabs(e1[ax])) ax = k;
    double t[3] = {0, 0, 0};
    t[ax] = 1;
    double cr[3] = {e1[1] * t[2] - e1[2] * t[1], e1[2] * t[0] - e1[0] * t[2], e1[0] * t[1] - e1[1] * t[0]};
    const double cl = std::sqrt(dot3(cr, cr));
    for (int k = 0; k < 3; ++k) nn[k] = cr[k] / cl;
  }
  e2[0] = nn[1] * e1[2] - nn[2] * e1[1];
  e2[1] = nn[2] * e1[0] - nn[0] * e1[2];
  e2[2] = nn[0] * e1[1] - nn[1] * e1[0];
  if (flat) return;
  const double cx = dot3(ac, e1), cy = dot3(ac, e2);  // cy > 0
  const double area = 0.5 * L * cy;
  r = std::sqrt(4.0 * area / std::sqrt(3.0));
  m00 = r / L;
  m01 = (0.5 * r - cx * m00) / cy;
  m11 = (0.5 * std::sqrt(3.0) * r) / cy;
  const double fro = m00 * m00 + m01 * m01 + m11 * m11, det = m00 * m11;
  const double smax = std::sqrt(0.5 * (fro + std::sqrt(std::max(0.0, fro * fro - 4 * det * det))));
  inv_smin = smax / det;
}

void Frame::score(const IVec3& x, Cand& out) const {
  const double d[3] = {x[0] - A[0], x[1] - A[1], x[2] - A[2]};
  const double u = dot3(d, e1), w = dot3(d, e2), h = dot3(d, nn);
  const double xp = m00 * u + m01 * w, yp = m11 * w;
  const double bx = r - xp;
  const double la2 = xp * xp + yp * yp + h * h, lb2 = bx * bx + yp * yp + h * h;
  out.cos = (la2 == 0 || lb2 == 0) ? 2.0 : (-xp * bx + yp * yp + h * h) / std::sqrt(la2 * lb2);
  out.tier = (!flat && yp > 0 && std::fabs(h) < yp) ? 1u : 0u;
  out.key = out.tier ? 1.0 - kBehindWeight * (1.0 - std::min(out.cos, 1.0)) : out.cos;
}

double Frame::radius_for_cos(double c) const {
  if (zero || c >= 0.9999999) return -1.0;
  if (c < -1) c = -1;
  const double rr = std::max(0.5 * r, r * (1 + c) / (2 * std::sqrt(1 - c * c)));
  return rr * inv_smin * (1 + 1e-6) + 1e-3;
}

Cand Ranker::score_node(std::uint32_t node) const {
  Cand c;
  fr_.score(f_.pos[f_.vtx[node]], c);
  c.fid = f_.fid[node];
  c.node = node;
  return c;
}

Cand Ranker::score_point(std::uint32_t v) const {
  Cand c;
  fr_.score(pts_->pos[v], c);
  c.fid = v;
  c.node = kNone;
  return c;
}

namespace {

// Cells of 2^shift units overlapping the ball (centre c, radius r) within [0, max_code]^3: visit(key). Returns
// false (nothing visited) when the bounding box has more than max_cells cells.
template <class V>
bool for_cells_in_ball(const double* c, double r, std::int32_t max_code, int shift, std::uint64_t max_cells,
                       V&& visit) {
  std::uint32_t lo[3], hi[3];
  std::uint64_t cells = 1;
  for (int k = 0; k < 3; ++k) {
    const double l = std::max(0.0, std::floor(c[k] - r));
    const double h = std::min(static_cast<double>(max_code), std::ceil(c[k] + r));
    if (h < l) return true;  // ball outside the grid: no candidate
    lo[k] = static_cast<std::uint32_t>(l) >> shift;
    hi[k] = static_cast<std::uint32_t>(h) >> shift;
    cells *= hi[k] - lo[k] + 1;
  }
  if (cells > max_cells) return false;
  const double side = static_cast<double>(1u << shift), r2 = r * r;
  auto gap = [&](std::uint32_t i, int k) {  // distance from c[k] to cell i's extent on axis k
    const double a = i * side, b = a + side;
    return c[k] < a ? a - c[k] : (c[k] > b ? c[k] - b : 0.0);
  };
  for (std::uint32_t z = lo[2]; z <= hi[2]; ++z) {
    const double dz = gap(z, 2);
    for (std::uint32_t y = lo[1]; y <= hi[1]; ++y) {
      const double dy = gap(y, 1);
      if (dz * dz + dy * dy > r2) continue;
      for (std::uint32_t x = lo[0]; x <= hi[0]; ++x) {
        const double dx = gap(x, 0);
        if (dz * dz + dy * dy + dx * dx <= r2) visit(cell_key(x, y, z));
      }
    }
  }
  return true;
}

}  // namespace

template <class F>
void Ranker::each_in_ball(double radius, F&& f, bool& exhaustive) {
  exhaustive = brute_ || radius < 0;
  if (!exhaustive) {
    // The front grid: exhaustive when the box has many more cells than the front has nodes.
    exhaustive = !for_cells_in_ball(
        fr_.mid, radius, max_code_, f_.shift, std::min<std::uint64_t>(4096, 4ull * f_.grid_count + 64),
        [&](std::uint64_t key) { f_.for_cell(key, [&](std::uint32_t node) { f(score_node(node)); }); });
  }
  if (exhaustive) f_.for_all([&](std::uint32_t node) { f(score_node(node)); });
  if (!pts_) {
    brute_queries += exhaustive;
    return;
  }
  bool ex2 = brute_ || radius < 0;
  if (!ex2) {
    // The finest level whose bounding box of the ball has at most 512 cells (else the coarsest).
    std::size_t li = 0;
    for (; li + 1 < pts_->levels.size(); ++li) {
      const double side = static_cast<double>(1u << pts_->levels[li].shift);
      const double per_axis = std::floor(2 * radius / side) + 2;
      if (per_axis * per_axis * per_axis <= 512) break;
    }
    const PointGrid::Level& L = pts_->levels[li];
    ex2 = !for_cells_in_ball(fr_.mid, radius, max_code_, L.shift,
                             std::min<std::uint64_t>(32768, 4ull * pts_->live_count + 64), [&](std::uint64_t key) {
                               const std::uint32_t s = L.cells.find(key);
                               if (s == kNone) return;
                               for (std::uint32_t i = L.begin[s]; i < L.begin[s + 1]; ++i)
                                 if (pts_->live[L.items[i]]) f(score_point(L.items[i]));
                             });
  }
  if (ex2) {
    for (std::uint32_t v = 0; v < pts_->n; ++v)
      if (pts_->live[v]) f(score_point(v));
  }
  brute_queries += exhaustive || ex2;
}

void Ranker::gather(double c, std::vector<Cand>& out) {
  bool ex = false;
  each_in_ball(
      fr_.radius_for_cos(c),
      [&](const Cand& x) {
        ++scored;
        if (x.key <= c && x.fid != fa_ && x.fid != fb_) out.push_back(x);
      },
      ex);
}

void Ranker::gather_all(std::vector<Cand>& out) {
  bool ex = false;
  each_in_ball(
      -1.0,
      [&](const Cand& x) {
        ++scored;
        if (x.fid != fa_ && x.fid != fb_) out.push_back(x);
      },
      ex);
}

void Ranker::begin(std::uint32_t n) {
  const std::uint32_t m = f_.next[n];
  gate_ = n;
  fa_ = f_.fid[n];
  fb_ = f_.fid[m];
  fr_.init(f_.pos[f_.vtx[n]], f_.pos[f_.vtx[m]], f_.pos[f_.third[n]]);
  near_.clear();
  buf_.clear();
  const std::uint64_t before = scored;
  gather(kContextCos, buf_);
  begin_scored += scored - before;
  best_ctx_cos_ = 2.0;
  for (const Cand& x : buf_) {
    if (x.key <= kInsertCos) near_.push_back(x);
    best_ctx_cos_ = std::min(best_ctx_cos_, x.key);
  }
  std::sort(near_.begin(), near_.end(), better);
}

std::uint32_t Ranker::rank_of(const Cand& d) {
  std::uint32_t k = 0;
  if (d.key <= kInsertCos) {
    for (const Cand& x : near_) k += better(x, d);
    return k;
  }
  buf_.clear();
  gather(d.key, buf_);
  for (const Cand& x : buf_) k += better(x, d);
  return k;
}

bool Ranker::kth(std::uint32_t k, Cand& out) {
  if (k < near_.size()) {
    out = near_[k];
    return true;
  }
  for (double c : {0.8, 0.9, 0.96, 0.99, 0.998}) {
    buf_.clear();
    gather(c, buf_);
    if (buf_.size() > k) {
      std::nth_element(buf_.begin(), buf_.begin() + k, buf_.end(), better);
      out = buf_[k];
      return true;
    }
  }
  buf_.clear();
  gather_all(buf_);
  if (buf_.size() <= k) return false;
  std::nth_element(buf_.begin(), buf_.begin() + k, buf_.end(), better);
  out = buf_[k];
  return true;
}

bool Ranker::setup_specials() {
  num_specials_ = 0;
  if (near_.empty()) {
    if (!kth(0, best_)) return false;
  } else {
    best_ = near_.front();
  }
  const std::uint32_t m = f_.next[gate_];
  for (const std::uint32_t x : {f_.next[m]}) {
    if (!f_.in_grid[x] || f_.fid[x] == fa_ || f_.fid[x] == fb_ || x == best_.node) continue;
    if (num_specials_ == 1 && specials_[0] == x) continue;
    specials_[num_specials_++] = x;
  }
  return true;
}

std::uint64_t Ranker::position_of(const Cand& d) {
  const bool ok = setup_specials();
  (void)ok;  // d is a candidate, so there is one
  if (d.node == best_.node && d.fid == best_.fid) return 0;
  for (std::uint32_t i = 0; i < num_specials_; ++i)
    if (d.node == specials_[i]) return 1 + i;
  const std::uint32_t r = rank_of(d);
  std::uint32_t below = 0;  // specials before d in rule order (no rank query needed)
  for (std::uint32_t i = 0; i < num_specials_; ++i) below += better(score_node(specials_[i]), d);
  return 1 + num_specials_ + (r - 1 - below);
}

bool Ranker::at_position(std::uint64_t k, Cand& out) {
  if (!setup_specials()) return false;
  if (k == 0) {
    out = best_;
    return true;
  }
  if (k <= num_specials_) {
    out = score_node(specials_[k - 1]);
    return true;
  }
  // The (j = k - 1 - specials)-th candidate after rank 0 that is not a special: its rule rank is
  // j + 1 + (specials before it); at most two specials, so this settles in at most three lookups.
  const std::uint64_t j = k - 1 - num_specials_;
  std::uint64_t r = j + 1;
  for (int iter = 0; iter < 4; ++iter) {
    if (r > 0xFFFFFFF0u || !kth(static_cast<std::uint32_t>(r), out)) return false;
    std::uint32_t before = 0;
    bool is_special = false;
    for (std::uint32_t i = 0; i < num_specials_; ++i) {
      const Cand sp = score_node(specials_[i]);
      is_special |= sp.node == out.node && sp.fid == out.fid;
      before += better(sp, out) || (sp.node == out.node && sp.fid == out.fid);
    }
    const std::uint64_t want = j + 1 + before;
    if (want == r && !is_special) return true;
    r = want;
  }
  return false;
}

}  // namespace tessera::codec::guided
