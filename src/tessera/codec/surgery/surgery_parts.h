// Internal pieces of the topological surgery codec, shared by its encoder and decoder (not a public API).
//
// A closed manifold piece is described by three symbol sequences (ComponentSymbols):
// - the vertex spanning tree (VST) as child counts in preorder, children ordered as the cut edges come around
//   each vertex (starting after the parent edge);
// - the jump edges: the 2g extra cut edges that make the cut surface a disk on a genus-g piece, each given by its
//   two ends (vertex, slot in that vertex's cyclic list of cut edges);
// - the triangle tree of the cut polygon in preorder: leaf, left-only, right-only or branching node.
// bounding_loop + triangulate (bounding_loop.cpp) turn them back into triangles.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tessera/codec/edgebreaker/closed_mesh.h"
#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera::codec::surgery {

constexpr std::uint32_t kNone = 0xFFFFFFFFu;
constexpr std::uint32_t kDummy = 0xFFFFFFFEu;

// Triangle tree node kinds. The node covers polygon interval [a, b] and is triangle (a, m, b).
enum TriKind : std::uint8_t { kLeaf = 0, kLeft = 1, kRight = 2, kBranch = 3 };  // kLeft: only child (a, m), m = b-1

struct Jump {
  std::uint32_t a = 0, slot_a = 0, b = 0, slot_b = 0;  // component-local vertex ids (preorder), slots
};

struct ComponentSymbols {
  std::vector<std::uint32_t> child_count;  // VST, preorder; [0] is the root
  std::vector<Jump> jumps;
  std::vector<std::uint8_t> tri_kind;      // triangle tree, preorder, size = polygon size - 2
};

// --- vertex_tree.cpp (encoder side) ---
struct Cut {
  std::vector<ComponentSymbols> components;
  std::vector<std::uint32_t> traversal;  // closed-mesh vertex per traversal id (components concatenated)
};
// Fails with kInternal only if `cm` is not a closed oriented manifold (a bug upstream).
Result<Cut> cut_closed_mesh(const eb::ClosedMesh& cm);

// --- bounding_loop.cpp (both sides) ---
// Component-local vertex of each polygon position (size 2 * (V - 1 + jumps)); kCorrupt if the symbols do not
// describe one closed walk.
Result<std::vector<std::uint32_t>> bounding_loop(std::span<const std::uint32_t> child_count,
                                                 std::span<const Jump> jumps);
// Triangles (polygon positions a < m < b, oriented a -> m -> b) of the triangle tree over a polygon of n sides.
Result<std::vector<std::array<std::uint32_t, 3>>> triangulate(std::span<const std::uint8_t> kinds, std::uint32_t n);

// --- surgery_coder.cpp (entropy coding) ---
struct Meta {
  std::uint64_t trav_vertices = 0, isolated = 0;
  std::vector<std::uint32_t> dummies;                              // traversal ids, ascending
  std::vector<std::pair<std::uint32_t, std::uint32_t>> glue;       // (traversal id, final id), ascending
  std::vector<std::array<std::uint32_t, 3>> degenerate;            // final ids
};
struct BitSplit {
  std::uint64_t meta = 0, vst = 0, jumps = 0, tree = 0, marching = 0;
  std::uint64_t vst_runs = 0, triangle_runs = 0;
};
std::string write_connectivity(const Meta& meta, std::span<const ComponentSymbols> comps, BitSplit* split);

struct DecodedConnectivity {
  Mesh mesh;                              // num_vertices vertices at the origin; real faces, then degenerate
  std::uint64_t manifold_faces = 0;
  std::vector<std::uint32_t> parent;      // VST parent per traversal id (kNone for roots)
  std::vector<std::uint32_t> final_of;    // final id per traversal id, kDummy for dummy vertices
};
Result<DecodedConnectivity> read_connectivity(std::span<const std::uint8_t> bytes, std::uint64_t num_vertices,
                                              std::uint64_t num_faces);

}  // namespace tessera::codec::surgery
