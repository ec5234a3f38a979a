// Round-trip check shared by the tests, `tessera compare` and the bench programs: is a decoded mesh the input
// up to the vertex renumbering the encoder reported?
//
// Contract: `decoded_to_input[i]` names the input vertex of decoded vertex i (EncodeStats::decoded_to_input).
// The check passes when the map is a permutation of the input's vertices, the decoded faces equal the input's
// as a multiset of triangles (each kept in its orientation, any rotation), and every coordinate is within half
// a quantization step of `bits` bits over the input's bounding box. On failure the Error (kCorrupt) names the
// first difference. O((V + F) log F), allocates O(V + F).
#pragma once

#include <cstdint>
#include <span>

#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera::codec {

struct RoundTripReport {
  double max_coordinate_error = 0;  // over all vertices, absolute units
  double tolerance = 0;             // half a quantization step (plus float slack)
};

Result<RoundTripReport> verify_round_trip(const Mesh& input, const Mesh& decoded,
                                          std::span<const std::uint32_t> decoded_to_input, int bits);

}  // namespace tessera::codec
