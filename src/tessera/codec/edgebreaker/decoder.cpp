// Edgebreaker decoder: the single forward pass mirroring encoder.cpp (see there for the method and papers).
//
// The boundary of the decoded region is a pool of loop nodes (vertex occurrence: final and traversal id, next,
// prev, the corner opposite the node's outgoing edge); per traversal vertex the decoded valence, conquered
// triangles and loop occurrences drive the symbol contexts and the ear rule (edgebreaker.h); C/L/R/E are O(1)
// pointer updates, S/M walk the loop to the coded split candidate, at most the loop's tracked size. Gluing a new
// triangle to the loop also fills the opposite-corner table that the geometry pass (prediction.cpp) walks. Vertex
// ids are final ids from the start (dummy vertices of holes from their flag at the C, glued copies of non-manifold
// vertices from their flag at creation, each up to the count that opens the stream), so faces go straight into the output mesh's
// corner array (its face offsets are added after the geometry pass, once the opposite table is freed).
// Safety: every count is checked against what the section sizes can justify (a binary decision costs at least
// ~1/640 bit with this coder's probability bounds), every offset walk against the loop size, every id against the
// ids decoded so far; reading past a section's end is kTruncated. Any decoded valences only change contexts,
// forced symbols, the gate and which loop nodes count as split candidates, all of which the checks above cover.
#include <algorithm>
#include <bit>

#include <fmt/format.h>

#include "tessera/codec/edgebreaker/closed_mesh.h"
#include "tessera/codec/edgebreaker/edgebreaker.h"

namespace tessera::codec::eb {
namespace {

// Upper bound on the number of binary decisions a range-coded section of `bytes` bytes can yield.
std::uint64_t justified(std::size_t bytes) { return (static_cast<std::uint64_t>(bytes) + 8) * 9400; }

Error corrupt(const char* section, std::string what) {
  return make_error(ErrorCode::kCorrupt, fmt::format("{} section: {}", section, what));
}
Error truncated(const char* section) {
  return make_error(ErrorCode::kTruncated, fmt::format("{} section: stream ends early", section));
}

struct Pool {
  // final id, traversal id, links, opposite corner, traversal id of the vertex opposite the node's outgoing edge
  std::vector<std::uint32_t> vtx, tv, next, prev, oc, ot;
  std::vector<std::uint32_t> free_list;
  std::uint32_t make(std::uint32_t v, std::uint32_t t, std::uint32_t o, std::uint32_t opp_tv) {
    if (!free_list.empty()) {
      const std::uint32_t n = free_list.back();
      free_list.pop_back();
      vtx[n] = v;
      tv[n] = t;
      oc[n] = o;
      ot[n] = opp_tv;
      return n;
    }
    vtx.push_back(v);
    tv.push_back(t);
    oc.push_back(o);
    ot.push_back(opp_tv);
    next.push_back(0);
    prev.push_back(0);
    return static_cast<std::uint32_t>(vtx.size() - 1);
  }
};

}  // namespace

Result<Connectivity> decode_connectivity(std::span<const std::uint8_t> conn_bytes, const DecodeLimits& limits) {
  // The counts at the start of the connectivity stream (format.md §5).
  // The section omits the range coder's leading 0 byte and the flush's three trailing 0 bytes (format.md §6).
  entropy::RangeDecoder conn(conn_bytes.data(), conn_bytes.size(), entropy::RangeDecoder::kTrimmed);
  entropy::UIntModel<32, 2> m_count, m_id;
  const std::uint64_t conn_budget = justified(conn_bytes.size());
  const std::uint64_t n_isolated = m_count.decode(conn);
  const std::uint64_t n_dummies = m_count.decode(conn);
  const std::uint64_t n_glue = m_count.decode(conn);
  const std::uint64_t n_degenerate = m_count.decode(conn);
  if (conn.overrun()) return truncated("connectivity");
  if (n_isolated > limits.num_vertices) return corrupt("connectivity", "isolated vertex count exceeds the vertex count");
  // Every traversal vertex codes at least one decision (its valence), every degenerate face three; a C, S or M
  // codes at least two (its symbol's and a valence or an offset), a piece's seed three, and each forced L/R/E
  // removes a loop node that one of those added: no more faces than coded decisions (the budget bounds both, and
  // with it every allocation below).
  if (n_degenerate > limits.num_faces || n_degenerate > conn_budget)
    return corrupt("connectivity", "degenerate face count exceeds the stream");
  const std::uint64_t real_faces = limits.num_faces - n_degenerate;  // faces the traversal emits
  if (real_faces > conn_budget)
    return corrupt("connectivity", fmt::format("{} faces cannot come from {} bytes", real_faces, conn_bytes.size()));
  const std::uint64_t mesh_vertices = limits.num_vertices - n_isolated;
  if (n_dummies > conn_budget || n_glue > conn_budget || mesh_vertices + n_dummies + n_glue > conn_budget)
    return corrupt("connectivity", "more vertices than the stream can hold");
  const std::uint64_t trav_vertices = mesh_vertices + n_dummies + n_glue;
  // A hole's fan has one face per boundary edge of a real face, so at most 3 real_faces dummy faces.
  const std::uint64_t max_faces = 4 * real_faces;

  Connectivity out;
  out.num_vertices = limits.num_vertices;
  auto& corners = out.corners;
  corners.reserve(static_cast<std::size_t>(3 * limits.num_faces));
  out.opposite.reserve(static_cast<std::size_t>(3 * real_faces));
  auto& opp = out.opposite;

  ConnModels models;
  apply_priors(models);
  SymbolCoder& sym = models.sym;
  OffsetCoder& off = models.off;
  ValenceCoder& val = models.val;
  GlueCoder& gc = models.gc;
  // Per traversal vertex, appended as vertices are decoded (st.size() == trav). The reservation is all of them:
  // trav_vertices = mesh_vertices + n_dummies + n_glue, checked above against the header's vertex count and the
  // dummy and glue lists already read (meshes with holes no longer reallocate near the end).
  std::vector<VertexState> st;
  st.reserve(static_cast<std::size_t>(trav_vertices));
  std::uint64_t trav = 0, faces = 0, nfinal = 0;
  std::uint64_t di = 0, gi = 0;

  // Next vertex in traversal order: its final id, kDummy, or kNone if the stream contradicts the counts.
  // `dummy`: the connectivity stream says the vertex is a hole's dummy vertex; a real vertex reads its glue flag
  // (and representative) while glued copies remain.
  auto visit = [&](bool dummy) -> std::uint32_t {
    ++trav;
    if (dummy) {
      if (di >= n_dummies) return kNone;
      ++di;
      return kDummy;
    }
    if (gi < n_glue && conn.decode(gc.is_glued)) {
      ++gi;
      const std::uint32_t rep = gc.rep.decode(conn);
      return rep < nfinal ? rep : kNone;
    }
    if (nfinal >= mesh_vertices) return kNone;
    return static_cast<std::uint32_t>(nfinal++);
  };
  // Appends triangle (a, b, c) if real; returns its first corner or kNone.
  auto emit = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) -> std::uint32_t {
    ++faces;
    if (a == kDummy || b == kDummy || c == kDummy) return kNone;
    const std::uint32_t c0 = static_cast<std::uint32_t>(opp.size());
    corners.push_back(VertexId(a)), corners.push_back(VertexId(b)), corners.push_back(VertexId(c));
    opp.push_back(kNone), opp.push_back(kNone), opp.push_back(kNone);
    return c0;
  };
  auto link = [&](std::uint32_t x, std::uint32_t y) {
    if (x != kNone && y != kNone) opp[x] = y, opp[y] = x;
  };
  auto corner = [](std::uint32_t c0, std::uint32_t k) { return c0 == kNone ? kNone : c0 + k; };
  // Built only on failure: formatting it up front cost every decode a call into fmt (its code pages and the lazy
  // symbol binding showed as ~100 KB of the small meshes' decode peak).
  auto bad_vertex = [] { return corrupt("connectivity", "vertex stream disagrees with its counts"); };

  Pool pool;
  std::vector<std::pair<std::uint32_t, std::uint64_t>> stack;  // (gate node, loop size)
  // Components follow each other until the header's faces are decoded.
  while (corners.size() / 3 < real_faces) {
    if (trav + 3 > trav_vertices || faces >= max_faces) return corrupt("connectivity", "too many components");
    const std::uint32_t t0 = static_cast<std::uint32_t>(trav);
    const std::uint32_t v0 = visit(false), v1 = visit(false), v2 = visit(false);  // a seed face is a real face
    if (v0 == kNone || v1 == kNone || v2 == kNone) return bad_vertex();
    for (const std::uint32_t v : {v0, v1, v2})
      st.push_back({val.decode(conn, v == kDummy, ValenceCoder::seed_context()), 1, 1});
    const std::uint32_t f0 = emit(v0, v1, v2);
    // Seed loop v0 -> v1 -> v2: the corner opposite edge v0->v1 is v2's, and so on.
    const std::uint32_t n0 = pool.make(v0, t0, corner(f0, 2), t0 + 2), n1 = pool.make(v1, t0 + 1, corner(f0, 0), t0),
                        n2 = pool.make(v2, t0 + 2, corner(f0, 1), t0 + 1);
    pool.next[n0] = n1, pool.next[n1] = n2, pool.next[n2] = n0;
    pool.prev[n0] = n2, pool.prev[n1] = n0, pool.prev[n2] = n1;
    std::uint32_t gate = n0;
    std::uint64_t size = 3;
    stack.clear();
    for (;;) {
      // (The last faces of a piece may be a hole's dummy faces: only exceeding the header's count is an error.)
      if (faces >= max_faces || corners.size() / 3 > real_faces)
        return corrupt("connectivity", "more faces than the header announces");
      // ear_gate (edgebreaker.h) unrolled so that the four loop nodes around the gate are looked up once.
      std::uint32_t n = gate, m = pool.next[n], p = pool.prev[n], m2 = pool.next[m];
      VertexState *xp = &st[pool.tv[p]], *xa = &st[pool.tv[n]], *xb = &st[pool.tv[m]], *xm2 = &st[pool.tv[m2]];
      if (is_ear(*xm2)) {
        p = n, n = m, m = m2, m2 = pool.next[m2];
        xp = xa, xa = xb, xb = xm2, xm2 = &st[pool.tv[m2]];
      } else if (is_ear(*xp)) {
        m2 = m, m = n, n = p, p = pool.prev[p];
        xm2 = xb, xb = xa, xa = xp, xp = &st[pool.tv[p]];
      }
      gate = n;
      VertexState& sa = *xa;
      VertexState& sb = *xb;
      const std::uint32_t s = sym.decode(conn, symbol_context(*xp, sa, sb, *xm2, size, stack.size()));
      if (conn.overrun()) return truncated("connectivity");
      const std::uint32_t a = pool.vtx[n], b = pool.vtx[m];
      ++sa.done, ++sb.done;  // T = (b, a, x): the third vertex's count is added per case
      // T = (b, a, v): corner 0 = b (opposite edge a->v), 1 = a (opposite v->b), 2 = v (opposite the gate).
      switch (s) {
        case kC: {
          if (trav >= trav_vertices) return corrupt("connectivity", "more vertices than announced");
          const std::uint32_t tv = static_cast<std::uint32_t>(trav);
          const bool hole = di < n_dummies && a != kDummy && b != kDummy && conn.decode(val.hole);
          const std::uint32_t v = visit(hole);
          if (v == kNone) return bad_vertex();
          const ValenceContext ctx =
              ValenceCoder::context(xp->valence, sa.valence, sb.valence, xm2->valence, st[pool.ot[n]].valence,
                                    st[pool.ot[p]].valence, st[pool.ot[m]].valence, a == kDummy || b == kDummy);
          st.push_back({val.decode(conn, v == kDummy, ctx), 1, 1});  // sa, sb, xp, xm2 may dangle from here on
          const std::uint32_t t = emit(b, a, v);
          link(pool.oc[n], corner(t, 2));
          const std::uint32_t w = pool.make(v, tv, corner(t, 1), pool.tv[n]);
          pool.oc[n] = corner(t, 0);
          pool.ot[n] = pool.tv[m];
          pool.next[n] = w, pool.prev[w] = n, pool.next[w] = m, pool.prev[m] = w;
          ++size;
          gate = w;
          break;
        }
        case kL: {
          if (size < 3) return corrupt("connectivity", "L on a loop of two");
          const std::uint32_t t = emit(b, a, pool.vtx[p]);
          link(pool.oc[n], corner(t, 2));
          link(pool.oc[p], corner(t, 0));
          pool.oc[p] = corner(t, 1);
          pool.ot[p] = pool.tv[n];
          ++st[pool.tv[p]].done;
          --sa.occ;
          pool.next[p] = m, pool.prev[m] = p;
          pool.free_list.push_back(n);
          --size;
          gate = p;
          break;
        }
        case kR: {
          if (size < 3) return corrupt("connectivity", "R on a loop of two");
          const std::uint32_t mm = pool.next[m];
          const std::uint32_t t = emit(b, a, pool.vtx[mm]);
          link(pool.oc[n], corner(t, 2));
          link(pool.oc[m], corner(t, 1));
          pool.oc[n] = corner(t, 0);
          pool.ot[n] = pool.tv[m];
          ++st[pool.tv[mm]].done;
          --sb.occ;
          pool.next[n] = mm, pool.prev[mm] = n;
          pool.free_list.push_back(m);
          --size;
          gate = n;
          break;
        }
        case kE: {
          if (size != 3) return corrupt("connectivity", "E on a loop that is not a triangle");
          const std::uint32_t t = emit(b, a, pool.vtx[p]);
          link(pool.oc[n], corner(t, 2));
          link(pool.oc[p], corner(t, 0));
          link(pool.oc[m], corner(t, 1));
          VertexState& sp = st[pool.tv[p]];
          ++sp.done;
          --sa.occ, --sb.occ, --sp.occ;
          pool.free_list.push_back(n), pool.free_list.push_back(m), pool.free_list.push_back(p);
          size = 0;
          break;
        }
        default: {  // S or M
          std::uint32_t w;
          std::uint64_t new_size, pushed_size = 0;
          const bool split = s == kS;
          bool swap_loops = false;
          if (s == kS) {
            if (size < 3) return corrupt("connectivity", "split on a loop of two");
            // The halves' candidates (edgebreaker.h, OffsetCoder): (size - 1) / 2 nodes after b, (size - 2) / 2
            // before a.
            auto cand = [&](std::uint32_t x) { return split_candidate(st[pool.tv[x]]); };
            const std::uint64_t nf = OffsetCoder::half_candidates(pool.next[m], pool.next.data(), (size - 1) / 2, cand);
            const std::uint64_t nb = OffsetCoder::half_candidates(pool.prev[n], pool.prev.data(), (size - 2) / 2, cand);
            if (nf == 0 && nb == 0) return corrupt("connectivity", "split without a candidate");
            const int dir = nf == 0 ? 1 : nb == 0 ? 0 : conn.decode(off.dir(size));
            const std::uint64_t j = OffsetCoder::decode_offset(conn, off.offset(size), dir ? nb : nf);
            if (conn.overrun()) return truncated("connectivity");
            // w: the j-th split candidate (0-based) after b (before a), at most size - 2 nodes away.
            std::uint64_t k = 1, seen = 0;
            w = dir ? pool.prev[n] : pool.next[m];
            for (;;) {
              if (split_candidate(st[pool.tv[w]]) && seen++ == j) break;
              if (++k > size - 2) return corrupt("connectivity", "split offset outside the loop");
              w = dir ? pool.prev[w] : pool.next[w];
            }
            // After the splice: B = {w2, m .. prev(w)}, A = {n, w .. p}.
            const std::uint64_t size_b = dir ? size - k : k + 1, size_a = size + 1 - size_b;
            swap_loops = size_b > size_a;
            new_size = swap_loops ? size_a : size_b;
            pushed_size = swap_loops ? size_b : size_a;
          } else {
            if (stack.empty()) return corrupt("connectivity", "merge with a loop that does not exist");
            const std::uint64_t j = OffsetCoder::decode_offset(conn, off.stack_index, stack.size());
            if (conn.overrun()) return truncated("connectivity");
            if (j >= stack.size()) return corrupt("connectivity", "merge with a loop that does not exist");
            const std::size_t idx = stack.size() - 1 - static_cast<std::size_t>(j);
            const std::uint32_t g = stack[idx].first;
            const std::uint64_t s2 = stack[idx].second;
            // The halves: s2 / 2 + 1 nodes from g on, (s2 - 1) / 2 before g.
            auto cand = [&](std::uint32_t x) { return split_candidate(st[pool.tv[x]]); };
            const std::uint64_t nf = OffsetCoder::half_candidates(g, pool.next.data(), s2 / 2 + 1, cand);
            const std::uint64_t nb = OffsetCoder::half_candidates(pool.prev[g], pool.prev.data(), (s2 - 1) / 2, cand);
            if (nf == 0 && nb == 0) return corrupt("connectivity", "merge without a candidate");
            const int dir = nf == 0 ? 1 : nb == 0 ? 0 : conn.decode(off.dir(s2));
            const std::uint64_t jw = OffsetCoder::decode_offset(conn, off.offset(s2), dir ? nb : nf);
            if (conn.overrun()) return truncated("connectivity");
            // w: the jw-th split candidate (0-based) from g forward (from g's predecessor backward), fewer than s2
            // nodes away.
            std::uint64_t k = dir ? 1 : 0, seen = 0;
            if (k >= s2) return corrupt("connectivity", "merge offset outside the loop");
            w = dir ? pool.prev[g] : g;
            for (;;) {
              if (split_candidate(st[pool.tv[w]]) && seen++ == jw) break;
              if (++k >= s2) return corrupt("connectivity", "merge offset outside the loop");
              w = dir ? pool.prev[w] : pool.next[w];
            }
            stack.erase(stack.begin() + static_cast<std::ptrdiff_t>(idx));
            new_size = size + s2 + 1;
          }
          const std::uint32_t v = pool.vtx[w];
          VertexState& sv = st[pool.tv[w]];
          ++sv.done, ++sv.occ;
          const std::uint32_t t = emit(b, a, v);
          link(pool.oc[n], corner(t, 2));
          const std::uint32_t w2 = pool.make(v, pool.tv[w], corner(t, 1), pool.tv[n]);
          pool.oc[n] = corner(t, 0);
          pool.ot[n] = pool.tv[m];
          const std::uint32_t pw = pool.prev[w];
          pool.next[n] = w, pool.prev[w] = n, pool.next[pw] = w2, pool.prev[w2] = pw;
          pool.next[w2] = m, pool.prev[m] = w2;
          size = new_size;
          gate = w2;
          if (split) {
            stack.emplace_back(swap_loops ? w2 : n, pushed_size);
            if (swap_loops) gate = n;
          }
          break;
        }
      }
      if (s == kE) {
        if (stack.empty()) break;
        gate = stack.back().first;
        size = stack.back().second;
        stack.pop_back();
      }
    }
  }
  if (trav != trav_vertices || di != n_dummies || gi != n_glue || nfinal != mesh_vertices)
    return corrupt("connectivity", "decoded counts differ from the stream's counts");
  out.manifold_faces = corners.size() / 3;
  if (out.manifold_faces != real_faces)
    return corrupt("connectivity", fmt::format("{} faces decoded, header says {}", out.manifold_faces + n_degenerate,
                                               limits.num_faces));
  for (std::uint64_t i = 0; i < n_degenerate; ++i) {
    std::uint32_t id[3];
    for (auto& x : id) x = m_id.decode(conn);
    if (conn.overrun()) return truncated("connectivity");
    for (auto x : id)
      if (x >= limits.num_vertices) return corrupt("connectivity", "degenerate face references a missing vertex");
    for (auto x : id) corners.push_back(VertexId(x));
  }
  if (conn.overrun()) return truncated("connectivity");
  return out;
}

Result<Mesh> decode(std::span<const std::uint8_t> conn, std::span<const std::uint8_t> geom, const Quantizer& quant,
                    const DecodeLimits& limits) {
  auto c = decode_connectivity(conn, limits);
  if (!c.ok()) return c.take_error();
  const std::size_t n = static_cast<std::size_t>(c->num_vertices);
  if (n > justified(geom.size())) return corrupt("geometry", "too short for the announced vertex count");
  entropy::RangeDecoder dec(geom.data(), geom.size(), entropy::RangeDecoder::kTrimmed);  // format.md §7
  // The geometry decoder works inside the output positions (codes in the low 24 bits of each coordinate's bit
  // pattern) and they are dequantized in place: no second position array at the decoder's peak. The output's
  // face offsets (4 B/face) are built only after the opposite table (12 B/face) is freed: the peak is the corner
  // array, the opposite table and the positions (docs/bench.md, "dec peak / mesh").
  Mesh mesh;
  auto& pos = mesh.mutable_positions();
  pos.assign(n, Vec3f{0, 0, 0});
  TESSERA_TRY(decode_position_codes(c->corners, c->manifold_faces, c->opposite, static_cast<std::int32_t>(quant.max_code()),
                                    dec, pos));
  c->opposite.clear();
  c->opposite.shrink_to_fit();
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) pos[i][k] = quant.dequantize(std::bit_cast<std::uint32_t>(pos[i][k]) & 0xFFFFFFu, k);
  mesh.assign_triangles(std::move(c->corners));
  return mesh;
}

}  // namespace tessera::codec::eb
