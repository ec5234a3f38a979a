// `--codec surgery`: the glue of the topological surgery codec (Taubin & Rossignac 1998).
//
// Encoder: cut the input into closed oriented manifold pieces (edgebreaker/closed_mesh.h: non-manifold edges
// cut, non-manifold vertices split with a glue map, holes closed by dummy vertices, degenerate faces and isolated
// vertices set aside), cut each piece by its vertex tree and jump edges (vertex_tree.cpp), entropy-code the
// symbols (surgery_coder.cpp), then decode that connectivity again and code the positions in vertex-tree order
// with the ancestor predictor (tree_predictor.cpp), so both sides predict from exactly the same tree. Decoder:
// the same two steps in reverse. Final vertex ids are the vertex-tree preorder of the first copy of every input
// vertex (dummies and glued copies skipped), then isolated vertices.
#include "tessera/codec/surgery/surgery.h"

#include <chrono>

#include <fmt/format.h>

#include "tessera/codec/edgebreaker/closed_mesh.h"
#include "tessera/codec/surgery/surgery_parts.h"
#include "tessera/core/corner_table.h"

namespace tessera::codec::surgery {
namespace {

std::span<const std::uint8_t> view(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// Size in bits of codec/prediction.h's multi-parallelogram stream over the decoded faces (comparison only).
std::uint64_t parallelogram_bits(const DecodedConnectivity& dc, std::span<const IVec3> q, std::int32_t max_code) {
  Mesh good;
  for (std::size_t v = 0; v < dc.mesh.num_vertices(); ++v) good.add_vertex({0, 0, 0});
  for (std::uint64_t f = 0; f < dc.manifold_faces; ++f) {
    const auto t = dc.mesh.triangle(FaceId(static_cast<std::uint32_t>(f)));
    good.add_triangle(t[0], t[1], t[2]);
  }
  auto ct = CornerTable::build(good);
  if (!ct.ok()) return 0;
  std::vector<std::uint32_t> opp(ct->num_corners());
  for (std::size_t c = 0; c < opp.size(); ++c) opp[c] = ct->opposite(CornerId(static_cast<std::uint32_t>(c))).value;
  return 8 * encode_positions(dc.mesh, dc.manifold_faces, opp, q, max_code).size();
}

}  // namespace

Result<Streams> encode(const Mesh& mesh, const Quantizer& quant, bool compare_parallelogram) {
  Streams out;
  const eb::ClosedMesh cm = eb::build_closed_mesh(mesh);
  auto cut = cut_closed_mesh(cm);
  if (!cut.ok()) return cut.take_error();
  const std::uint32_t nv0 = static_cast<std::uint32_t>(mesh.num_vertices());
  Meta meta;
  meta.trav_vertices = cut->traversal.size();
  std::vector<std::uint32_t> final_of_original(nv0, kNone);
  out.final_to_input.reserve(nv0);
  for (std::uint32_t t = 0; t < cut->traversal.size(); ++t) {
    const std::uint32_t v = cut->traversal[t];
    if (v >= cm.num_split) {
      meta.dummies.push_back(t);
      continue;
    }
    const std::uint32_t orig = cm.original[v];
    if (final_of_original[orig] != kNone) {
      meta.glue.emplace_back(t, final_of_original[orig]);
      continue;
    }
    final_of_original[orig] = static_cast<std::uint32_t>(out.final_to_input.size());
    out.final_to_input.push_back(orig);
  }
  for (const std::uint32_t orig : cm.isolated) {
    final_of_original[orig] = static_cast<std::uint32_t>(out.final_to_input.size());
    out.final_to_input.push_back(orig);
  }
  if (out.final_to_input.size() != nv0) return make_error(ErrorCode::kInternal, "surgery: vertex map incomplete");
  meta.isolated = cm.isolated.size();
  for (const auto& d : cm.degenerate)
    meta.degenerate.push_back({final_of_original[d[0]], final_of_original[d[1]], final_of_original[d[2]]});
  BitSplit split;
  out.connectivity = write_connectivity(meta, cut->components, &split);
  out.meta_bits = split.meta;
  out.vst_bits = split.vst;
  out.jump_bits = split.jumps;
  out.tree_bits = split.tree;
  out.marching_bits = split.marching;
  out.vst_runs = split.vst_runs;
  out.triangle_runs = split.triangle_runs;
  out.components = cut->components.size();
  for (const auto& c : cut->components) out.jump_edges += c.jumps.size();

  // Geometry over exactly what the decoder will rebuild.
  auto dc = read_connectivity(view(out.connectivity), nv0, mesh.num_faces());
  if (!dc.ok())
    return make_error(ErrorCode::kInternal, "surgery encoder self-check: own connectivity does not decode: " +
                                                dc.error().message);
  std::vector<IVec3> q(nv0);
  for (std::uint32_t i = 0; i < nv0; ++i) {
    const Vec3f& p = mesh.position(VertexId(out.final_to_input[i]));
    for (int k = 0; k < 3; ++k) q[i][k] = static_cast<std::int32_t>(quant.quantize(p[k], k));
  }
  const Ancestry anc = make_ancestry(dc->parent, dc->final_of, nv0);
  const std::int32_t max_code = static_cast<std::int32_t>(quant.max_code());
  out.geometry = encode_tree_geometry(q, anc, max_code, &out.predictor_order);
  if (compare_parallelogram) {
    const auto t0 = std::chrono::steady_clock::now();
    out.parallelogram_bits = parallelogram_bits(*dc, q, max_code);
    out.parallelogram_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return out;
}

Result<Mesh> decode(std::span<const std::uint8_t> connectivity, std::span<const std::uint8_t> geometry,
                    const Quantizer& quant, std::uint64_t num_vertices, std::uint64_t num_faces) {
  // No honest geometry stream codes more than ~9400 vertices per byte (same bound as the other decoders).
  if (num_vertices > (static_cast<std::uint64_t>(geometry.size()) + 8) * 9400)
    return make_error(ErrorCode::kCorrupt, "geometry section: too short for the announced vertex count");
  auto dc = read_connectivity(connectivity, num_vertices, num_faces);
  if (!dc.ok()) return dc.take_error();
  const Ancestry anc = make_ancestry(dc->parent, dc->final_of, static_cast<std::size_t>(num_vertices));
  std::vector<IVec3> q;
  TESSERA_TRY(decode_tree_geometry(geometry, anc, static_cast<std::size_t>(num_vertices),
                                   static_cast<std::int32_t>(quant.max_code()), q));
  Mesh mesh = std::move(dc->mesh);
  auto& pos = mesh.mutable_positions();
  for (std::size_t i = 0; i < pos.size(); ++i)
    for (int k = 0; k < 3; ++k) pos[i][k] = quant.dequantize(static_cast<std::uint32_t>(q[i][k]), k);
  return mesh;
}

}  // namespace tessera::codec::surgery
