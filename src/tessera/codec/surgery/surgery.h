// `--codec surgery`: Taubin & Rossignac's topological surgery (1998) with tree-predicted geometry.
//
// Contract:
// - encode takes a validated all-triangle mesh (anything the single-rate codec accepts: non-manifold edges and
//   vertices, degenerate and duplicate faces, isolated vertices) and the fitted quantizer. The mesh is first cut
//   into closed oriented manifold pieces (edgebreaker/closed_mesh.h: boundary loops closed by dummy vertices,
//   non-manifold vertices split, a glue map restoring them); each piece of any genus is coded as a vertex
//   spanning tree, its jump edges (2g per piece) and the triangle tree of the cut polygon with marching bits.
//   Positions are coded in vertex-tree order, each predicted from its nearest K vertex-tree ancestors with
//   least-squares coefficients stored in the stream. Sections: connectivity, geometry (no meta section).
// - The decoded mesh has the input's faces (orientation kept): non-degenerate ones in triangle-tree order, then
//   the degenerate ones; vertices in vertex-tree preorder, unreferenced ones last (final_to_input).
// - decode never trusts the streams: counts must agree with the container header, every read is bounds-checked,
//   allocations grow only with decoded data; failures are kCorrupt / kTruncated naming the section.
// Complexity: O(V + F) time and memory on both sides (expected, one hash map in the encoder).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tessera/codec/prediction.h"
#include "tessera/codec/quantization.h"
#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera::codec::surgery {

struct Streams {
  std::string connectivity, geometry;
  std::vector<std::uint32_t> final_to_input;
  // Split of the connectivity section in bits (byte-exact boundaries of its sub-streams, summed = 8 * size).
  std::uint64_t meta_bits = 0, vst_bits = 0, jump_bits = 0, tree_bits = 0, marching_bits = 0;
  std::uint64_t components = 0, jump_edges = 0, vst_runs = 0, triangle_runs = 0;
  int predictor_order = 0;            // K chosen for the tree predictor
  std::uint64_t parallelogram_bits = 0;  // size of codec/prediction.h's geometry stream (if requested)
  double parallelogram_seconds = 0;      // time spent on that comparison (part of the encode time)
};

// compare_parallelogram: also run the shared multi-parallelogram coder on the decoded connectivity and report
// its size in Streams::parallelogram_bits (for comparison only; it is not stored).
Result<Streams> encode(const Mesh& mesh, const Quantizer& quant, bool compare_parallelogram = false);
Result<Mesh> decode(std::span<const std::uint8_t> connectivity, std::span<const std::uint8_t> geometry,
                    const Quantizer& quant, std::uint64_t num_vertices, std::uint64_t num_faces);

// --- tree predictor (tree_predictor.cpp) ---

constexpr int kMaxOrder = 4;      // K <= 4 ancestors
constexpr int kCoeffFracBits = 16;  // fixed-point coefficients

// Per vertex (final id), its nearest vertex-tree ancestors that carry a position (dummy vertices skipped),
// nearest first; count[v] in 0..kMaxOrder. Every ancestor id is < v.
struct Ancestry {
  std::vector<std::array<std::uint32_t, kMaxOrder>> anc;
  std::vector<std::uint8_t> count;
};
// parent: vertex-tree parent per traversal id (kNone = root); final_of: final id per traversal id or kDummy
// (= 0xFFFFFFFE); n: number of final vertices (vertices never traversed get no ancestors).
Ancestry make_ancestry(std::span<const std::uint32_t> parent, std::span<const std::uint32_t> final_of, std::size_t n);

// Least-squares coefficients of x_v = x_a1 + sum_{i=2..k} mu_i (x_ai - x_a1) over every vertex with >= k
// ancestors (all three coordinates pooled), i.e. eq. 3.1 with the lambdas constrained to sum to 1.
// Returns k-1 values (empty for k = 1); zeros where the system is singular.
std::vector<double> fit_coefficients(std::span<const IVec3> q, const Ancestry& a, int k);

// Geometry stream: the order K (1..4, chosen by trial coding), the fixed-point coefficients of orders 2..K,
// then the range-coded residuals in id order.
std::string encode_tree_geometry(std::span<const IVec3> q, const Ancestry& a, std::int32_t max_code,
                                 int* chosen_order = nullptr);
Status decode_tree_geometry(std::span<const std::uint8_t> bytes, const Ancestry& a, std::size_t n,
                            std::int32_t max_code, std::vector<IVec3>& q);

}  // namespace tessera::codec::surgery
