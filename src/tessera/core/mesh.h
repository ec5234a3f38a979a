// Mesh: float positions plus faces of any degree, stored as flat arrays.
//
// Faces are kept exactly as read (quads and n-gons are never triangulated silently). The face list is a CSR
// layout: face f has the vertex ids indices[face_begin[f] .. face_begin[f+1]). Triangle meshes are the fast
// path: all_triangles() is tracked on insertion, and triangle(f) is then valid for every face.
// Optional per-vertex attributes (quality, colour) are either empty or exactly one entry per vertex.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "tessera/core/ids.h"
#include "tessera/core/result.h"
#include "tessera/core/vec.h"

namespace tessera {

struct Box3 {
  Vec3f min{0, 0, 0};
  Vec3f max{0, 0, 0};
  bool empty = true;
  double diagonal() const {
    return empty ? 0.0 : norm(Vec3d(max) - Vec3d(min));
  }
};

class Mesh {
 public:
  Mesh() { face_begin_.push_back(0); }

  // --- vertices ---
  std::size_t num_vertices() const { return positions_.size(); }
  VertexId add_vertex(Vec3f p) {
    positions_.push_back(p);
    return VertexId(static_cast<std::uint32_t>(positions_.size() - 1));
  }
  const Vec3f& position(VertexId v) const { return positions_[v.value]; }
  Vec3f& position(VertexId v) { return positions_[v.value]; }
  std::span<const Vec3f> positions() const { return positions_; }
  std::vector<Vec3f>& mutable_positions() { return positions_; }
  void reserve_vertices(std::size_t n) { positions_.reserve(n); }

  // --- faces ---
  std::size_t num_faces() const { return face_begin_.size() - 1; }
  std::size_t num_corners() const { return indices_.size(); }
  // Appends a face; ids are not checked here (validate() does that).
  FaceId add_face(std::span<const VertexId> vs);
  // Inline fast path of add_face for the decoders' inner loops (same result as add_face of {a, b, c}).
  FaceId add_triangle(VertexId a, VertexId b, VertexId c) {
    indices_.push_back(a);
    indices_.push_back(b);
    indices_.push_back(c);
    face_begin_.push_back(static_cast<std::uint32_t>(indices_.size()));
    return FaceId(static_cast<std::uint32_t>(face_begin_.size() - 2));
  }
  FaceId add_triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    return add_triangle(VertexId(a), VertexId(b), VertexId(c));
  }
  std::span<const VertexId> face(FaceId f) const {
    return {indices_.data() + face_begin_[f.value], face_begin_[f.value + 1] - face_begin_[f.value]};
  }
  std::uint32_t face_degree(FaceId f) const { return face_begin_[f.value + 1] - face_begin_[f.value]; }
  // Valid only when all_triangles(): the three vertices of triangle f.
  std::array<VertexId, 3> triangle(FaceId f) const {
    const VertexId* p = indices_.data() + 3 * static_cast<std::size_t>(f.value);
    return {p[0], p[1], p[2]};
  }
  bool all_triangles() const { return all_triangles_; }
  // Flat corner array: when all_triangles(), corner c belongs to face c/3.
  std::span<const VertexId> indices() const { return indices_; }
  std::span<const std::uint32_t> face_begin() const { return face_begin_; }
  void reserve_faces(std::size_t faces, std::size_t corners) {
    face_begin_.reserve(faces + 1);
    indices_.reserve(corners);
  }
  // Replaces all faces by corners.size() / 3 triangles, triangle f = corners[3f .. 3f+3), taking over the array
  // (no copy; the face offsets are built here, so a decoder can fill the corners first and add the offsets last).
  // corners.size() must be a multiple of 3; ids are not checked here (validate() does that).
  void assign_triangles(std::vector<VertexId>&& corners);

  // --- optional per-vertex attributes (empty, or one per vertex) ---
  std::vector<float>& vertex_quality() { return quality_; }
  const std::vector<float>& vertex_quality() const { return quality_; }
  std::vector<std::array<std::uint8_t, 3>>& vertex_colors() { return colors_; }
  const std::vector<std::array<std::uint8_t, 3>>& vertex_colors() const { return colors_; }

  void clear();
  Box3 bounding_box() const;  // over all vertices (referenced or not); empty if there are none

  // Checks every face index is < num_vertices(), faces have >= 3 corners, positions are finite, attribute arrays
  // have the right size. O(V + corners).
  Status validate() const;

  friend bool operator==(const Mesh& a, const Mesh& b) {
    return a.positions_ == b.positions_ && a.face_begin_ == b.face_begin_ && a.indices_ == b.indices_;
  }

 private:
  std::vector<Vec3f> positions_;
  std::vector<std::uint32_t> face_begin_;
  std::vector<VertexId> indices_;
  std::vector<float> quality_;
  std::vector<std::array<std::uint8_t, 3>> colors_;
  bool all_triangles_ = true;
};

}  // namespace tessera
