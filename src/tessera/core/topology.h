// Topology analysis of a polygon mesh (any face degree) and the storage cost of the seed's data structures.
//
// Definitions (documented in docs/core.md):
// - edges: distinct unordered vertex pairs {a != b} appearing as consecutive corners of a face.
// - boundary edge: on exactly one face side; non-manifold edge: on more than two.
// - boundary loops: cycles of boundary edges, pairing at each vertex incoming with outgoing boundary half-edges.
// - components: classes of faces connected through shared edges.
// - non-manifold vertex: its incident faces do not form one fan connected through its manifold edges.
// - inconsistently oriented edge: a manifold edge whose two half-edges run the same direction.
// - orientable: every component can be oriented consistently across its manifold edges.
// - euler: used vertices - edges + faces. genus: sum over orientable components without non-manifold edges or
//   vertices of (2 - chi_c - b_c) / 2, b_c its boundary loops (for a closed surface the usual genus).
// - degenerate face: a repeated vertex index or zero area; duplicate face: same vertex set as an earlier face.
// - valence: number of edges at a vertex; valence entropy = -sum p_k log2 p_k over used vertices.
// Complexity: O(V + corners log(max valence)) time, O(V + corners) memory. Precondition: mesh.validate() ok.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera {

struct ComponentInfo {
  std::uint64_t vertices = 0, edges = 0, faces = 0, boundary_loops = 0;
  std::int64_t euler = 0;
  bool orientable = true;
  bool manifold = true;
  std::int64_t genus = -1;  // -1 when not defined (non-orientable or non-manifold component)
};

struct StorageCost {
  // Bits, with 32-bit floats and references of ceil(log2(count)) bits (seed 000, slides 27-31).
  std::uint64_t triangle_list = 0;      // every corner stores its 3 coordinates
  std::uint64_t indexed = 0;            // corners * ref(V) + 3V floats
  std::uint64_t indexed_adjacency = 0;  // corners * (ref(V) + ref(F)) + 3V floats
};

struct TopologyReport {
  std::uint64_t vertices = 0, used_vertices = 0, faces = 0, edges = 0;
  std::uint64_t boundary_edges = 0, boundary_loops = 0, components = 0;
  std::uint64_t nonmanifold_edges = 0, nonmanifold_vertices = 0;
  std::uint64_t inconsistent_edges = 0;
  bool orientable = true;
  std::int64_t euler = 0;
  std::int64_t genus = 0;
  std::uint64_t degenerate_faces = 0, duplicate_faces = 0;
  std::map<std::uint32_t, std::uint64_t> face_degrees;  // degree -> count
  std::map<std::uint32_t, std::uint64_t> valences;      // valence -> count (used vertices)
  double valence_entropy = 0.0;                          // bits / vertex
  Box3 bbox;
  StorageCost storage;
  std::vector<ComponentInfo> component_info;  // one per component, largest (by faces) first
};

Result<TopologyReport> analyze_topology(const Mesh& mesh);

// The seed's three storage costs for V vertices, F faces and `corners` face corners (3F for triangles).
StorageCost storage_cost(std::uint64_t vertices, std::uint64_t faces, std::uint64_t corners);

}  // namespace tessera
