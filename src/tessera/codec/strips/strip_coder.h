// Triangle-strip connectivity coder (`--codec strips`): the seed's direct strip encoding (seed 000 slide 40,
// seed 003): strip count and lengths, two vertex references per strip start plus one per triangle, and one
// swap bit per triangle for generalized strips; references name a new vertex, a slot of a 32-entry
// move-to-front cache of recently used vertices, or (rarely) an earlier vertex by its first-use distance.
//
// Contract:
// - encode_strip_connectivity: mesh validated, all triangles (kUnsupported otherwise). Every face is kept, with
//   its orientation: strips from strips::stripify, then each degenerate face as a one-triangle strip. Vertices are
//   numbered by first use; vertex_order maps that numbering to input ids (unreferenced vertices are not in it).
//   O(F).
// - decode_strip_connectivity: never trusts the stream: counts are checked against max_triangles / max_vertices
//   and against the stream size, references against what is decoded; kTruncated / kCorrupt on failure. The
//   triangles come back in the encoder's order, in first-use numbering.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera::strips {

struct StripCoderStats {
  std::uint64_t strips = 0, triangles = 0, swaps = 0, new_refs = 0, cache_refs = 0, global_refs = 0;
};

Result<std::string> encode_strip_connectivity(const Mesh& mesh, std::vector<std::uint32_t>& vertex_order,
                                              StripCoderStats* stats = nullptr);

struct DecodedStrips {
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::uint32_t vertices = 0;  // distinct vertices referenced
};
Result<DecodedStrips> decode_strip_connectivity(std::span<const std::uint8_t> bytes, std::uint64_t max_triangles,
                                                std::uint64_t max_vertices);

}  // namespace tessera::strips
