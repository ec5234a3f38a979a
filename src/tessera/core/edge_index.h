// EdgeIndex: the undirected edges of a polygon mesh and, for each, the face sides ("half-edges") on it.
//
// Half-edge h is corner h of the mesh's flat corner array: it runs from indices[h] to the next corner of the same
// face. Edges group half-edges by unordered vertex pair; an edge with one half-edge is a boundary edge, two is a
// manifold edge (consistently oriented when they run in opposite directions), more is a non-manifold edge.
// Half-edges whose two ends are the same vertex (faces with a repeated index) belong to no edge (edge_of = invalid).
// Build: O(corners + V) time and memory (counting sort by lower vertex, then a sort within each vertex bucket).
// Precondition: mesh.validate() succeeded.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "tessera/core/ids.h"
#include "tessera/core/mesh.h"

namespace tessera {

class EdgeIndex {
 public:
  explicit EdgeIndex(const Mesh& mesh);

  std::size_t num_edges() const { return edge_begin_.size() - 1; }
  // Edge of half-edge h (invalid for a degenerate half-edge a->a).
  EdgeId edge_of(CornerId h) const { return edge_of_[h.value]; }
  // Half-edges lying on edge e, in increasing corner order.
  std::span<const CornerId> half_edges(EdgeId e) const {
    return {half_edges_.data() + edge_begin_[e.value], edge_begin_[e.value + 1] - edge_begin_[e.value]};
  }
  std::uint32_t multiplicity(EdgeId e) const { return edge_begin_[e.value + 1] - edge_begin_[e.value]; }
  // Endpoints of edge e, lower id first.
  VertexId v0(EdgeId e) const { return ends_[2 * e.value]; }
  VertexId v1(EdgeId e) const { return ends_[2 * e.value + 1]; }
  // Start / end vertex of half-edge h, and the face it belongs to.
  VertexId from(CornerId h) const { return VertexId(mesh_indices_[h.value]); }
  VertexId to(CornerId h) const { return VertexId(mesh_indices_[next_[h.value]]); }
  CornerId next_in_face(CornerId h) const { return CornerId(next_[h.value]); }
  CornerId prev_in_face(CornerId h) const { return CornerId(prev_[h.value]); }
  FaceId face_of(CornerId h) const { return FaceId(face_of_[h.value]); }

 private:
  std::vector<std::uint32_t> mesh_indices_;  // copy of corner -> vertex
  std::vector<std::uint32_t> next_, prev_, face_of_;
  std::vector<EdgeId> edge_of_;
  std::vector<std::uint32_t> edge_begin_;
  std::vector<CornerId> half_edges_;
  std::vector<VertexId> ends_;
};

}  // namespace tessera
