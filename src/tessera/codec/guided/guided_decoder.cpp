// Decoder of the geometry-guided connectivity codec: the forward pass mirroring guided_encoder.cpp (see there and
// guided.h for the method; Huang, Hua, Wang & Bao, "Geometry Based Connectivity Compression of Triangle Mesh").
//
// At each gate it rebuilds the same front, the same rescaled frame and the same candidate ranking as the encoder,
// reads one code and turns it into the third vertex: a new vertex (its position from the parallelogram rule plus
// the coded residual), or the candidate of the coded rank (found by an expanding ball query, ranking.h).
// Safety: counts are checked against the header and what the section sizes can justify, a rank must name an
// existing candidate, explicit ids must name vertices decoded so far, positions must stay on the quantization
// grid, the number of steps is bounded by the faces announced; reading past a section is kTruncated.
#include <fmt/format.h>

#include <algorithm>
#include <memory>

#include "tessera/codec/guided/guided.h"
#include "tessera/codec/guided/models.h"
#include "tessera/codec/guided/point_order.h"
#include "tessera/codec/guided/ranking.h"

namespace tessera::codec::guided {
namespace {

// Upper bound on the binary decisions a range-coded section of `bytes` bytes can yield (edgebreaker/decoder.cpp).
std::uint64_t justified(std::size_t bytes) { return (static_cast<std::uint64_t>(bytes) + 8) * 9400; }

Error corrupt(const char* section, std::string what) {
  return make_error(ErrorCode::kCorrupt, fmt::format("{} section: {}", section, what));
}
Error truncated(const char* section) {
  return make_error(ErrorCode::kTruncated, fmt::format("{} section: stream ends early", section));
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

Result<Mesh> decode(std::span<const std::uint8_t> conn_bytes, std::span<const std::uint8_t> geom_bytes,
                    const Quantizer& quant, std::uint64_t num_vertices, std::uint64_t num_faces) {
  const int bits = quant.bits;
  const std::int32_t max_code = static_cast<std::int32_t>(quant.max_code());
  entropy::RangeDecoder conn(conn_bytes.data(), conn_bytes.size());
  entropy::UIntModel<32, 2> header;
  const std::uint32_t mode = header.decode(conn);
  const std::uint32_t shift = header.decode(conn);
  const std::uint64_t n_iso = header.decode(conn);
  const std::uint64_t n_deg = header.decode(conn);
  if (conn.overrun()) return truncated("connectivity");
  const bool pf = mode == 1;
  if (mode > 1) return corrupt("connectivity", fmt::format("unknown mode {}", mode));
  if (static_cast<int>(shift) < std::max(0, bits - 21) || static_cast<int>(shift) > bits)
    return corrupt("connectivity", fmt::format("grid cell shift {} invalid for {} bits", shift, bits));
  if (n_deg > num_faces || n_deg > justified(conn_bytes.size()))
    return corrupt("connectivity", "degenerate face count disagrees with the header");
  const std::uint64_t mf = num_faces - n_deg;
  if (mf > justified(conn_bytes.size())) return corrupt("connectivity", "too short for the face count");
  if (n_iso > num_vertices || (pf && n_iso != 0)) return corrupt("connectivity", "isolated vertex count");
  if (num_vertices > justified(geom_bytes.size())) return corrupt("geometry", "too short for the vertex count");
  if (mf > 0 && num_vertices < 3) return corrupt("connectivity", "faces without vertices");
  const int id_bits = num_vertices > 1 ? entropy::bit_length(static_cast<std::uint32_t>(num_vertices - 1)) : 0;
  auto get_id = [&]() -> std::uint32_t {
    if (id_bits > 16) {
      const std::uint32_t hi = conn.decode_direct(id_bits - 16);
      return (hi << 16) | conn.decode_direct(16);
    }
    return id_bits > 0 ? conn.decode_direct(id_bits) : 0;
  };
  const std::uint64_t n_trav = num_vertices - n_iso;  // interleaved: vertices the traversal creates

  entropy::RangeDecoder geom(geom_bytes.data(), geom_bytes.size());
  std::vector<IVec3> q;
  PointGrid pts;
  if (pf) {
    TESSERA_TRY(decode_morton_gaps(static_cast<std::size_t>(num_vertices), bits, geom, q));
    pts.build(q.data(), static_cast<std::uint32_t>(num_vertices), static_cast<int>(shift), bits);
  } else {
    q.assign(static_cast<std::size_t>(num_vertices), IVec3{0, 0, 0});
  }
  Front front;
  front.init(q.data(), static_cast<int>(shift));
  Ranker ranker(front, pf ? &pts : nullptr, max_code, false);
  const std::uint64_t budget = ranking_budget(mf, num_vertices, conn_bytes.size() + geom_bytes.size());
  auto codes = std::make_unique<CodeModel>();
  auto res = std::make_unique<ResidualModel>();
  SideModel side;
  std::vector<Act> act(static_cast<std::size_t>(num_vertices), Act{0, 0, 0});
  std::uint64_t nfinal = 0;
  IVec3 last_pos{max_code / 2, max_code / 2, max_code / 2};
  bool off_grid = false;

  auto read_position = [&](const IVec3& pred, const int* cx) -> std::uint32_t {
    const std::uint32_t f = static_cast<std::uint32_t>(nfinal++);
    IVec3 r;
    for (int k = 0; k < 3; ++k) {
      r[k] = res->r[k][cx[k]].decode(geom);
      const std::int64_t x = static_cast<std::int64_t>(pred[k]) + r[k];
      if (x < 0 || x > max_code) off_grid = true;
      q[f][k] = static_cast<std::int32_t>(std::clamp<std::int64_t>(x, 0, max_code));
    }
    act[f] = activity_of(r);
    last_pos = q[f];
    return f;
  };
  // Interleaved mode: a new occurrence — a glued copy of a decoded vertex or a new vertex. kNone on bad data.
  auto interleaved_vertex = [&](const IVec3& pred, const int* cx) -> std::uint32_t {
    if (conn.decode(side.glued)) {
      const std::uint32_t id = side.id.decode(conn);
      return id < nfinal ? id : kNone;
    }
    if (nfinal >= n_trav) return kNone;
    return read_position(pred, cx);
  };

  Mesh mesh;
  mesh.reserve_faces(static_cast<std::size_t>(num_faces), static_cast<std::size_t>(3 * num_faces));
  std::uint64_t faces = 0, steps = 0;
  const std::uint64_t max_steps = 4 * mf;
  while (faces < mf) {  // a new component while faces remain
    std::uint32_t fids[3];
    for (int i = 0; i < 3; ++i) {
      if (pf) {
        fids[i] = get_id();
        if (fids[i] >= num_vertices) return corrupt("connectivity", "seed vertex id out of range");
        pts.kill(fids[i]);
      } else {
        const IVec3 pred = i == 0 ? last_pos : q[fids[i - 1]];
        const int cx[3] = {kActivity - 1, kActivity - 1, kActivity - 1};
        fids[i] = interleaved_vertex(pred, cx);
        if (fids[i] == kNone) return corrupt("connectivity", "seed vertex disagrees with the vertex count");
      }
    }
    if (conn.overrun()) return truncated("connectivity");
    if (fids[0] == fids[1] || fids[1] == fids[2] || fids[0] == fids[2])
      return corrupt("connectivity", "degenerate seed triangle");
    mesh.add_triangle(fids[0], fids[1], fids[2]);
    ++faces;
    std::uint32_t gate = front.seed(fids[0], fids[0], fids[1], fids[1], fids[2], fids[2]);
    for (;;) {
      if (gate == kNone) gate = front.pop_gate();
      if (gate == kNone) break;
      if (++steps > max_steps) return corrupt("connectivity", "more steps than the faces allow");
      const std::uint32_t n = gate, m = front.next[n], p = front.prev[n];
      ranker.begin(n);
      if (ranker.begin_scored > budget) return corrupt("connectivity", "ranking work exceeds what the counts allow");
      const auto& near = ranker.near();
      CodeContext ctx;
      ctx.cos_class = cos_class(ranker.best_context_cos());
      ctx.best_is_point = !near.empty() && near.front().node == kNone;
      ctx.corner = corner_class(q[front.vtx[p]], q[front.vtx[n]], q[front.vtx[m]], q[front.vtx[front.next[m]]]);
      ctx.cnt_a = front.cnt[n];
      ctx.cnt_b = front.cnt[m];
      ctx.bnd_prev = front.bnd[p] != 0;
      ctx.bnd_next = front.bnd[m] != 0;
      const bool pred_new = !pf && near.empty();
      const std::uint64_t code = codes->decode(conn, ctx);
      if (conn.overrun()) return truncated("connectivity");
      if (code == kCodeBoundary) {
        gate = front.boundary(n);
        continue;
      }
      if (faces >= mf) return corrupt("connectivity", "more faces than announced");
      const std::uint32_t a = front.vtx[n], b = front.vtx[m];
      std::uint32_t fv = kNone;
      bool is_new = false;
      std::uint64_t k = 0;
      if (pf) {
        if (code == kCodeOther) {
          fv = side.id.decode(conn);
          if (conn.overrun()) return truncated("connectivity");
          if (fv >= num_vertices || pts.live[fv] || fv == a || fv == b)
            return corrupt("connectivity", "vertex copy names an unknown vertex");
          is_new = true;
        } else {
          k = code == kCodeRight ? 0 : code - 2;
        }
      } else if ((pred_new && code == kCodeRight) || (!pred_new && code == kCodeOther)) {
        const IVec3& A = q[a];
        const IVec3& B = q[b];
        const IVec3& C = q[front.third[n]];
        IVec3 pred;
        for (int j = 0; j < 3; ++j) pred[j] = std::clamp(A[j] + B[j] - C[j], 0, max_code);
        const Act& x = act[a];
        const Act& y = act[b];
        int cx[3];
        for (int j = 0; j < 3; ++j) cx[j] = (x[j] + y[j] + 1) / 2;
        fv = interleaved_vertex(pred, cx);
        if (conn.overrun()) return truncated("connectivity");
        if (geom.overrun()) return truncated("geometry");
        if (fv == kNone || fv == a || fv == b) return corrupt("connectivity", "new vertex disagrees with the counts");
        is_new = true;
      } else {
        k = (code == kCodeRight || code == kCodeOther) ? 0 : code - 2;
      }
      ++faces;
      if (is_new) {
        mesh.add_triangle(b, a, fv);
        gate = front.add_new(n, fv, fv);
        continue;
      }
      Cand c;
      if (!ranker.at_position(k, c)) return corrupt("connectivity", fmt::format("rank {} but fewer candidates", k));
      if (ranker.scored > kDecodeWorkFactor * budget)
        return corrupt("connectivity", "ranking work exceeds what the counts allow");
      if (c.node == kNone) {  // positions-first: an unvisited vertex
        pts.kill(c.fid);
        mesh.add_triangle(b, a, c.fid);
        gate = front.add_new(n, c.fid, c.fid);
        continue;
      }
      const std::uint32_t w = c.node, mm = front.next[m];
      const bool zl = w == p && conn.decode(side.zip_left);
      const bool zr = w == mm && conn.decode(side.zip_right);
      if (conn.overrun()) return truncated("connectivity");
      mesh.add_triangle(b, a, front.vtx[w]);
      if (zl && zr) {
        gate = front.close(n);
      } else if (zl) {
        gate = front.zip_left(n);
      } else if (zr) {
        gate = front.zip_right(n);
      } else {
        gate = front.splice(n, w);
      }
    }
  }
  if (faces != mf) return corrupt("connectivity", fmt::format("{} faces decoded, {} announced", faces, mf));
  if (!pf) {
    if (nfinal != n_trav) return corrupt("connectivity", "decoded vertex count differs from the stream header");
    const int cx[3] = {kActivity - 1, kActivity - 1, kActivity - 1};
    for (std::uint64_t i = 0; i < n_iso; ++i) read_position(last_pos, cx);
    if (geom.overrun()) return truncated("geometry");
    if (off_grid) return corrupt("geometry", "a position leaves the quantization grid");
  }
  for (std::uint64_t i = 0; i < n_deg; ++i) {
    std::uint32_t id[3];
    for (auto& x : id) x = header.decode(conn);
    if (conn.overrun()) return truncated("connectivity");
    for (auto x : id)
      if (x >= num_vertices) return corrupt("connectivity", "degenerate face references a missing vertex");
    mesh.add_triangle(id[0], id[1], id[2]);
  }
  auto& pos = mesh.mutable_positions();
  pos.resize(static_cast<std::size_t>(num_vertices));
  for (std::size_t i = 0; i < pos.size(); ++i)
    for (int j = 0; j < 3; ++j) pos[i][j] = quant.dequantize(static_cast<std::uint32_t>(q[i][j]), j);
  return mesh;
}

}  // namespace tessera::codec::guided
