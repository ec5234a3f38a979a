// Geometry coding of quantized positions over a decoded connectivity: multi-parallelogram prediction and
// context-modelled residuals. Shared bit for bit by encoder and decoder.
//
// Contract: vertices are coded in a greedy order computed from the connectivity alone (most parallelograms
// available first; positions come back indexed by vertex id); vertex v is predicted from the faces around it whose
// other two vertices are already coded: the mean of every parallelogram x + y - z whose opposite vertex z is also
// coded (in the angle mode each mixed with the apex predicted from the angles around x and y; or, with 2..4 of
// them, the encoder's chosen subset), else the mean of such edges' midpoints, else a coded
// neighbour, else the previously coded vertex. `opposite` must come from
// decode_connectivity (so both sides see the same corners); a fan walk is bounded, so inconsistent corner data
// from a corrupt stream yields kCorrupt, never a hang. O(V + F) time, O(V) extra memory.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tessera/core/mesh.h"
#include "tessera/core/result.h"
#include "tessera/entropy/range_coder.h"

namespace tessera::codec {

using IVec3 = std::array<std::int32_t, 3>;

// Encodes q[0..n) (n = q.size()) as a complete range-coded stream; faces are the first `manifold_faces` faces
// of `mesh`. The stream starts with one direct bit choosing the predictor (0: mean of all parallelograms,
// 1: the parallelogram of v's creation triangle, i.e. of its lowest corner; this encoder writes 0, decoders read
// both), then one direct bit choosing the residual frame (0: world axes, 1: rotated so the normal is axis 0;
// then a flag and, if set, the 16 blend weights, then the angle prediction's flag and weight; docs/format.md §7).
// threads > 1: the encoder's per-mesh trials run on two threads (same bytes for every thread count).
std::string encode_positions(const Mesh& mesh, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                             std::span<const IVec3> q, std::int32_t max_code, unsigned threads = 1);
// The same into an existing stream with the multi-parallelogram predictor (mode bit 0), no trial.
void encode_positions(const Mesh& mesh, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                      std::span<const IVec3> q, std::int32_t max_code, entropy::RangeEncoder& enc);
// The geometry models' priors (docs/format.md §7, part of the format): per residual frame (0: world axes,
// 1: rotated) and prior slot, the initial probability of a 0 as p0 >> 4 (0: no prior, p = 1/2) and the initial
// update count of the model (its warm-up stage: how much the prior is trusted). The default set is the trained
// table of geometry_priors.h (made by bench/train_priors.cpp); encoder and decoder both start from it.
inline constexpr std::size_t kGeometryPriorSlots = 2295;
struct GeometryPriors {
  const std::uint16_t* p[2];  // [frame][slot]
  const std::uint8_t* n[2];   // [frame][slot]
};
const GeometryPriors& default_geometry_priors();
// The final model states of encoded meshes, per frame and slot (update-count weighted sums), for the trainer.
struct GeometryModelTally {
  std::vector<double> sum_pn[2], sum_ppn[2], sum_n[2];  // sum of p0 * n, p0^2 * n and n (p0 in [0, 1))
};
// encode_positions with the given priors (nullptr: every model at p = 1/2, n = 0) instead of the default ones;
// with `tally`, adds the final model states of the pass that was kept (bench/train_priors.cpp). Only
// encode_positions' priors decode.
// The model family of a prior slot (residual lengths, mantissas, their partners', selection, sign, snap, snap
// partners', snap index: 0..8), for the trainer's per-family trust.
int geometry_prior_family(std::size_t slot);
std::string encode_positions_with(const Mesh& mesh, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                                  std::span<const IVec3> q, std::int32_t max_code, const GeometryPriors* priors,
                                  GeometryModelTally* tally, unsigned threads = 1);
// Decodes n positions into q; kCorrupt when a decoded coordinate leaves [0, max_code], kTruncated on overrun.
Status decode_positions(const Mesh& mesh, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                        std::size_t n, std::int32_t max_code, entropy::RangeDecoder& dec, std::vector<IVec3>& q);

// The same for n = codes.size() vertices, using the output positions themselves as the decoder's working memory
// (no code, activity or corner arrays: what keeps the decode peak low): on success the low 24 bits of
// std::bit_cast<std::uint32_t>(codes[v][k]) are the code of vertex v on axis k, the high 8 bits are scratch (mask
// them). The contents are unspecified on failure. max_code < 2^24. The faces are given as a flat triangle corner
// array (what mesh.indices() of a triangle mesh is), so a decoder need not have built the face offsets yet.
Status decode_position_codes(std::span<const VertexId> corners, std::uint64_t manifold_faces,
                             std::span<const std::uint32_t> opposite, std::int32_t max_code, entropy::RangeDecoder& dec, std::span<Vec3f> codes);

}  // namespace tessera::codec
