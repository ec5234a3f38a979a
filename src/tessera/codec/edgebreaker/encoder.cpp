// Edgebreaker encoder (Rossignac, "Edgebreaker: connectivity compression for triangle meshes", IEEE TVCG 1999)
// with interleaved parallelogram geometry coding (Touma & Gotsman, "Triangle mesh compression", GI 1998).
//
// The mesh is first cut into closed oriented manifold pieces (closed_mesh.cpp). Each piece is conquered
// triangle by triangle from a seed face; the boundary of the conquered region is kept as explicit doubly linked
// loops of vertex occurrences, and each new triangle, entered through the gate edge, gets one CLERS symbol.
// Departures from the paper: S symbols carry an explicit signed offset (the shorter way round the loop to the
// third vertex) instead of being resolved by the decoder's look-ahead or Wrap&Zip; handles produce an M symbol
// (merge with a loop on the stack: stack index + offset), like the cut-border machine of Gumhold & Strasser
// (1998); after a split the traversal goes on with the smaller of the two loops. S and M offsets count only the
// loop nodes that can be a split's third vertex (three or more triangles left, from the valences), coded below
// the candidate count of the loop half they walk when both sides can count it (edgebreaker.h, OffsetCoder), and hole
// (dummy) vertices are flagged in the connectivity stream at their C, glued copies of non-manifold vertices at
// their creation (the counts open the stream; there is no meta section). That keeps the decoder a single forward
// pass with O(1) work per C/L/R/E symbol. The symbols are coded
// valence-aware, after Touma & Gotsman's valence coder (1998) and Alliez & Desbrun's "Valence-driven
// connectivity encoding for 3D meshes" (2001): each vertex's valence in its closed piece is coded when the vertex
// is created (seed vertices, C), and the remaining degrees of the gate's vertices then force L/R/E (not coded)
// or give the context of the C-vs-S/M decision; before each triangle the gate moves onto an adjacent "ear"
// (a loop vertex with one triangle left), Alliez & Desbrun's most-constrained-first rule restricted to the two
// loop neighbours of the gate, which removes most splits. Departure from both: the traversal stays Edgebreaker's
// (explicit S/M offsets), the valences only pick contexts, forced symbols and the gate, so the decoder's checks
// are the same whatever valences it reads. The valence decisions and the symbol decisions after a missed
// prediction mix several context models (logistic mixing after Mahoney's PAQ/lpaq coders, integer-only; the
// valences also through an adaptive probability map), see edgebreaker.h and format.md §6; all of them start from
// priors trained on meshes outside the dev corpus (conn_priors.cpp) instead of 1/2. The geometry is coded
// afterwards over the corner table the decoder will rebuild (prediction.cpp); the encoder derives it from its own
// traversal instead of decoding its streams.
#include <cassert>
#include <type_traits>
#include <utility>

#include "tessera/codec/edgebreaker/closed_mesh.h"
#include "tessera/codec/edgebreaker/edgebreaker.h"
#include "tessera/codec/edgebreaker/loops.h"

namespace tessera::codec::eb {

Result<EncodedStreams> encode(const Mesh& mesh, const Quantizer& quant, unsigned threads) {
  ConnModels models;
  apply_priors(models);
  return encode(mesh, quant, threads, models);
}

Result<EncodedStreams> encode(const Mesh& mesh, const Quantizer& quant, unsigned threads, ConnModels& models) {
  EncodedStreams out;
  ClosedMesh cm = build_closed_mesh(mesh);
  const std::uint32_t nv0 = static_cast<std::uint32_t>(mesh.num_vertices());
  const auto& V = cm.corner_vertex;
  const auto& T = cm.twin;
  const std::uint32_t nf = cm.num_faces();
  const std::int32_t max_code = static_cast<std::int32_t>(quant.max_code());

  std::vector<std::uint8_t> face_done(nf, 0), visited(cm.num_vertices, 0);
  std::vector<std::uint32_t> final_of(cm.num_vertices, kNone), final_of_original(nv0, kNone);
  out.final_to_input.reserve(nv0);
  std::uint32_t dummies_left = cm.num_vertices - cm.num_split;  // the decoder knows the count from the stream's start
  std::uint32_t nfinal = 0;

  entropy::RangeEncoder conn(out.connectivity);
  SymbolCoder& sym = models.sym;
  OffsetCoder& off = models.off;
  ValenceCoder& val = models.val;
  std::vector<VertexState> st(cm.num_vertices);
  for (const std::uint32_t v : V) ++st[v].valence;
  auto is_dummy = [&](std::uint32_t v) { return v >= cm.num_split; };

  // Header of the stream: the counts the decoder needs before the traversal (format.md §5). Glued copies: the
  // split vertices beyond the first copy of each input vertex.
  std::uint32_t glue_left = 0;
  {
    std::vector<std::uint8_t> seen(nv0, 0);
    for (std::uint32_t v = 0; v < cm.num_split; ++v) {
      glue_left += seen[cm.original[v]];
      seen[cm.original[v]] = 1;
    }
  }
  {
    entropy::UIntModel<32, 2> m_count;
    m_count.encode(conn, static_cast<std::uint32_t>(cm.isolated.size()));
    m_count.encode(conn, dummies_left);
    m_count.encode(conn, glue_left);
    m_count.encode(conn, static_cast<std::uint32_t>(cm.degenerate.size()));
  }
  GlueCoder& gc = models.gc;

  // A real vertex codes, while glued copies remain, whether it is one, and if so its representative's final id.
  auto visit = [&](std::uint32_t v) {
    visited[v] = 1;
    if (v >= cm.num_split) {
      --dummies_left;
      final_of[v] = kDummy;
      return;
    }
    const std::uint32_t orig = cm.original[v];
    const bool glued = final_of_original[orig] != kNone;
    if (glue_left > 0) {
      conn.encode(gc.is_glued, glued ? 1 : 0);
      if (glued) gc.rep.encode(conn, final_of_original[orig]), --glue_left;
    }
    if (glued) {
      final_of[v] = final_of_original[orig];
      return;
    }
    const std::uint32_t f = nfinal++;
    final_of[v] = f;
    final_of_original[orig] = f;
    out.final_to_input.push_back(orig);
  };

  Loops lp;
  std::vector<std::uint32_t> node_of_he(V.size(), kNone);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> stack;  // (gate node, loop id)
  // The decoder's face order: per conquered real face, the corner the decoder numbers 0 (it emits T = (b, a, x)
  // from the gate corner's twin, the seed face as it stands); dummy faces are not emitted.
  // Its corner table is linked as the faces come, like the decoder's (neighbours conquered just before are hot):
  // corner k of decoded face i is cm corner face_k0[i] rotated k times, the opposite of cm corner c is
  // prev(twin(next(c))), kNone until that face is conquered (for good next to a dummy face).
  std::vector<std::uint32_t> face_k0;
  face_k0.reserve(cm.num_real_faces);
  std::vector<std::uint32_t> dec_corner(3ull * cm.num_real_faces), opposite(3ull * cm.num_real_faces);
  auto emit_face = [&](std::uint32_t f, std::uint32_t k0) {
    if (f >= cm.num_real_faces) return;
    const std::uint32_t i = static_cast<std::uint32_t>(face_k0.size());
    face_k0.push_back(k0);
    const std::uint32_t ks[3] = {k0, next_corner(k0), prev_corner(k0)};
    for (std::uint32_t k = 0; k < 3; ++k) dec_corner[ks[k]] = 3 * i + k;
    for (std::uint32_t k = 0; k < 3; ++k) {
      const std::uint32_t o = prev_corner(T[next_corner(ks[k])]);
      const std::uint32_t fo = o / 3;
      if (fo < cm.num_real_faces && face_done[fo]) {
        opposite[3 * i + k] = dec_corner[o];
        opposite[dec_corner[o]] = 3 * i + k;
      } else {
        opposite[3 * i + k] = kNone;
      }
    }
  };
  bool valences_ok = true;
  auto code_symbol = [&](std::uint32_t s, std::uint32_t n, std::uint32_t m) {
    valences_ok &= sym.encode(
        conn, s, symbol_context(st[lp.vtx[lp.prev[n]]], st[lp.vtx[n]], st[lp.vtx[m]], st[lp.vtx[lp.next[m]]],
                                lp.size[lp.loop[n]], stack.size()));
  };
  // Every conquered triangle (a, b, x) adds to the three vertices' conquered counts.
  auto conquer = [&](std::uint32_t a, std::uint32_t b, std::uint32_t x) { ++st[a].done, ++st[b].done, ++st[x].done; };

  for (std::uint32_t f0 = 0; f0 < cm.num_real_faces; ++f0) {
    if (face_done[f0]) continue;
    const std::uint32_t c0 = 3 * f0;
    const std::uint32_t v0 = V[c0], v1 = V[c0 + 1], v2 = V[c0 + 2];
    assert(!visited[v0] && !visited[v1] && !visited[v2]);
    visit(v0);
    visit(v1);
    visit(v2);
    for (const std::uint32_t x : {v0, v1, v2}) {
      val.encode(conn, st[x].valence, is_dummy(x), ValenceCoder::seed_context());
      st[x].done = 1, st[x].occ = 1;
    }
    emit_face(f0, c0);
    face_done[f0] = 1;
    std::uint32_t L = lp.new_loop(3);
    const std::uint32_t n0 = lp.make(v0, c0, L), n1 = lp.make(v1, c0 + 1, L), n2 = lp.make(v2, c0 + 2, L);
    lp.next[n0] = n1, lp.next[n1] = n2, lp.next[n2] = n0;
    lp.prev[n0] = n2, lp.prev[n1] = n0, lp.prev[n2] = n1;
    node_of_he[c0] = n0, node_of_he[c0 + 1] = n1, node_of_he[c0 + 2] = n2;
    std::uint32_t gate = n0;
    std::uint32_t ahead[2] = {c0, c0};  // the corners prefetched at the previous step
    for (;;) {
      gate = ear_gate(gate, lp.next.data(), lp.prev.data(), [&](std::uint32_t x) { return is_ear(st[lp.vtx[x]]); });
      const std::uint32_t n = gate, m = lp.next[n], p = lp.prev[n];
      const std::uint32_t h = lp.he[n];
      const std::uint32_t t = T[h];
      const std::uint32_t tf = t / 3;
      const std::uint32_t nt = next_corner(t), cv = prev_corner(t);  // T's half-edges a->v and v->b
      const std::uint32_t v = V[cv];
      // The next triangles are mostly across T's other two edges: start loading their corners now.
      // One step later those records have arrived: load the states of their third vertices.
      for (const std::uint32_t e : ahead) __builtin_prefetch(&st[V[prev_corner(e)]], 1);
      ahead[0] = T[nt], ahead[1] = T[cv];
      for (const std::uint32_t e : ahead) {
        __builtin_prefetch(&V[e]);
        __builtin_prefetch(&T[e]);
        __builtin_prefetch(&node_of_he[e], 1);
        if (e < dec_corner.size()) __builtin_prefetch(&dec_corner[e], 1);
      }
      assert(!face_done[tf]);
      emit_face(tf, t);
      if (!visited[v]) {
        code_symbol(kC, n, m);
        const std::uint32_t a = lp.vtx[n], b = lp.vtx[m];
        if (dummies_left > 0 && !is_dummy(a) && !is_dummy(b)) conn.encode(val.hole, is_dummy(v) ? 1 : 0);
        visit(v);
        // The vertex opposite a loop node's edge in its conquered triangle.
        auto opposite_of = [&](std::uint32_t node) { return st[V[prev_corner(lp.he[node])]].valence; };
        val.encode(conn, st[v].valence, is_dummy(v),
                   ValenceCoder::context(st[lp.vtx[p]].valence, st[a].valence, st[b].valence,
                                         st[lp.vtx[lp.next[m]]].valence, opposite_of(n), opposite_of(p),
                                         opposite_of(m), is_dummy(a) || is_dummy(b)));
        conquer(a, b, v);
        st[v].occ = 1;
        const std::uint32_t w = lp.make(v, cv, L);
        lp.he[n] = nt;
        node_of_he[nt] = n;
        node_of_he[cv] = w;
        lp.next[n] = w, lp.prev[w] = n, lp.next[w] = m, lp.prev[m] = w;
        ++lp.size[L];
        face_done[tf] = 1;
        gate = w;
        continue;
      }
      const bool lc = face_done[T[nt] / 3] != 0, rc = face_done[T[cv] / 3] != 0;
      if (lc && rc) {
        code_symbol(kE, n, m);
        assert(lp.next[m] == p);
        conquer(lp.vtx[n], lp.vtx[m], lp.vtx[p]);
        --st[lp.vtx[n]].occ, --st[lp.vtx[m]].occ, --st[lp.vtx[p]].occ;
        face_done[tf] = 1;
        lp.release(n), lp.release(m), lp.release(p);
        if (stack.empty()) break;
        gate = stack.back().first;
        L = stack.back().second;
        stack.pop_back();
        continue;
      }
      if (lc) {
        code_symbol(kL, n, m);
        conquer(lp.vtx[n], lp.vtx[m], lp.vtx[p]);
        --st[lp.vtx[n]].occ;
        assert(node_of_he[T[nt]] == p);
        lp.he[p] = cv;
        node_of_he[cv] = p;
        lp.next[p] = m, lp.prev[m] = p;
        lp.release(n);
        --lp.size[L];
        face_done[tf] = 1;
        gate = p;
        continue;
      }
      if (rc) {
        code_symbol(kR, n, m);
        assert(node_of_he[T[cv]] == m);
        lp.he[n] = nt;
        node_of_he[nt] = n;
        const std::uint32_t mm = lp.next[m];
        conquer(lp.vtx[n], lp.vtx[m], lp.vtx[mm]);
        --st[lp.vtx[m]].occ;
        lp.next[n] = mm, lp.prev[mm] = n;
        lp.release(m);
        --lp.size[L];
        face_done[tf] = 1;
        gate = n;
        continue;
      }
      // S or M: find the occurrence of v whose unconquered wedge holds T by swinging around v.
      std::uint32_t c = cv;
      for (;;) {
        const std::uint32_t c2 = next_corner(T[c]);
        if (face_done[c2 / 3]) break;
        c = c2;
      }
      const std::uint32_t w = lp.next[node_of_he[T[c]]];
      assert(lp.vtx[w] == v);
      const std::uint32_t lw = lp.loop[w];
      const std::uint64_t s = lp.size[L];
      std::uint32_t newL = L;
      std::uint32_t next_gate = kNone;
      if (lw == L) {
        // Split: the shorter way round from the gate.
        const Loops::Way way = lp.split_way(n, m, w);
        const bool forward = way.forward;
        code_symbol(kS, n, m);
        // The offset counts the split candidates strictly between the gate and w (a and b already count T).
        ++st[lp.vtx[n]].done, ++st[lp.vtx[m]].done;
        std::uint32_t j = 0;
        for (std::uint32_t x = forward ? lp.next[m] : lp.prev[n]; x != w; x = forward ? lp.next[x] : lp.prev[x])
          j += split_candidate(st[lp.vtx[x]]);
        valences_ok &= split_candidate(st[v]);
        // The halves: (s - 1) / 2 nodes after b, (s - 2) / 2 before a (a tie goes forward).
        auto cand = [&](std::uint32_t x) { return split_candidate(st[lp.vtx[x]]); };
        const std::uint64_t nf = OffsetCoder::half_candidates(lp.next[m], lp.next.data(), (s - 1) / 2, cand);
        const std::uint64_t nb = OffsetCoder::half_candidates(lp.prev[n], lp.prev.data(), (s - 2) / 2, cand);
        if (nf != 0 && nb != 0) conn.encode(off.dir(s), forward ? 0 : 1);
        valences_ok &= (forward ? nf : nb) > j;  // kUnbounded included
        OffsetCoder::encode_offset(conn, off.offset(s), j, forward ? nf : nb);
        ++st[v].done;
        ++st[v].occ;
        const std::uint32_t w2 = lp.splice_apex(n, m, w, v, nt, cv, L, node_of_he.data());
        std::tie(newL, next_gate) = lp.split_loops(way, s, L, n, w2, stack);
      } else {
        // Merge with a loop waiting on the stack (a handle).
        const std::size_t j = stack_position(stack, lw);
        const std::uint32_t g = stack[j].first;
        const bool forward = lp.merge_way(g, w).forward;
        code_symbol(kM, n, m);
        OffsetCoder::encode_offset(conn, off.stack_index, static_cast<std::uint32_t>(stack.size() - 1 - j), stack.size());
        ++st[lp.vtx[n]].done, ++st[lp.vtx[m]].done;
        std::uint32_t jw = 0;
        for (std::uint32_t x = forward ? g : lp.prev[g]; x != w; x = forward ? lp.next[x] : lp.prev[x])
          jw += split_candidate(st[lp.vtx[x]]);
        valences_ok &= split_candidate(st[v]);
        const std::uint64_t s2 = lp.size[lw];
        // The halves: s2 / 2 + 1 nodes from g on, (s2 - 1) / 2 before g (a tie goes forward).
        auto cand = [&](std::uint32_t x) { return split_candidate(st[lp.vtx[x]]); };
        const std::uint64_t nf = OffsetCoder::half_candidates(g, lp.next.data(), s2 / 2 + 1, cand);
        const std::uint64_t nb = OffsetCoder::half_candidates(lp.prev[g], lp.prev.data(), (s2 - 1) / 2, cand);
        if (nf != 0 && nb != 0) conn.encode(off.dir(s2), forward ? 0 : 1);
        valences_ok &= (forward ? nf : nb) > jw;
        OffsetCoder::encode_offset(conn, off.offset(s2), jw, forward ? nf : nb);
        newL = lp.merge_loops(L, s, lw, s2, n, w);
        stack.erase(stack.begin() + static_cast<std::ptrdiff_t>(j));
        ++st[v].done;
        ++st[v].occ;
        lp.splice_apex(n, m, w, v, nt, cv, newL, node_of_he.data());
      }
      face_done[tf] = 1;
      L = newL;
      // w2: continue with T's edge v->b, unless a split left the larger loop there (then a->v, on loop A).
      gate = next_gate != kNone ? next_gate : lp.prev[m];
    }
  }
  if (!valences_ok) return make_error(ErrorCode::kInternal, "encoder: a forced symbol contradicts the mesh");

  for (const std::uint32_t orig : cm.isolated) {
    final_of_original[orig] = nfinal++;
    out.final_to_input.push_back(orig);
  }
  // Trailer: the degenerate faces (final ids). (format.md §5).
  {
    entropy::UIntModel<32, 2> m_id;
    for (const auto& d : cm.degenerate)
      for (int k = 0; k < 3; ++k) m_id.encode(conn, final_of_original[d[k]]);
  }
  conn.finish();
  entropy::trim_finished(out.connectivity);  // without the lead byte and three flush bytes (format.md §6)

  // Geometry: over the corner table the decoder will rebuild (faces in emission order, final vertex ids).
  const std::uint32_t nd = static_cast<std::uint32_t>(face_k0.size());
  Mesh dmesh;
  dmesh.reserve_faces(nd, 3ull * nd);
  for (std::uint32_t i = 0; i < nd; ++i) {
    const std::uint32_t k0 = face_k0[i];
    dmesh.add_triangle(final_of[V[k0]], final_of[V[next_corner(k0)]], final_of[V[prev_corner(k0)]]);
  }
  // The traversal's arrays are done with: free them before the geometry pass allocates its own.
  auto release = [](auto& x) { std::decay_t<decltype(x)>().swap(x); };
  release(cm.corner_vertex), release(cm.twin), release(node_of_he), release(face_k0), release(face_done);
  release(dec_corner), release(visited), release(final_of), release(st), release(lp.vtx), release(lp.next);
  release(lp.prev), release(lp.he), release(lp.loop);
  std::vector<IVec3> qf(nv0);  // quantized positions in final-id order
  for (std::uint32_t i = 0; i < nv0; ++i) {
    const Vec3f& p = mesh.position(VertexId(out.final_to_input[i]));
    for (int k = 0; k < 3; ++k) qf[i][k] = static_cast<std::int32_t>(quant.quantize(p[k], k));
  }
  out.geometry = encode_positions(dmesh, nd, opposite, qf, max_code, threads);
  entropy::trim_finished(out.geometry);  // format.md §7
  return out;
}

}  // namespace tessera::codec::eb
