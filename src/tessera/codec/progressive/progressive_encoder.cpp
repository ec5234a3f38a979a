// Progressive encoder: progressive meshes (Hoppe 1996) built by quadric-priced (Garland & Heckbert 1997)
// half-edge collapses, grouped into batches of independent collapses and coded coarse to fine as batches of
// vertex splits, in the manner of Pajarola & Rossignac's compressed progressive meshes (CPM, 2000): per batch a
// context-coded split bit per vertex of the current mesh, for each split the two cut edges as positions in the
// split vertex's ring (start, span), and the new vertex's position predicted from its ring.
//
// Steps: (1) quantize; (2) simplify: each pass prices every half-edge u -> v between two clean vertices (see
// ring_of) by (Q_u + Q_v)(p_v), sorts them and performs, cheapest first and below the pass's cost quantile,
// every collapse that passes the link condition (Dey et al. 1999: the two rings share exactly the two apexes),
// keeps the merged ring <= kMaxRing, flips no face normal, and touches no vertex locked by an earlier collapse
// of the pass (a collapse locks v and its new ring, so the surviving vertices of a pass are pairwise
// non-adjacent and their splits commute); (3) the remaining mesh is the base, coded with the Edgebreaker
// encoder (codec/edgebreaker) on the same quantization grid; (4) the encoder decodes the base exactly as the
// decoder will and replays the passes in reverse, coding each split against that replica, so vertex ids, rings
// and contexts are the decoder's by construction; (5) each LOD is measured against the full mesh.
// Departures from CPM: half-edge collapses (positions stay exact, no split offsets); cut edges coded as ring
// positions with adaptive models per ring size instead of CPM's fixed-length codes (the start as its rank in a
// geometric order of the candidate arcs, start_order); the split bit's context is the vertex's degree, flatness,
// ring elongation and already excluded ring vertices (split_context). Coarse LODs are coded at reduced precision (the grid of p_k <= Q bits per LOD,
// chosen from a first full-precision pass's Hausdorff distances; refinement records add the missing bits when p
// rises), after Lee, Lavoue & Dupont (2012, "Rate-distortion optimization for progressive compression of 3D mesh
// with color attributes"), whose quantization precision is adapted to each intermediate mesh; departures: the
// precision only rises (never re-coarsened), chosen by a fixed rule from the measured distance rather than an
// R-D search, and raised by explicit per-vertex refinement bits; the last LOD is exact. Between the two passes
// the base may move up (base_share: the finest first-pass LOD, or a partly undone pass, whose single-rate coding
// fits 1 % of the stream; the simplification is rerun to stop there), and one more pass without measure finds the
// batches spanning the budget shares, which are cut in two LODs (budget_shares).
// Distance veto (bound_quantile): each face carries bounds on its distance to the full mesh both ways, carried
// through the collapses as in Klein, Liebich & Strasser (1996, "Mesh reduction with error control") and
// Ciampalini et al. (1997, "Multiresolution decimation based on global error"); a pass skips the candidates whose
// bound exceeds the 0.75 quantile of its candidates' and the mesh's bound so far. Departures: per-face bounds
// instead of per-sample distances, used to defer collapses, never to stop. Measured and rejected (bench_rd cells
// won of 12, corpus bytes; docs/progressive.md "Distance veto"): quantile 0.5: 4, 238808 B; 0.9: 4; passes ordered
// by the bound instead of the quadric: 2 cells, bunny +4.0 %; the budget cut's first part by the bound instead of
// Collapse::err: the same 12 distances. The LOD table is bit-packed (append_lod_table_bits; knot1 header 85 -> 69
// B); measured and rejected in session 10 (docs/progressive.md "round 4"): bound_quantile 0.65 / 0.85 and 0.65 in
// the passes above 3 / 5 / 10 / 20 % of the vertices: 5-6 cells, each winning bunny 5 % or not and losing another;
// cost quantile 1 in passes below 60-200 vertices (knot1 bases of 15-19 vertices, LOD 0 still ends at >= 111 B of
// a 98 B budget); the base at 1-3 bits when no LOD fits (knot1: 101 B at 1 bit against 95 B).
#include <algorithm>
#include <memory>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <cstdlib>

#include <fmt/format.h>

#include "tessera/codec/container.h"
#include "tessera/codec/edgebreaker/edgebreaker.h"
#include "tessera/codec/progressive/progressive.h"
#include "tessera/codec/progressive/progressive_common.h"
#include "tessera/codec/progressive/quadric.h"
#include "tessera/codec/progressive/removal.h"
#include "tessera/entropy/bytes.h"
#include "tessera/metric/bvh.h"
#include "tessera/metric/hausdorff.h"

namespace tessera {

using codec::IVec3;
using codec::prog::kMaxRing;
using codec::prog::kNoVertex;
using codec::prog::Ring;
using codec::prog::Topo;

namespace {

// choose_base's estimate of the final stream from the first pass is within about 0.5 % (corpus).
constexpr double kBaseShareMargin = 0.995;
// Budget splits: the first part gets this share of the batch's splits per share of its record that fits below the
// budget, less the slack (its record's size, CRC and count, the header's extra entry); no split when less than
// kBudgetMinRoom of the record fits.
constexpr double kBudgetFill = 0.9;
constexpr double kBudgetSlackBytes = 8;
constexpr double kBudgetMinRoom = 0.1;
// The simplifier's distance veto takes its quantile from about this many candidates per pass.
constexpr std::size_t kBoundSamples = 4096;

struct Collapse {
  std::uint32_t u, v, ra, rb;  // u merges into v; faces (u, v, ra) and (u, rb, v) disappear
  double err = 0;              // squared distance (grid units) of u to v's fan just after the collapse
  double bound = 0;            // distance bound (grid units) of v's new fan to the full mesh, both ways
};

Vec3d pos(const Topo& m, std::uint32_t v) {
  return {static_cast<double>(m.q[v][0]), static_cast<double>(m.q[v][1]), static_cast<double>(m.q[v][2])};
}

class Simplifier {
 public:
  Simplifier(Topo& m, const ProgressiveOptions& opt) : m_(m), opt_(opt) {
    const std::size_t nv = m.q.size();
    quad_.resize(nv);
    dead_.assign(nv, 0);
    lock_.assign(nv, 0);
    mark_.assign(nv, 0);
    alive_face_.assign(m.tri.size(), 1);
    fwd_.assign(m.tri.size(), 0.0);
    rev_.assign(m.tri.size(), 0.0);
    double total_area = 0;
    std::size_t nondeg = 0;
    for (const auto& t : m.tri) {
      const Vec3d n = cross(pos(m, t[1]) - pos(m, t[0]), pos(m, t[2]) - pos(m, t[0]));
      const double a2 = norm(n);
      if (a2 > 0) total_area += 0.5 * a2, ++nondeg;
    }
    const double floor_w = nondeg ? 0.3 * total_area / static_cast<double>(nondeg) : 0.0;
    for (const auto& t : m.tri) {
      if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
      const Vec3d p0 = pos(m, t[0]);
      const Vec3d n = cross(pos(m, t[1]) - p0, pos(m, t[2]) - p0);
      const double len = norm(n);
      if (!(len > 0)) continue;
      const Vec3d nn = n * (1.0 / len);
      const double w = 0.5 * len + floor_w;
      for (int j = 0; j < 3; ++j) quad_[t[j]].add_plane(nn, -dot(nn, p0), w);
    }
    alive_vertices_ = nv;
    // slot_[3f + j]: where face f sits in vf of its corner j (first corner of that vertex), so that a face leaves
    // the list of a hub vertex (thousands of faces) in O(1) instead of a scan.
    slot_.assign(3 * m.tri.size(), 0);
    for (std::uint32_t x = 0; x < nv; ++x)
      for (std::uint32_t i = 0; i < m.vf[x].size(); ++i) slot_[corner(m.vf[x][i], x)] = i;
  }

  std::vector<std::vector<Collapse>> run() {
    std::vector<std::vector<Collapse>> batches;
    struct Cand {
      double cost;
      std::uint32_t u, v;
    };
    std::vector<Cand> cand;
    std::vector<double> bounds;
    const std::size_t nv = m_.q.size();
    for (std::uint32_t pass = 1; pass <= opt_.max_batches; ++pass) {
      cand.clear();
      Ring r;
      for (std::uint32_t u = 0; u < nv; ++u) {
        if (dead_[u] || !ring_of(m_, u, r)) continue;
        for (std::uint32_t i = 0; i < r.k; ++i) {
          const std::uint32_t v = r.v[i];
          cand.push_back({(quad_[u] + quad_[v]).eval(pos(m_, v)), u, v});
        }
      }
      if (cand.empty()) break;
      std::sort(cand.begin(), cand.end(), [](const Cand& a, const Cand& b) {
        if (a.cost != b.cost) return a.cost < b.cost;
        if (a.u != b.u) return a.u < b.u;
        return a.v < b.v;
      });
      const double q = std::clamp(opt_.cost_quantile, 0.0, 1.0);
      const double cut = cand[std::min(cand.size() - 1, static_cast<std::size_t>(q * static_cast<double>(cand.size())))].cost;
      // Distance veto (ProgressiveOptions::bound_quantile): the candidates below the cost cut whose distance bound
      // (collapse_bound) exceeds both the mesh's current bound and that quantile of theirs wait for a later,
      // coarser pass, so that the pass raises the mesh's largest error as little as its quadric order allows.
      const double bound_q = opt_.bound_quantile;
      double veto = std::numeric_limits<double>::infinity();
      if (bound_q > 0 && bound_q < 1) {
        std::size_t n_below = 0;
        while (n_below < cand.size() && cand[n_below].cost <= cut) ++n_below;
        // The quantile from at most ~kBoundSamples candidates spread evenly over the cost order; a candidate's own
        // bound is computed only when it comes up (below).
        bounds.clear();
        const std::size_t stride = std::max<std::size_t>(1, n_below / kBoundSamples);
        for (std::size_t i = 0; i < n_below; i += stride) bounds.push_back(collapse_bound(cand[i].u, cand[i].v));
        if (!bounds.empty()) {
          const auto at = std::min(bounds.size() - 1, static_cast<std::size_t>(bound_q * static_cast<double>(bounds.size())));
          std::nth_element(bounds.begin(), bounds.begin() + static_cast<std::ptrdiff_t>(at), bounds.end());
          veto = std::max(bounds[at], mesh_bound_);
        }
      }
      std::vector<Collapse> done;
      const bool capped = pass == opt_.max_batches;
      for (const Cand& c : cand) {
        if (c.cost > cut || (capped && done.size() >= last_cap_)) break;
        if (lock_[c.u] == pass || lock_[c.v] == pass || dead_[c.u] || dead_[c.v]) continue;
        if (veto < std::numeric_limits<double>::infinity() && over_bound(c.u, c.v, veto)) continue;
        Collapse col;
        if (!try_collapse(c.u, c.v, pass, col)) continue;
        done.push_back(col);
      }
      if (done.empty()) break;
      for (const Collapse& col : done) mesh_bound_ = std::max(mesh_bound_, col.bound);
      alive_vertices_ -= done.size();
      const bool small = static_cast<double>(done.size()) < opt_.min_batch_fraction * static_cast<double>(alive_vertices_);
      batches.push_back(std::move(done));
      if (small) break;
    }
    return batches;
  }

  // The last pass (number max_batches) performs at most this many collapses: its cheapest `cap`, the same as
  // without the cap, so the result lies between the meshes after the last two passes.
  void cap_last_pass(std::size_t cap) { last_cap_ = cap; }

  const std::vector<std::uint8_t>& dead() const { return dead_; }
  const std::vector<std::uint8_t>& alive_faces() const { return alive_face_; }

 private:
  bool try_collapse(std::uint32_t u, std::uint32_t v, std::uint32_t pass, Collapse& out) {
    Ring ru, rv;
    if (!ring_of(m_, u, ru) || !ring_of(m_, v, rv)) return false;
    const std::uint32_t d = ru.k + rv.k - 4;
    if (d < 3 || d > kMaxRing) return false;
    std::uint32_t i0 = ru.k;
    for (std::uint32_t i = 0; i < ru.k; ++i)
      if (ru.v[i] == v) i0 = i;
    if (i0 == ru.k) return false;
    const std::uint32_t ra = ru.v[(i0 + 1) % ru.k], rb = ru.v[(i0 + ru.k - 1) % ru.k];
    // Link condition: the rings share exactly ra and rb.
    ++stamp_;
    for (std::uint32_t i = 0; i < rv.k; ++i) mark_[rv.v[i]] = stamp_;
    std::uint32_t common = 0;
    for (std::uint32_t i = 0; i < ru.k; ++i)
      if (ru.v[i] != v && mark_[ru.v[i]] == stamp_) ++common;
    if (common != 2) return false;
    // No face of u may flip or degenerate when u moves onto v.
    const Vec3d pv = pos(m_, v);
    for (std::uint32_t i = 0; i < ru.k; ++i) {
      const auto& t = m_.tri[ru.f[i]];
      if (t[0] == v || t[1] == v || t[2] == v) continue;
      const Vec3d a = pos(m_, t[0]), b = pos(m_, t[1]), c = pos(m_, t[2]);
      const Vec3d n_old = cross(b - a, c - a);
      const Vec3d a2 = t[0] == u ? pv : a, b2 = t[1] == u ? pv : b, c2 = t[2] == u ? pv : c;
      const Vec3d n_new = cross(b2 - a2, c2 - a2);
      const double l_old = norm2(n_old), l_new = norm2(n_new);
      if (!(l_new > 1e-12 * l_old) || !(l_new > 0)) return false;
      if (dot(n_old, n_new) <= 0.0) return false;
    }
    // Distance bounds of the faces that change (before the collapse moves them).
    const double bound = collapse_bound(u, v, true);
    // Collapse.
    for (const std::uint32_t f : m_.vf[u]) {
      auto& t = m_.tri[f];
      if (t[0] == v || t[1] == v || t[2] == v) {
        alive_face_[f] = 0;
        for (int j = 0; j < 3; ++j)
          if (t[j] != u) remove_face(t[j], f);
        continue;
      }
      for (auto& x : t)
        if (x == u) x = v;
      slot_[corner(f, v)] = static_cast<std::uint32_t>(m_.vf[v].size());
      m_.vf[v].push_back(f);
    }
    m_.vf[u].clear();
    dead_[u] = 1;
    quad_[v] += quad_[u];
    lock_[u] = lock_[v] = pass;
    for (const std::uint32_t f : m_.vf[v])
      for (const std::uint32_t x : m_.tri[f]) lock_[x] = pass;
    double err = std::numeric_limits<double>::infinity();
    const Vec3d pu = pos(m_, u);
    for (const std::uint32_t f : m_.vf[v]) {
      const auto& t = m_.tri[f];
      err = std::min(err, metric::point_triangle_distance2(pu, pos(m_, t[0]), pos(m_, t[1]), pos(m_, t[2])));
    }
    out = {u, v, ra, rb, std::isfinite(err) ? err : 0.0, bound};
    return true;
  }

  // Bound on the distance, both ways, between the full mesh and v's fan after collapsing u onto v (grid units;
  // Klein, Liebich & Strasser 1996, with per-face bounds carried through the collapses as in Ciampalini et al.
  // 1997). Face f of u becomes f' (u replaced by v). A point x of f is a convex combination with weight a at u, so
  // its distance to f' is at most a |u - f'| (distance to a triangle is convex and the other two corners are
  // shared): the full mesh's points within fwd(f) of f are within fwd(f) + |u - f'| of f', and those of the two
  // vanishing faces (u, v, ra), (u, rb, v) likewise of the f' through v and ra (rb): fwd(f') = max(fwd(f), fwd of
  // the vanishing faces) + |u - f'|. The other way, a point of f' is within |v - f| of f, which is within rev(f)
  // of the full mesh: rev(f') = rev(f) + |v - f|. Faces of v without u keep theirs. With `commit` the new values
  // are stored. Returns the largest of the new values.
  double collapse_bound(std::uint32_t u, std::uint32_t v, bool commit = false) {
    const Vec3d pu = pos(m_, u), pv = pos(m_, v);
    double gone = 0;
    for (const std::uint32_t f : m_.vf[u]) {
      const auto& t = m_.tri[f];
      if (t[0] == v || t[1] == v || t[2] == v) gone = std::max(gone, fwd_[f]);
    }
    double worst = 0;
    for (const std::uint32_t f : m_.vf[u]) {
      const auto& t = m_.tri[f];
      if (t[0] == v || t[1] == v || t[2] == v) continue;
      const Vec3d a = pos(m_, t[0]), b = pos(m_, t[1]), c = pos(m_, t[2]);
      const Vec3d a2 = t[0] == u ? pv : a, b2 = t[1] == u ? pv : b, c2 = t[2] == u ? pv : c;
      const double fw = std::max(fwd_[f], gone) + std::sqrt(metric::point_triangle_distance2(pu, a2, b2, c2));
      const double rv = rev_[f] + std::sqrt(metric::point_triangle_distance2(pv, a, b, c));
      if (commit) fwd_[f] = fw, rev_[f] = rv;
      worst = std::max({worst, fw, rv});
    }
    return worst;
  }

  // collapse_bound(u, v) > limit, decided without the distances when the old bounds settle it: each new value is
  // an old one plus a distance of at most |u - v| (u lies on f, v on f').
  bool over_bound(std::uint32_t u, std::uint32_t v, double limit) {
    double gone = 0, old = 0;
    for (const std::uint32_t f : m_.vf[u]) {
      const auto& t = m_.tri[f];
      if (t[0] == v || t[1] == v || t[2] == v)
        gone = std::max(gone, fwd_[f]);
      else
        old = std::max({old, fwd_[f], rev_[f]});
    }
    old = std::max(old, gone);
    if (old > limit) return true;
    if (old + norm(pos(m_, u) - pos(m_, v)) <= limit) return false;
    return collapse_bound(u, v) > limit;
  }

  std::size_t corner(std::uint32_t f, std::uint32_t x) const {
    const auto& t = m_.tri[f];
    return 3 * static_cast<std::size_t>(f) + (t[0] == x ? 0 : t[1] == x ? 1 : 2);
  }
  // Same as remove_face_from (the last face takes f's place, so the lists keep the same order), in O(1).
  void remove_face(std::uint32_t x, std::uint32_t f) {
    auto& l = m_.vf[x];
    const std::uint32_t i = slot_[corner(f, x)];
    const std::uint32_t last = l.back();
    l[i] = last;
    l.pop_back();
    if (last != f) slot_[corner(last, x)] = i;
  }

  Topo& m_;
  const ProgressiveOptions& opt_;
  std::vector<Quadric> quad_;
  std::vector<std::uint8_t> dead_, alive_face_;
  std::vector<double> fwd_, rev_;  // per face: distance bounds full mesh -> face's region, face -> full mesh
  double mesh_bound_ = 0;          // largest bound of a performed collapse
  std::vector<std::uint32_t> lock_, mark_, slot_;
  std::uint32_t stamp_ = 0;
  std::size_t alive_vertices_ = 0;
  std::size_t last_cap_ = SIZE_MAX;
};

std::string varint(std::uint64_t v) {
  std::string s;
  entropy::ByteWriter w(s);
  w.varint(v);
  return s;
}

}  // namespace

namespace codec::prog {

Topo quantized_topo(const Mesh& mesh, const Quantizer& quant) {
  const auto nv = static_cast<std::uint32_t>(mesh.num_vertices());
  const auto nf = static_cast<std::uint32_t>(mesh.num_faces());
  Topo work;
  work.q.resize(nv);
  work.vf.resize(nv);
  for (std::uint32_t v = 0; v < nv; ++v)
    for (int c = 0; c < 3; ++c)
      work.q[v][c] = static_cast<std::int32_t>(quant.quantize(mesh.position(VertexId(v))[c], c));
  work.tri.reserve(nf);
  for (std::uint32_t f = 0; f < nf; ++f) {
    const auto t = mesh.triangle(FaceId(f));
    work.add_face(t[0].value, t[1].value, t[2].value);
  }
  return work;
}

Status LodMeter::add(const Topo& t, bool measured, int bits) {
  LodInfo l;
  l.bits = bits;
  l.vertices = static_cast<std::uint32_t>(t.q.size());
  l.faces = static_cast<std::uint32_t>(t.tri.size());
  if (measured && measure_) {
    const auto m0 = std::chrono::steady_clock::now();
    const Mesh lod = to_mesh(t, quant_);
    if (lod.num_faces() > 0) {
      metric::MeasureOptions mo;
      mo.samples = samples_;
      mo.tolerance = 0;
      mo.threads = 1;
      if (!have_tree_) {
        reference_tree_ = metric::target_bvh(reference_);
        have_tree_ = true;
      }
      auto rep = metric::measure_distance(reference_, reference_tree_, lod, mo);
      seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - m0).count();
      if (!rep.ok()) return rep.take_error();
      l.hausdorff = static_cast<float>(rep->hausdorff);
    }
  }
  lods_.push_back(l);
  return {};
}

Result<EncodedBase> encode_base(const Topo& work, std::span<const IVec3> q_in, std::span<const std::uint8_t> dead,
                                std::span<const std::uint8_t> alive_faces, const Quantizer& quant, int bits) {
  const auto nv = static_cast<std::uint32_t>(q_in.size());
  const int shift = quant.bits - bits;
  const Quantizer cq = coarse_quantizer(quant, bits);
  std::vector<std::uint32_t> base_to_in;
  std::vector<std::uint32_t> base_id(nv, kNoVertex);
  for (std::uint32_t v = 0; v < nv; ++v)
    if (!dead[v]) {
      base_id[v] = static_cast<std::uint32_t>(base_to_in.size());
      base_to_in.push_back(v);
    }
  Mesh base;
  base.reserve_vertices(base_to_in.size());
  for (const std::uint32_t v : base_to_in)
    base.add_vertex({cq.dequantize(static_cast<std::uint32_t>(q_in[v][0] >> shift), 0),
                     cq.dequantize(static_cast<std::uint32_t>(q_in[v][1] >> shift), 1),
                     cq.dequantize(static_cast<std::uint32_t>(q_in[v][2] >> shift), 2)});
  for (std::size_t f = 0; f < work.tri.size(); ++f)
    if (alive_faces[f]) {
      const auto& t = work.tri[f];
      base.add_triangle(base_id[t[0]], base_id[t[1]], base_id[t[2]]);
    }
  auto eb_streams = eb::encode(base, cq);
  if (!eb_streams.ok()) return eb_streams.take_error();
  EncodedBase out;
  out.payload = varint(eb_streams->connectivity.size()) + eb_streams->connectivity + eb_streams->geometry;
  out.conn_bytes = eb_streams->connectivity.size();
  out.geom_bytes = eb_streams->geometry.size();
  TESSERA_TRY(decode_base({reinterpret_cast<const std::uint8_t*>(out.payload.data()), out.payload.size()}, quant,
                          static_cast<std::uint32_t>(base.num_vertices()), static_cast<std::uint32_t>(base.num_faces()),
                          out.mirror, bits));
  out.dec2in.resize(out.mirror.q.size());
  out.in2dec.assign(nv, kNoVertex);
  for (std::size_t i = 0; i < out.dec2in.size(); ++i) {
    out.dec2in[i] = base_to_in[eb_streams->final_to_input[i]];
    out.in2dec[out.dec2in[i]] = static_cast<std::uint32_t>(i);
    const IVec3& t = q_in[out.dec2in[i]];
    if (out.mirror.q[i] != IVec3{cell_centre(t[0] >> shift, shift), cell_centre(t[1] >> shift, shift),
                                 cell_centre(t[2] >> shift, shift)})
      return make_error(ErrorCode::kInternal, "progressive: base mesh positions do not survive requantization");
  }
  return out;
}

// Header, LOD table and payloads: the layout parse_header reads (docs/progressive.md); shared by both methods.
Result<std::string> assemble_stream(std::uint32_t nv, std::uint32_t nf, const Quantizer& quant, float diagonal,
                                    ProgressiveMethod method, bool snap, std::vector<LodInfo>& lods,
                                    const std::vector<std::string>& payloads, std::size_t& header_end) {
  const int bits = quant.bits;
  for (std::size_t i = 0; i < lods.size(); ++i)
    if (lods[i].bits < 1 || lods[i].bits > bits || (i > 0 && lods[i].bits < lods[i - 1].bits) ||
        (i + 1 == lods.size() && lods[i].bits != bits))
      return make_error(ErrorCode::kInternal, "progressive: LOD precisions not rising to the stream's bits");
  // The table: LOD 0's precision (u8) and Hausdorff code (varint), then the bit-packed falls and rises of the
  // LODs between (append_lod_table_bits); the last LOD's code is 0 and its precision the stream's, both implied.
  std::string table;
  {
    std::vector<std::uint16_t> codes(lods.size());
    std::vector<int> precisions(lods.size());
    for (std::size_t i = 0; i < lods.size(); ++i) {
      codes[i] = hausdorff_code(lods[i].hausdorff, diagonal);
      precisions[i] = lods[i].bits;
      lods[i].hausdorff = hausdorff_from_code(codes[i], diagonal);
    }
    if (codes.back() != 0) return make_error(ErrorCode::kInternal, "progressive: the last LOD's distance is not 0");
    entropy::ByteWriter tw(table);
    tw.u8(static_cast<std::uint8_t>(precisions[0]));
    tw.varint(codes[0]);
    append_lod_table_bits(table, codes, precisions);
  }
  // The LOD records: varint S (bytes after it), the checksum of the rest, the counts (LOD 0: vertices, faces;
  // LOD k > 0: added vertices, faces implied: two per vertex), the payload.
  std::vector<std::string> records(lods.size());
  std::uint64_t body = 0;
  for (std::size_t i = 0; i < lods.size(); ++i) {
    std::string rest;
    entropy::ByteWriter rw(rest);
    if (i == 0) {
      rw.varint(lods[i].vertices);
      rw.varint(lods[i].faces);
    } else {
      if (lods[i].faces - lods[i - 1].faces != 2 * (lods[i].vertices - lods[i - 1].vertices))
        return make_error(ErrorCode::kInternal, "progressive: a batch does not add two faces per vertex");
      rw.varint(lods[i].vertices - lods[i - 1].vertices);
    }
    rest += payloads[i];
    const std::size_t cb = codec::prog::lod_crc_bytes_for_payload(rest.size());
    const std::uint32_t c = codec::prog::lod_checksum(reinterpret_cast<const std::uint8_t*>(rest.data()), rest.size(), cb);
    std::string& rec = records[i];
    entropy::ByteWriter w(rec);
    w.varint(cb + rest.size());
    if (cb == 2)
      w.u16(static_cast<std::uint16_t>(c));
    else
      w.u32(c);
    rec += rest;
    body += rec.size();
  }
  // The counts (vertices, faces, LODs) and the stream's total length T are varints before the table (T's own
  // length counts).
  const std::string counts = varint(nv) + varint(nf) + varint(lods.size());
  const std::uint64_t fixed = codec::prog::kFixedHeader + counts.size() + table.size();
  std::uint64_t total = fixed + body;
  while (fixed + varint(total).size() + body != total) total = fixed + varint(total).size() + body;
  header_end = fixed + varint(total).size();
  std::uint64_t offset = header_end;
  for (std::size_t i = 0; i < lods.size(); ++i) {
    lods[i].begin_offset = offset;
    offset += records[i].size();
    lods[i].end_offset = offset;
  }
  if (offset != total) return make_error(ErrorCode::kInternal, "progressive: stream length mismatch");
  if (offset >= 0xFFFFFFFFu) return make_error(ErrorCode::kLimit, "progressive stream exceeds 4 GiB");
  std::string out;
  out.reserve(offset);
  entropy::ByteWriter w(out);
  for (char c : {'T', 'E', 'S', 'S'}) w.u8(static_cast<std::uint8_t>(c));
  w.u8(codec::kFormatVersion);
  w.u8(static_cast<std::uint8_t>(CodecId::kProgressive));
  w.u8(snap ? 1 : 0);                        // byte 6: flags, bit 0 snap
  w.u8(static_cast<std::uint8_t>(method));  // byte 7: method
  w.u8(static_cast<std::uint8_t>(bits));
  w.f32(quant.origin.x);
  w.f32(quant.origin.y);
  w.f32(quant.origin.z);
  w.f32(quant.side);
  w.f32(diagonal);
  w.u16(0);  // CRC-16, patched below
  out += counts;
  w.varint(total);
  out += table;
  if (out.size() != header_end) return make_error(ErrorCode::kInternal, "progressive: header length mismatch");
  const std::uint16_t crc =
      codec::prog::header_crc({reinterpret_cast<const std::uint8_t*>(out.data()), out.size()}, header_end);
  for (int i = 0; i < 2; ++i)
    out[codec::prog::kHeaderCrcAt + i] = static_cast<char>(static_cast<std::uint8_t>(crc >> (8 * i)));
  for (const auto& r : records) out += r;
  return out;
}

}  // namespace codec::prog

Result<std::string> progressive_encode(const Mesh& mesh, const ProgressiveOptions& options, EncodeStats* stats,
                                       ProgressiveStats* pstats) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  TESSERA_TRY(mesh.validate());
  if (!mesh.all_triangles())
    return make_error(ErrorCode::kUnsupported, "the codec encodes triangle meshes only (triangulate first)");
  if (mesh.num_vertices() >= 0x7FFFFFF0u || mesh.num_faces() >= 0x3FFFFFFFu)
    return make_error(ErrorCode::kLimit, "mesh too large for the .tess format");
  auto resolved = codec::resolve_bits(mesh.positions(), options.bits, options.max_error);
  if (!resolved.ok()) return resolved.take_error();
  const int bits = *resolved;
  if (options.max_batches + 1 > codec::prog::kMaxLods)
    return make_error(ErrorCode::kInvalidInput, fmt::format("at most {} batches", codec::prog::kMaxLods - 1));
  const codec::Quantizer quant = codec::Quantizer::fit(mesh.positions(), bits);
  if (options.method == ProgressiveMethod::kRemoval)
    return codec::prog::removal_encode(mesh, options, bits, quant, t0, stats, pstats);  // removal_encoder.cpp
  const auto nv = static_cast<std::uint32_t>(mesh.num_vertices());
  const auto nf = static_cast<std::uint32_t>(mesh.num_faces());

  // (1) quantized working mesh
  Topo work = codec::prog::quantized_topo(mesh, quant);
  const std::vector<IVec3> q_in = work.q;
  // Reference for the LOD distances: the full mesh as the full stream decodes it.
  Mesh reference = codec::prog::to_mesh(work, quant);

  // (2) simplify (again, stopping earlier, when the first coding pass picks a finer base: choose_base below)
  ProgressiveOptions simp_options = options;
  auto simp = std::make_unique<Simplifier>(work, simp_options);
  std::vector<std::vector<Collapse>> batches = simp->run();
  const auto t1 = clock::now();
  double resimplify_seconds = 0;

  // (3) base mesh, (4) decoded back as the decoder will decode it, and the batches coded against that replica:
  // one pass at the LOD precisions `plan` (one per LOD; empty: each from the LOD's mean edge length).
  const double frac = options.coarse_step_fraction;
  std::vector<std::string> payloads;
  std::uint64_t conn_bytes = 0, geom_bytes = 0, side_sel_bytes = 0, side_cut_bytes = 0;
  std::vector<std::uint32_t> dec2in;
  std::vector<LodInfo> lods;
  double measure_seconds = 0;
  bool snap = options.snap == 1;
  int passes = 0;
  // The first pass keeps the meshes of its small LODs (exact positions, faces) for choose_base.
  struct Snapshot {
    std::vector<IVec3> q;
    std::vector<std::array<std::uint32_t, 3>> tri;
  };
  std::vector<Snapshot> snaps;
  const std::size_t snap_max_vertices = simp_options.base_share > 0 ? static_cast<std::size_t>(0.2 * nv) : 0;
  auto keep_snapshot = [&](const Topo& mirror, const std::vector<std::uint32_t>& d2i) {
    if (passes != 0 || mirror.q.size() > snap_max_vertices) return;  // LOD k is snaps[k]
    Snapshot sn;
    sn.q.reserve(mirror.q.size());
    for (std::size_t i = 0; i < mirror.q.size(); ++i) sn.q.push_back(q_in[d2i[i]]);
    sn.tri = mirror.tri;
    snaps.push_back(std::move(sn));
  };
  auto code_pass = [&](const std::vector<int>& plan, std::uint64_t samples) -> Status {
    int base_bits = bits;
    auto coded_base = codec::prog::encode_pass_base(work, q_in, simp->dead(), simp->alive_faces(), quant, plan, frac,
                                                    !batches.empty(), base_bits);
    if (!coded_base.ok()) return coded_base.take_error();
    payloads.clear();
    payloads.push_back(std::move(coded_base->payload));
    conn_bytes = coded_base->conn_bytes;
    geom_bytes = coded_base->geom_bytes;
    Topo mirror = std::move(coded_base->mirror);
    dec2in = std::move(coded_base->dec2in);
    std::vector<std::uint32_t> in2dec = std::move(coded_base->in2dec);
    codec::prog::LodMeter meter(reference, quant, static_cast<int>(samples));
    std::vector<LodInfo>& mlods = meter.lods();
    TESSERA_TRY(meter.add(mirror, !batches.empty(), base_bits));
    keep_snapshot(mirror, dec2in);
    codec::prog::Models models;
    // The same split bits and cut records coded again into two side streams (never written), only to report how
    // the connectivity bits divide between them.
    codec::prog::Models side_models;
    models.res.snap_on = side_models.res.snap_on = snap;
    auto trial = std::make_unique<codec::prog::SnapTrial>();
    trial->active = options.snap < 0 && passes == 0 && frac > 0 && samples > 0 && !batches.empty();
    std::string side_sel, side_cut, side_geom;
    entropy::RangeEncoder side_se(side_sel), side_ce(side_cut), side_ge(side_geom);
    std::uint64_t batch_bytes = 0;
    const auto max_code = static_cast<std::int32_t>(quant.max_code());
    std::vector<std::uint32_t> rec_of, excluded;
    std::uint32_t stamp = 0;
    for (std::size_t bi = batches.size(); bi-- > 0;) {
      const std::vector<Collapse>& recs = batches[bi];
      const auto n = static_cast<std::uint32_t>(mirror.q.size());
      rec_of.assign(n, kNoVertex);
      excluded.resize(n, 0);
      ++stamp;
      for (std::uint32_t j = 0; j < recs.size(); ++j) {
        const std::uint32_t dv = in2dec[recs[j].v];
        if (dv == kNoVertex || rec_of[dv] != kNoVertex)
          return make_error(ErrorCode::kInternal, "progressive: a split vertex is missing from the replica");
        rec_of[dv] = j;
      }
      std::string payload;
      entropy::RangeEncoder ce(payload);
      // This LOD's precision (the plan's, or from the mean edge of the previous LOD scaled by sqrt(vertices
      // before / after)), and the refinement of every decoded vertex when it rises.
      const int prev_bits = mlods.back().bits;
      const int lod_bits = codec::prog::batch_precision(plan, mlods.size(), bi > 0 && frac > 0, mirror, quant, q_in,
                                                        dec2in, recs.size(), frac, prev_bits);
      const int from = bits - prev_bits, to = bits - lod_bits;
      if (to < from)
        codec::prog::encode_refinement(models.refine, ce, side_models.refine, side_ge, mirror,
                                       [&](std::uint32_t v) { return q_in[dec2in[v]]; }, from, to);
      std::vector<std::uint32_t> chosen;
      Ring r, ru;
      for (std::uint32_t v = 0; v < n; ++v) {
        const bool is_split = rec_of[v] != kNoVertex;
        if (excluded[v] == stamp || !ring_of(mirror, v, r)) {
          if (is_split) return make_error(ErrorCode::kInternal, "progressive: a split vertex is not eligible");
          continue;
        }
        std::uint32_t ex = 0;
        for (std::uint32_t i = 0; i < r.k; ++i) ex += excluded[r.v[i]] == stamp ? 1u : 0u;
        const std::uint32_t sctx = codec::prog::split_context(mirror, v, r, ex);
        ce.encode(models.sel[sctx], is_split);
        side_se.encode(side_models.sel[sctx], is_split);
        if (!is_split) continue;
        chosen.push_back(v);
        for (std::uint32_t i = 0; i < r.k; ++i) excluded[r.v[i]] = stamp;
      }
      for (const std::uint32_t v : chosen) {
        const Collapse& c = recs[rec_of[v]];
        if (!ring_of(mirror, v, r)) return make_error(ErrorCode::kInternal, "progressive: split ring lost");
        std::uint32_t a = r.k, b = r.k;
        for (std::uint32_t i = 0; i < r.k; ++i) {
          if (r.v[i] == in2dec[c.ra]) a = i;
          if (r.v[i] == in2dec[c.rb]) b = i;
        }
        if (a == r.k || b == r.k || a == b) return make_error(ErrorCode::kInternal, "progressive: cut edges not in ring");
        const std::uint32_t delta = (b + r.k - a) % r.k;
        std::uint32_t order[kMaxRing];
        codec::prog::start_order(mirror, v, r, delta, order);
        std::uint32_t rank = 0;
        while (order[rank] != a) ++rank;
        models.span[r.k].encode(ce, delta);
        models.start[std::min<std::uint32_t>(delta, 11)].encode(ce, rank);
        side_models.span[r.k].encode(side_ce, delta);
        side_models.start[std::min<std::uint32_t>(delta, 11)].encode(side_ce, rank);
        const auto u = static_cast<std::uint32_t>(mirror.q.size());
        mirror.q.push_back(q_in[c.u]);
        mirror.vf.emplace_back();
        codec::prog::split(mirror, v, r, a, delta, u);
        dec2in.push_back(c.u);
        in2dec[c.u] = u;
        if (!ring_of(mirror, u, ru)) return make_error(ErrorCode::kInternal, "progressive: split vertex unclean");
        const codec::prog::RingFrame fr = codec::prog::ring_frame(mirror, ru, v, codec::prog::kSplitVertexExtraWeight);
        const int ctx = codec::prog::residual_context(mirror, ru, fr, to);
        mirror.q[u] = codec::prog::encode_ring_position(models.res, ce, fr, ctx, q_in[c.u], max_code, to);
        codec::prog::encode_ring_position(side_models.res, side_ge, fr, ctx, q_in[c.u], max_code, to);
        trial->code(fr, ctx, q_in[c.u], max_code, to);
      }
      TESSERA_TRY(codec::prog::close_batch(ce, payload, recs.size(), batch_bytes, payloads));
      TESSERA_TRY(meter.add(mirror, bi > 0, lod_bits));
      keep_snapshot(mirror, dec2in);
    }
    side_se.finish();
    side_ce.finish();
    side_ge.finish();
    codec::prog::attribute_batch_bytes(batch_bytes, static_cast<double>(side_sel.size() + side_cut.size()),
                                       static_cast<double>(side_geom.size()), conn_bytes, geom_bytes);
    if (mirror.q.size() != nv || mirror.tri.size() != nf)
      return make_error(ErrorCode::kInternal, "progressive: the replay does not end at the input's counts");
    lods = std::move(mlods);
    side_sel_bytes = side_sel.size();
    side_cut_bytes = side_cut.size();
    if (trial->active) snap = trial->snap_wins();
    ++passes;
    measure_seconds += meter.seconds();
    return {};
  };
  // Coarse precision: a first pass at full precision measures every LOD (at most 1000 samples per direction),
  // then LOD k gets the smallest precision whose half step is at most coarse_step_fraction x its distance
  // (never below LOD k-1's; the last LOD full). Without a measure (hausdorff_samples = 0) the distance is
  // estimated as kEdgeToHausdorff x the LOD's mean edge length, in the same single pass.
  // With base_share, between the two passes: choose_base picks the finest first-pass LOD K that can be the base
  // (its single-rate record and the header within base_share of the estimated stream); the simplification is run
  // again for the passes above K only, and the plan is made from LODs K.. as if K were LOD 0.
  const float diagonal = static_cast<float>(reference.bounding_box().diagonal());
  const std::uint64_t samples = options.hausdorff_samples;
  std::vector<int> plan;
  if (frac > 0 && samples > 0 && !batches.empty()) {
    TESSERA_TRY(code_pass(std::vector<int>(batches.size() + 1, quant.bits), std::min<std::uint64_t>(samples, 1000)));
    std::size_t first_lod = 0, capped_last = SIZE_MAX;
    int first_bits = 0;
    if (simp_options.base_share > 0 && snaps.size() > 1) {
      std::vector<LodInfo> l1 = lods;
      std::size_t h1 = 0;
      auto s1 = codec::prog::assemble_stream(nv, nf, quant, diagonal, ProgressiveMethod::kCollapse, snap, l1, payloads, h1);
      if (!s1.ok()) return s1.take_error();
      const auto t1_bytes = static_cast<double>(s1->size());
      // Bytes of the LOD table of `ls` (stored distances) at the precisions `pl`.
      auto table_bytes = [&](const std::vector<LodInfo>& ls, const std::vector<int>& pl) {
        std::vector<std::uint16_t> codes(ls.size());
        for (std::size_t i = 0; i < ls.size(); ++i)
          codes[i] = i + 1 == ls.size() ? 0 : codec::prog::hausdorff_code(ls[i].hausdorff, diagonal);
        std::string t = "p" + varint(codes[0]);
        codec::prog::append_lod_table_bits(t, codes, pl);
        return t.size();
      };
      // The finest LOD k >= 1 that fits at precision fixed_p (0: the rule's p_k), with its coded base (best_k = 0
      // when none fits).
      // Whether a base of `payload` bytes (v vertices, f faces) in place of LODs 0..k at precision p fits; `rest`:
      // the first-pass bytes of the records that follow it.
      auto fits = [&](std::size_t k, int p, std::size_t payload, std::size_t v, std::size_t f, double rest) {
        const std::size_t body = varint(v).size() + varint(f).size() + payload;
        const std::size_t cb = codec::prog::lod_crc_bytes_for_payload(body);
        const double record = static_cast<double>(varint(cb + body).size() + cb + body);
        // One table entry (~1 byte) per LOD left out, one byte per precision rise of the final plan.
        const std::vector<LodInfo> tail(lods.begin() + static_cast<std::ptrdiff_t>(k), lods.end());
        const std::vector<int> pl = codec::prog::precision_plan(quant, tail, frac, options.coarse_small_fraction,
                                                                options.small_lod_share, p);
        const double header = static_cast<double>(h1 - table_bytes(l1, std::vector<int>(l1.size(), quant.bits)) +
                                                  table_bytes(tail, pl));
        return header + record <= simp_options.base_share * kBaseShareMargin * (header + record + rest);
      };
      auto encode_snapshot = [&](std::size_t k, int p) {
        const Snapshot& sn = snaps[k];
        Topo t;
        t.tri = sn.tri;
        const std::vector<std::uint8_t> dead(sn.q.size(), 0), alive(sn.tri.size(), 1);
        return codec::prog::encode_base(t, sn.q, dead, alive, quant, p);
      };
      // The finest LOD k >= 1 that fits at precision fixed_p (0: the rule's p_k), with its coded base (best_k = 0
      // when none fits).
      auto fit = [&](int fixed_p, std::size_t& best_k, int& best_p) -> Result<codec::prog::EncodedBase> {
        codec::prog::EncodedBase best;
        best_k = 0;
        for (std::size_t k = 1; k < snaps.size() && k + 1 < lods.size(); ++k) {
          const int p = fixed_p > 0 ? fixed_p : codec::prog::precision_for(quant, 2 * frac * lods[k].hausdorff, 1);
          auto eb = encode_snapshot(k, p);
          if (!eb.ok()) return eb.take_error();
          if (!fits(k, p, eb->payload.size(), snaps[k].q.size(), snaps[k].tri.size(),
                    t1_bytes - static_cast<double>(l1[k].end_offset)))
            break;
          best_k = k;
          best_p = p;
          best = std::move(*eb);
        }
        return best;
      };
      // The rule's precisions, then 1..base_precision_drops bits below the precision that gives (or LOD 1's):
      // each gives the finest base that fits; the one whose decoded mesh is closest to the full mesh is taken.
      codec::prog::LodMeter probe(reference, quant, static_cast<int>(samples));
      double best_h = 0;
      int rule_p = codec::prog::precision_for(quant, 2 * frac * lods[1].hausdorff, 1);
      for (int drop = 0; drop <= options.base_precision_drops; ++drop) {
        if (drop > 0 && rule_p - drop < 1) break;
        std::size_t k = 0;
        int p = 0;
        auto eb = fit(drop == 0 ? 0 : rule_p - drop, k, p);
        if (!eb.ok()) return eb.take_error();
        if (k == 0) continue;
        TESSERA_TRY(probe.add(eb->mirror, true, p));
        const double h = probe.lods().back().hausdorff;
        if (drop == 0) rule_p = p;
        if (first_lod == 0 || h < best_h) first_lod = k, first_bits = p, best_h = h;
      }
      measure_seconds += probe.seconds();
      // Between LOD K = first_lod and K + 1 (which does not fit): the pass that leads from K + 1 to K performs
      // only its cheapest collapses, leaving its costliest `keep` vertices in the base; keep from the sizes of K
      // and K + 1 by linear interpolation, shrunk until the base fits (at most 3 tries).
      if (first_lod > 0 && first_lod + 1 < snaps.size() && first_lod + 2 < lods.size()) {
        auto eb_k = encode_snapshot(first_lod, first_bits);
        auto eb_k1 = encode_snapshot(first_lod + 1, first_bits);
        if (!eb_k.ok()) return eb_k.take_error();
        if (!eb_k1.ok()) return eb_k1.take_error();
        const std::size_t k = first_lod;
        const auto n_pass = static_cast<double>(snaps[k + 1].q.size() - snaps[k].q.size());
        const double s0 = static_cast<double>(eb_k->payload.size()), s1b = static_cast<double>(eb_k1->payload.size());
        const double rest1 = t1_bytes - static_cast<double>(l1[k + 1].end_offset);
        const double rec1 = static_cast<double>(l1[k + 1].end_offset - l1[k + 1].begin_offset);
        // Largest payload that fits, by bisection on the byte count with `fits`.
        double lo = s0, hi = s1b;
        for (int it = 0; it < 20; ++it) {
          const double mid = 0.5 * (lo + hi);
          const double t = s1b > s0 ? (mid - s0) / (s1b - s0) : 0.0;
          if (fits(k, first_bits, static_cast<std::size_t>(mid), snaps[k].q.size(), snaps[k].tri.size(),
                   rest1 + rec1 * (1 - t)))
            lo = mid;
          else
            hi = mid;
        }
        auto keep = static_cast<std::size_t>(s1b > s0 ? 0.97 * n_pass * (lo - s0) / (s1b - s0) : 0.0);
        for (int attempt = 0; attempt < 3 && keep > 0; ++attempt) {
          const std::size_t cap = static_cast<std::size_t>(n_pass) - keep;
          ProgressiveOptions o = simp_options;
          o.max_batches = static_cast<std::uint32_t>(batches.size() - k);
          Topo w = codec::prog::quantized_topo(mesh, quant);
          Simplifier sp(w, o);
          sp.cap_last_pass(cap);
          const auto r0 = clock::now();
          auto bs = sp.run();
          resimplify_seconds += std::chrono::duration<double>(clock::now() - r0).count();
          if (bs.size() != o.max_batches || bs.back().size() != cap)
            return make_error(ErrorCode::kInternal, "progressive: the capped simplification differs");
          auto eb = codec::prog::encode_base(w, q_in, sp.dead(), sp.alive_faces(), quant, first_bits);
          if (!eb.ok()) return eb.take_error();
          const double t = static_cast<double>(keep) / n_pass;
          if (fits(k, first_bits, eb->payload.size(), eb->mirror.q.size(), eb->mirror.tri.size(),
                   rest1 + rec1 * (1 - t))) {
            capped_last = cap;
            break;
          }
          keep = keep * 3 / 4;
        }
      }
    }
    if (first_lod > 0) {
      simp_options.max_batches = static_cast<std::uint32_t>(batches.size() - first_lod);
      work = codec::prog::quantized_topo(mesh, quant);
      simp = std::make_unique<Simplifier>(work, simp_options);
      simp->cap_last_pass(capped_last);
      const auto r0 = clock::now();
      batches = simp->run();
      resimplify_seconds += std::chrono::duration<double>(clock::now() - r0).count();
      if (batches.size() != simp_options.max_batches)
        return make_error(ErrorCode::kInternal, "progressive: the shorter simplification differs");
    }
    const std::vector<LodInfo> tail(lods.begin() + static_cast<std::ptrdiff_t>(first_lod), lods.end());
    plan = codec::prog::precision_plan(quant, tail, frac, options.coarse_small_fraction, options.small_lod_share,
                                        first_bits);
  }
  // LODs ending at the budgets (ProgressiveOptions::budget_shares): a pass without measure gives the offsets;
  // the batch whose record spans a budget B becomes two, its costliest collapses first (the splits of one batch
  // commute: no split vertex neighbours another's), sized so that the first ends just below B.
  bool any_budget = false;
  for (const double b : simp_options.budget_shares) any_budget = any_budget || b > 0;
  if (any_budget && !plan.empty() && batches.size() + 1 + simp_options.budget_shares.size() <= codec::prog::kMaxLods) {
    TESSERA_TRY(code_pass(plan, 0));
    std::vector<LodInfo> l2 = lods;
    std::size_t h2 = 0;
    auto s2 = codec::prog::assemble_stream(nv, nf, quant, diagonal, ProgressiveMethod::kCollapse, snap, l2, payloads, h2);
    if (!s2.ok()) return s2.take_error();
    const auto total = static_cast<double>(s2->size());
    const std::size_t nb = batches.size();
    std::vector<std::size_t> first_part(nb + 1, 0);  // per LOD k >= 1: splits of its batch decoded first, 0 = whole
    for (const double share : simp_options.budget_shares) {
      if (!(share > 0)) continue;
      const double budget = share * total;
      for (std::size_t k = 1; k < l2.size(); ++k) {
        if (!(static_cast<double>(l2[k - 1].end_offset) <= budget && budget < static_cast<double>(l2[k].end_offset)))
          continue;
        // The first part stays at LOD k-1's precision: the refinement record (about 1 byte per 8 refined bits)
        // goes with the second.
        const double refine = static_cast<double>(3 * l2[k - 1].vertices * (plan[k] - plan[k - 1])) / 8.0;
        const double record = std::max(1.0, static_cast<double>(l2[k].end_offset - l2[k].begin_offset) - refine);
        const double room = budget - static_cast<double>(l2[k - 1].end_offset) - kBudgetSlackBytes;
        const std::size_t whole = batches[nb - k].size();
        // When the whole record but its refinement fits, all splits but one go first (a LOD needs a split).
        const auto m = std::min(static_cast<std::size_t>(kBudgetFill * static_cast<double>(whole) * room / record),
                                whole - 1);
        if (room >= kBudgetMinRoom * record && m >= 1 && first_part[k] == 0) first_part[k] = m;
      }
    }
    std::vector<std::vector<Collapse>> coarse_first;  // batches in decoding order
    std::vector<int> plan2{plan[0]};
    for (std::size_t k = 1; k <= nb; ++k) {
      std::vector<Collapse>& b = batches[nb - k];
      if (const std::size_t m = first_part[k]; m > 0) {
        // The first part: the m collapses that moved a vertex farthest from the surface left (Collapse::err).
        std::vector<std::uint32_t> idx(b.size());
        std::iota(idx.begin(), idx.end(), 0u);
        std::stable_sort(idx.begin(), idx.end(), [&](std::uint32_t x, std::uint32_t y) { return b[x].err > b[y].err; });
        std::vector<std::uint8_t> first(b.size(), 0);
        for (std::size_t i = 0; i < m; ++i) first[idx[i]] = 1;
        std::vector<Collapse> a, rest;
        for (std::size_t i = 0; i < b.size(); ++i) (first[i] ? a : rest).push_back(b[i]);
        coarse_first.push_back(std::move(a));
        b = std::move(rest);
        plan2.push_back(plan[k - 1]);
      }
      coarse_first.push_back(std::move(b));
      plan2.push_back(plan[k]);
    }
    batches.assign(std::make_move_iterator(coarse_first.rbegin()), std::make_move_iterator(coarse_first.rend()));
    plan = std::move(plan2);
  }
  TESSERA_TRY(code_pass(plan, samples));

  // (5) stream
  std::size_t header_end = 0;
  auto assembled = codec::prog::assemble_stream(nv, nf, quant, diagonal, ProgressiveMethod::kCollapse, snap, lods,
                                                payloads, header_end);
  if (!assembled.ok()) return assembled.take_error();
  std::string out = std::move(*assembled);

  const auto t2 = clock::now();
  if (stats) {
    stats->vertices = nv;
    stats->faces = nf;
    stats->bits = bits;
    stats->bytes = out.size();
    stats->header_bytes = header_end;
    stats->connectivity_bits = 8 * conn_bytes;
    stats->geometry_bits = 8 * geom_bytes;
    stats->max_error = quant.max_error(mesh.positions());
    stats->decoded_to_input = dec2in;
    stats->extra.emplace_back("lods", static_cast<double>(lods.size()));
    stats->extra.emplace_back("base_vertices", static_cast<double>(lods[0].vertices));
    stats->extra.emplace_back("base_faces", static_cast<double>(lods[0].faces));
    stats->extra.emplace_back("base_bytes", static_cast<double>(payloads[0].size()));
    stats->extra.emplace_back("split_bits", static_cast<double>(8 * side_sel_bytes));
    stats->extra.emplace_back("cut_bits", static_cast<double>(8 * side_cut_bytes));
    stats->extra.emplace_back("simplify_seconds", std::chrono::duration<double>(t1 - t0).count() + resimplify_seconds);
    stats->extra.emplace_back("measure_seconds", measure_seconds);
  }
  if (pstats) {
    pstats->base_bytes = payloads[0].size();
    pstats->connectivity_bits = 8 * conn_bytes;
    pstats->geometry_bits = 8 * geom_bytes;
    pstats->base_vertices = lods[0].vertices;
    pstats->base_faces = lods[0].faces;
    pstats->batches = static_cast<std::uint32_t>(batches.size());
    // LOD k still has batches[0 .. nb-k-1] collapsed: its bound is the largest of their collapses'.
    const std::size_t nb = batches.size();
    std::vector<double> upto(nb + 1, 0.0);
    for (std::size_t j = 0; j < nb; ++j) {
      upto[j + 1] = upto[j];
      for (const Collapse& c : batches[j]) upto[j + 1] = std::max(upto[j + 1], c.bound);
    }
    pstats->lod_bounds.assign(lods.size(), 0.0);
    for (std::size_t k = 0; k < lods.size() && k <= nb; ++k) pstats->lod_bounds[k] = upto[nb - k] * quant.step();
    pstats->split_bits = 8 * side_sel_bytes;
    pstats->cut_bits = 8 * side_cut_bytes;
    pstats->simplify_seconds = std::chrono::duration<double>(t1 - t0).count() + resimplify_seconds;
    pstats->measure_seconds = measure_seconds;
    pstats->code_seconds = std::chrono::duration<double>(t2 - t1).count() - measure_seconds - resimplify_seconds;
  }
  return out;
}

}  // namespace tessera
