// Turning an arbitrary indexed triangle mesh into closed, oriented, vertex-manifold pieces for Edgebreaker.
//
// Contract (build_closed_mesh):
// - Faces with a repeated vertex index are set aside in `degenerate` (original ids, original orientation).
// - Every edge shared by exactly two faces with opposite orientations is kept (twins); every other edge
//   (boundary, non-manifold, or inconsistently oriented) is cut. Vertices are then split into one copy per fan
//   of faces around them, so every split vertex is manifold; `original` maps each split vertex back.
// - Each boundary loop of the cut surface is closed by a fan around a new dummy vertex (ids >= num_split),
//   whose faces are appended after the real ones (ids >= num_real_faces). Real faces keep their orientation.
// - Vertices that no non-degenerate face references are listed in `isolated` (ascending original ids).
// Complexity: O(F + V) time and memory.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "tessera/core/mesh.h"

namespace tessera::codec::eb {

constexpr std::uint32_t kNone = 0xFFFFFFFFu;

inline std::uint32_t next_corner(std::uint32_t c) { return c % 3 == 2 ? c - 2 : c + 1; }
inline std::uint32_t prev_corner(std::uint32_t c) { return c % 3 == 0 ? c + 2 : c - 1; }

struct ClosedMesh {
  std::vector<std::uint32_t> corner_vertex;  // 3 per face
  std::vector<std::uint32_t> twin;           // corner c's half-edge v(c)->v(next(c)) is reversed by twin[c]
  std::uint32_t num_vertices = 0;            // split + dummy
  std::uint32_t num_split = 0;               // ids < num_split are real (split) vertices
  std::uint32_t num_real_faces = 0;
  std::vector<std::uint32_t> original;       // per split vertex: input vertex id
  std::vector<std::array<std::uint32_t, 3>> degenerate;
  std::vector<std::uint32_t> isolated;
  std::uint32_t num_faces() const { return static_cast<std::uint32_t>(corner_vertex.size() / 3); }
};

ClosedMesh build_closed_mesh(const Mesh& mesh);

}  // namespace tessera::codec::eb
