// CornerTable: compact adjacency for triangle meshes (Rossignac's corner table: V and O arrays).
//
// Corner c is corner c%3 of triangle c/3. vertex(c) is its vertex; opposite(c) is the corner facing c across the
// edge (next(c), prev(c)) in the neighbouring triangle, or invalid when that edge is a boundary edge, a non-manifold
// edge (> 2 triangles) or an inconsistently oriented manifold edge. Non-manifold input is represented faithfully:
// no triangle or vertex is dropped or duplicated; edge_multiplicity(c) tells how many triangles share the edge
// facing c, and vertex_corners(v) lists every corner of v (vertex -> incident faces), whatever its topology.
// Build: O(V + F) time and memory. Fails (kUnsupported) when the mesh has a non-triangle face, (kInvalidInput) when
// mesh.validate() fails.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "tessera/core/ids.h"
#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera {

class CornerTable {
 public:
  static Result<CornerTable> build(const Mesh& mesh);

  std::size_t num_corners() const { return v_.size(); }
  std::size_t num_faces() const { return v_.size() / 3; }
  std::size_t num_vertices() const { return vc_begin_.size() - 1; }

  static CornerId next(CornerId c) { return CornerId(c.value % 3 == 2 ? c.value - 2 : c.value + 1); }
  static CornerId prev(CornerId c) { return CornerId(c.value % 3 == 0 ? c.value + 2 : c.value - 1); }
  static FaceId face(CornerId c) { return FaceId(c.value / 3); }
  static CornerId corner(FaceId f, int k) { return CornerId(3 * f.value + static_cast<std::uint32_t>(k)); }

  VertexId vertex(CornerId c) const { return v_[c.value]; }
  CornerId opposite(CornerId c) const { return o_[c.value]; }
  // Number of triangles on the edge facing corner c (1 = boundary, 2 = manifold, > 2 non-manifold).
  std::uint32_t edge_multiplicity(CornerId c) const { return mult_[c.value]; }

  // face -> vertices, face -> adjacent faces (invalid where there is no unique manifold neighbour).
  std::array<VertexId, 3> face_vertices(FaceId f) const {
    return {v_[3 * f.value], v_[3 * f.value + 1], v_[3 * f.value + 2]};
  }
  std::array<FaceId, 3> face_neighbours(FaceId f) const;
  // vertex -> every corner at that vertex (hence every incident face), in increasing corner order.
  std::span<const CornerId> vertex_corners(VertexId v) const {
    return {vc_.data() + vc_begin_[v.value], vc_begin_[v.value + 1] - vc_begin_[v.value]};
  }

 private:
  std::vector<VertexId> v_;
  std::vector<CornerId> o_;
  std::vector<std::uint32_t> mult_;
  std::vector<std::uint32_t> vc_begin_;
  std::vector<CornerId> vc_;
};

}  // namespace tessera
