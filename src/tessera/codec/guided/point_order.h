// Traversal-independent position coding for the guided codec's positions-first mode: vertices sorted along the
// Morton (Z-order) curve of their quantized coordinates, then the gaps between consecutive Morton codes.
//
// Contract: morton_order returns a permutation of 0..n-1 (ties by index); encode_morton_gaps codes the points in
// that order; decode_morton_gaps reads n points, kCorrupt if a code leaves the 3*bits-bit grid, kTruncated on
// overrun. O(n log n) encode, O(n) decode.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "tessera/codec/guided/front.h"
#include "tessera/core/result.h"
#include "tessera/entropy/range_coder.h"

namespace tessera::codec::guided {

std::vector<std::uint32_t> morton_order(std::span<const IVec3> q, int bits);
void encode_morton_gaps(std::span<const IVec3> q_sorted, int bits, entropy::RangeEncoder& enc);
Status decode_morton_gaps(std::size_t n, int bits, entropy::RangeDecoder& dec, std::vector<IVec3>& q);

}  // namespace tessera::codec::guided
