// Encoder of the geometry-guided connectivity codec: Huang, Hua, Wang & Bao, "Geometry Based Connectivity
// Compression of Triangle Mesh" (Zhejiang University; seed 001), on an Edgebreaker-like traversal (Rossignac,
// IEEE TVCG 1999) with parallelogram-predicted positions (Touma & Gotsman, GI 1998).
//
// Each step takes a gate from the front (front.h), ranks the candidate third vertices by the simplified
// ball-pivoting rule after the local rescaling (ranking.h), predicts "new vertex" when no candidate in front of
// the gate has cos <= 0.6, and writes one code (guided.h): 0 when the prediction is right, 1 for a boundary
// gate, 2 for the other one of {new vertex, rank 0}, k + 2 for rank k >= 1. New vertices' residuals against the
// parallelogram prediction across the gate follow in the geometry section in the same order. Departures from the
// document: codes are arithmetic coded with contexts (models.h) instead of measured by their zero-order entropy;
// occurrences with both front edges on the mesh boundary leave the candidate set; candidates behind the gate rank
// last; two rare side bits resolve what ranks cannot (whether a chosen loop neighbour shares the edge with the
// new triangle — false only across a cut edge — and whether a new vertex is a copy of a non-manifold vertex
// already decoded, then with its id); positions-first mode (Options) codes every position first and ranks
// unvisited vertices too. The connectivity of non-manifold input is cut first (edgebreaker/closed_mesh.h).
#include <algorithm>
#include <cassert>
#include <cmath>
#include <memory>

#include "tessera/codec/edgebreaker/closed_mesh.h"
#include "tessera/codec/guided/guided.h"
#include "tessera/codec/guided/models.h"
#include "tessera/codec/guided/point_order.h"
#include "tessera/codec/guided/ranking.h"

namespace tessera::codec::guided {

using eb::next_corner;
using eb::prev_corner;

double entropy_bits(std::span<const std::uint64_t> h) {
  std::uint64_t total = 0;
  for (auto x : h) total += x;
  double e = 0;
  for (auto x : h)
    if (x) {
      const double p = static_cast<double>(x) / static_cast<double>(total);
      e -= p * std::log2(p);
    }
  return e;
}

namespace {
// Cell size of the candidate grids: about three mean edge lengths, a power of two.
int choose_shift(std::span<const IVec3> q, const std::vector<std::uint32_t>& corner_vertex, std::uint32_t faces,
                 int bits) {
  double sum = 0;
  for (std::uint32_t c = 0; c < 3 * faces; ++c) {
    const IVec3& a = q[corner_vertex[c]];
    const IVec3& b = q[corner_vertex[next_corner(c)]];
    double d2 = 0;
    for (int k = 0; k < 3; ++k) d2 += static_cast<double>(a[k] - b[k]) * (a[k] - b[k]);
    sum += std::sqrt(d2);
  }
  const double mean = faces ? sum / (3.0 * faces) : 1.0;
  int s = static_cast<int>(std::lround(std::log2(std::max(1.0, 3.0 * mean))));
  return std::clamp(s, std::max(0, bits - 21), bits);
}

// A vertex id in [0, 2^bits) as raw bits.
void put_id(entropy::RangeEncoder& enc, std::uint32_t id, int bits) {
  if (bits > 16) {
    enc.encode_direct(id >> 16, bits - 16);
    enc.encode_direct(id & 0xFFFFu, 16);
  } else if (bits > 0) {
    enc.encode_direct(id, bits);
  }
}

using Act = std::array<std::uint8_t, 3>;
inline Act activity_of(const IVec3& r) {
  Act a;
  for (int k = 0; k < 3; ++k) {
    const std::int64_t x = r[k] < 0 ? -static_cast<std::int64_t>(r[k]) : r[k];
    a[k] = static_cast<std::uint8_t>(std::min(entropy::bit_length(static_cast<std::uint32_t>(x)), kActivity - 1));
  }
  return a;
}

}  // namespace

Result<Streams> encode(const Mesh& mesh, const Quantizer& quant, const Options& opt) {
  Streams out;
  const eb::ClosedMesh cm = eb::build_closed_mesh(mesh);
  const std::uint32_t nv0 = static_cast<std::uint32_t>(mesh.num_vertices());
  const std::uint32_t nf = cm.num_real_faces;
  const std::uint32_t nc = 3 * nf;
  const auto& V = cm.corner_vertex;
  const auto& T = cm.twin;
  const int bits = quant.bits;
  const std::int32_t max_code = static_cast<std::int32_t>(quant.max_code());
  const bool pf = opt.positions_first;

  std::vector<IVec3> qin(nv0);
  for (std::uint32_t v = 0; v < nv0; ++v) {
    const Vec3f& p = mesh.position(VertexId(v));
    for (int k = 0; k < 3; ++k) qin[v][k] = static_cast<std::int32_t>(quant.quantize(p[k], k));
  }
  std::vector<IVec3> qs(cm.num_split);
  for (std::uint32_t v = 0; v < cm.num_split; ++v) qs[v] = qin[cm.original[v]];
  const int shift = choose_shift(qs, V, nf, bits);

  // Final ids: positions-first mode numbers vertices in Morton order, interleaved mode by first visit.
  std::vector<std::uint32_t> final_of_original(nv0, kNone);
  std::vector<IVec3> qf;  // positions by final id (positions-first)
  if (pf) {
    out.final_to_input = morton_order(qin, bits);
    qf.resize(nv0);
    for (std::uint32_t i = 0; i < nv0; ++i) {
      final_of_original[out.final_to_input[i]] = i;
      qf[i] = qin[out.final_to_input[i]];
    }
  } else {
    out.final_to_input.reserve(nv0);
  }
  std::uint32_t nfinal = 0;

  PointGrid pts;
  if (pf) pts.build(qf.data(), nv0, shift, bits);
  Front front;
  front.init(qs.data(), shift);
  Ranker ranker(front, pf ? &pts : nullptr, max_code, opt.brute_force_ranking);
  const std::uint64_t size_budget = ranking_budget_for_size(nf, nv0);
  const char* const too_much_work =
      "guided codec: too many clustered or coincident vertices for the geometric ranking (quadratic work); use "
      "another --codec";

  entropy::RangeEncoder conn(out.connectivity), geom(out.geometry);
  auto codes = std::make_unique<CodeModel>();
  auto res = std::make_unique<ResidualModel>();
  SideModel side;
  std::vector<Act> act(nv0, Act{0, 0, 0});  // by final id
  std::vector<std::uint8_t> face_done(nf, 0), visited(cm.num_split, 0);
  std::vector<std::uint32_t> he, node_of_he(nc, kNone);
  out.code_histogram.assign(8, 0);
  auto put_code = [&](std::uint32_t code, const CodeContext& ctx) {
    codes->encode(conn, code, ctx);
    if (code >= out.code_histogram.size()) out.code_histogram.resize(code + 1, 0);
    ++out.code_histogram[code];
    ++out.codes;
  };
  auto valid_twin = [&](std::uint32_t c) { return T[c] != eb::kNone && T[c] < nc; };
  auto set_he = [&](std::uint32_t node, std::uint32_t h) {
    if (node >= he.size()) he.resize(node + 1, kNone);
    he[node] = h;
    node_of_he[h] = node;
  };

  // Interleaved mode: the position of a new occurrence (or its glue to an earlier copy); returns its final id.
  IVec3 last_pos{max_code / 2, max_code / 2, max_code / 2};
  auto code_position = [&](std::uint32_t orig, const IVec3& pred, int ctx_x, int ctx_y, int ctx_z) {
    const std::uint32_t f = nfinal++;
    final_of_original[orig] = f;
    out.final_to_input.push_back(orig);
    const int cx[3] = {ctx_x, ctx_y, ctx_z};
    IVec3 r;
    for (int k = 0; k < 3; ++k) {
      r[k] = qin[orig][k] - pred[k];
      res->r[k][cx[k]].encode(geom, r[k]);
    }
    act[f] = activity_of(r);
    last_pos = qin[orig];
    return f;
  };
  auto interleaved_vertex = [&](std::uint32_t v, const IVec3& pred, const int* ctx) {
    const std::uint32_t orig = cm.original[v];
    const bool glued = final_of_original[orig] != kNone;
    conn.encode(side.glued, glued);
    if (glued) {
      side.id.encode(conn, final_of_original[orig]);
      return final_of_original[orig];
    }
    return code_position(orig, pred, ctx[0], ctx[1], ctx[2]);
  };

  // Stream header; the number of components is implicit (a new one starts while faces remain).
  entropy::UIntModel<32, 2> header;
  header.encode(conn, pf ? 1 : 0);
  header.encode(conn, static_cast<std::uint32_t>(shift));
  header.encode(conn, pf ? 0u : static_cast<std::uint32_t>(cm.isolated.size()));
  header.encode(conn, static_cast<std::uint32_t>(cm.degenerate.size()));
  const int id_bits = nv0 > 1 ? entropy::bit_length(nv0 - 1) : 0;
  for (std::uint32_t f0 = 0; f0 < nf; ++f0) {
    if (face_done[f0]) continue;
    const std::uint32_t c0 = 3 * f0;
    std::uint32_t fids[3];
    for (int i = 0; i < 3; ++i) {
      const std::uint32_t v = V[c0 + i];
      assert(!visited[v]);
      visited[v] = 1;
      const std::uint32_t orig = cm.original[v];
      if (pf) {
        fids[i] = final_of_original[orig];
        put_id(conn, fids[i], id_bits);
        pts.kill(fids[i]);
      } else {
        const IVec3 pred = i == 0 ? last_pos : qs[V[c0 + i - 1]];
        const int ctx[3] = {kActivity - 1, kActivity - 1, kActivity - 1};
        fids[i] = interleaved_vertex(v, pred, ctx);
      }
    }
    face_done[f0] = 1;
    std::uint32_t gate = front.seed(V[c0], fids[0], V[c0 + 1], fids[1], V[c0 + 2], fids[2]);
    // seed: node n0 = gate (edge v0->v1), n1, n2 were made in that order
    set_he(gate, c0);
    set_he(front.next[gate], c0 + 1);
    set_he(front.prev[gate], c0 + 2);
    for (;;) {
      if (gate == kNone) gate = front.pop_gate();
      if (gate == kNone) break;
      const std::uint32_t n = gate, m = front.next[n], p = front.prev[n];
      ranker.begin(n);
      if (!opt.brute_force_ranking &&
          (ranker.begin_scored > size_budget || ranker.scored > kEncodeWorkFactor * size_budget))
        return make_error(ErrorCode::kLimit, too_much_work);
      const auto& near = ranker.near();
      CodeContext ctx;
      ctx.cos_class = cos_class(ranker.best_context_cos());
      ctx.best_is_point = !near.empty() && near.front().node == kNone;
      ctx.corner = corner_class(qs[front.vtx[p]], qs[front.vtx[n]], qs[front.vtx[m]], qs[front.vtx[front.next[m]]]);
      ctx.cnt_a = front.cnt[n];
      ctx.cnt_b = front.cnt[m];
      ctx.bnd_prev = front.bnd[p] != 0;
      ctx.bnd_next = front.bnd[m] != 0;
      const bool pred_new = !pf && near.empty();
      const std::uint32_t h = he[n];
      if (!valid_twin(h)) {
        put_code(kCodeBoundary, ctx);
        gate = front.boundary(n);
        continue;
      }
      const std::uint32_t t = T[h];
      const std::uint32_t tf = t / 3;
      assert(!face_done[tf]);
      const std::uint32_t nt = next_corner(t), cv = prev_corner(t);  // T's half-edges a->v and v->b
      const std::uint32_t v = V[cv];
      face_done[tf] = 1;
      if (!visited[v]) {
        visited[v] = 1;
        const std::uint32_t orig = cm.original[v];
        std::uint32_t fv;
        if (pf) {
          if (pts.live[final_of_original[orig]]) {
            const std::uint64_t k = ranker.position_of(ranker.score_point(final_of_original[orig]));
            put_code(k == 0 ? kCodeRight : static_cast<std::uint32_t>(k + 2), ctx);
            pts.kill(final_of_original[orig]);
          } else {
            put_code(kCodeOther, ctx);
            side.id.encode(conn, final_of_original[orig]);
          }
          fv = final_of_original[orig];
        } else {
          put_code(pred_new ? kCodeRight : kCodeOther, ctx);
          const IVec3& A = qs[front.vtx[n]];
          const IVec3& B = qs[front.vtx[m]];
          const IVec3& C = qs[front.third[n]];
          IVec3 pred;
          for (int k = 0; k < 3; ++k) pred[k] = std::clamp(A[k] + B[k] - C[k], 0, max_code);
          const Act& x = act[front.fid[n]];
          const Act& y = act[front.fid[m]];
          int cx[3];
          for (int k = 0; k < 3; ++k) cx[k] = (x[k] + y[k] + 1) / 2;
          fv = interleaved_vertex(v, pred, cx);
        }
        gate = front.add_new(n, v, fv);
        set_he(n, nt);
        set_he(gate, cv);
        continue;
      }
      const std::uint32_t mm = front.next[m];
      const bool lc = valid_twin(nt) && he[p] == T[nt];
      const bool rc = valid_twin(cv) && he[m] == T[cv];
      std::uint32_t w = kNone;
      if (lc) {
        w = p;
      } else if (rc) {
        w = mm;
      } else {
        // The occurrence of v whose free wedge holds T: swing across v's outgoing edges to a conquered face
        // (its edge x->v is the occurrence's incoming front edge), else the other way.
        std::uint32_t c = cv;
        for (;;) {
          if (!valid_twin(c)) break;
          const std::uint32_t tc = T[c];
          if (face_done[tc / 3] && tc / 3 != tf) {
            assert(he[node_of_he[tc]] == tc);
            w = front.next[node_of_he[tc]];
            break;
          }
          c = next_corner(tc);
        }
        if (w == kNone) {
          c = cv;
          for (;;) {
            const std::uint32_t e = prev_corner(c);
            assert(valid_twin(e));
            const std::uint32_t tc = T[e];
            if (face_done[tc / 3] && tc / 3 != tf) {
              assert(he[node_of_he[tc]] == tc);
              w = node_of_he[tc];
              break;
            }
            c = tc;
          }
        }
      }
      assert(w != kNone && front.vtx[w] == v && front.in_grid[w]);
      const std::uint64_t k = ranker.position_of(ranker.score_node(w));
      put_code(k >= 1 ? static_cast<std::uint32_t>(k + 2) : (pred_new ? kCodeOther : kCodeRight), ctx);
      if (w == p) conn.encode(side.zip_left, lc);
      if (w == mm) conn.encode(side.zip_right, rc);
      if (lc && rc) {
        gate = front.close(n);
      } else if (lc) {
        gate = front.zip_left(n);
        set_he(p, cv);
      } else if (rc) {
        gate = front.zip_right(n);
        set_he(n, nt);
      } else {
        gate = front.splice(n, w);
        set_he(n, nt);
        set_he(gate, cv);
      }
    }
  }
  out.scored = ranker.scored;
  out.brute_queries = ranker.brute_queries;

  // Isolated vertices (interleaved: positions after the traversal; positions-first: already coded).
  if (!pf) {
    for (const std::uint32_t orig : cm.isolated) {
      const IVec3 pred = last_pos;
      code_position(orig, pred, kActivity - 1, kActivity - 1, kActivity - 1);
    }
  } else {
    encode_morton_gaps(qf, bits, geom);
  }
  for (const auto& d : cm.degenerate)
    for (int k = 0; k < 3; ++k) header.encode(conn, final_of_original[d[k]]);
  conn.finish();
  geom.finish();
  // The decoder's cap also depends on the stream's size, known only now.
  const std::uint64_t budget = ranking_budget(nf, nv0, out.connectivity.size() + out.geometry.size());
  if (!opt.brute_force_ranking && (ranker.begin_scored > budget || ranker.scored > kEncodeWorkFactor * budget))
    return make_error(ErrorCode::kLimit, too_much_work);
  return out;
}

}  // namespace tessera::codec::guided
