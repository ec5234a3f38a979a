// Shelling-order connectivity coder (`--codec shelling`): De Floriani, Magillo & Puppo (1998), seed 000 slides
// 46-52; docs/shelling.md.
//
// Triangles are emitted so that each new one shares part of its boundary with the union of the previous ones.
// The coder keeps that union's boundary (the "current polygon", cycles of boundary nodes) and examines its edges
// in LIFO (or FIFO) order; each examination sends one 2-bit code: SKIP (nothing added across this edge, for now
// or for good), VERTEX (the triangle across the edge brings a new vertex), LEFT / RIGHT (it closes with the
// polygon vertex before the edge's start / after its end, removing that vertex from the polygon). Every vertex is
// sent once, every polygon edge examined once after its last change.
// Departures that make it total (any genus, boundaries, components, non-manifold input): a VERTEX whose vertex is
// already known carries an escape (its first-use number and which of its polygon nodes it joins, which splits or
// merges polygon cycles as a handle or a pinch needs); when no edge is left to examine, a restart names an
// earlier SKIP whose edge is re-examined (its code is then never SKIP) or seeds a new piece with an explicit
// triangle. Degenerate faces (a repeated vertex) are listed explicitly after the others.
//
// Contract:
// - encode_shelling: mesh validated and all triangles (kUnsupported otherwise). Every face comes back with its
//   orientation; non-degenerate faces in shelling order, then the degenerate ones. Vertices are numbered by first
//   use; vertex_order maps that numbering to input ids (unreferenced vertices are not in it). O(V + F) time and
//   memory apart from escapes (O(valence) each).
// - decode_shelling never trusts the stream: exactly max_triangles faces are decoded (the count in the container
//   header), every new vertex must be < max_vertices, every reference names a known vertex / a live polygon node,
//   no face repeats a vertex, the number of examined codes is bounded by 4x the face count, and an exhausted
//   stream is kTruncated. Allocation
//   grows only with what has been decoded. O(stream + F) time.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera::shelling {

enum class Code : std::uint8_t { kSkip = 0, kVertex = 1, kLeft = 2, kRight = 3 };

struct ShellingOptions {
  // Context model of the 2-bit codes: 0 = one adaptive model, 1 = previous code, 2 = previous code and how many
  // emitted triangles the edge's two endpoints already have (the default).
  int context = 2;
  // Edge order: false = LIFO (the default, follows the newest edges), true = FIFO (rings, as in the paper).
  bool fifo = false;
};

struct ShellingStats {
  std::uint64_t triangles = 0, degenerate = 0, vertices = 0;
  std::uint64_t codes = 0;                        // examined edges = 2-bit codes sent
  std::uint64_t skip = 0, vertex = 0, left = 0, right = 0;
  std::uint64_t escapes = 0;                      // VERTEX codes naming a known vertex (split / merge / pinch)
  std::uint64_t restarts = 0;                     // restarts re-examining a polygon node
  std::uint64_t seeds = 0;                        // explicit seed triangles (one per piece)
  std::uint64_t coded_bits = 0;                   // size of the whole stream
};

struct EncodedShelling {
  std::string bytes;
  std::vector<std::uint32_t> vertex_order;  // first-use number -> input vertex id
  ShellingStats stats;
};

struct DecodedShelling {
  std::vector<std::array<std::uint32_t, 3>> triangles;  // first-use numbering, encoder's order
  std::uint32_t vertices = 0;                           // distinct vertices referenced
  ShellingStats stats;
};

Result<EncodedShelling> encode_shelling(const Mesh& mesh, const ShellingOptions& options = {});
Result<DecodedShelling> decode_shelling(std::span<const std::uint8_t> bytes, std::uint64_t max_triangles,
                                        std::uint64_t max_vertices);

}  // namespace tessera::shelling
