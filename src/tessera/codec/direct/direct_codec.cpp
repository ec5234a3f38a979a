// Glue between the direct connectivity coders (strips/strip_coder, gtm/gtm, shelling/shelling) and the .tess geometry coder.
//
// Both sides run the connectivity decoder, order the faces non-degenerate first, build a CornerTable over those
// (boundary, non-manifold and inconsistently oriented edges have no opposite) and code the quantized positions in
// first-use order with codec::encode_positions / decode_positions, the multi-parallelogram predictor of the
// single-rate codec (Touma & Gotsman 1998 style). Unreferenced vertices follow the referenced ones. Nothing here is
// new method; it is what makes the seeds' coders comparable with Edgebreaker on the same geometry coding.
#include "tessera/codec/direct/direct_codec.h"

#include <array>
#include <cassert>
#include <concepts>

#include <fmt/format.h>

#include "tessera/codec/gtm/gtm.h"
#include "tessera/codec/prediction.h"
#include "tessera/codec/shelling/shelling.h"
#include "tessera/codec/strips/strip_coder.h"
#include "tessera/core/corner_table.h"
#include "tessera/entropy/range_coder.h"

namespace tessera::codec::direct {
namespace {

using Tri = std::array<std::uint32_t, 3>;

std::span<const std::uint8_t> view(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

struct Decoded {
  std::vector<Tri> triangles;
  std::uint32_t vertices = 0;
};

Result<Decoded> decode_connectivity(std::span<const std::uint8_t> bytes, std::uint64_t nv, std::uint64_t nf,
                                    Method method) {
  Decoded d;
  if (method == Method::kShelling) {
    auto r = shelling::decode_shelling(bytes, nf, nv);
    if (!r.ok()) return make_error(r.error().code, "connectivity section: " + r.error().message);
    d.triangles = std::move(r->triangles);
    d.vertices = r->vertices;
  } else if (method == Method::kGtm) {
    auto r = gtm::read_gtm(bytes, nf, nv);
    if (!r.ok()) return make_error(r.error().code, "connectivity section: " + r.error().message);
    d.triangles = std::move(r->triangles);
    d.vertices = r->vertices;
  } else {
    auto r = strips::decode_strip_connectivity(bytes, nf, nv);
    if (!r.ok()) return make_error(r.error().code, "connectivity section: " + r.error().message);
    d.triangles = std::move(r->triangles);
    d.vertices = r->vertices;
  }
  if (d.triangles.size() != nf)
    return make_error(ErrorCode::kCorrupt, fmt::format("connectivity section: {} faces decoded, header says {}",
                                                       d.triangles.size(), nf));
  return d;
}

// Faces (non-degenerate first, stable), the count of non-degenerate ones, and their opposite corners.
struct Topology {
  Mesh mesh;
  std::uint64_t manifold_faces = 0;
  std::vector<std::uint32_t> opposite;
};

Result<Topology> topology(const std::vector<Tri>& tris, std::uint64_t nv) {
  Topology t;
  Mesh good;
  for (std::uint64_t v = 0; v < nv; ++v) good.add_vertex({0, 0, 0});
  std::vector<Tri> degenerate;
  for (const Tri& x : tris) {
    if (x[0] == x[1] || x[1] == x[2] || x[0] == x[2]) degenerate.push_back(x);
    else good.add_triangle(x[0], x[1], x[2]);
  }
  t.manifold_faces = good.num_faces();
  auto ct = CornerTable::build(good);
  if (!ct.ok()) return make_error(ErrorCode::kCorrupt, "connectivity section: " + ct.error().message);
  t.opposite.resize(ct->num_corners());
  for (std::size_t c = 0; c < ct->num_corners(); ++c) t.opposite[c] = ct->opposite(CornerId(static_cast<std::uint32_t>(c))).value;
  for (const Tri& x : degenerate) good.add_triangle(x[0], x[1], x[2]);
  t.mesh = std::move(good);
  return t;
}

// The geometry section: codec::encode_positions' stream, trimmed by 4 bytes (format.md §7).
std::string encode_geometry(const Mesh& mesh, std::uint64_t faces, std::span<const std::uint32_t> opp,
                            std::span<const IVec3> q, std::int32_t max_code) {
  std::string out = encode_positions(mesh, faces, opp, q, max_code);
  entropy::trim_finished(out);
  return out;
}

}  // namespace

Result<Streams> encode(const Mesh& mesh, const Quantizer& quant, Method method) {
  Streams out;
  std::vector<std::uint32_t> order;
  if (method == Method::kShelling) {
    auto e = shelling::encode_shelling(mesh);
    if (!e.ok()) return e.take_error();
    out.connectivity = std::move(e->bytes);
    order = std::move(e->vertex_order);
    const auto& s = e->stats;
    out.extra = {{"shelling_codes", double(s.codes)},     {"shelling_skip", double(s.skip)},
                 {"shelling_vertex", double(s.vertex)},   {"shelling_left", double(s.left)},
                 {"shelling_right", double(s.right)},     {"shelling_escapes", double(s.escapes)},
                 {"shelling_restarts", double(s.restarts)}, {"shelling_seeds", double(s.seeds)}};
  } else if (method == Method::kGtm) {
    auto p = gtm::build_gtm(mesh);
    if (!p.ok()) return p.take_error();
    gtm::write_gtm(*p, out.connectivity);
    order = std::move(p->vertex_order);
  } else {
    auto c = strips::encode_strip_connectivity(mesh, order);
    if (!c.ok()) return c.take_error();
    out.connectivity = std::move(*c);
  }
  // Final numbering: first-use order, then the unreferenced vertices.
  const std::size_t nv = mesh.num_vertices();
  std::vector<std::uint8_t> referenced(nv, 0);
  for (std::uint32_t v : order) referenced[v] = 1;
  out.final_to_input = order;
  for (std::uint32_t v = 0; v < nv; ++v)
    if (!referenced[v]) out.final_to_input.push_back(v);
  // Geometry over exactly what the decoder will see.
  auto dec = decode_connectivity(view(out.connectivity), nv, mesh.num_faces(), method);
  if (!dec.ok()) return make_error(ErrorCode::kInternal, "own connectivity does not decode: " + dec.error().message);
  auto topo = topology(dec->triangles, nv);
  if (!topo.ok()) return topo.take_error();
  std::vector<IVec3> q(nv);
  for (std::size_t i = 0; i < nv; ++i) {
    const Vec3f p = mesh.position(VertexId(out.final_to_input[i]));
    for (int k = 0; k < 3; ++k) q[i][k] = static_cast<std::int32_t>(quant.quantize(p[k], k));
  }
  out.geometry = encode_geometry(topo->mesh, topo->manifold_faces, std::span<const std::uint32_t>(topo->opposite),
                                 std::span<const IVec3>(q), static_cast<std::int32_t>(quant.max_code()));
  return out;
}

Result<Mesh> decode(std::span<const std::uint8_t> connectivity, std::span<const std::uint8_t> geometry,
                    const Quantizer& quant, std::uint64_t num_vertices, std::uint64_t num_faces, Method method) {
  // Same bound as the Edgebreaker decoder: no honest geometry stream codes more than ~9400 vertices per byte.
  if (num_vertices > (static_cast<std::uint64_t>(geometry.size()) + 8) * 9400)
    return make_error(ErrorCode::kCorrupt, "geometry section: too short for the announced vertex count");
  auto dec = decode_connectivity(connectivity, num_vertices, num_faces, method);
  if (!dec.ok()) return dec.take_error();
  auto topo = topology(dec->triangles, num_vertices);
  if (!topo.ok()) return topo.take_error();
  entropy::RangeDecoder rd(geometry.data(), geometry.size(), entropy::RangeDecoder::kTrimmed);
  std::vector<IVec3> q;
  TESSERA_TRY(decode_positions(topo->mesh, topo->manifold_faces, topo->opposite, num_vertices,
                               static_cast<std::int32_t>(quant.max_code()), rd, q));
  Mesh mesh = std::move(topo->mesh);
  auto& pos = mesh.mutable_positions();
  pos.resize(num_vertices);
  for (std::size_t i = 0; i < num_vertices; ++i)
    for (int k = 0; k < 3; ++k) pos[i][k] = quant.dequantize(static_cast<std::uint32_t>(q[i][k]), k);
  return mesh;
}

}  // namespace tessera::codec::direct
