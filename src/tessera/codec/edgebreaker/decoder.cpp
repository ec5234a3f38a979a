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

// The loop nodes as one record each (the six fields of a node are read together: one cache line per node
// rather than one per field array); freed nodes are chained through their next links and reused first.
struct Node {
  // final id, traversal id, links, opposite corner, traversal id of the vertex opposite the node's outgoing edge
  std::uint32_t vtx, tv, next, prev, oc, ot;
};
struct Pool {
  std::vector<Node> nodes;
  std::uint32_t free_head = kNone;
  Node& operator[](std::uint32_t i) { return nodes[i]; }
  void release(std::uint32_t n) { nodes[n].next = free_head, free_head = n; }
  std::uint32_t make(std::uint32_t v, std::uint32_t t, std::uint32_t o, std::uint32_t opp_tv) {
    if (free_head != kNone) {
      const std::uint32_t n = free_head;
      Node& x = nodes[n];
      free_head = x.next;
      x.vtx = v, x.tv = t, x.oc = o, x.ot = opp_tv;
      return n;
    }
    nodes.push_back({v, t, 0, 0, o, opp_tv});
    return static_cast<std::uint32_t>(nodes.size() - 1);
  }
  // OffsetCoder::half_candidates on the node records: the split candidates among `len` nodes from x on, along
  // the next (dir 0) or prev (dir 1) links; kUnbounded beyond kHalfCap nodes.
  template <class Cand>
  std::uint64_t half_candidates(std::uint32_t x, int dir, std::uint64_t len, Cand cand) const {
    if (len > OffsetCoder::kHalfCap) return OffsetCoder::kUnbounded;
    std::uint64_t c = 0;
    for (std::uint64_t i = 0; i < len; ++i) {
      const Node& nd = nodes[x];
      c += cand(nd) ? 1u : 0u;
      x = dir ? nd.prev : nd.next;
    }
    return c;
  }
};

}  // namespace

Result<Connectivity> decode_connectivity(std::span<const std::uint8_t> meta_bytes,
                                         std::span<const std::uint8_t> conn_bytes, const DecodeLimits& limits) {
  // The counts at the start of the connectivity stream (format.md §5; the meta section is empty).
  if (!meta_bytes.empty()) return corrupt("meta", "not empty");
  // The section omits the range coder's leading 0 byte and the flush's three trailing 0 bytes (format.md §6).
  std::vector<std::uint8_t> stream(conn_bytes.size() + 4, 0);
  std::copy(conn_bytes.begin(), conn_bytes.end(), stream.begin() + 1);
  entropy::RangeDecoder conn(stream.data(), stream.size());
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
  // Both arrays are reserved for the header's counts (bounded above) and written through pointers: appends had
  // become an out-of-line call per corner. Their sizes grow in doubling steps within the reservation (no
  // reallocation, the pointers stay valid), so a corrupt stream touches memory in proportion to the faces it
  // actually decodes. A new corner starts without an opposite (a cut or a hole) until a gluing links it.
  corners.reserve(static_cast<std::size_t>(3 * limits.num_faces));
  out.opposite.reserve(static_cast<std::size_t>(3 * real_faces));
  VertexId* const cp = corners.data();
  std::uint32_t* const opp = out.opposite.data();
  std::uint64_t filled = 0;  // faces both arrays are sized for
  auto grow = [&] {
    filled = std::min<std::uint64_t>(real_faces, std::max<std::uint64_t>(1024, 2 * filled));
    corners.resize(static_cast<std::size_t>(3 * filled));
    out.opposite.resize(static_cast<std::size_t>(3 * filled), kNone);
  };

  ConnModels models;
  apply_priors(models);
  SymbolCoder& sym = models.sym;
  OffsetCoder& off = models.off;
  ValenceCoder& val = models.val;
  GlueCoder& gc = models.gc;
  // Per traversal vertex, appended as vertices are decoded (st.size() == trav). The reservation is all of them:
  // trav_vertices = mesh_vertices + n_dummies + n_glue, checked above against the header's vertex count and the
  // dummy and glue lists already read (no reallocation: the state pointers below stay valid).
  std::vector<VertexState> st;
  st.reserve(static_cast<std::size_t>(trav_vertices));
  std::uint64_t trav = 0, faces = 0, nfinal = 0;
  std::uint64_t di = 0, gi = 0;

  // Next vertex in traversal order: its final id, kDummy, or kNone if the stream contradicts the counts.
  // `dummy`: the connectivity stream says the vertex is a hole's dummy vertex; a real vertex reads its glue flag
  // (and representative) while glued copies remain.
  auto visit = [&](bool dummy) __attribute__((always_inline)) -> std::uint32_t {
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
  // Appends triangle (a, b, c) if real; returns its first corner or kNone. A real face beyond the header's
  // count is not stored: it sets too_many, which ends the decode at the next symbol or after the traversal.
  std::uint64_t nreal = 0;
  bool too_many = false;
  auto emit = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) __attribute__((always_inline)) -> std::uint32_t {
    ++faces;
    if (a == kDummy || b == kDummy || c == kDummy) return kNone;
    if (nreal == filled) [[unlikely]] {
      if (filled == real_faces) {
        too_many = true;
        return kNone;
      }
      grow();
    }
    const std::uint32_t c0 = static_cast<std::uint32_t>(3 * nreal++);
    cp[c0] = VertexId(a), cp[c0 + 1] = VertexId(b), cp[c0 + 2] = VertexId(c);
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
  while (nreal < real_faces && !too_many) {
    if (trav + 3 > trav_vertices || faces >= max_faces) return corrupt("connectivity", "too many components");
    const std::uint32_t t0 = static_cast<std::uint32_t>(trav);
    const std::uint32_t v0 = visit(false), v1 = visit(false), v2 = visit(false);  // a seed face is a real face
    if (v0 == kNone || v1 == kNone || v2 == kNone) return bad_vertex();
    for (const std::uint32_t k : {0u, 1u, 2u})
      st.push_back({val.decode(conn, (k == 0 ? v0 : k == 1 ? v1 : v2) == kDummy, ValenceCoder::seed_context()), 1, 1});
    const std::uint32_t f0 = emit(v0, v1, v2);
    // Seed loop v0 -> v1 -> v2: the corner opposite edge v0->v1 is v2's, and so on.
    const std::uint32_t n0 = pool.make(v0, t0, corner(f0, 2), t0 + 2), n1 = pool.make(v1, t0 + 1, corner(f0, 0), t0),
                        n2 = pool.make(v2, t0 + 2, corner(f0, 1), t0 + 1);
    pool[n0].next = n1, pool[n1].next = n2, pool[n2].next = n0;
    pool[n0].prev = n2, pool[n1].prev = n0, pool[n2].prev = n1;
    std::uint32_t gate = n0;
    std::uint64_t size = 3;
    stack.clear();
    for (;;) {
      // (The last faces of a piece may be a hole's dummy faces: only exceeding the header's count is an error.)
      if (faces >= max_faces || too_many)
        return corrupt("connectivity", "more faces than the header announces");
      // ear_gate (edgebreaker.h) unrolled so that the four loop nodes around the gate are looked up once.
      std::uint32_t n = gate, m = pool[n].next, p = pool[n].prev, m2 = pool[m].next;
      VertexState *xp = &st[pool[p].tv], *xa = &st[pool[n].tv], *xb = &st[pool[m].tv], *xm2 = &st[pool[m2].tv];
      if (is_ear(*xm2)) {
        p = n, n = m, m = m2, m2 = pool[m2].next;
        xp = xa, xa = xb, xb = xm2, xm2 = &st[pool[m2].tv];
      } else if (is_ear(*xp)) {
        m2 = m, m = n, n = p, p = pool[p].prev;
        xm2 = xb, xb = xa, xa = xp, xp = &st[pool[p].tv];
      }
      gate = n;
      VertexState& sa = *xa;
      VertexState& sb = *xb;
      const std::uint32_t s = sym.decode(conn, symbol_context(*xp, sa, sb, *xm2, size, stack.size()));
      if (conn.overrun()) return truncated("connectivity");
      const std::uint32_t a = pool[n].vtx, b = pool[m].vtx;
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
              ValenceCoder::context(xp->valence, sa.valence, sb.valence, xm2->valence, st[pool[n].ot].valence,
                                    st[pool[p].ot].valence, st[pool[m].ot].valence, a == kDummy || b == kDummy);
          st.push_back({val.decode(conn, v == kDummy, ctx), 1, 1});
          const std::uint32_t t = emit(b, a, v);
          link(pool[n].oc, corner(t, 2));
          const std::uint32_t w = pool.make(v, tv, corner(t, 1), pool[n].tv);
          pool[n].oc = corner(t, 0);
          pool[n].ot = pool[m].tv;
          pool[n].next = w, pool[w].prev = n, pool[w].next = m, pool[m].prev = w;
          ++size;
          gate = w;
          break;
        }
        case kL: {
          if (size < 3) return corrupt("connectivity", "L on a loop of two");
          const std::uint32_t t = emit(b, a, pool[p].vtx);
          link(pool[n].oc, corner(t, 2));
          link(pool[p].oc, corner(t, 0));
          pool[p].oc = corner(t, 1);
          pool[p].ot = pool[n].tv;
          ++st[pool[p].tv].done;
          --sa.occ;
          pool[p].next = m, pool[m].prev = p;
          pool.release(n);
          --size;
          gate = p;
          break;
        }
        case kR: {
          if (size < 3) return corrupt("connectivity", "R on a loop of two");
          const std::uint32_t mm = pool[m].next;
          const std::uint32_t t = emit(b, a, pool[mm].vtx);
          link(pool[n].oc, corner(t, 2));
          link(pool[m].oc, corner(t, 1));
          pool[n].oc = corner(t, 0);
          pool[n].ot = pool[m].tv;
          ++st[pool[mm].tv].done;
          --sb.occ;
          pool[n].next = mm, pool[mm].prev = n;
          pool.release(m);
          --size;
          gate = n;
          break;
        }
        case kE: {
          if (size != 3) return corrupt("connectivity", "E on a loop that is not a triangle");
          const std::uint32_t t = emit(b, a, pool[p].vtx);
          link(pool[n].oc, corner(t, 2));
          link(pool[p].oc, corner(t, 0));
          link(pool[m].oc, corner(t, 1));
          VertexState& sp = st[pool[p].tv];
          ++sp.done;
          --sa.occ, --sb.occ, --sp.occ;
          pool.release(n), pool.release(m), pool.release(p);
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
            auto cand = [&](const Node& x) { return split_candidate(st[x.tv]); };
            const std::uint64_t nf = pool.half_candidates(pool[m].next, 0, (size - 1) / 2, cand);
            const std::uint64_t nb = pool.half_candidates(pool[n].prev, 1, (size - 2) / 2, cand);
            if (nf == 0 && nb == 0) return corrupt("connectivity", "split without a candidate");
            const int dir = nf == 0 ? 1 : nb == 0 ? 0 : conn.decode(off.dir(size));
            const std::uint64_t j = OffsetCoder::decode_offset(conn, off.offset(size), dir ? nb : nf);
            if (conn.overrun()) return truncated("connectivity");
            // w: the j-th split candidate (0-based) after b (before a), at most size - 2 nodes away.
            std::uint64_t k = 1, seen = 0;
            w = dir ? pool[n].prev : pool[m].next;
            for (;;) {
              if (split_candidate(st[pool[w].tv]) && seen++ == j) break;
              if (++k > size - 2) return corrupt("connectivity", "split offset outside the loop");
              w = dir ? pool[w].prev : pool[w].next;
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
            auto cand = [&](const Node& x) { return split_candidate(st[x.tv]); };
            const std::uint64_t nf = pool.half_candidates(g, 0, s2 / 2 + 1, cand);
            const std::uint64_t nb = pool.half_candidates(pool[g].prev, 1, (s2 - 1) / 2, cand);
            if (nf == 0 && nb == 0) return corrupt("connectivity", "merge without a candidate");
            const int dir = nf == 0 ? 1 : nb == 0 ? 0 : conn.decode(off.dir(s2));
            const std::uint64_t jw = OffsetCoder::decode_offset(conn, off.offset(s2), dir ? nb : nf);
            if (conn.overrun()) return truncated("connectivity");
            // w: the jw-th split candidate (0-based) from g forward (from g's predecessor backward), fewer than s2
            // nodes away.
            std::uint64_t k = dir ? 1 : 0, seen = 0;
            if (k >= s2) return corrupt("connectivity", "merge offset outside the loop");
            w = dir ? pool[g].prev : g;
            for (;;) {
              if (split_candidate(st[pool[w].tv]) && seen++ == jw) break;
              if (++k >= s2) return corrupt("connectivity", "merge offset outside the loop");
              w = dir ? pool[w].prev : pool[w].next;
            }
            stack.erase(stack.begin() + static_cast<std::ptrdiff_t>(idx));
            new_size = size + s2 + 1;
          }
          const std::uint32_t v = pool[w].vtx;
          VertexState& sv = st[pool[w].tv];
          ++sv.done, ++sv.occ;
          const std::uint32_t t = emit(b, a, v);
          link(pool[n].oc, corner(t, 2));
          const std::uint32_t w2 = pool.make(v, pool[w].tv, corner(t, 1), pool[n].tv);
          pool[n].oc = corner(t, 0);
          pool[n].ot = pool[m].tv;
          const std::uint32_t pw = pool[w].prev;
          pool[n].next = w, pool[w].prev = n, pool[pw].next = w2, pool[w2].prev = pw;
          pool[w2].next = m, pool[m].prev = w2;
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
  if (too_many) return corrupt("connectivity", "more faces than the header announces");
  if (trav != trav_vertices || di != n_dummies || gi != n_glue || nfinal != mesh_vertices)
    return corrupt("connectivity", "decoded counts differ from the stream's counts");
  out.manifold_faces = nreal;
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

Result<Mesh> decode(std::span<const std::uint8_t> meta, std::span<const std::uint8_t> conn,
                    std::span<const std::uint8_t> geom, const Quantizer& quant, const DecodeLimits& limits) {
  auto c = decode_connectivity(meta, conn, limits);
  if (!c.ok()) return c.take_error();
  const std::size_t n = static_cast<std::size_t>(c->num_vertices);
  if (n > justified(geom.size())) return corrupt("geometry", "too short for the announced vertex count");
  entropy::RangeDecoder dec(geom.data(), geom.size());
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
  // Quantizer::dequantize with its step (a division) and origin hoisted: the same double operations per value.
  const double step = quant.step();
  const double org[3] = {quant.origin[0], quant.origin[1], quant.origin[2]};
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k)
      pos[i][k] = static_cast<float>(org[k] + static_cast<double>(std::bit_cast<std::uint32_t>(pos[i][k]) & 0xFFFFFFu) * step);
  mesh.assign_triangles(std::move(c->corners));
  return mesh;
}

}  // namespace tessera::codec::eb
