// Corner table construction (Rossignac, "3D compression made simple: Edgebreaker on a corner-table", 2001),
// built in linear time from the EdgeIndex instead of the paper's sort of all corners: each edge with exactly two
// oppositely directed half-edges links the two facing corners.
#include "tessera/core/corner_table.h"

#include "tessera/core/edge_index.h"

namespace tessera {

Result<CornerTable> CornerTable::build(const Mesh& mesh) {
  TESSERA_TRY(mesh.validate());
  if (!mesh.all_triangles()) return make_error(ErrorCode::kUnsupported, "corner table needs a triangle mesh");
  CornerTable t;
  const std::size_t nc = mesh.num_corners(), nv = mesh.num_vertices();
  t.v_.assign(mesh.indices().begin(), mesh.indices().end());
  t.o_.assign(nc, CornerId());
  t.mult_.assign(nc, 0);
  const EdgeIndex edges(mesh);
  // Half-edge h (from corner h to next(h)) faces corner prev(h).
  for (std::size_t e = 0; e < edges.num_edges(); ++e) {
    const auto hs = edges.half_edges(EdgeId(static_cast<std::uint32_t>(e)));
    for (CornerId h : hs) t.mult_[prev(h).value] = static_cast<std::uint32_t>(hs.size());
    if (hs.size() == 2 && edges.from(hs[0]) == edges.to(hs[1])) {
      t.o_[prev(hs[0]).value] = prev(hs[1]);
      t.o_[prev(hs[1]).value] = prev(hs[0]);
    }
  }
  // Degenerate half-edges (a -> a) lie on no edge: the facing corner sees a zero-length "edge" with one triangle.
  for (std::size_t c = 0; c < nc; ++c)
    if (t.mult_[c] == 0) t.mult_[c] = 1;
  t.vc_begin_.assign(nv + 1, 0);
  for (std::size_t c = 0; c < nc; ++c) t.vc_begin_[t.v_[c].value + 1]++;
  for (std::size_t v = 0; v < nv; ++v) t.vc_begin_[v + 1] += t.vc_begin_[v];
  t.vc_.resize(nc);
  std::vector<std::uint32_t> fill(t.vc_begin_.begin(), t.vc_begin_.end() - 1);
  for (std::size_t c = 0; c < nc; ++c) t.vc_[fill[t.v_[c].value]++] = CornerId(static_cast<std::uint32_t>(c));
  return t;
}

std::array<FaceId, 3> CornerTable::face_neighbours(FaceId f) const {
  std::array<FaceId, 3> r;
  for (int k = 0; k < 3; ++k) {
    const CornerId o = o_[3 * f.value + static_cast<std::uint32_t>(k)];
    r[static_cast<std::size_t>(k)] = o.valid() ? face(o) : FaceId();
  }
  return r;
}

}  // namespace tessera
