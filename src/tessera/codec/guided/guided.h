// Geometry-guided connectivity codec (`--codec guided`): Huang, Hua, Wang & Bao, "Geometry Based Connectivity
// Compression of Triangle Mesh" (Zhejiang University), seed 001. See docs/guided.md.
//
// An Edgebreaker-like traversal conquers the mesh from a seed triangle per component; at each gate the decoder
// predicts the third vertex from geometry (the simplified ball-pivoting rank among front vertices, or a new
// vertex when the best one is not inside the pivoting ball) and the stream holds one code per step (Table 1 of
// the document, shifted by one): 0 = prediction right, 1 = the gate is a mesh-boundary edge, 2 = the other one
// of {new vertex, rank 0} (interleaved mode) / a vertex copy not among the candidates (positions-first mode),
// k + 2 = the vertex of rank k >= 1. Codes are binarised and coded with context-adaptive models on the range
// coder (entropy/range_coder.h). Interleaved mode codes each new vertex's parallelogram residual right after its
// code; positions-first mode codes every position first (Morton order, point_order.cpp) and ranks unvisited
// vertices too, so no "new vertex" guess is needed.
//
// Contract (encode): a validated all-triangle mesh; non-manifold input is cut into manifold pieces first
// (edgebreaker/closed_mesh.h, its dummy hole fans ignored), degenerate faces (repeated index) are listed at the
// end of the connectivity section, isolated vertices' positions after the traversal's. Sections: connectivity
// (a small header — mode, grid cell size, counts —, the codes and side bits, degenerate faces) and geometry.
// Decoded: every input vertex (final_to_input gives the numbering) and every face with its orientation. decode
// never trusts the stream: counts are checked against the header and the section sizes, every rank against the
// candidates present, every id against the ids decoded so far; failures are kCorrupt / kTruncated naming the section.
// O(F) expected time on meshes with bounded local sampling density, O(V + F) memory.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tessera/codec/quantization.h"
#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera::codec::guided {

struct Options {
  bool positions_first = false;
  bool brute_force_ranking = false;  // tests: rank every candidate instead of using the grids (same stream)
};

struct Streams {
  std::string connectivity, geometry;
  std::vector<std::uint32_t> final_to_input;
  // Statistics of the code stream.
  std::vector<std::uint64_t> code_histogram;  // index = code
  std::uint64_t codes = 0;
  std::uint64_t scored = 0, brute_queries = 0;  // candidates scored, exhaustive scans
};

Result<Streams> encode(const Mesh& mesh, const Quantizer& quant, const Options& options = {});

Result<Mesh> decode(std::span<const std::uint8_t> connectivity, std::span<const std::uint8_t> geometry,
                    const Quantizer& quant, std::uint64_t num_vertices, std::uint64_t num_faces);

// Zero-order entropy of a histogram, bits per symbol.
double entropy_bits(std::span<const std::uint64_t> histogram);

}  // namespace tessera::codec::guided
