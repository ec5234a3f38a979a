// Progressive encoder, vertex-removal method: decimation by removal of vertices of bounded degree with
// retriangulation of the hole, in passes that each remove an independent set (Snoeyink & van Kreveld 1997's
// independent sets for TINs, on a surface), coded coarse to fine as re-insertions "split the triangle t that
// contains v, then apply the packed sequence of edge swaps that recovers the old triangulation" (De Floriani,
// Magillo & Puppo 1998, seed 000 slides 58-61).
//
// Steps: (1) quantize; (2) simplify: each pass gives every clean vertex of degree <= kRemovalMaxDegree its best
// retriangulation (a dynamic programme over the ring polygon minimising the largest distance of v's old fan to
// the new patch, among triangulations whose new edges do not exist yet in the mesh, so the topology is kept, and
// whose triangles face the ring's normal with some quality) and prices it by v's error quadric (Garland &
// Heckbert 1997, planes of the input faces; a removed vertex hands its quadric to its ring in equal shares) at
// v's projection on the new patch; the pass keeps the vertices priced below its removal_cost_quantile (0.75) and
// removes, those of degree < kRemovalPreferredDegree (6) first, then degree 6, then 7 and 8 (Alliez & Desbrun
// 2001's preference for small valences: small holes need few swap bits and leave the ring valences near 6), each
// group cheapest first, every vertex not adjacent to one removed earlier in the pass (an independent set); (3) the remaining mesh is
// the base, coded with the Edgebreaker encoder (codec/edgebreaker); (4) the encoder decodes the base as the
// decoder will and replays the passes in reverse with insert_vertex (removal.h), coding each batch against that
// replica: per coarse triangle in id order a selection bit (1 for the lowest-id triangle of each hole), per
// re-insertion a swap bit per visited star edge (1 iff the face across it belongs to the hole) and the position
// predicted from the ring (the collapse method's tangent-plane predictor); (5) each LOD is measured against the
// full mesh, and the stream is written by assemble_stream (progressive_encoder.cpp) with method byte 1.
// Departures from the paper: the hole's triangle is named by a context-coded bit per triangle instead of a
// vertex id and a triangle index (log n + log b bits); the swap sequence is coded in a canonical first-in
// first-out order as one adaptive bit per star edge instead of a swap index per step (log((b-1)!) bits), which is
// possible because the result of the swaps does not depend on their order: v ends up joined to every vertex of
// the hole.
#include <algorithm>
#include <memory>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "tessera/codec/edgebreaker/edgebreaker.h"
#include "tessera/codec/progressive/progressive.h"
#include "tessera/codec/progressive/progressive_common.h"
#include "tessera/codec/progressive/quadric.h"
#include "tessera/codec/progressive/removal.h"
#include "tessera/entropy/bytes.h"
#include "tessera/metric/hausdorff.h"

namespace tessera::codec::prog {

namespace {

constexpr std::uint32_t kB = kRemovalMaxDegree;

struct Removal {
  std::uint32_t v = 0, k = 0;
  std::array<std::uint32_t, 3> faces[kB - 2];  // the hole's new triangles (input ids), k - 2 of them
};

Vec3d pos(const Topo& m, std::uint32_t v) {
  return {static_cast<double>(m.q[v][0]), static_cast<double>(m.q[v][1]), static_cast<double>(m.q[v][2])};
}

void add_scaled(Quadric& to, const Quadric& q, double s) {
  to.a00 += s * q.a00; to.a01 += s * q.a01; to.a02 += s * q.a02;
  to.a11 += s * q.a11; to.a12 += s * q.a12; to.a22 += s * q.a22;
  to.b0 += s * q.b0; to.b1 += s * q.b1; to.b2 += s * q.b2;
  to.c += s * q.c;
}

class Remover {
 public:
  Remover(Topo& m, const ProgressiveOptions& opt) : m_(m), opt_(opt) {
    const std::size_t nv = m.q.size();
    quad_.resize(nv);
    dead_.assign(nv, 0);
    lock_.assign(nv, 0);
    alive_face_.assign(m.tri.size(), 1);
    for (const auto& t : m.tri) {
      if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
      const Vec3d p0 = pos(m, t[0]);
      const Vec3d n = cross(pos(m, t[1]) - p0, pos(m, t[2]) - p0);
      const double len = norm(n);
      if (!(len > 0)) continue;
      const Vec3d nn = n * (1.0 / len);
      for (int j = 0; j < 3; ++j) quad_[t[j]].add_plane(nn, -dot(nn, p0), 0.5 * len);
    }
    alive_ = nv;
  }

  std::vector<std::vector<Removal>> run() {
    std::vector<std::vector<Removal>> batches;
    struct Cand {
      std::uint32_t rank;  // 0: degree < kRemovalPreferredDegree, 1: equal, 2: above; lower ranks are removed first
      double cost;
      std::uint32_t v;
    };
    auto before = [](const Cand& a, const Cand& b) {
      if (a.rank != b.rank) return a.rank < b.rank;
      return a.cost != b.cost ? a.cost < b.cost : a.v < b.v;
    };
    std::vector<Cand> cand;
    const auto nv = static_cast<std::uint32_t>(m_.q.size());
    for (std::uint32_t pass = 1; pass <= opt_.max_batches; ++pass) {
      cand.clear();
      Ring r;
      for (std::uint32_t v = 0; v < nv; ++v) {
        if (dead_[v] || !ring_of(m_, v, r) || r.k > kB) continue;
        Removal tmp;
        double c = 0;
        if (triangulate(v, r, tmp, c)) cand.push_back({(r.k >= kRemovalPreferredDegree ? 1u : 0u) + (r.k > kRemovalPreferredDegree ? 1u : 0u), c, v});
      }
      if (cand.empty()) break;
      std::sort(cand.begin(), cand.end(),
                [](const Cand& a, const Cand& b) { return a.cost != b.cost ? a.cost < b.cost : a.v < b.v; });
      const double q = std::clamp(opt_.removal_cost_quantile, 0.0, 1.0);
      const double cut =
          cand[std::min(cand.size() - 1, static_cast<std::size_t>(q * static_cast<double>(cand.size())))].cost;
      cand.erase(std::find_if(cand.begin(), cand.end(), [&](const Cand& c) { return c.cost > cut; }), cand.end());
      std::stable_sort(cand.begin(), cand.end(), before);
      std::vector<Removal> done;
      for (const Cand& c : cand) {
        if (lock_[c.v] == pass) continue;  // a neighbour of a vertex removed in this pass: independence
        if (2 * (done.size() + 1) > alive_) break;  // the decoder allows a batch at most doubling the mesh
        Removal rec;
        if (!try_remove(c.v, pass, rec)) continue;
        done.push_back(rec);
      }
      if (done.empty()) break;
      alive_ -= done.size();
      const bool small = static_cast<double>(done.size()) < opt_.min_batch_fraction * static_cast<double>(alive_);
      batches.push_back(std::move(done));
      if (small) break;
    }
    return batches;
  }

  const std::vector<std::uint8_t>& dead() const { return dead_; }
  const std::vector<std::uint8_t>& alive_faces() const { return alive_face_; }

 private:
  bool edge_exists(std::uint32_t a, std::uint32_t b) const {
    if (m_.vf[b].size() < m_.vf[a].size()) std::swap(a, b);  // scan the shorter face list
    for (const std::uint32_t f : m_.vf[a])
      for (const std::uint32_t x : m_.tri[f])
        if (x == b) return true;
    return false;
  }

  // Best retriangulation of v's hole and the cost of removing v. Admissible triangles face the ring's normal
  // (cosine > 0.2) and have quality 4 sqrt(3) area / (sum of squared edges) > 0.05; admissible diagonals are
  // new edges (the mesh keeps its topology). A triangle's error is the largest distance to its plane of the
  // points of v's old fan that project into it along the ring normal (v and the midpoints of its edges), over
  // the mean ring edge length, plus 0.05 (1 - quality); a dynamic programme over the ring polygon minimises the
  // largest triangle error. The cost is v's quadric at its projection on the new patch.
  bool triangulate(std::uint32_t v, const Ring& r, Removal& out, double& cost) const {
    const std::uint32_t k = r.k;
    Vec3d p[kB];
    for (std::uint32_t i = 0; i < k; ++i) p[i] = pos(m_, r.v[i]);
    const Vec3d pv = pos(m_, v);
    Vec3d nring{0, 0, 0};
    double mean_edge = 0;
    for (std::uint32_t i = 0; i < k; ++i) {
      nring = nring + cross(p[i] - pv, p[(i + 1) % k] - pv);
      mean_edge += norm(p[(i + 1) % k] - p[i]);
    }
    mean_edge /= k;
    const double lring = norm(nring);
    if (!(lring > 0) || !(mean_edge > 0)) return false;
    const Vec3d nh = nring * (1.0 / lring);
    // Samples of the old fan: v, then the midpoints of its edges.
    Vec3d smp[kB + 1];
    smp[0] = pv;
    for (std::uint32_t i = 0; i < k; ++i) smp[i + 1] = (pv + p[i]) * 0.5;
    bool diag_ok[kB][kB];
    for (std::uint32_t i = 0; i < k; ++i)
      for (std::uint32_t j = i + 2; j < k; ++j) diag_ok[i][j] = (i == 0 && j == k - 1) || !edge_exists(r.v[i], r.v[j]);
    // Point-in-triangle along nh: the signed areas of the sub-triangles, measured about nh.
    auto inside = [&](const Vec3d& s, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
      const double u = dot(cross(b - a, s - a), nh), w = dot(cross(c - b, s - b), nh), x = dot(cross(a - c, s - c), nh);
      return u >= 0 && w >= 0 && x >= 0;
    };
    auto tri_error = [&](std::uint32_t i, std::uint32_t m, std::uint32_t j) {
      const Vec3d n = cross(p[m] - p[i], p[j] - p[i]);
      const double ln = norm(n);
      if (!(ln > 0) || dot(n, nh) <= 0.2 * ln) return 1e300;
      const double sq = norm2(p[m] - p[i]) + norm2(p[j] - p[m]) + norm2(p[i] - p[j]);
      const double quality = 2.0 * std::sqrt(3.0) * ln / sq;
      if (!(quality > 0.05)) return 1e300;
      const Vec3d nt = n * (1.0 / ln);
      double e = 0;
      for (std::uint32_t t = 0; t <= k; ++t)
        if (inside(smp[t], p[i], p[m], p[j])) e = std::max(e, std::fabs(dot(smp[t] - p[i], nt)));
      return e / mean_edge + 0.05 * (1.0 - quality);
    };
    double best[kB][kB];
    std::uint32_t arg[kB][kB];
    for (std::uint32_t len = 2; len < k; ++len)
      for (std::uint32_t i = 0; i + len < k; ++i) {
        const std::uint32_t j = i + len;
        best[i][j] = 1e300;
        arg[i][j] = kNoVertex;
        if (!diag_ok[i][j]) continue;
        for (std::uint32_t m = i + 1; m < j; ++m) {
          double s = tri_error(i, m, j);
          if (m - i >= 2) s = std::max(s, best[i][m]);
          if (j - m >= 2) s = std::max(s, best[m][j]);
          if (s < best[i][j]) best[i][j] = s, arg[i][j] = m;
        }
      }
    if (!(best[0][k - 1] < 1e299)) return false;
    std::uint32_t stack[2 * kB][2];
    std::uint32_t sp = 0, nf = 0;
    stack[sp][0] = 0, stack[sp][1] = k - 1, ++sp;
    Vec3d proj = pv - nh * dot(pv - p[0], nh);  // if v projects into no new triangle: the ring plane
    while (sp > 0) {
      --sp;
      const std::uint32_t i = stack[sp][0], j = stack[sp][1];
      const std::uint32_t m = arg[i][j];
      out.faces[nf++] = {r.v[i], r.v[m], r.v[j]};
      if (inside(pv, p[i], p[m], p[j])) {
        const Vec3d nt = cross(p[m] - p[i], p[j] - p[i]);
        proj = pv - nt * (dot(pv - p[i], nt) / norm2(nt));
      }
      if (m - i >= 2) stack[sp][0] = i, stack[sp][1] = m, ++sp;
      if (j - m >= 2) stack[sp][0] = m, stack[sp][1] = j, ++sp;
    }
    cost = quad_[v].eval(proj);
    return nf == k - 2;
  }

  bool try_remove(std::uint32_t v, std::uint32_t pass, Removal& out) {
    Ring r;
    if (dead_[v] || !ring_of(m_, v, r) || r.k > kB) return false;
    double c = 0;
    if (!triangulate(v, r, out, c)) return false;
    out.v = v;
    out.k = r.k;
    for (const std::uint32_t f : m_.vf[v]) {
      alive_face_[f] = 0;
      for (const std::uint32_t x : m_.tri[f])
        if (x != v) remove_face_from(m_.vf[x], f);
    }
    m_.vf[v].clear();
    dead_[v] = 1;
    for (std::uint32_t i = 0; i + 2 < r.k; ++i) {
      m_.add_face(out.faces[i][0], out.faces[i][1], out.faces[i][2]);
      alive_face_.push_back(1);
    }
    lock_[v] = pass;
    for (std::uint32_t i = 0; i < r.k; ++i) {
      lock_[r.v[i]] = pass;
      add_scaled(quad_[r.v[i]], quad_[v], 1.0 / r.k);
    }
    return true;
  }

  Topo& m_;
  const ProgressiveOptions& opt_;
  std::vector<Quadric> quad_;
  std::vector<std::uint8_t> dead_, alive_face_;
  std::vector<std::uint32_t> lock_;
  std::size_t alive_ = 0;
};

// The face of m with the vertices (a, b, c) in this cyclic order, or kNoVertex.
std::uint32_t find_face(const Topo& m, std::uint32_t a, std::uint32_t b, std::uint32_t c) {
  // Rotate so that a has the shortest face list (a hub vertex must not make the replay quadratic).
  if (m.vf[b].size() < m.vf[a].size() && m.vf[b].size() <= m.vf[c].size()) {
    const std::uint32_t t = a;
    a = b, b = c, c = t;
  } else if (m.vf[c].size() < m.vf[a].size()) {
    const std::uint32_t t = c;
    c = b, b = a, a = t;
  }
  for (const std::uint32_t f : m.vf[a]) {
    const auto& t = m.tri[f];
    for (int j = 0; j < 3; ++j)
      if (t[j] == a && t[(j + 1) % 3] == b && t[(j + 2) % 3] == c) return f;
  }
  return kNoVertex;
}

// log2(x!)
double log2_factorial(std::uint32_t x) {
  double s = 0;
  for (std::uint32_t i = 2; i <= x; ++i) s += std::log2(static_cast<double>(i));
  return s;
}

}  // namespace

Result<std::string> removal_encode(const Mesh& mesh, const ProgressiveOptions& options, int bits, const Quantizer& quant,
                                   std::chrono::steady_clock::time_point t0, EncodeStats* stats,
                                   ProgressiveStats* pstats) {
  using clock = std::chrono::steady_clock;
  const auto nv = static_cast<std::uint32_t>(mesh.num_vertices());
  const auto nf = static_cast<std::uint32_t>(mesh.num_faces());

  // (1) quantized working mesh
  Topo work = quantized_topo(mesh, quant);
  const std::vector<IVec3> q_in = work.q;
  Mesh reference = to_mesh(work, quant);

  // (2) simplify
  Remover rem(work, options);
  const std::vector<std::vector<Removal>> batches = rem.run();
  const auto t1 = clock::now();

  // (3) base mesh, (4) decoded back as the decoder will decode it, and the batches replayed against it: one pass
  // at the LOD precisions `plan` (empty: from the mean edge lengths), as the collapse encoder.
  const double frac = options.coarse_step_fraction;
  std::vector<std::string> payloads;
  std::uint64_t conn_bytes = 0, geom_bytes = 0, side_sel_bytes = 0, side_swap_bytes = 0, removed = 0;
  std::uint32_t max_degree = 0;
  std::vector<std::uint32_t> dec2in;
  std::vector<LodInfo> lods;
  double measure_seconds = 0;
  bool snap = options.snap == 1;
  int passes = 0;
  auto code_pass = [&](const std::vector<int>& plan, std::uint64_t samples) -> Status {
    int base_bits = bits;
    auto coded_base = encode_pass_base(work, q_in, rem.dead(), rem.alive_faces(), quant, plan, frac, !batches.empty(),
                                       base_bits);
    if (!coded_base.ok()) return coded_base.take_error();
    payloads.clear();
    payloads.push_back(std::move(coded_base->payload));
    conn_bytes = coded_base->conn_bytes;
    geom_bytes = coded_base->geom_bytes;
    Topo mirror = std::move(coded_base->mirror);
    dec2in = std::move(coded_base->dec2in);
    std::vector<std::uint32_t> in2dec = std::move(coded_base->in2dec);
    LodMeter meter(reference, quant, static_cast<int>(samples));
    std::vector<LodInfo>& mlods = meter.lods();
    TESSERA_TRY(meter.add(mirror, !batches.empty(), base_bits));
    RemovalModels models;
    // The same decisions coded again into side streams (never written), to report how the bits divide.
    RemovalModels side_models;
    models.res.snap_on = side_models.res.snap_on = snap;
    auto trial = std::make_unique<SnapTrial>();
    trial->active = options.snap < 0 && passes == 0 && frac > 0 && samples > 0 && !batches.empty();
    std::string side_sel, side_swap, side_geom;
    entropy::RangeEncoder side_se(side_sel), side_we(side_swap), side_ge(side_geom);
    std::uint64_t batch_bytes = 0;
    removed = 0;
    max_degree = 0;
    const auto max_code = static_cast<std::int32_t>(quant.max_code());
    std::vector<std::uint32_t> canon_rec, hole_rec, consumed;
    std::vector<std::uint8_t> big;
    for (std::size_t bi = batches.size(); bi-- > 0;) {
      const std::vector<Removal>& recs = batches[bi];
      std::string payload;
      entropy::RangeEncoder ce(payload);
      // This LOD's precision (the plan's, or from the previous LOD's mean edge, as the collapse encoder) and the
      // refinement of every decoded vertex when it rises.
      const int prev_bits = mlods.back().bits;
      const int lod_bits = batch_precision(plan, mlods.size(), bi > 0 && frac > 0, mirror, quant, q_in, dec2in,
                                           recs.size(), frac, prev_bits);
      const int from = bits - prev_bits, to = bits - lod_bits;
      if (to < from)
        encode_refinement(models.refine, ce, side_models.refine, side_ge, mirror,
                          [&](std::uint32_t x) { return q_in[dec2in[x]]; }, from, to);
      const auto nf0 = static_cast<std::uint32_t>(mirror.tri.size());
      canon_rec.assign(nf0, kNoVertex);
      hole_rec.assign(nf0, kNoVertex);
      consumed.assign(nf0, 0);
      big_faces(mirror, big);
      for (std::uint32_t j = 0; j < recs.size(); ++j) {
        std::uint32_t canon = kNoVertex;
        for (std::uint32_t i = 0; i + 2 < recs[j].k; ++i) {
          const auto& t = recs[j].faces[i];
          const std::uint32_t a = in2dec[t[0]], b = in2dec[t[1]], c = in2dec[t[2]];
          const std::uint32_t f = a == kNoVertex || b == kNoVertex || c == kNoVertex ? kNoVertex : find_face(mirror, a, b, c);
          if (f == kNoVertex || hole_rec[f] != kNoVertex)
            return make_error(ErrorCode::kInternal, "progressive removal: a hole triangle is missing from the replica");
          hole_rec[f] = j;
          canon = std::min(canon, f);
        }
        canon_rec[canon] = j;
      }
      Ring ru;
      std::uint32_t inserted = 0;
      for (std::uint32_t f = 0; f < nf0; ++f) {
        if (consumed[f] == 1) continue;
        const auto& t = mirror.tri[f];
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
        const std::uint32_t sctx = select_context(mirror, f, consumed, 1, big);
        const std::uint32_t j = canon_rec[f];
        ce.encode(models.select[sctx], j != kNoVertex);
        side_se.encode(side_models.select[sctx], j != kNoVertex);
        if (j == kNoVertex) continue;
        const Removal& rec = recs[j];
        const auto v = static_cast<std::uint32_t>(mirror.q.size());
        mirror.q.push_back(q_in[rec.v]);
        mirror.vf.emplace_back();
        const bool ok = insert_vertex(mirror, f, v, consumed, 1, big, [&](std::uint32_t deg, std::uint32_t pc, std::uint32_t shape, std::uint32_t g) {
          const bool b = g < nf0 && hole_rec[g] == j;
          ce.encode(models.swap[deg][pc][shape], b);
          side_we.encode(side_models.swap[deg][pc][shape], b);
          return b;
        });
        if (!ok || !ring_of(mirror, v, ru) || ru.k != rec.k)
          return make_error(ErrorCode::kInternal, "progressive removal: the swaps do not recover the hole");
        max_degree = std::max(max_degree, ru.k);
        dec2in.push_back(rec.v);
        in2dec[rec.v] = v;
        const RingFrame fr = ring_frame(mirror, ru);
        const int ctx = residual_context(mirror, ru, fr, to);
        mirror.q[v] = encode_ring_position(models.res, ce, fr, ctx, q_in[rec.v], max_code, to);
        encode_ring_position(side_models.res, side_ge, fr, ctx, q_in[rec.v], max_code, to);
        trial->code(fr, ctx, q_in[rec.v], max_code, to);
        ++inserted;
      }
      if (inserted != recs.size())
        return make_error(ErrorCode::kInternal, "progressive removal: a hole was not selected");
      TESSERA_TRY(close_batch(ce, payload, recs.size(), batch_bytes, payloads));
      removed += recs.size();
      TESSERA_TRY(meter.add(mirror, bi > 0, lod_bits));
    }
    side_se.finish();
    side_we.finish();
    side_ge.finish();
    attribute_batch_bytes(batch_bytes, static_cast<double>(side_sel.size() + side_swap.size()),
                          static_cast<double>(side_geom.size()), conn_bytes, geom_bytes);
    if (mirror.q.size() != nv || mirror.tri.size() != nf)
      return make_error(ErrorCode::kInternal, "progressive removal: the replay does not end at the input's counts");
    lods = std::move(mlods);
    side_sel_bytes = side_sel.size();
    side_swap_bytes = side_swap.size();
    if (trial->active) snap = trial->snap_wins();
    ++passes;
    measure_seconds += meter.seconds();
    return {};
  };
  TESSERA_TRY(code_with_precision_plan(code_pass, lods, quant, options, options.hausdorff_samples, batches.size()));

  // (5) stream
  std::size_t header_end = 0;
  auto out = assemble_stream(nv, nf, quant, static_cast<float>(reference.bounding_box().diagonal()),
                             ProgressiveMethod::kRemoval, snap, lods, payloads, header_end);
  if (!out.ok()) return out.take_error();

  // The seed's cost of the same refinements (slide 61): n (log n + log b + log((b-1)!) - 1) bits for n removed
  // vertices, b = the degree bound; and Hoppe's vertex splits (slide 57): n (log n + log(b (b - 1))).
  const double n = static_cast<double>(removed);
  const double logn = nv > 1 ? std::log2(static_cast<double>(nv)) : 0.0;
  const double seed_bits = n * (logn + std::log2(static_cast<double>(kB)) + log2_factorial(kB - 1) - 1.0);
  const auto t2 = clock::now();
  if (stats) {
    stats->vertices = nv;
    stats->faces = nf;
    stats->bits = bits;
    stats->bytes = out->size();
    stats->header_bytes = header_end;
    stats->connectivity_bits = 8 * conn_bytes;
    stats->geometry_bits = 8 * geom_bytes;
    stats->max_error = quant.max_error(mesh.positions());
    stats->decoded_to_input = dec2in;
    stats->extra.emplace_back("lods", static_cast<double>(lods.size()));
    stats->extra.emplace_back("base_vertices", static_cast<double>(lods[0].vertices));
    stats->extra.emplace_back("base_faces", static_cast<double>(lods[0].faces));
    stats->extra.emplace_back("base_bytes", static_cast<double>(payloads[0].size()));
    stats->extra.emplace_back("removed_vertices", n);
    stats->extra.emplace_back("max_removed_degree", static_cast<double>(max_degree));
    stats->extra.emplace_back("select_bits", static_cast<double>(8 * side_sel_bytes));
    stats->extra.emplace_back("swap_bits", static_cast<double>(8 * side_swap_bytes));
    stats->extra.emplace_back("seed_formula_bits", seed_bits);
    stats->extra.emplace_back("simplify_seconds", std::chrono::duration<double>(t1 - t0).count());
    stats->extra.emplace_back("measure_seconds", measure_seconds);
  }
  if (pstats) {
    pstats->base_bytes = payloads[0].size();
    pstats->connectivity_bits = 8 * conn_bytes;
    pstats->geometry_bits = 8 * geom_bytes;
    pstats->base_vertices = lods[0].vertices;
    pstats->base_faces = lods[0].faces;
    pstats->batches = static_cast<std::uint32_t>(batches.size());
    pstats->split_bits = 8 * side_sel_bytes;
    pstats->cut_bits = 8 * side_swap_bytes;
    pstats->simplify_seconds = std::chrono::duration<double>(t1 - t0).count();
    pstats->measure_seconds = measure_seconds;
    pstats->code_seconds = std::chrono::duration<double>(t2 - t1).count() - measure_seconds;
  }
  return std::move(*out);
}

}  // namespace tessera::codec::prog
