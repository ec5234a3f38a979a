// Fast codec encoder: Edgebreaker (Rossignac, "Edgebreaker: connectivity compression for triangle meshes", IEEE
// TVCG 1999) over the closed manifold pieces of the mesh (codec/edgebreaker/closed_mesh.h), each symbol one rANS
// symbol in the context of the previous one.
//
// The traversal is the default encoder's (codec/edgebreaker/encoder.cpp: explicit doubly linked boundary loops, S
// with the shorter signed offset to its third vertex, M = merge with a stacked loop for handles, after Gumhold &
// Strasser's cut-border machine 1998, the smaller loop first after a split), without its valence coding and ear
// gate: the gate after C is the new vertex's edge to b, after L the predecessor's, after R the gate's own.
// Offsets count every loop node. Hole (dummy) vertices are flagged at their C, glued copies of non-manifold
// vertices at their creation with their representative's final id (raw), the degenerate faces' ids come last.
// The geometry pass (fast_geometry.cpp) runs over the corner table the decoder will build: the encoder gets it by
// decoding its own connectivity stream, so both sides see the same faces, corners and vertex order by construction.
#include <cassert>

#include "tessera/codec/edgebreaker/closed_mesh.h"
#include "tessera/codec/edgebreaker/loops.h"
#include "tessera/codec/fast/fast_common.h"
#include "tessera/entropy/bytes.h"

namespace tessera::codec::fast {

using eb::Loops;
using eb::next_corner;
using eb::prev_corner;

Result<Encoded> encode(const Mesh& mesh, const Quantizer& quant) {
  Encoded out;
  eb::ClosedMesh cm = eb::build_closed_mesh(mesh);
  const std::uint32_t nv0 = static_cast<std::uint32_t>(mesh.num_vertices());
  const auto& V = cm.corner_vertex;
  const auto& T = cm.twin;
  const std::uint32_t nf = cm.num_faces();

  std::vector<std::uint8_t> face_done(nf, 0), visited(cm.num_vertices, 0);
  std::vector<std::uint32_t> final_of_original(nv0, kNone);
  out.final_to_input.reserve(nv0);
  std::uint32_t dummies_left = cm.num_vertices - cm.num_split;
  std::uint32_t nfinal = 0;
  auto is_dummy = [&](std::uint32_t v) { return v >= cm.num_split; };

  std::uint32_t glue_left = 0;
  {
    std::vector<std::uint8_t> seen(nv0, 0);
    for (std::uint32_t v = 0; v < cm.num_split; ++v) {
      glue_left += seen[cm.original[v]];
      seen[cm.original[v]] = 1;
    }
  }
  std::string prefix;
  {
    entropy::ByteWriter bw(prefix);
    bw.varint(cm.isolated.size());
    bw.varint(dummies_left);
    bw.varint(glue_left);
    bw.varint(cm.degenerate.size());
  }
  ConnModels models;
  entropy::RansEncoder<> enc;
  std::string raw_bytes;
  entropy::BitWriter raw(raw_bytes);

  // Final id per closed-mesh vertex (kDummy for holes' dummies), and the faces conquered at each final id, as
  // the decoder counts them for its symbol contexts.
  std::vector<std::uint32_t> final_of(cm.num_vertices, kDummy);
  std::vector<std::uint8_t> done(nv0 + 1, 0);
  auto conquer = [&](std::uint32_t x, std::uint32_t y, std::uint32_t z) {
    for (const std::uint32_t u : {x, y, z}) {
      const std::uint32_t f = final_of[u];
      if (f != kDummy) ++done[f];  // mod 256, as the decoder counts
    }
  };
  auto visit = [&](std::uint32_t v) {
    visited[v] = 1;
    if (is_dummy(v)) {
      --dummies_left;
      return;
    }
    const std::uint32_t orig = cm.original[v];
    const bool glued = final_of_original[orig] != kNone;
    if (glue_left > 0) {
      enc.put(models.glue, glued ? 1 : 0);
      if (glued) raw.put(final_of_original[orig], bit_length(nfinal)), --glue_left;
    }
    if (glued) {
      final_of[v] = final_of_original[orig];
      return;
    }
    final_of[v] = nfinal;
    final_of_original[orig] = nfinal++;
    out.final_to_input.push_back(orig);
  };

  Loops lp;
  std::vector<std::uint32_t> node_of_he(V.size(), kNone);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> stack;  // (gate node, loop id)
  std::uint32_t last = kC;
  auto code_symbol = [&](std::uint32_t s, std::uint32_t n, std::uint32_t m) {
    enc.put(models.sym[ConnModels::sym_context(last, final_of[lp.vtx[n]], final_of[lp.vtx[m]], done.data())], s);
    last = s;
  };

  for (std::uint32_t f0 = 0; f0 < cm.num_real_faces; ++f0) {
    if (face_done[f0]) continue;
    const std::uint32_t c0 = 3 * f0;
    const std::uint32_t v0 = V[c0], v1 = V[c0 + 1], v2 = V[c0 + 2];
    assert(!visited[v0] && !visited[v1] && !visited[v2]);
    visit(v0);
    visit(v1);
    visit(v2);
    conquer(v0, v1, v2);
    face_done[f0] = 1;
    last = kC;
    std::uint32_t L = lp.new_loop(3);
    const std::uint32_t n0 = lp.make(v0, c0, L), n1 = lp.make(v1, c0 + 1, L), n2 = lp.make(v2, c0 + 2, L);
    lp.next[n0] = n1, lp.next[n1] = n2, lp.next[n2] = n0;
    lp.prev[n0] = n2, lp.prev[n1] = n0, lp.prev[n2] = n1;
    node_of_he[c0] = n0, node_of_he[c0 + 1] = n1, node_of_he[c0 + 2] = n2;
    std::uint32_t gate = n0;
    for (;;) {
      const std::uint32_t n = gate, m = lp.next[n], p = lp.prev[n];
      const std::uint32_t h = lp.he[n];
      const std::uint32_t t = T[h];
      const std::uint32_t tf = t / 3;
      const std::uint32_t nt = next_corner(t), cv = prev_corner(t);  // T's half-edges a->v and v->b
      const std::uint32_t v = V[cv];
      assert(!face_done[tf]);
      if (!visited[v]) {
        code_symbol(kC, n, m);
        const std::uint32_t a = lp.vtx[n], b = lp.vtx[m];
        if (dummies_left > 0 && !is_dummy(a) && !is_dummy(b)) enc.put(models.hole, is_dummy(v) ? 1 : 0);
        visit(v);
        conquer(a, b, v);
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
        assert(node_of_he[T[nt]] == p);
        conquer(lp.vtx[n], lp.vtx[m], lp.vtx[p]);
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
        const eb::Loops::Way way = lp.split_way(n, m, w);
        code_symbol(kS, n, m);
        conquer(lp.vtx[n], lp.vtx[m], v);
        enc.put(models.dir, way.forward ? 0 : 1);
        put_uint(enc, raw, models.offset[ConnModels::size_class(s)], way.steps - 1);
        const std::uint32_t w2 = lp.splice_apex(n, m, w, v, nt, cv, L, node_of_he.data());
        std::tie(newL, next_gate) = lp.split_loops(way, s, L, n, w2, stack);
      } else {
        // Merge with a loop waiting on the stack (a handle).
        const std::size_t j = eb::stack_position(stack, lw);
        const eb::Loops::Way way = lp.merge_way(stack[j].first, w);
        code_symbol(kM, n, m);
        conquer(lp.vtx[n], lp.vtx[m], v);
        put_uint(enc, raw, models.stack_index, static_cast<std::uint32_t>(stack.size() - 1 - j));
        enc.put(models.dir, way.forward ? 0 : 1);
        const std::uint64_t s2 = lp.size[lw];
        put_uint(enc, raw, models.offset[ConnModels::size_class(s2)], way.forward ? way.steps : way.steps - 1);
        newL = lp.merge_loops(L, s, lw, s2, n, w);
        stack.erase(stack.begin() + static_cast<std::ptrdiff_t>(j));
        lp.splice_apex(n, m, w, v, nt, cv, newL, node_of_he.data());
      }
      face_done[tf] = 1;
      L = newL;
      gate = next_gate != kNone ? next_gate : lp.prev[m];
    }
  }
  for (const std::uint32_t orig : cm.isolated) {
    final_of_original[orig] = nfinal++;
    out.final_to_input.push_back(orig);
  }
  const int id_bits = bit_length(nv0 ? nv0 - 1 : 0);
  for (const auto& d : cm.degenerate)
    for (int k = 0; k < 3; ++k) raw.put(final_of_original[d[k]], id_bits);
  raw.finish();
  std::string rans;
  enc.finish(rans);
  {
    std::string& c = out.connectivity;
    c = prefix;
    entropy::ByteWriter bw(c);
    bw.varint(rans.size());
    c += rans;
    c += raw_bytes;
  }
  // The traversal's arrays are done with before the geometry pass.
  auto release = [](auto& x) { std::decay_t<decltype(x)>().swap(x); };
  release(cm.corner_vertex), release(cm.twin), release(node_of_he), release(face_done), release(visited);
  release(lp.vtx), release(lp.next), release(lp.prev), release(lp.he), release(lp.loop);

  Limits limits;
  limits.num_vertices = nv0;
  limits.num_faces = mesh.num_faces();
  Connectivity conn;
  if (auto st = decode_connectivity(
          {reinterpret_cast<const std::uint8_t*>(out.connectivity.data()), out.connectivity.size()}, limits, conn);
      !st.ok())
    return make_error(ErrorCode::kInternal, "fast encoder: its connectivity does not decode: " + st.error().message);
  std::vector<std::array<std::int32_t, 3>> q(nv0);
  for (std::uint32_t i = 0; i < nv0; ++i) {
    const Vec3f& pp = mesh.position(VertexId(out.final_to_input[i]));
    for (int k = 0; k < 3; ++k) q[i][k] = static_cast<std::int32_t>(quant.quantize(pp[k], k));
  }
  out.geometry = encode_positions(conn, q, quant.bits);
  return out;
}

}  // namespace tessera::codec::fast
